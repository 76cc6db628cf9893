//! The Structured Text printer: a [`RobotCode`] as IEC 61131-3 Structured Text for
//! TwinCAT 3 ([`robot_files`]), the second printer of the same straight-line
//! [`Program`]s that [`super::rust`] prints, so the PLC computes the same operations in
//! the same order as the Rust.
//!
//! # What is emitted, per robot (`generated/st/<module>/`)
//!
//! - one `FUNCTION_BLOCK FB_<Name>` (`.TcPOU`) per generated function: its arguments as
//!   `VAR_INPUT`, its results as `VAR_OUTPUT`, one `VAR_TEMP` per IR slot (`fT<slot>`, the
//!   `t<slot>` of the Rust); calling the block computes the outputs from the inputs and
//!   nothing else (no state survives a call);
//! - `FB_ForwardKinematics`: [`rust::FK_ITERATIONS`](crate::emit::rust::FK_ITERATIONS) calls of
//!   `FB_FkStep` in a `FOR` loop, as the Rust `forward_kinematics`;
//! - for redundancy r ≥ 2, `FB_Redistribute`: taut-core's active-set solver printed METHOD
//!   for function (`active_set.rs`), its warm start in `VAR`, with the helpers
//!   `F_PositivePart` and `F_Clamp` and the weights in `GVL_Robot` (r = 1 prints the
//!   closed form from the IR, as every other block);
//! - `FB_Controller` (every robot): the Rust `Controller`, step for step, with its state
//!   in `VAR`, a `Reset` METHOD, a `PRIVATE` `Hold` and the runtime parameters as
//!   `VAR_INPUT`s starting at the description's defaults (literals);
//! - the DUTs (`.TcDUT`): the named array types of the interfaces (`T_CoordVector`,
//!   `T_CableVector`, `T_CableCoordMatrix`, `T_CoordMatrix`, sized by `GVL_Robot`), the
//!   status ENUM `E_TautStatus` and the UNION `U_LrealBits`;
//! - a TcUnit suite, `FB_TautTests` with one test METHOD per block and the recorded
//!   vectors (inputs and the Rust's outputs, [`eval_as_rust`]) in `GVL_TautVectors`, a
//!   test of the bit helpers and one of the controller's input fault;
//! - the helper `FUNCTION`s `F_IsNaN`, `F_IsFinite`, `F_IsPositive`, `F_IsNegative` (on
//!   the bits), `F_Sign`, `F_Min` and `F_Max`;
//! - `GVL_Robot` (`.TcGVL`, `{attribute 'qualified_only'}` `VAR_GLOBAL CONSTANT`): the
//!   robot's constants (mass, …), the sizes, the home pose and the defaults of the runtime
//!   parameters (`fUMinDefault`, `aAlphaDefault`, …: no block declares a GVL's name);
//! - `<module>_plcopen.xml`: the same DUTs, POUs (but the TcUnit suite) and GVL as one
//!   PLCopen TC6 XML project (for CODESYS-family IDEs, or TwinCAT's "Import PLCopenXML"),
//!   bodies byte-identical.
//!
//! The text keeps to strict IEC 61131-3 (3rd edition): `;` after every `END_IF`/`END_FOR`,
//! named types in every interface, no name equal to a GVL's ignoring case, no start value
//! or loop bound through a qualified GVL access; the one extension is the UNION. See
//! `docs/plc.md`.
//!
//! # Rules, and why the ST equals the Rust bit for bit
//!
//! - Only `LREAL` (IEEE 754 binary64, as `f64`) for reals; arrays are 1-based
//!   (`q[0]` is `aPose[1]`, `j[2][1]` is `aJ[3, 2]`), matrices `ARRAY[1..rows, 1..cols]`
//!   behind the named types; parameter names follow [`INTERFACE_NAMES`].
//! - Literals are the shortest decimal that reads back to the same bits, always with a
//!   digit on both sides of the point (`1.0`, `1.0E-12`, `-2.5`), so they parse as reals.
//! - `+ − · /` and unary `−` are the IEEE operations of the Rust; `SQRT` is correctly
//!   rounded on both sides; `SIN`, `COS`, `EXP`, `LN` are libm's in the Rust (the
//!   project's interpreter uses libm too: bit-identical; on a real PLC they are the
//!   runtime's and may differ by an ulp or so).
//! - No `EXPT`/`**` exists in the IR (powers are products, fractional powers
//!   `EXP(γ·LN(x))`, in the Rust's order). No `SEL` (it evaluates both inputs).
//! - `Min`/`Max` are `F_Min`/`F_Max`, written with `IF` to reproduce Rust's
//!   `f64::min`/`f64::max` on x86-64 exactly: `F_Max(a, b)` is `b` when `a` is NaN, `a`
//!   when `b` is, else `b` if `b > a`, else `a` (ties give `a`). `Sign` is `F_Sign` (0 for
//!   0 and NaN), `Select` an inline `IF F_IsPositive(c)`, `Abs` the standard `ABS`.
//! - **No comparison of a NaN.** Ordered comparisons raise IEEE invalid-operation on a
//!   NaN: finiteness (`F_IsFinite`), NaN, positive and negative are tested on the bits
//!   through `U_LrealBits`, and the only ordered comparison (in `F_Min`/`F_Max`) sees two
//!   non-NaN operands. Status codes become `E_TautStatus` by equality tests on values
//!   that are never NaN.
//! - **Division.** Every division by a value is guarded:
//!   `IF d <> 0.0 THEN t := a / d; ELSE t := 0.0; END_IF;`, so it can never raise
//!   TwinCAT's division-by-zero exception (which stops the task). When `d` is 0 the ST
//!   would give 0.0 where the Rust gives ±∞ or NaN — so the printer *proves* that this
//!   cannot happen and refuses to print a program where it cannot ([`divisor_floors`]):
//!   every divisor must be a positive constant, or a `max(·)` with a positive floor, its
//!   square root, a sum or minimum of such — which is the case for every division the
//!   derivation makes (`1/max(‖l‖, ε)`, `1/max(|v̂ᵢ|, 10⁻¹²)`, …). Since `F_Max` with
//!   a positive operand returns at least that operand even for a NaN, the divisor is
//!   positive on *every* input, the `ELSE` branch never runs, and the ST equals the Rust
//!   bit for bit. A division by a non-zero literal cannot raise and is not wrapped.
//! - Likewise every `SQRT` argument is provably non-negative (a floor, or a sum of
//!   squares) and every `LN` argument provably positive, or the printer refuses.
//! - Identifiers: at most 31 characters, Beckhoff prefixes (`FB_`, `F_`, `GVL_`; `a` for
//!   arrays, `f` for LREAL, `n` for integers, `b` for BOOL, `fb` for instances), checked
//!   case-insensitively against the IEC 61131-3/TwinCAT keyword list ([`KEYWORDS`]: `DT`,
//!   `S`, `R`, `LN`, `MIN`, …) and for case-insensitive clashes.
//! - GUIDs are name-based (UUID v5 of `taut/<module>/<POU>`), and nothing depends on the
//!   time or the machine: generating twice gives the same bytes.
//!
//! The file frames come from the askama templates in `templates/st/`.

