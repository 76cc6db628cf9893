//! File formats: the GVL, the TwinCAT XML frames (askama templates) and PLCopen TC6 XML.

use super::*;

/// The constants of `GVL_Robot`.
pub(super) fn gvl_vars(code: &RobotCode) -> Result<Vec<Var>, StError> {
    let lit = |name: &str, x: f64| {
        literal(x).ok_or_else(|| error(name, format!("the constant {x} has no ST literal")))
    };
    let int = |name: &str, k: usize, doc: &str| Var {
        name: name.into(),
        ty: Ty::Int,
        init: Some(vec![k.to_string()]),
        doc: doc.into(),
    };
    let mut vars = vec![
        int(
            "nCoordinates",
            code.n,
            &format!("generalized coordinates ({})", code.coordinates.join(", ")),
        ),
        int("nCables", code.m, "cables"),
        int(
            "nFkIterations",
            crate::emit::rust::FK_ITERATIONS,
            "Gauss-Newton steps of FB_ForwardKinematics",
        ),
    ];
    for (name, value, doc) in &code.constants {
        vars.push(Var {
            name: gvl_name(
                &format!("f{}", camel(name)),
                RUNTIME_CONSTANTS.contains(&name.as_str()),
            ),
            ty: Ty::LReal,
            init: Some(vec![lit(name, *value)?]),
            doc: doc.clone(),
        });
    }
    if let Some(d) = &code.controller {
        let law = default_law(d);
        vars.push(Var {
            name: gvl_name("nLaw", true),
            ty: Ty::Int,
            init: Some(vec![law.to_string()]),
            doc: "the description's default law: 0 law B (integral), 1 law A (terminal), \
                  2 law C (compliant, the robust mode)"
                .into(),
        });
        let mut vector = |name: &str, values: &[f64], doc: &str| -> Result<(), StError> {
            vars.push(Var {
                name: gvl_name(&format!("a{}", camel(name)), name != "home"),
                ty: Ty::array(code, &[values.len()]),
                init: Some(
                    values
                        .iter()
                        .map(|&v| lit(name, v))
                        .collect::<Result<_, _>>()?,
                ),
                doc: doc.into(),
            });
            Ok(())
        };
        vector(
            "home",
            &d.home,
            "home pose (m, rad): where the controller starts",
        )?;
        for (name, values, doc) in &d.vectors {
            vector(name, values, doc)?;
        }
        for (name, value, doc) in &d.scalars {
            vars.push(Var {
                name: gvl_name(&format!("f{}", camel(name)), true),
                ty: Ty::LReal,
                init: Some(vec![lit(name, *value)?]),
                doc: doc.clone(),
            });
        }
    }
    if has_active_set(code) {
        // The fallback's weights: the IR of redundancy 1 bakes them in, the active-set
        // block reads them here.
        let (name, values, doc) = code
            .vector_constants
            .iter()
            .find(|(name, _, _)| name == "redistribution_weights")
            .ok_or_else(|| error(GVL, "the robot has no redistribution weights"))?;
        vars.push(Var {
            name: WEIGHTS.into(),
            ty: Ty::array(code, &[values.len()]),
            init: Some(
                values
                    .iter()
                    .map(|&v| lit(name, v))
                    .collect::<Result<_, _>>()?,
            ),
            doc: doc.clone(),
        });
    }
    let mut seen: Vec<String> = Vec::new();
    for v in &vars {
        check_identifier(&v.name).map_err(|m| error(GVL, m))?;
        let upper = v.name.to_ascii_uppercase();
        if seen.contains(&upper) {
            return Err(error(GVL, format!("`{}` is declared twice", v.name)));
        }
        seen.push(upper);
    }
    Ok(vars)
}

/// The header shared by the GVL and the PLCopen file: provenance and every POU's
/// operation count.
pub(super) fn summary(code: &RobotCode, version: &str) -> Vec<String> {
    let mut lines = vec![format!(
        "Structured Text (IEC 61131-3, TwinCAT 3) for the robot {}.",
        code.robot
    )];
    lines.extend(provenance(code, version));
    lines.push(String::new());
    lines.push("Operations per function block:".into());
    for f in &code.functions {
        lines.push(format!(
            "- {}: {}",
            fb_name(&f.name),
            crate::emit::rust::ops(f)
        ));
    }
    lines.push(format!(
        "- FB_ForwardKinematics: {} x FB_FkStep",
        crate::emit::rust::FK_ITERATIONS
    ));
    if has_active_set(code) {
        let (bound, _) = active_set_operations(code.m, code.n);
        lines.push(format!(
            "- FB_Redistribute (the active-set method, iterative): at most {bound} ops per call"
        ));
    }
    lines
}

