//! The PLCopen TC6 XML project of a robot carries, in the schema's own elements, what
//! the schema has: the DUTs' array types and the status ENUM in `<types><dataTypes>`,
//! the GVL as a `<globalVars>` list of a `<configuration>`, every POU in `<pous>`; and in
//! vendor `<addData>` only what TC6 2.01 lacks: the METHODs (their declaration as text
//! keeps `PRIVATE`), the
//! UNION of the bit tests and the GVL's `qualified_only` attribute. No TC6 schema file
//! is available from the package registries this project uses, so the structure is
//! checked here element by element (CI also checks that every file is well-formed XML).

use std::path::{Path, PathBuf};

use taut_modelgen::emit;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("modelgen lies inside the workspace")
        .to_path_buf()
}

/// The text between the first `<tag` and its `</tag>`.
fn element<'a>(xml: &'a str, tag: &str) -> &'a str {
    let open = xml
        .find(&format!("<{tag}"))
        .unwrap_or_else(|| panic!("no <{tag}>"));
    let close = xml[open..]
        .find(&format!("</{tag}>"))
        .unwrap_or_else(|| panic!("no </{tag}>"))
        + open;
    &xml[open..close]
}

#[test]
fn the_plcopen_project_holds_dut_gvl_and_pous_in_standard_elements() {
    let root = workspace_root();
    for robot in ["paper-config1", "spatial-cube8"] {
        let generated = emit::generate_robot(&root.join(format!("robots/{robot}.toml")), &root)
            .unwrap_or_else(|e| panic!("{e}"));
        let module = &generated.code.module;
        let xml = &generated
            .st
            .iter()
            .find(|(n, _)| *n == emit::st::plcopen_file(module))
            .expect("the PLCopen file")
            .1;
        let dut_names: Vec<String> = generated
            .st
            .iter()
            .filter_map(|(n, _)| n.strip_suffix(".TcDUT").map(str::to_string))
            .collect();
        assert!(dut_names.len() >= 5, "{robot}: {dut_names:?}");
        let data_types = element(xml, "dataTypes");
        for dut in &dut_names {
            assert!(
                data_types.contains(&format!("<dataType name=\"{dut}\">")),
                "{robot}: {dut} not in <dataTypes>"
            );
        }
        // Arrays and the ENUM in the schema's elements.
        let vector = element(
            &data_types[data_types.find("name=\"T_CoordVector\"").unwrap()..],
            "baseType",
        );
        assert!(vector.contains("<array>") && vector.contains("<dimension lower=\"1\""));
        let status = element(
            &data_types[data_types.find("name=\"E_TautStatus\"").unwrap()..],
            "baseType",
        );
        for member in [
            "Ok",
            "Infeasible",
            "Degenerate",
            "InputFault",
            "OutputFault",
        ] {
            assert!(
                status.contains(&format!("<value name=\"{member}\"")),
                "{member}"
            );
        }
        // The GVL: a standard global variable list of a configuration, not vendor data.
        let instances = element(xml, "instances");
        let configuration = element(instances, "configuration");
        assert!(configuration.contains("<globalVars name=\"GVL_Robot\" constant=\"true\">"));
        assert!(configuration.contains("<variable name=\"nCoordinates\">"));
        assert!(
            !xml.contains("plcopenxml/globalvars"),
            "{robot}: the GVL in addData"
        );
        // Every native POU (but the TcUnit suite) is a <pou>; the controller's methods are
        // vendor data with their access.
        for (name, _) in generated.st.iter().filter(|(n, _)| n.ends_with(".TcPOU")) {
            let pou = name.trim_end_matches(".TcPOU");
            if pou == "FB_TautTests" {
                continue;
            }
            assert!(
                xml.contains(&format!("<pou name=\"{pou}\" ")),
                "{robot}: {pou} not a <pou>"
            );
        }
        if xml.contains("<pou name=\"FB_Controller\" ") {
            assert!(xml.contains("<Method name=\"Hold\"") && xml.contains("METHOD PRIVATE Hold"));
            assert!(xml.contains("<Method name=\"Reset\""));
        }
        // Interfaces name the DUTs (the active-set FB_Redistribute's working storage in
        // VAR is anonymous arrays, which IEC allows outside interfaces).
        assert!(xml.contains("<derived name=\"T_CoordVector\" />"));
        let pous = element(xml, "pous");
        for section in ["inputVars", "outputVars", "inOutVars"] {
            let mut rest = pous;
            while let Some(at) = rest.find(&format!("<{section}>")) {
                let vars = element(&rest[at..], section);
                assert!(
                    !vars.contains("<array>"),
                    "{robot}: an anonymous array in {section}"
                );
                rest = &rest[at + section.len() + 2..];
            }
        }
    }
}