mod active_set;
mod controller;
mod decl;
mod files;
mod names;
mod stmt;
mod suite;

use askama::Template;

use crate::codegen::{Function, Param, RobotCode, Shape};
use crate::ir::{Instr, Program, Slot};

pub use active_set::active_set_operations;
use active_set::*;
use controller::*;
use decl::*;
pub use files::plcopen_file;
use files::*;
use names::*;
pub use names::{
    GVL, INTERFACE_NAMES, KEYWORDS, MAX_IDENTIFIER, camel, check_identifier, fb_name, guid,
    guid_text, is_keyword, literal, uuid_v5,
};
use stmt::*;
pub use stmt::{divisor_floors, never_negative};
use suite::*;
pub use suite::{VECTORS_GVL, eval_as_rust};

/// A [`RobotCode`] that cannot be printed as Structured Text: which item, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StError {
    /// The function, POU or name at fault.
    pub item: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for StError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}`: {}", self.item, self.message)
    }
}

impl std::error::Error for StError {}

fn error(item: &str, message: impl Into<String>) -> StError {
    StError {
        item: item.to_string(),
        message: message.into(),
    }
}

/// Every file of `generated/st/<module>/` for one robot, by generator `version`: file name
/// → content, in a fixed order (helpers, one FB per function, FB_ForwardKinematics, the
/// GVL, the PLCopen XML).
pub fn robot_files(code: &RobotCode, version: &str) -> Result<Vec<(String, String)>, StError> {
    let mut pous = helpers(code, version);
    if has_active_set(code) {
        pous.extend(active_set_helpers(code, version));
    }
    for f in &code.functions {
        pous.push(function_block(code, f, version)?);
    }
    pous.push(forward_kinematics(code, version)?);
    if has_active_set(code) {
        pous.push(active_set_block(code, version)?);
    }
    if let Some(c) = controller(code, version)? {
        pous.push(c);
    }
    let mut names: Vec<String> = pous.iter().map(|p| p.name.to_ascii_uppercase()).collect();
    names.push(GVL.to_ascii_uppercase());
    names.sort();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(error(&w[0], "two POUs have this name"));
    }
    let gvl = gvl_vars(code)?;
    // Strict IEC: no name declared in a block equals a GVL name, even ignoring case.
    for pou in &pous {
        let names = pou
            .inputs
            .iter()
            .chain(&pou.outputs)
            .chain(&pou.locals)
            .chain(&pou.temps)
            .chain(
                pou.methods
                    .iter()
                    .flat_map(|m| m.inputs.iter().chain(&m.temps)),
            );
        for v in names {
            if gvl.iter().any(|g| g.name.eq_ignore_ascii_case(&v.name)) {
                return Err(error(
                    &pou.name,
                    format!("`{}` is also a name of {GVL}", v.name),
                ));
            }
        }
    }
    let (suite, vectors) = test_suite(code, version)?;
    let mut all: Vec<&Pou> = pous.iter().collect();
    all.push(&suite);
    let duts = duts(code, version, &all, &[&gvl, &vectors]);
    let mut files = Vec::new();
    for dut in &duts {
        files.push((format!("{}.TcDUT", dut.name), tc_dut(&code.module, dut)?));
    }
    for pou in &pous {
        files.push((format!("{}.TcPOU", pou.name), tc_pou(&code.module, pou)?));
    }
    let gvl_text = GvlTemplate {
        name: GVL.into(),
        id: guid(&code.module, GVL),
        declaration: gvl_declaration(code, version, &gvl),
    }
    .render()
    .map_err(|e| error(GVL, format!("template: {e}")))?;
    files.push((format!("{GVL}.TcGVL"), gvl_text + "\n"));
    // The TcUnit suite: native files only (it needs the TcUnit library).
    files.push((
        format!("{}.TcPOU", suite.name),
        tc_pou(&code.module, &suite)?,
    ));
    let mut declaration = comment_block(&[
        format!("{VECTORS_GVL}: the recorded vectors of FB_TautTests."),
        provenance(code, version).join(" "),
    ]);
    declaration.push("{attribute 'qualified_only'}".into());
    declaration.push("VAR_GLOBAL CONSTANT".into());
    declaration.extend(vectors.iter().map(Var::line));
    declaration.push("END_VAR".into());
    let vectors_text = GvlTemplate {
        name: VECTORS_GVL.into(),
        id: guid(&code.module, VECTORS_GVL),
        declaration: joined(&declaration),
    }
    .render()
    .map_err(|e| error(VECTORS_GVL, format!("template: {e}")))?;
    files.push((format!("{VECTORS_GVL}.TcGVL"), vectors_text + "\n"));
    files.push((
        plcopen_file(&code.module),
        plcopen(code, version, &duts, &pous, &gvl),
    ));
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_read_back_exactly_and_always_have_a_point() {
        for x in [
            0.1,
            1.0,
            -2.5,
            1e-12,
            1e16,
            1e300,
            7.8,
            f64::MIN_POSITIVE,
            5e-324,
            123456.0,
        ] {
            let s = literal(x).unwrap();
            let (mantissa, _) = s.split_once('E').unwrap_or((&s, ""));
            let digits = mantissa.trim_start_matches('-');
            let (int, frac) = digits.split_once('.').expect("a point");
            assert!(!int.is_empty() && !frac.is_empty(), "{s}");
            assert_eq!(
                s.replace('E', "e").parse::<f64>().unwrap().to_bits(),
                x.to_bits()
            );
        }
        assert_eq!(literal(1e-12).unwrap(), "1.0E-12");
        assert_eq!(
            literal(2.2250738585072014e-308).unwrap(),
            "2.2250738585072014E-308"
        );
        assert_eq!(literal(f64::NAN), None);
    }

    #[test]
    fn uuid_v5_matches_the_rfc_example() {
        // uuid.uuid5(uuid.NAMESPACE_DNS, "python.org")
        let dns = [
            0x6b, 0xa7, 0xb8, 0x10, 0x9d, 0xad, 0x11, 0xd1, 0x80, 0xb4, 0x00, 0xc0, 0x4f, 0xd4,
            0x30, 0xc8,
        ];
        assert_eq!(
            guid_text(uuid_v5(dns, "python.org")),
            "{886313e1-3b8a-5372-9b90-0c9aee199e5d}"
        );
    }

    #[test]
    fn keywords_and_long_names_are_rejected_case_insensitively() {
        for bad in [
            "dt", "Dt", "S", "r", "ln", "Min", "max", "sel", "REAL", "fT_", "a__b", "1a",
        ] {
            assert!(check_identifier(bad).is_err(), "{bad}");
        }
        assert!(check_identifier(&"a".repeat(32)).is_err());
        for good in [
            "fDt",
            "aQ",
            "FB_Jacobian",
            "fT12",
            "GVL_Robot",
            &"a".repeat(31),
        ] {
            assert!(check_identifier(good).is_ok(), "{good}");
        }
        assert_eq!(camel("xd_ddd"), "XdDdd");
        assert_eq!(camel("u_min"), "UMin");
    }
}