#[derive(Template)]
#[template(path = "st/pou.TcPOU.txt", escape = "none")]
pub(super) struct PouTemplate {
    pub(super) name: String,
    pub(super) id: String,
    pub(super) declaration: String,
    pub(super) body: String,
    pub(super) methods: Vec<MethodText>,
}

pub(super) struct MethodText {
    pub(super) name: String,
    pub(super) id: String,
    pub(super) declaration: String,
    pub(super) body: String,
}

#[derive(Template)]
#[template(path = "st/gvl.TcGVL.txt", escape = "none")]
pub(super) struct GvlTemplate {
    pub(super) name: String,
    pub(super) id: String,
    pub(super) declaration: String,
}

pub(super) fn tc_pou(module: &str, pou: &Pou) -> Result<String, StError> {
    let t = PouTemplate {
        name: pou.name.clone(),
        id: guid(module, &pou.name),
        declaration: pou.declaration(),
        body: pou.body_text(),
        methods: pou
            .methods
            .iter()
            .map(|m| MethodText {
                name: m.name.clone(),
                id: guid(module, &format!("{}/{}", pou.name, m.name)),
                declaration: m.declaration(),
                body: joined(&m.body),
            })
            .collect(),
    };
    t.render()
        .map(|s| s + "\n")
        .map_err(|e| error(&pou.name, format!("template: {e}")))
}

pub(super) fn gvl_declaration(code: &RobotCode, version: &str, vars: &[Var]) -> String {
    let mut out = comment_block(&summary(code, version));
    out.push("{attribute 'qualified_only'}".into());
    out.push("VAR_GLOBAL CONSTANT".into());
    out.extend(vars.iter().map(Var::line));
    out.push("END_VAR".into());
    joined(&out)
}

/// XML text escaping (element content and attribute values).
pub(super) fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A minimal indenting XML writer for the PLCopen file.
pub(super) struct Xml {
    pub(super) lines: Vec<String>,
    pub(super) depth: usize,
}

impl Xml {
    pub(super) fn line(&mut self, text: impl AsRef<str>) {
        self.lines
            .push(format!("{}{}", "  ".repeat(self.depth), text.as_ref()));
    }

    pub(super) fn open(&mut self, tag: impl AsRef<str>) {
        self.line(format!("<{}>", tag.as_ref()));
        self.depth += 1;
    }

    pub(super) fn close(&mut self, name: &str) {
        self.depth -= 1;
        self.line(format!("</{name}>"));
    }

    /// `<xhtml>` with `text` verbatim (escaped), as PLCopen holds ST and documentation.
    pub(super) fn xhtml(&mut self, text: &str) {
        let pad = "  ".repeat(self.depth);
        self.lines.push(format!(
            "{pad}<xhtml xmlns=\"http://www.w3.org/1999/xhtml\">{}</xhtml>",
            xml(text)
        ));
    }

    pub(super) fn ty(&mut self, ty: &Ty) {
        self.open("type");
        match ty {
            Ty::LReal => self.line("<LREAL />"),
            Ty::Bool => self.line("<BOOL />"),
            Ty::Int => self.line("<INT />"),
            Ty::Word => self.line("<LWORD />"),
            Ty::Derived(_) | Ty::Array(..) | Ty::Status => {
                self.line(format!("<derived name=\"{}\" />", xml(&ty.text())))
            }
            Ty::Work(dims, elem) => {
                self.open("array");
                for d in dims {
                    self.line(format!("<dimension lower=\"1\" upper=\"{d}\" />"));
                }
                self.open("baseType");
                self.line(format!("<{} />", elem.text()));
                self.close("baseType");
                self.close("array");
            }
        }
        self.close("type");
    }

    pub(super) fn variable(&mut self, v: &Var) {
        if v.ty == Ty::LReal && v.init.is_none() && v.doc.is_empty() {
            // The bulk of a file: the temporaries, one line each.
            let name = xml(&v.name);
            self.line(format!(
                "<variable name=\"{name}\"><type><LREAL /></type></variable>"
            ));
            return;
        }
        self.open(format!("variable name=\"{}\"", xml(&v.name)));
        self.ty(&v.ty);
        if let Some(values) = &v.init {
            self.open("initialValue");
            if matches!(v.ty, Ty::Array(..)) && !is_reference(values) {
                self.open("arrayValue");
                for value in values {
                    self.line(format!(
                        "<value><simpleValue value=\"{}\" /></value>",
                        xml(value)
                    ));
                }
                self.close("arrayValue");
            } else {
                self.line(format!(
                    "<simpleValue value=\"{}\" />",
                    xml(&values.join(", "))
                ));
            }
            self.close("initialValue");
        }
        if !v.doc.is_empty() {
            self.open("documentation");
            self.xhtml(&v.doc);
            self.close("documentation");
        }
        self.close("variable");
    }

    pub(super) fn vars(&mut self, tag: &str, vars: &[Var]) {
        if vars.is_empty() {
            return;
        }
        self.open(tag);
        for v in vars {
            self.variable(v);
        }
        self.close(tag);
    }

    /// One TC6 `<dataType>`: arrays and the ENUM in the schema's own elements (array bounds
    /// as the literals the schema requires); the UNION, which the schema lacks, as
    /// CODESYS's vendor `union` data with its members.
    pub(super) fn data_type(&mut self, dut: &Dut) {
        self.open(format!("dataType name=\"{}\"", xml(&dut.name)));
        self.open("baseType");
        match &dut.kind {
            DutKind::Array(dims) => {
                self.open("array");
                for d in dims {
                    self.line(format!("<dimension lower=\"1\" upper=\"{d}\" />"));
                }
                self.open("baseType");
                self.line("<LREAL />");
                self.close("baseType");
                self.close("array");
            }
            DutKind::Status => {
                self.open("enum");
                self.open("values");
                for (name, value) in STATUS_VALUES {
                    self.line(format!("<value name=\"{name}\" value=\"{value}\" />"));
                }
                self.close("values");
                self.close("enum");
            }
            DutKind::Bits => {
                self.open("struct");
                self.variable(&Var::new("fValue", Ty::LReal, "the value"));
                self.variable(&Var::new("nBits", Ty::Word, "its IEEE 754 bits"));
                self.close("struct");
            }
        }
        self.close("baseType");
        if dut.kind == DutKind::Bits {
            self.open("addData");
            self.open(
                "data name=\"http://www.3s-software.com/plcopenxml/union\" \
                 handleUnknown=\"implementation\"",
            );
            self.line(format!("<union name=\"{BITS_UNION}\" />"));
            self.close("data");
            self.close("addData");
        }
        self.open("documentation");
        self.xhtml(&dut.comment.join("\n"));
        self.close("documentation");
        self.close("dataType");
    }

    pub(super) fn body(&mut self, body: &str) {
        self.open("body");
        self.open("ST");
        self.xhtml(body);
        self.close("ST");
        self.close("body");
    }
}

/// The PLCopen TC6 XML project holding `pous` and the GVL.
pub(super) fn plcopen(
    code: &RobotCode,
    version: &str,
    duts: &[Dut],
    pous: &[Pou],
    gvl: &[Var],
) -> String {
    let mut x = Xml {
        lines: vec!["<?xml version=\"1.0\" encoding=\"utf-8\"?>".into()],
        depth: 0,
    };
    x.open("project xmlns=\"http://www.plcopen.org/xml/tc6_0200\"");
    // The schema requires a creation time; a fixed one keeps the file deterministic.
    x.line(format!(
        "<fileHeader companyName=\"taut\" productName=\"taut-gen\" productVersion=\"{}\" \
         creationDateTime=\"2000-01-01T00:00:00\" />",
        xml(version)
    ));
    x.open(format!(
        "contentHeader name=\"{}\" version=\"{}\"",
        xml(&code.module),
        xml(version)
    ));
    x.line(format!(
        "<Comment>{}</Comment>",
        xml(&summary(code, version).join("\n"))
    ));
    x.open("coordinateInfo");
    for language in ["fbd", "ld", "sfc"] {
        x.line(format!(
            "<{language}><scaling x=\"1\" y=\"1\" /></{language}>"
        ));
    }
    x.close("coordinateInfo");
    x.close("contentHeader");
    x.open("types");
    x.open("dataTypes");
    for dut in duts {
        x.data_type(dut);
    }
    x.close("dataTypes");
    x.open("pous");
    for pou in pous {
        let kind = match pou.kind {
            Kind::Function | Kind::Predicate => "function",
            Kind::FunctionBlock => "functionBlock",
        };
        x.open(format!(
            "pou name=\"{}\" pouType=\"{kind}\"",
            xml(&pou.name)
        ));
        x.open("interface");
        if pou.kind == Kind::Function {
            x.line("<returnType><LREAL /></returnType>");
        }
        if pou.kind == Kind::Predicate {
            x.line("<returnType><BOOL /></returnType>");
        }
        x.vars("inputVars", &pou.inputs);
        x.vars("outputVars", &pou.outputs);
        x.vars("localVars", &pou.locals);
        x.vars("tempVars", &pou.temps);
        x.close("interface");
        x.body(&pou.body_text());
        if !pou.methods.is_empty() {
            x.open("addData");
            for m in &pou.methods {
                x.open(
                    "data name=\"http://www.3s-software.com/plcopenxml/method\" \
                     handleUnknown=\"implementation\"",
                );
                x.open(format!(
                    "Method name=\"{}\" ObjectId=\"{}\"",
                    xml(&m.name),
                    guid(&code.module, &format!("{}/{}", pou.name, m.name))
                ));
                x.open("interface");
                x.vars("inputVars", &m.inputs);
                x.vars("tempVars", &m.temps);
                x.close("interface");
                x.body(&joined(&m.body));
                // The declaration as text (CODESYS's form), which keeps `PRIVATE`.
                x.open("addData");
                x.open(
                    "data name=\"http://www.3s-software.com/plcopenxml/interfaceasplaintext\" \
                     handleUnknown=\"implementation\"",
                );
                x.open("InterfaceAsPlainText");
                x.xhtml(&m.declaration());
                x.close("InterfaceAsPlainText");
                x.close("data");
                x.close("addData");
                x.close("Method");
                x.close("data");
            }
            x.close("addData");
        }
        x.open("documentation");
        x.xhtml(&pou.comment.join("\n"));
        x.close("documentation");
        x.close("pou");
    }
    x.close("pous");
    x.close("types");
    // The GVL as a standard TC6 global variable list of a configuration.
    x.open("instances");
    x.open("configurations");
    x.open(format!("configuration name=\"{}\"", xml(&code.module)));
    x.open(format!("globalVars name=\"{GVL}\" constant=\"true\""));
    for v in gvl {
        x.variable(v);
    }
    x.open("addData");
    x.open(
        "data name=\"http://www.3s-software.com/plcopenxml/attributes\" \
         handleUnknown=\"implementation\"",
    );
    x.line("<Attributes><Attribute Name=\"qualified_only\" Value=\"\" /></Attributes>");
    x.close("data");
    x.close("addData");
    x.close("globalVars");
    x.close("configuration");
    x.close("configurations");
    x.close("instances");
    x.close("project");
    joined(&x.lines)
}

/// The name of the PLCopen file of robot module `module`.
pub fn plcopen_file(module: &str) -> String {
    format!("{module}_plcopen.xml")
}

/// What a DUT declares.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum DutKind {
    /// A named array of LREAL with these dimensions.
    Array(Vec<usize>),
    /// [`STATUS_ENUM`].
    Status,
    /// [`BITS_UNION`].
    Bits,
}

/// One data unit type (`.TcDUT`).
#[derive(Clone, Debug)]
pub(super) struct Dut {
    pub(super) name: String,
    pub(super) kind: DutKind,
    pub(super) comment: Vec<String>,
    /// The declaration text (`TYPE … END_TYPE`).
    pub(super) declaration: String,
}

#[derive(Template)]
#[template(path = "st/dut.TcDUT.txt", escape = "none")]
pub(super) struct DutTemplate {
    pub(super) name: String,
    pub(super) id: String,
    pub(super) declaration: String,
}

/// Every array type declared by `vars`.
fn array_types<'a>(
    vars: impl Iterator<Item = &'a Var>,
    out: &mut Vec<(Vec<usize>, (usize, usize))>,
) {
    for v in vars {
        if let Ty::Array(dims, sizes) = &v.ty
            && !out.iter().any(|(d, _)| d == dims)
        {
            out.push((dims.clone(), *sizes));
        }
    }
}

/// The DUTs of a robot: the status ENUM, the bits UNION and every array type the POUs
/// and GVLs use, by name.
pub(super) fn duts(code: &RobotCode, version: &str, pous: &[&Pou], gvls: &[&[Var]]) -> Vec<Dut> {
    let mut arrays = Vec::new();
    for pou in pous {
        array_types(
            pou.inputs
                .iter()
                .chain(&pou.outputs)
                .chain(&pou.locals)
                .chain(&pou.temps)
                .chain(
                    pou.methods
                        .iter()
                        .flat_map(|m| m.inputs.iter().chain(&m.locals).chain(&m.temps)),
                ),
            &mut arrays,
        );
    }
    for g in gvls {
        array_types(g.iter(), &mut arrays);
    }
    let header = |name: &str, what: &str| {
        let mut c = vec![format!("{name}: {what}")];
        c.extend(provenance(code, version));
        c
    };
    let mut out = Vec::new();
    for (dims, sizes) in arrays {
        let (name, bounds) = array_type(&dims, sizes);
        let ranges: Vec<String> = bounds.iter().map(|b| format!("1..{b}")).collect();
        let what = match dims.as_slice() {
            [_] => format!("a vector of {} LREAL ({}).", dims[0], bounds[0]),
            _ => format!(
                "a {} matrix of LREAL, row-major as the Rust ([{}]).",
                dims.iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join(" x "),
                bounds.join(", ")
            ),
        };
        let comment = header(&name, &what);
        let mut text = comment_block(&comment);
        text.push(format!(
            "TYPE {name} : ARRAY[{}] OF LREAL;",
            ranges.join(", ")
        ));
        text.push("END_TYPE".into());
        out.push(Dut {
            name,
            kind: DutKind::Array(dims),
            comment,
            declaration: joined(&text),
        });
    }
    let comment = header(
        STATUS_ENUM,
        "the status of FB_Controller and of the redistribution blocks, as \
         taut_core::control::Status (the redistribution reports Ok, Infeasible or Degenerate).",
    );
    let mut text = comment_block(&comment);
    text.push("{attribute 'qualified_only'}".into());
    text.push("{attribute 'strict'}".into());
    text.push(format!("TYPE {STATUS_ENUM} :"));
    text.push("(".into());
    for (k, (name, value)) in STATUS_VALUES.iter().enumerate() {
        let sep = if k + 1 < STATUS_VALUES.len() { "," } else { "" };
        text.push(format!("    {name} := {value}{sep}"));
    }
    text.push(");".into());
    text.push("END_TYPE".into());
    out.push(Dut {
        name: STATUS_ENUM.into(),
        kind: DutKind::Status,
        comment,
        declaration: joined(&text),
    });
    let comment = header(
        BITS_UNION,
        "an LREAL and its 64 IEEE 754 bits at the same address, so that F_IsNaN, \
         F_IsFinite, F_IsPositive and F_IsNegative test a value on its bits (no \
         floating-point comparison: no invalid-operation exception on a NaN). UNION is a \
         TwinCAT/CODESYS extension of IEC 61131-3, the one construct here outside the \
         standard's text.",
    );
    let mut text = comment_block(&comment);
    text.push(format!("TYPE {BITS_UNION} :"));
    text.push("UNION".into());
    text.push("    fValue : LREAL;".into());
    text.push("    nBits : LWORD;".into());
    text.push("END_UNION".into());
    text.push("END_TYPE".into());
    out.push(Dut {
        name: BITS_UNION.into(),
        kind: DutKind::Bits,
        comment,
        declaration: joined(&text),
    });
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// The `.TcDUT` file of `dut`.
pub(super) fn tc_dut(module: &str, dut: &Dut) -> Result<String, StError> {
    DutTemplate {
        name: dut.name.clone(),
        id: guid(module, &dut.name),
        declaration: dut.declaration.clone(),
    }
    .render()
    .map(|s| s + "\n")
    .map_err(|e| error(&dut.name, format!("template: {e}")))
}
