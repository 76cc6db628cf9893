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
//! - `FB_ForwardKinematics`: [`rust::FK_ITERATIONS`](super::rust::FK_ITERATIONS) calls of
//!   `FB_FkStep` in a `FOR` loop, as the Rust `forward_kinematics`;
//! - `FB_Controller` (robots of redundancy 1): the Rust `Controller`, step for step, with
//!   its state in `VAR`, `Reset` and `Hold` METHODs and the runtime parameters as
//!   `VAR_INPUT`s defaulting to the GVL (robots of higher redundancy have none: their
//!   redistribution is taut-core's active-set solver, which has no ST version);
//! - a TcUnit suite, `FB_TautTests` with one test METHOD per block and the recorded
//!   vectors (inputs and the Rust's outputs, [`eval_as_rust`]) in `GVL_TautVectors`;
//! - the helper `FUNCTION`s `F_Sign`, `F_Min` and `F_Max`;
//! - `GVL_Robot` (`.TcGVL`, `{attribute 'qualified_only'}` `VAR_GLOBAL CONSTANT`): the
//!   robot's constants (mass, default limits and period, …), the controller's default
//!   gains and home pose, and the sizes;
//! - `<module>_plcopen.xml`: the same POUs (but the TcUnit suite) and GVL as one PLCopen
//!   TC6 XML project (for CODESYS-family IDEs, or TwinCAT's "Import PLCopenXML"), bodies
//!   byte-identical.
//!
//! # Rules, and why the ST equals the Rust bit for bit
//!
//! - Only `LREAL` (IEEE 754 binary64, as `f64`) for reals; arrays are 1-based
//!   (`q[0]` is `aQ[1]`, `j[2][1]` is `aJ[3, 2]`), matrices `ARRAY[1..rows, 1..cols]`.
//! - Literals are the shortest decimal that reads back to the same bits, always with a
//!   digit on both sides of the point (`1.0`, `1.0E-12`, `-2.5`), so they parse as reals.
//! - `+ − · /` and unary `−` are the IEEE operations of the Rust; `SQRT` is correctly
//!   rounded on both sides; `SIN`, `COS`, `EXP`, `LN` are libm's in the Rust (the
//!   project's interpreter uses libm too: bit-identical; on a real PLC they are the
//!   runtime's and may differ by an ulp or so).
//! - No `EXPT`/`**` exists in the IR (powers are products, fractional powers
//!   `EXP(γ·LN(x))`, in the Rust's order). No `SEL` (it evaluates both inputs).
//! - `Min`/`Max` are `F_Min`/`F_Max`, written with `IF` to reproduce Rust's
//!   `f64::min`/`f64::max` on x86-64 exactly: `F_Max(a, b)` is `b` when `a` is NaN or
//!   `b > a`, else `a` (so a NaN operand yields the other one, and ties give `a`).
//!   `Sign` is `F_Sign` (0 for 0 and NaN), `Select` an inline `IF c > 0.0`, `Abs` the
//!   standard `ABS`.
//! - **Division.** Every division by a value is guarded:
//!   `IF d <> 0.0 THEN t := a / d; ELSE t := 0.0; END_IF`, so it can never raise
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

use askama::Template;

use crate::codegen::{Function, Param, RobotCode, Shape};
use crate::ir::{Instr, Program, Slot};

/// IEC 61131-3 and TwinCAT 3 keywords, standard function and function-block names, type
/// names and operators: none may be used as an identifier (compared case-insensitively).
pub const KEYWORDS: &[&str] = &[
    "ABS",
    "ABSTRACT",
    "ACOS",
    "ACTION",
    "ADD",
    "ADR",
    "ADRINST",
    "AND",
    "AND_THEN",
    "ANDN",
    "ANY",
    "ANY_BIT",
    "ANY_DATE",
    "ANY_INT",
    "ANY_NUM",
    "ANY_REAL",
    "ANY_STRING",
    "ARRAY",
    "ASIN",
    "AT",
    "ATAN",
    "ATAN2",
    "BIT",
    "BITADR",
    "BOOL",
    "BY",
    "BYTE",
    "CAL",
    "CALC",
    "CALCN",
    "CASE",
    "CHAR",
    "CLASS",
    "CONCAT",
    "CONFIGURATION",
    "CONSTANT",
    "CONTINUE",
    "COS",
    "CTD",
    "CTU",
    "CTUD",
    "D",
    "DATE",
    "DATE_AND_TIME",
    "DELETE",
    "DINT",
    "DIV",
    "DO",
    "DT",
    "DWORD",
    "ELSE",
    "ELSIF",
    "END_ACTION",
    "END_CASE",
    "END_CLASS",
    "END_CONFIGURATION",
    "END_FOR",
    "END_FUNCTION",
    "END_FUNCTION_BLOCK",
    "END_IF",
    "END_INTERFACE",
    "END_METHOD",
    "END_NAMESPACE",
    "END_PROGRAM",
    "END_PROPERTY",
    "END_REPEAT",
    "END_RESOURCE",
    "END_STEP",
    "END_STRUCT",
    "END_TRANSITION",
    "END_TYPE",
    "END_UNION",
    "END_VAR",
    "END_WHILE",
    "EN",
    "ENO",
    "EQ",
    "EXIT",
    "EXP",
    "EXPT",
    "EXTENDS",
    "F_EDGE",
    "F_TRIG",
    "FALSE",
    "FINAL",
    "FIND",
    "FOR",
    "FROM",
    "FUNCTION",
    "FUNCTION_BLOCK",
    "GE",
    "GT",
    "IF",
    "IMPLEMENTS",
    "INDEXOF",
    "INI",
    "INITIAL_STEP",
    "INSERT",
    "INT",
    "INTERFACE",
    "INTERNAL",
    "INTERVAL",
    "JMP",
    "JMPC",
    "JMPCN",
    "LD",
    "LDATE",
    "LDATE_AND_TIME",
    "LDN",
    "LDT",
    "LE",
    "LEFT",
    "LEN",
    "LIMIT",
    "LINT",
    "LN",
    "LOG",
    "LREAL",
    "LT",
    "LTIME",
    "LTIME_OF_DAY",
    "LTOD",
    "LWORD",
    "MAX",
    "METHOD",
    "MID",
    "MIN",
    "MOD",
    "MOVE",
    "MUL",
    "MUX",
    "NAMESPACE",
    "NE",
    "NON_RETAIN",
    "NOT",
    "NULL",
    "OF",
    "ON",
    "OR",
    "OR_ELSE",
    "ORN",
    "OVERLAP",
    "PERSISTENT",
    "POINTER",
    "PRIORITY",
    "PRIVATE",
    "PROGRAM",
    "PROPERTY",
    "PROTECTED",
    "PUBLIC",
    "R",
    "R_EDGE",
    "R_TRIG",
    "R1",
    "READ_ONLY",
    "READ_WRITE",
    "REAL",
    "REF",
    "REF_TO",
    "REFERENCE",
    "REPEAT",
    "REPLACE",
    "RESOURCE",
    "RET",
    "RETAIN",
    "RETC",
    "RETCN",
    "RETURN",
    "RIGHT",
    "ROL",
    "ROR",
    "RS",
    "S",
    "S1",
    "SEL",
    "SHL",
    "SHR",
    "SIN",
    "SINGLE",
    "SINT",
    "SIZEOF",
    "SQRT",
    "SR",
    "ST",
    "STEP",
    "STN",
    "STRING",
    "STRUCT",
    "SUB",
    "SUPER",
    "T",
    "TAN",
    "TASK",
    "THEN",
    "THIS",
    "TIME",
    "TIME_OF_DAY",
    "TO",
    "TOD",
    "TOF",
    "TON",
    "TP",
    "TRANSITION",
    "TRUE",
    "TRUNC",
    "TYPE",
    "UDINT",
    "UINT",
    "ULINT",
    "UNION",
    "UNTIL",
    "USING",
    "USINT",
    "VAR",
    "VAR_ACCESS",
    "VAR_CONFIG",
    "VAR_EXTERNAL",
    "VAR_GLOBAL",
    "VAR_IN_OUT",
    "VAR_INPUT",
    "VAR_INST",
    "VAR_OUTPUT",
    "VAR_STAT",
    "VAR_TEMP",
    "WCHAR",
    "WHILE",
    "WITH",
    "WORD",
    "WSTRING",
    "XOR",
    "XORN",
    "XSIZEOF",
];

/// The longest identifier TwinCAT accepts everywhere (and the IEC's portable minimum).
pub const MAX_IDENTIFIER: usize = 31;

/// The global variable list of every robot.
pub const GVL: &str = "GVL_Robot";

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

/// An `f64` as the shortest IEC real literal that reads back to the same bits: `1.0`,
/// `0.1`, `1.0E-12`, `-2.5`, `2.2250738585072014E-308` — always `digits.digits` with an
/// optional `E` exponent, which every IEC parser reads as a real. `None` for NaN and ±∞,
/// which have no literal.
pub fn literal(x: f64) -> Option<String> {
    if !x.is_finite() {
        return None;
    }
    // `{:?}` is Rust's shortest round-trip form; it keeps `.0` on integers but writes
    // `1e-12` and `1e16` without a point.
    let s = format!("{x:?}");
    Some(match s.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => format!("{mantissa}E{exponent}"),
        Some((mantissa, exponent)) => format!("{mantissa}.0E{exponent}"),
        None => s,
    })
}

/// `snake_case` as `CamelCase`: `u_min` → `UMin`, `xd_ddd` → `XdDdd`, `fk_step` → `FkStep`.
pub fn camel(name: &str) -> String {
    name.split('_')
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            match c.next() {
                Some(first) => first.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// Why `name` is not a usable ST identifier, or `Ok`: letters, digits and single inner
/// underscores, starting with a letter, at most [`MAX_IDENTIFIER`] characters, not a
/// keyword (case-insensitive).
pub fn check_identifier(name: &str) -> Result<(), String> {
    let valid = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !name.contains("__")
        && !name.ends_with('_');
    if !valid {
        return Err(format!("`{name}` is not an IEC identifier"));
    }
    if name.len() > MAX_IDENTIFIER {
        return Err(format!(
            "`{name}` is longer than {MAX_IDENTIFIER} characters"
        ));
    }
    if is_keyword(name) {
        return Err(format!("`{name}` is an IEC 61131-3/TwinCAT keyword"));
    }
    Ok(())
}

/// Whether `name` is in [`KEYWORDS`] (case-insensitive).
pub fn is_keyword(name: &str) -> bool {
    KEYWORDS.iter().any(|k| k.eq_ignore_ascii_case(name))
}

/// RFC 4122 URL namespace, the namespace of every GUID taut emits.
const NAMESPACE_URL: [u8; 16] = [
    0x6b, 0xa7, 0xb8, 0x11, 0x9d, 0xad, 0x11, 0xd1, 0x80, 0xb4, 0x00, 0xc0, 0x4f, 0xd4, 0x30, 0xc8,
];

/// The name-based (version 5, SHA-1) UUID of `name` in `namespace` (RFC 4122 §4.3).
pub fn uuid_v5(namespace: [u8; 16], name: &str) -> [u8; 16] {
    let mut sha = sha1_smol::Sha1::new();
    sha.update(&namespace);
    sha.update(name.as_bytes());
    let digest = sha.digest().bytes();
    let mut u = [0u8; 16];
    u.copy_from_slice(&digest[..16]);
    u[6] = (u[6] & 0x0f) | 0x50;
    u[8] = (u[8] & 0x3f) | 0x80;
    u
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`, lower case, as TwinCAT writes GUIDs.
pub fn guid_text(u: [u8; 16]) -> String {
    let hex: String = u.iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The GUID of object `object` (`FB_Jacobian`, `FB_Controller/Reset`) of robot `module`.
pub fn guid(module: &str, object: &str) -> String {
    guid_text(uuid_v5(NAMESPACE_URL, &format!("taut/{module}/{object}")))
}

/// For every slot of `program`, a floor `b > 0` that the slot's value is at least on
/// every input (NaN included), or `None` where no such floor is evident. The rules:
/// a positive constant is its own floor; `max(a, b)` has the larger floor of its operands
/// (`F_Max` and `f64::max` return the other operand for a NaN); `sqrt`, `abs`, `min`,
/// `+` and `select` of floored operands are floored (rounding is monotone).
pub fn divisor_floors(program: &Program) -> Vec<Option<f64>> {
    let mut floor: Vec<Option<f64>> = Vec::with_capacity(program.instrs.len());
    for instr in &program.instrs {
        let f = |s: Slot| floor.get(s.index()).copied().flatten();
        let value = match *instr {
            Instr::Const(c) if c > 0.0 && c.is_finite() => Some(c),
            Instr::Max(a, b) => match (f(a), f(b)) {
                (Some(x), Some(y)) => Some(x.max(y)),
                (x, y) => x.or(y),
            },
            Instr::Min(a, b) => match (f(a), f(b)) {
                (Some(x), Some(y)) => Some(x.min(y)),
                _ => None,
            },
            Instr::Add(a, b) => match (f(a), f(b)) {
                (Some(x), Some(y)) => Some(x + y),
                _ => None,
            },
            Instr::Sqrt(a) => f(a).map(taut_core::math::sqrt),
            Instr::Abs(a) => f(a),
            Instr::Select {
                then, otherwise, ..
            } => match (f(then), f(otherwise)) {
                (Some(x), Some(y)) => Some(x.min(y)),
                _ => None,
            },
            _ => None,
        };
        floor.push(value.filter(|v| *v > 0.0));
    }
    floor
}

/// For every slot, whether its value is never negative (it may be +0, −0 or NaN): the
/// arguments `SQRT` may take without an invalid-operation exception.
pub fn never_negative(program: &Program) -> Vec<bool> {
    let floors = divisor_floors(program);
    let mut ok: Vec<bool> = Vec::with_capacity(program.instrs.len());
    for (i, instr) in program.instrs.iter().enumerate() {
        let n = |s: Slot| ok.get(s.index()).copied().unwrap_or(false);
        let value = floors[i].is_some()
            || match *instr {
                Instr::Const(c) => c >= 0.0,
                Instr::Mul(a, b) => a == b || (n(a) && n(b)),
                Instr::Add(a, b) | Instr::Div(a, b) | Instr::Min(a, b) => n(a) && n(b),
                Instr::Max(a, b) => n(a) || n(b),
                Instr::Abs(_) | Instr::Exp(_) => true,
                Instr::Sqrt(a) => n(a),
                Instr::Select {
                    then, otherwise, ..
                } => n(then) && n(otherwise),
                _ => false,
            };
        ok.push(value);
    }
    ok
}

/// The type of a declared variable.
#[derive(Clone, Debug, PartialEq)]
enum Ty {
    LReal,
    Bool,
    Int,
    /// `ARRAY[1..d0, 1..d1, …] OF LREAL`.
    Array(Vec<usize>),
    /// A function block or struct type.
    Derived(String),
}

impl Ty {
    fn of(shape: Shape) -> Ty {
        match shape {
            Shape::Scalar => Ty::LReal,
            Shape::Vector(n) => Ty::Array(vec![n]),
            Shape::Matrix(r, c) => Ty::Array(vec![r, c]),
        }
    }

    fn text(&self) -> String {
        match self {
            Ty::LReal => "LREAL".into(),
            Ty::Bool => "BOOL".into(),
            Ty::Int => "INT".into(),
            Ty::Array(dims) => {
                let ranges: Vec<String> = dims.iter().map(|d| format!("1..{d}")).collect();
                format!("ARRAY[{}] OF LREAL", ranges.join(", "))
            }
            Ty::Derived(name) => name.clone(),
        }
    }
}

/// A declared variable.
#[derive(Clone, Debug)]
struct Var {
    name: String,
    ty: Ty,
    /// Initial value: one literal, or the elements of an array.
    init: Option<Vec<String>>,
    doc: String,
}

impl Var {
    fn new(name: impl Into<String>, ty: Ty, doc: impl Into<String>) -> Var {
        Var {
            name: name.into(),
            ty,
            init: None,
            doc: doc.into(),
        }
    }

    fn line(&self) -> String {
        let init = match &self.init {
            None => String::new(),
            Some(values) if matches!(self.ty, Ty::Array(_)) && !is_reference(values) => {
                format!(" := [{}]", values.join(", "))
            }
            Some(values) => format!(" := {}", values.join(", ")),
        };
        let doc = if self.doc.is_empty() {
            String::new()
        } else {
            format!(" (* {} *)", comment_text(&self.doc))
        };
        format!("    {} : {}{init};{doc}", self.name, self.ty.text())
    }
}

/// Whether an initial value is a (qualified) constant's name rather than literals.
fn is_reference(values: &[String]) -> bool {
    matches!(values, [one] if one.starts_with("GVL_"))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// `FUNCTION <name> : LREAL`.
    Function,
    FunctionBlock,
}

/// A method of a function block.
#[derive(Clone, Debug)]
struct Method {
    name: String,
    comment: Vec<String>,
    inputs: Vec<Var>,
    locals: Vec<Var>,
    temps: Vec<Var>,
    body: Vec<String>,
}

/// One program organisation unit, printed twice (TcPOU and PLCopen) from this.
#[derive(Clone, Debug)]
struct Pou {
    name: String,
    kind: Kind,
    /// `EXTENDS` base of a function block (the TcUnit suite's `TcUnit.FB_TestSuite`).
    extends: Option<String>,
    comment: Vec<String>,
    inputs: Vec<Var>,
    outputs: Vec<Var>,
    locals: Vec<Var>,
    temps: Vec<Var>,
    body: Vec<String>,
    methods: Vec<Method>,
}

/// Comment text that cannot end or nest a comment or end a CDATA section.
fn comment_text(text: &str) -> String {
    text.replace("(*", "( *")
        .replace("*)", "* )")
        .replace("]]>", "]] >")
}

/// The widest comment line (text after the indentation), where words allow.
const COMMENT_WIDTH: usize = 92;

/// `text` broken at spaces into lines of at most [`COMMENT_WIDTH`] characters (a longer
/// word stays whole); list items (`- `) continue indented by two.
fn wrap(text: &str) -> Vec<String> {
    let hang = if text.starts_with("- ") { "  " } else { "" };
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let width = line.chars().count() + 1 + word.chars().count();
        if !line.trim().is_empty() && width > COMMENT_WIDTH {
            lines.push(std::mem::take(&mut line));
            line.push_str(hang);
        } else if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    lines.push(line);
    lines
}

/// A block comment over `lines` (each wrapped).
fn comment_block(lines: &[String]) -> Vec<String> {
    let mut out = vec!["(*".to_string()];
    for l in lines {
        for l in l.split('\n').flat_map(|l| wrap(&comment_text(l))) {
            let l = l.trim_end();
            out.push(if l.is_empty() {
                String::new()
            } else {
                format!("    {l}")
            });
        }
    }
    out.push("*)".into());
    out
}

/// `VAR…END_VAR` sections; `VAR_TEMP` of plain LREALs are listed several per line.
fn section(keyword: &str, vars: &[Var], out: &mut Vec<String>) {
    if vars.is_empty() {
        return;
    }
    out.push(keyword.into());
    let plain = |v: &Var| v.ty == Ty::LReal && v.init.is_none() && v.doc.is_empty();
    if keyword == "VAR_TEMP" && vars.iter().all(plain) {
        for chunk in vars.chunks(10) {
            let names: Vec<&str> = chunk.iter().map(|v| v.name.as_str()).collect();
            out.push(format!("    {} : LREAL;", names.join(", ")));
        }
    } else {
        out.extend(vars.iter().map(Var::line));
    }
    out.push("END_VAR".into());
}

fn joined(lines: &[String]) -> String {
    let mut text = lines.join("\n");
    text.push('\n');
    text
}

impl Pou {
    fn declaration(&self) -> String {
        let mut out = comment_block(&self.comment);
        out.push(match self.kind {
            Kind::Function => format!("FUNCTION {} : LREAL", self.name),
            Kind::FunctionBlock => match &self.extends {
                Some(base) => format!("FUNCTION_BLOCK {} EXTENDS {base}", self.name),
                None => format!("FUNCTION_BLOCK {}", self.name),
            },
        });
        section("VAR_INPUT", &self.inputs, &mut out);
        section("VAR_OUTPUT", &self.outputs, &mut out);
        section("VAR", &self.locals, &mut out);
        section("VAR_TEMP", &self.temps, &mut out);
        joined(&out)
    }

    fn body_text(&self) -> String {
        joined(&self.body)
    }

    /// Every name this POU declares, for the identifier and clash checks.
    fn check(&self) -> Result<(), StError> {
        check_identifier(&self.name).map_err(|m| error(&self.name, m))?;
        let mut scopes: Vec<Vec<&Var>> = vec![
            self.inputs
                .iter()
                .chain(&self.outputs)
                .chain(&self.locals)
                .chain(&self.temps)
                .collect(),
        ];
        for m in &self.methods {
            check_identifier(&m.name).map_err(|e| error(&self.name, e))?;
            let mut scope = scopes[0].clone();
            scope.extend(m.inputs.iter().chain(&m.locals).chain(&m.temps));
            scopes.push(scope);
        }
        for scope in scopes {
            let mut seen: Vec<String> = vec![self.name.to_ascii_uppercase()];
            for v in scope {
                check_identifier(&v.name).map_err(|m| error(&self.name, m))?;
                let upper = v.name.to_ascii_uppercase();
                if seen.contains(&upper) {
                    return Err(error(
                        &self.name,
                        format!("`{}` is declared twice (ST is case-insensitive)", v.name),
                    ));
                }
                seen.push(upper);
            }
        }
        Ok(())
    }
}

impl Method {
    fn declaration(&self) -> String {
        let mut out = comment_block(&self.comment);
        out.push(format!("METHOD {}", self.name));
        section("VAR_INPUT", &self.inputs, &mut out);
        section("VAR", &self.locals, &mut out);
        section("VAR_TEMP", &self.temps, &mut out);
        joined(&out)
    }
}

/// The ST name of a parameter: `a<Name>` for arrays, `f<Name>` for scalars.
fn param_name(p: &Param) -> String {
    let prefix = if p.shape == Shape::Scalar { "f" } else { "a" };
    format!("{prefix}{}", camel(&p.name))
}

/// The ST expression of element `k` (row-major) of parameter `p`.
fn element(p: &Param, k: usize) -> String {
    let name = param_name(p);
    match p.shape {
        Shape::Scalar => name,
        Shape::Vector(_) => format!("{name}[{}]", k + 1),
        Shape::Matrix(_, c) => format!("{name}[{}, {}]", k / c + 1, k % c + 1),
    }
}

/// The name of the function block of generated function `name`.
pub fn fb_name(name: &str) -> String {
    format!("FB_{}", camel(name))
}

/// The name of the temporary holding slot `i`.
fn temp(i: usize) -> String {
    format!("fT{i}")
}

/// Prints one program's statements.
struct Printer<'a> {
    f: &'a Function,
    inputs: Vec<String>,
    floors: Vec<Option<f64>>,
    never_negative: Vec<bool>,
}

impl Printer<'_> {
    fn value(&self, s: Slot, in_operator: bool) -> Result<String, StError> {
        Ok(match self.f.program.instrs.get(s.index()) {
            Some(Instr::Const(c)) => {
                let lit = literal(*c).ok_or_else(|| {
                    error(
                        &self.f.name,
                        format!("slot {} is the non-finite constant {c}", s.0),
                    )
                })?;
                if in_operator && lit.starts_with('-') {
                    format!("({lit})")
                } else {
                    lit
                }
            }
            Some(Instr::Input(i)) => self.inputs[*i].clone(),
            Some(_) => temp(s.index()),
            None => return Err(error(&self.f.name, format!("slot {} is missing", s.0))),
        })
    }

    fn op(&self, s: Slot) -> Result<String, StError> {
        self.value(s, true)
    }

    fn arg(&self, s: Slot) -> Result<String, StError> {
        self.value(s, false)
    }

    /// The statements defining slot `i` (none for constants and inputs, inlined).
    fn statements(&self, i: usize, out: &mut Vec<String>) -> Result<(), StError> {
        let t = temp(i);
        let call = |name: &str, args: &[Slot]| -> Result<String, StError> {
            let args = args
                .iter()
                .map(|&a| self.arg(a))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(format!("{t} := {name}({});", args.join(", ")))
        };
        let line = match self.f.program.instrs[i] {
            Instr::Const(_) | Instr::Input(_) => return Ok(()),
            Instr::Add(a, b) => format!("{t} := {} + {};", self.op(a)?, self.op(b)?),
            Instr::Sub(a, b) => format!("{t} := {} - {};", self.op(a)?, self.op(b)?),
            Instr::Mul(a, b) => format!("{t} := {} * {};", self.op(a)?, self.op(b)?),
            Instr::Neg(a) => format!("{t} := -{};", self.op(a)?),
            Instr::Div(a, b) => {
                let quotient = format!("{t} := {} / {};", self.op(a)?, self.op(b)?);
                if let Some(Instr::Const(c)) = self.f.program.instrs.get(b.index())
                    && *c != 0.0
                    && c.is_finite()
                {
                    // A non-zero literal divisor cannot raise.
                    quotient
                } else {
                    let floor = self.floors[b.index()].ok_or_else(|| {
                        error(
                            &self.f.name,
                            format!(
                                "slot {i} divides by slot {}, which is not provably non-zero: \
                                 the guarded ST would differ from the Rust at 0",
                                b.0
                            ),
                        )
                    })?;
                    let d = self.arg(b)?;
                    let floor = literal(floor).unwrap_or_default();
                    out.push(format!("IF {d} <> 0.0 THEN"));
                    out.push(format!("    {quotient}"));
                    out.push("ELSE".into());
                    out.push(format!(
                        "    {t} := 0.0; (* never runs: {d} >= {floor} > 0 on every input *)"
                    ));
                    out.push("END_IF".into());
                    return Ok(());
                }
            }
            Instr::Sqrt(a) => {
                if !self.never_negative[a.index()] {
                    return Err(error(
                        &self.f.name,
                        format!("slot {i} takes the root of a value that may be negative"),
                    ));
                }
                call("SQRT", &[a])?
            }
            Instr::Ln(a) => {
                if self.floors[a.index()].is_none() {
                    return Err(error(
                        &self.f.name,
                        format!("slot {i} takes the logarithm of a value not provably positive"),
                    ));
                }
                call("LN", &[a])?
            }
            Instr::Sin(a) => call("SIN", &[a])?,
            Instr::Cos(a) => call("COS", &[a])?,
            Instr::Exp(a) => call("EXP", &[a])?,
            Instr::Abs(a) => call("ABS", &[a])?,
            Instr::Sign(a) => call("F_Sign", &[a])?,
            Instr::Min(a, b) => call("F_Min", &[a, b])?,
            Instr::Max(a, b) => call("F_Max", &[a, b])?,
            Instr::Select {
                cond,
                then,
                otherwise,
            } => {
                out.push(format!("IF {} > 0.0 THEN", self.op(cond)?));
                out.push(format!("    {t} := {};", self.arg(then)?));
                out.push("ELSE".into());
                out.push(format!("    {t} := {};", self.arg(otherwise)?));
                out.push("END_IF".into());
                return Ok(());
            }
        };
        out.push(line);
        Ok(())
    }
}

/// Checks that `f`'s program inputs and outputs are its parameters' elements, in order.
fn check_signature(f: &Function) -> Result<(), StError> {
    let inputs: Vec<String> = f.args.iter().flat_map(Param::element_names).collect();
    let outputs: Vec<String> = f.results.iter().flat_map(Param::element_names).collect();
    let program_outputs: Vec<String> = f.program.outputs.iter().map(|(n, _)| n.clone()).collect();
    if inputs != f.program.inputs || outputs != program_outputs {
        return Err(error(
            &f.name,
            "the program's inputs/outputs are not the parameters' elements in order",
        ));
    }
    if f.results.is_empty() {
        return Err(error(&f.name, "has no result"));
    }
    f.program
        .validate()
        .map_err(|e| error(&f.name, format!("invalid program: {e}")))
}

/// The lines that open every file's header: what it is and where it came from.
fn provenance(code: &RobotCode, version: &str) -> Vec<String> {
    let plural = |k: usize| if k == 1 { "" } else { "s" };
    vec![format!(
        "Generated by taut-gen {version} from {} (fnv1a64 {:016x}) for the robot {}: {} \
         coordinate{} ({}), {} cable{}. Do not edit: regenerate with taut-gen --all.",
        code.source,
        code.source_hash,
        code.robot,
        code.n,
        plural(code.n),
        code.coordinates.join(", "),
        code.m,
        plural(code.m)
    )]
}

/// The function block of one generated function.
fn function_block(code: &RobotCode, f: &Function, version: &str) -> Result<Pou, StError> {
    check_signature(f)?;
    let name = fb_name(&f.name);
    let var = |p: &Param| {
        Var::new(
            param_name(p),
            Ty::of(p.shape),
            format!("{}: {}", p.name, p.doc),
        )
    };
    let inputs: Vec<Var> = f.args.iter().map(var).collect();
    let outputs: Vec<Var> = f.results.iter().map(var).collect();
    let printer = Printer {
        f,
        inputs: f
            .args
            .iter()
            .flat_map(|p| (0..p.shape.len()).map(move |k| element(p, k)))
            .collect(),
        floors: divisor_floors(&f.program),
        never_negative: never_negative(&f.program),
    };
    let mut body = Vec::new();
    let mut temps = Vec::new();
    let mut guarded = 0;
    for (i, instr) in f.program.instrs.iter().enumerate() {
        if matches!(instr, Instr::Const(_) | Instr::Input(_)) {
            continue;
        }
        let before = body.len();
        printer.statements(i, &mut body)?;
        if body[before..].iter().any(|l| l.contains(" <> 0.0 THEN")) {
            guarded += 1;
        }
        temps.push(Var::new(temp(i), Ty::LReal, ""));
    }
    body.push(format!(
        "(* Results: {} *)",
        f.results
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let mut outputs_iter = f.program.outputs.iter();
    for p in &f.results {
        for k in 0..p.shape.len() {
            let (_, s) = outputs_iter
                .next()
                .ok_or_else(|| error(&f.name, "fewer outputs than result elements"))?;
            body.push(format!("{} := {};", element(p, k), printer.arg(*s)?));
        }
    }
    let mut comment = vec![format!("{name}: the generated function `{}`.", f.name)];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.extend(f.doc.iter().cloned());
    comment.push(String::new());
    comment.push(format!("Operations: {}.", super::rust::ops(f)));
    if guarded > 0 {
        comment.push(format!(
            "Divisions by a variable: {guarded}, each guarded by IF <divisor> <> 0.0 (no \
             floating-point exception); every divisor is provably at least a positive floor \
             (a MAX with a positive constant), so no ELSE branch ever runs and the results \
             equal the Rust's bit for bit."
        ));
    }
    comment.push(
        "Stateless: the outputs depend on this call's inputs only (temporaries in VAR_TEMP)."
            .into(),
    );
    let pou = Pou {
        name,
        kind: Kind::FunctionBlock,
        extends: None,
        comment,
        inputs,
        outputs,
        locals: Vec::new(),
        temps,
        body,
        methods: Vec::new(),
    };
    pou.check()?;
    Ok(pou)
}

/// `FB_ForwardKinematics`: `FB_FkStep` iterated, as the Rust `forward_kinematics`.
fn forward_kinematics(code: &RobotCode, version: &str) -> Result<Pou, StError> {
    let step = code
        .functions
        .iter()
        .find(|f| f.name == "fk_step")
        .ok_or_else(|| {
            error(
                "fk_step",
                "is required for FB_ForwardKinematics but missing",
            )
        })?;
    let shapes: Vec<Shape> = step.args.iter().map(|p| p.shape).collect();
    let results: Vec<Shape> = step.results.iter().map(|p| p.shape).collect();
    if shapes != [Shape::Vector(code.n), Shape::Vector(code.m)]
        || results != [Shape::Vector(code.n)]
    {
        return Err(error(
            "fk_step",
            "must map (q: [n], lengths: [m]) to q_next: [n]",
        ));
    }
    let (q, lengths, next) = (
        param_name(&step.args[0]),
        param_name(&step.args[1]),
        param_name(&step.results[0]),
    );
    let fb = fb_name(&step.name);
    let mut comment =
        vec!["FB_ForwardKinematics: forward kinematics from measured cable lengths.".to_string()];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(format!(
        "The pose whose cable lengths are aLengths, by GVL_Robot.nFkIterations ({}) damped \
         Gauss-Newton steps ({fb}) warm-started from aInitial, normally the pose of the \
         previous cycle; the fixed count keeps the cost the same every cycle.",
        super::rust::FK_ITERATIONS
    ));
    comment.push(format!(
        "Operations: {} x {fb} ({}).",
        super::rust::FK_ITERATIONS,
        super::rust::ops(step)
    ));
    let pou = Pou {
        name: "FB_ForwardKinematics".into(),
        kind: Kind::FunctionBlock,
        extends: None,
        comment,
        inputs: vec![
            Var::new(
                "aLengths",
                Ty::Array(vec![code.m]),
                "measured cable lengths (m)",
            ),
            Var::new(
                "aInitial",
                Ty::Array(vec![code.n]),
                "the pose to start from (m, rad)",
            ),
        ],
        outputs: vec![Var::new(
            "aQ",
            Ty::Array(vec![code.n]),
            "the pose after the last step (m, rad)",
        )],
        locals: vec![
            Var::new(
                "fbStep",
                Ty::Derived(fb.clone()),
                "one damped Gauss-Newton step",
            ),
            Var::new("nStep", Ty::Int, "loop counter"),
        ],
        temps: Vec::new(),
        body: vec![
            "aQ := aInitial;".into(),
            format!("FOR nStep := 1 TO {GVL}.nFkIterations DO"),
            format!("    fbStep({q} := aQ, {lengths} := aLengths);"),
            format!("    aQ := fbStep.{next};"),
            "END_FOR".into(),
        ],
        methods: Vec::new(),
    };
    pou.check()?;
    Ok(pou)
}

/// The largest finite LREAL: `ABS(x) <= FINITE_MAX` is false for NaN and ±∞.
const FINITE_MAX: &str = "1.7976931348623157E308";

/// `FB_Controller`: the Rust `Controller` of a robot of redundancy 1 (closed-form
/// redistribution), step for step — `None` for other robots (their redistribution is the
/// Rust active-set solver of taut-core, which has no ST version) and for robots without
/// control laws.
fn controller(code: &RobotCode, version: &str) -> Result<Option<Pou>, StError> {
    let Some(defaults) = &code.controller else {
        return Ok(None);
    };
    let find = |name: &str| code.functions.iter().find(|f| f.name == name);
    let (
        Some(integral),
        Some(terminal),
        Some(compliant),
        Some(redistribute),
        Some(rates),
        Some(drive),
        Some(velocity),
    ) = (
        find("law_integral"),
        find("law_terminal"),
        find("law_compliant"),
        find("redistribute"),
        find("cable_rates"),
        find("drive"),
        find("velocity"),
    )
    else {
        return Ok(None);
    };
    if code.m != code.n + 1 {
        return Ok(None);
    }
    let (n, m) = (code.n, code.m);
    let vec_n = || Ty::Array(vec![n]);
    let vec_m = || Ty::Array(vec![m]);
    let gvl = |name: &str| Some(vec![format!("{GVL}.{name}")]);
    let mut inputs = vec![
        Var::new(
            "aLengths",
            vec_m(),
            "measured cable lengths (m), from the encoders",
        ),
        Var::new("aCableRates", vec_m(), "measured cable rates (m/s)"),
        Var::new(
            "aMeasuredForces",
            vec_m(),
            "measured cable forces (N), from the load cells",
        ),
        Var::new("aX", vec_n(), "reference pose (m, rad)"),
        Var::new("aXd", vec_n(), "its first derivative"),
        Var::new("aXdd", vec_n(), "its second derivative"),
        Var::new("aXddd", vec_n(), "its third derivative"),
        Var {
            name: "nLaw".into(),
            ty: Ty::Int,
            init: gvl("nLaw"),
            doc: "0 law B (integral), 1 law A (terminal), 2 law C (compliant)".into(),
        },
    ];
    // The runtime parameters (the Rust `Params`), defaults from the GVL; inputs keep their
    // values between calls, so a PLC program tunes them online.
    let mut params: Vec<(String, String)> = Vec::new();
    for (name, doc) in [
        ("period", "control period T (s)"),
        ("u_min", "lower cable-force limit (N)"),
        ("u_max", "upper cable-force limit (N)"),
    ] {
        params.push((name.into(), doc.into()));
    }
    for (name, _, doc) in &defaults.vectors {
        params.push((name.clone(), doc.clone()));
    }
    for (name, _, doc) in &defaults.scalars {
        params.push((name.clone(), doc.clone()));
    }
    for (name, doc) in &params {
        let vector = defaults.vectors.iter().any(|(v, _, _)| v == name);
        let st = format!("{}{}", if vector { "a" } else { "f" }, camel(name));
        inputs.push(Var {
            init: gvl(&st),
            ty: if vector { vec_n() } else { Ty::LReal },
            doc: doc.clone(),
            name: st,
        });
    }
    let outputs = vec![
        Var::new(
            "aCableSpeed",
            vec_m(),
            "cable speed commands (m/s, positive pays out); zero on a fault",
        ),
        Var::new(
            "aForces",
            vec_m(),
            "the force set-points (N); the measured forces on a fault",
        ),
        Var::new(
            "aWrench",
            vec_n(),
            "the law's wrench (N, N m); zero on a fault",
        ),
        Var::new("aPose", vec_n(), "the estimated pose (m, rad)"),
        Var::new("aRate", vec_n(), "the estimated rates; zero on a fault"),
        Var::new(
            "aDisturbance",
            vec_n(),
            "the observer's disturbance estimate; zero on a fault",
        ),
        Var::new(
            "nStatus",
            Ty::Int,
            "0 ok, 1 infeasible, 2 degenerate, 3 input fault, 4 output fault (taut_core::control::Status)",
        ),
    ];
    let fb = |name: &str| Ty::Derived(fb_name(name));
    let locals = vec![
        Var::new(
            "aEstimate",
            vec_n(),
            "the pose estimate: the forward-kinematics warm start",
        ),
        Var::new("aZ1", vec_n(), "observer state z1"),
        Var::new("aZ2", vec_n(), "observer state z2"),
        Var::new("aUbar", vec_n(), "law B's integral state"),
        Var::new("aDelta", vec_n(), "law C's compliance offset"),
        Var::new("aDeltaRate", vec_n(), "law C's compliance offset rate"),
        Var::new("aTare", vec_n(), "law C's tare of the observed force"),
        Var::new(
            "fSinceReset",
            Ty::LReal,
            "time since the last reset (s), for law C's tare window",
        ),
        Var::new("aForcesPrev", vec_m(), "the last cycle's force set-points"),
        Var::new("aPi", vec_m(), "the force PI's integrals"),
        Var::new("bFirst", Ty::Bool, "no step since the last reset"),
        Var::new(
            "bInitialised",
            Ty::Bool,
            "Reset has run (at the first call, at the home pose)",
        ),
        Var::new(
            "fbForwardKinematics",
            Ty::Derived("FB_ForwardKinematics".into()),
            "",
        ),
        Var::new("fbVelocity", fb("velocity"), ""),
        Var::new("fbLawIntegral", fb("law_integral"), ""),
        Var::new("fbLawTerminal", fb("law_terminal"), ""),
        Var::new("fbLawCompliant", fb("law_compliant"), ""),
        Var::new("fbRedistribute", fb("redistribute"), ""),
        Var::new("fbCableRates", fb("cable_rates"), ""),
        Var::new("fbDrive", fb("drive"), ""),
        Var::new("fbJacobian", fb("jacobian"), ""),
        Var::new("fbGravity", fb("gravity"), ""),
    ];
    let temps = vec![
        Var::new("aQ", vec_n(), ""),
        Var::new("aQd", vec_n(), ""),
        Var::new("aW", vec_n(), ""),
        Var::new("aUbarNew", vec_n(), ""),
        Var::new("aDeltaNew", vec_n(), ""),
        Var::new("aDeltaRateNew", vec_n(), ""),
        Var::new("aTareNew", vec_n(), ""),
        Var::new("fTaring", Ty::LReal, ""),
        Var::new("aXc", vec_n(), ""),
        Var::new("aXcRate", vec_n(), ""),
        Var::new("aZ1New", vec_n(), ""),
        Var::new("aZ2New", vec_n(), ""),
        Var::new("aD", vec_n(), ""),
        Var::new("aJ", Ty::Array(vec![m, n]), ""),
        Var::new("aU", vec_m(), ""),
        Var::new("fInit", Ty::LReal, ""),
        Var::new("nCode", Ty::Int, ""),
        Var::new("nI", Ty::Int, ""),
        Var::new("bFinite", Ty::Bool, ""),
    ];

    // A law's arguments by their Rust names.
    let law_arg = |f: &Function, p: &Param| -> Result<String, StError> {
        Ok(match p.name.as_str() {
            "q" => "aQ".into(),
            "qd" => "aQd".into(),
            "xd" => "aX".into(),
            "xd_d" => "aXd".into(),
            "xd_dd" => "aXdd".into(),
            "xd_ddd" => "aXddd".into(),
            "z1" => "aZ1".into(),
            "z2" => "aZ2".into(),
            "u_prev" => "aForcesPrev".into(),
            "u_meas" => "aMeasuredForces".into(),
            "ubar" => "aUbar".into(),
            "delta" => "aDelta".into(),
            "delta_d" => "aDeltaRate".into(),
            "tare" => "aTare".into(),
            "taring" => "fTaring".into(),
            "init" => "fInit".into(),
            other if params.iter().any(|(n, _)| n == other) => param_name(p),
            other => {
                return Err(error(
                    &f.name,
                    format!("FB_Controller has no value for `{other}`"),
                ));
            }
        })
    };
    let call = |f: &Function, instance: &str, value: &dyn Fn(&Param) -> Result<String, StError>| {
        let args = f
            .args
            .iter()
            .map(|p| Ok(format!("{} := {}", param_name(p), value(p)?)))
            .collect::<Result<Vec<_>, StError>>()?;
        Ok::<String, StError>(format!("{instance}({});", args.join(", ")))
    };
    let out = |f: &Function, k: usize, shape: Shape| -> Result<String, StError> {
        match f.results.get(k) {
            Some(p) if p.shape == shape => Ok(param_name(p)),
            _ => Err(error(
                &f.name,
                format!("result {k} is not what FB_Controller expects"),
            )),
        }
    };
    let finite = |arrays: &[&str], k: usize| -> Vec<String> {
        let mut lines = vec![format!("FOR nI := 1 TO {k} DO")];
        for a in arrays {
            lines.push(format!(
                "    bFinite := bFinite AND ABS({a}[nI]) <= {FINITE_MAX};"
            ));
        }
        lines.push("END_FOR".into());
        lines
    };
    let sv = Shape::Vector(n);
    let mut body = vec![
        "IF NOT bInitialised THEN".to_string(),
        format!("    Reset(aStart := {GVL}.aHome);"),
        "END_IF".into(),
        "(* Inputs: NaN or infinite gives an input fault and a hold, the state kept. *)".into(),
        "bFinite := TRUE;".into(),
    ];
    body.extend(finite(&["aLengths", "aCableRates", "aMeasuredForces"], m));
    body.extend(finite(&["aX", "aXd", "aXdd", "aXddd"], n));
    body.extend([
        "IF NOT bFinite THEN".to_string(),
        "    Hold(nFault := 3);".into(),
        "    RETURN;".into(),
        "END_IF".into(),
        "(* Forward kinematics from the measured lengths, warm-started; velocity estimate. *)"
            .into(),
        "fbForwardKinematics(aLengths := aLengths, aInitial := aEstimate);".into(),
        "aQ := fbForwardKinematics.aQ;".into(),
        format!(
            "fbVelocity({} := aQ, {} := aCableRates);",
            param_name(&velocity.args[0]),
            param_name(&velocity.args[1])
        ),
        format!("aQd := fbVelocity.{};", out(velocity, 0, sv)?),
        "IF bFirst THEN".into(),
        "    fInit := 1.0;".into(),
        "ELSE".into(),
        "    fInit := 0.0;".into(),
        "END_IF".into(),
        "(* The observer (eq. 14) and the tracking law: C (the robust mode), A (eqs. 17-18) \
         or B (eqs. 23-33). *)"
            .into(),
        "IF nLaw = 2 THEN".into(),
        "    (* Law C's tare window: the first TARE_TIME after a reset. *)".into(),
        format!(
            "    IF fSinceReset < {} THEN",
            literal(taut_core::control::TARE_TIME).unwrap_or_else(|| "0.5".into())
        ),
        "        fTaring := 1.0;".into(),
        "    ELSE".into(),
        "        fTaring := 0.0;".into(),
        "    END_IF".into(),
        format!(
            "    {}",
            call(compliant, "fbLawCompliant", &|p| law_arg(compliant, p))?
        ),
        format!("    aW := fbLawCompliant.{};", out(compliant, 0, sv)?),
        "    aUbarNew := aUbar;".into(),
        format!(
            "    aDeltaNew := fbLawCompliant.{};",
            out(compliant, 1, sv)?
        ),
        format!(
            "    aDeltaRateNew := fbLawCompliant.{};",
            out(compliant, 2, sv)?
        ),
        format!(
            "    aJ := fbLawCompliant.{};",
            out(compliant, 3, Shape::Matrix(m, n))?
        ),
        format!("    aZ1New := fbLawCompliant.{};", out(compliant, 4, sv)?),
        format!("    aZ2New := fbLawCompliant.{};", out(compliant, 5, sv)?),
        format!("    aD := fbLawCompliant.{};", out(compliant, 6, sv)?),
        format!("    aTareNew := fbLawCompliant.{};", out(compliant, 7, sv)?),
        "ELSIF nLaw = 1 THEN".into(),
        format!(
            "    {}",
            call(terminal, "fbLawTerminal", &|p| law_arg(terminal, p))?
        ),
        format!("    aW := fbLawTerminal.{};", out(terminal, 0, sv)?),
        "    aUbarNew := aUbar;".into(),
        "    aDeltaNew := aDelta;".into(),
        "    aDeltaRateNew := aDeltaRate;".into(),
        "    aTareNew := aTare;".into(),
        format!(
            "    aJ := fbLawTerminal.{};",
            out(terminal, 2, Shape::Matrix(m, n))?
        ),
        format!("    aZ1New := fbLawTerminal.{};", out(terminal, 3, sv)?),
        format!("    aZ2New := fbLawTerminal.{};", out(terminal, 4, sv)?),
        format!("    aD := fbLawTerminal.{};", out(terminal, 5, sv)?),
        "ELSE".into(),
        format!(
            "    {}",
            call(integral, "fbLawIntegral", &|p| law_arg(integral, p))?
        ),
        format!("    aW := fbLawIntegral.{};", out(integral, 0, sv)?),
        format!("    aUbarNew := fbLawIntegral.{};", out(integral, 1, sv)?),
        format!(
            "    aJ := fbLawIntegral.{};",
            out(integral, 3, Shape::Matrix(m, n))?
        ),
        format!("    aZ1New := fbLawIntegral.{};", out(integral, 4, sv)?),
        format!("    aZ2New := fbLawIntegral.{};", out(integral, 5, sv)?),
        format!("    aD := fbLawIntegral.{};", out(integral, 6, sv)?),
        "    aDeltaNew := aDelta;".into(),
        "    aDeltaRateNew := aDeltaRate;".into(),
        "    aTareNew := aTare;".into(),
        "END_IF".into(),
        "(* Force redistribution (eqs. 34-36), closed form for redundancy 1, with the limits [MAX(u_min, slack floor), u_max]: the drive layer raises a set-point below the floor anyway. *)".into(),
        format!(
            "fbRedistribute({} := aJ, {} := aW, {} := F_Max(fUMin, fSlackFloor), {} := fUMax);",
            param_name(&redistribute.args[0]),
            param_name(&redistribute.args[1]),
            param_name(&redistribute.args[2]),
            param_name(&redistribute.args[3])
        ),
        format!(
            "aU := fbRedistribute.{};",
            out(redistribute, 0, Shape::Vector(m))?
        ),
    ]);
    let status = format!("fbRedistribute.{}", out(redistribute, 1, Shape::Scalar)?);
    body.extend([
        format!("IF {status} < 0.5 THEN"),
        "    nCode := 0;".into(),
        format!("ELSIF {status} < 1.5 THEN"),
        "    nCode := 1;".into(),
        "ELSE".into(),
        "    nCode := 2;".into(),
        "END_IF".into(),
        "(* The drive layer: cable speed from the reference's cable rates and the force PI. *)"
            .into(),
        "(* The reference the law tracks: law C's compliant reference aX + aDelta, else aX. *)"
            .into(),
        format!("FOR nI := 1 TO {n} DO"),
        "    IF nLaw = 2 THEN".into(),
        "        aXc[nI] := aX[nI] + aDeltaNew[nI];".into(),
        "        aXcRate[nI] := aXd[nI] + aDeltaRateNew[nI];".into(),
        "    ELSE".into(),
        "        aXc[nI] := aX[nI];".into(),
        "        aXcRate[nI] := aXd[nI];".into(),
        "    END_IF".into(),
        "END_FOR".into(),
        format!(
            "fbCableRates({} := aXc, {} := aXcRate);",
            param_name(&rates.args[0]),
            param_name(&rates.args[1])
        ),
    ]);
    let drive_value = |p: &Param| -> Result<String, StError> {
        Ok(match p.name.as_str() {
            "u_s" => "aU".into(),
            "u_meas" => "aMeasuredForces".into(),
            "ld_d" => format!("fbCableRates.{}", out(rates, 0, Shape::Vector(m))?),
            "pi" => "aPi".into(),
            other if params.iter().any(|(n, _)| n == other) => param_name(p),
            other => {
                return Err(error(
                    &drive.name,
                    format!("FB_Controller has no value for `{other}`"),
                ));
            }
        })
    };
    body.push(call(drive, "fbDrive", &drive_value)?);
    let speed = format!("fbDrive.{}", out(drive, 0, Shape::Vector(m))?);
    let pi_next = format!("fbDrive.{}", out(drive, 1, Shape::Vector(m))?);
    body.push("(* Every computed value finite, or an output fault and a hold. *)".into());
    body.push("bFinite := TRUE;".into());
    body.extend(finite(
        &[
            "aQ",
            "aQd",
            "aW",
            "aUbarNew",
            "aDeltaNew",
            "aDeltaRateNew",
            "aTareNew",
            "aZ1New",
            "aZ2New",
        ],
        n,
    ));
    body.extend(finite(&["aU", &speed, &pi_next], m));
    body.extend([
        "IF NOT bFinite THEN".to_string(),
        "    Hold(nFault := 4);".into(),
        "    RETURN;".into(),
        "END_IF".into(),
        "aEstimate := aQ;".into(),
        "aZ1 := aZ1New;".into(),
        "aZ2 := aZ2New;".into(),
        "aUbar := aUbarNew;".into(),
        "aDelta := aDeltaNew;".into(),
        "aDeltaRate := aDeltaRateNew;".into(),
        "aTare := aTareNew;".into(),
        "fSinceReset := fSinceReset + fPeriod;".into(),
        "aForcesPrev := aU;".into(),
        format!("aPi := {pi_next};"),
        "bFirst := FALSE;".into(),
        format!("aCableSpeed := {speed};"),
        "aForces := aU;".into(),
        "aWrench := aW;".into(),
        "aPose := aQ;".into(),
        "aRate := aQd;".into(),
        "aDisturbance := aD;".into(),
        "nStatus := nCode;".into(),
    ]);
    let jac = find("jacobian").ok_or_else(|| error("jacobian", "needed by FB_Controller"))?;
    let grav = find("gravity").ok_or_else(|| error("gravity", "needed by FB_Controller"))?;
    let mut reset = Method {
        name: "Reset".into(),
        comment: vec![
            "Reset: restarts at aStart (the body at rest there): clears the observer, the law and \
             the PI, and sets the last cycle's forces to the static ones at aStart (the \
             redistribution of the gravity wrench), as the Rust Controller::reset."
                .into(),
        ],
        inputs: vec![Var::new(
            "aStart",
            vec_n(),
            "the pose to restart at (m, rad)",
        )],
        locals: Vec::new(),
        temps: vec![Var::new("nK", Ty::Int, "")],
        body: Vec::new(),
    };
    reset.body = vec![
        "aEstimate := aStart;".into(),
        format!("FOR nK := 1 TO {n} DO"),
        "    aZ1[nK] := 0.0;".into(),
        "    aZ2[nK] := 0.0;".into(),
        "    aUbar[nK] := 0.0;".into(),
        "    aDelta[nK] := 0.0;".into(),
        "    aDeltaRate[nK] := 0.0;".into(),
        "    aTare[nK] := 0.0;".into(),
        "END_FOR".into(),
        "fSinceReset := 0.0;".into(),
        format!("FOR nK := 1 TO {m} DO"),
        "    aPi[nK] := 0.0;".into(),
        "END_FOR".into(),
        "bFirst := TRUE;".into(),
        "bInitialised := TRUE;".into(),
        format!("fbJacobian({} := aStart);", param_name(&jac.args[0])),
        format!("fbGravity({} := aStart);", param_name(&grav.args[0])),
        format!(
            "fbRedistribute({} := fbJacobian.{}, {} := fbGravity.{}, {} := F_Max(fUMin, fSlackFloor), {} := fUMax);",
            param_name(&redistribute.args[0]),
            out(jac, 0, Shape::Matrix(m, n))?,
            param_name(&redistribute.args[1]),
            out(grav, 0, Shape::Vector(n))?,
            param_name(&redistribute.args[2]),
            param_name(&redistribute.args[3])
        ),
        format!(
            "aForcesPrev := fbRedistribute.{};",
            out(redistribute, 0, Shape::Vector(m))?
        ),
    ];
    let hold = Method {
        name: "Hold".into(),
        comment: vec![
            "Hold: the output of a fault: zero cable speed, wrench, rates and disturbance, the \
             measured forces, the pose estimate of the last good cycle; the state is kept."
                .into(),
        ],
        inputs: vec![Var::new("nFault", Ty::Int, "the fault: 3 input, 4 output")],
        locals: Vec::new(),
        temps: vec![Var::new("nK", Ty::Int, "")],
        body: vec![
            format!("FOR nK := 1 TO {m} DO"),
            "    aCableSpeed[nK] := 0.0;".into(),
            "    aForces[nK] := aMeasuredForces[nK];".into(),
            "END_FOR".into(),
            format!("FOR nK := 1 TO {n} DO"),
            "    aWrench[nK] := 0.0;".into(),
            "    aRate[nK] := 0.0;".into(),
            "    aDisturbance[nK] := 0.0;".into(),
            "END_FOR".into(),
            "aPose := aEstimate;".into(),
            "nStatus := nFault;".into(),
        ],
    };
    let mut comment = vec!["FB_Controller: the robot's controller, once per fPeriod.".to_string()];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(
        "Forward kinematics, velocity estimate, observer, tracking law (B or A by \
         nLaw), closed-form force redistribution and the drive layer, step for step \
         as the Rust Controller::step of this robot: same blocks, same order, same state. \
         NaN or infinite inputs, or a non-finite computed value, give a fault status and a \
         hold (zero cable speed), the state kept. The gains, limits and period are inputs \
         with the description's defaults (GVL_Robot); change them between calls to tune \
         online. The first call resets at GVL_Robot.aHome (with the limits then in force); \
         call Reset to restart elsewhere."
            .into(),
    );
    let pou = Pou {
        name: "FB_Controller".into(),
        kind: Kind::FunctionBlock,
        extends: None,
        comment,
        inputs,
        outputs,
        locals,
        temps,
        body,
        methods: vec![reset, hold],
    };
    pou.check()?;
    Ok(Some(pou))
}

/// Recorded vectors per block in the TcUnit suite.
const SUITE_VECTORS: usize = 2;

/// The suite's relative tolerance: `|expected − actual| ≤ tol · (1 + |expected|)`. The
/// project's interpreter reproduces the Rust bit for bit; a PLC's own SIN, COS, EXP and LN
/// may differ from libm by an ulp, which the blocks amplify by at most their conditioning.
const SUITE_TOLERANCE: f64 = 1e-9;

/// `SUITE_TOLERANCE · (1 + |expected|)` rounded up to two significant digits, as a literal.
fn suite_delta(expected: f64) -> String {
    let delta = SUITE_TOLERANCE * (1.0 + expected.abs());
    let scale = 10f64.powi(delta.log10().floor() as i32 - 1);
    let rounded = (delta / scale).ceil() * scale;
    literal(format!("{rounded:.1e}").parse().unwrap_or(rounded)).unwrap_or_default()
}

/// The TcUnit suite's vector list.
pub const VECTORS_GVL: &str = "GVL_TautVectors";

/// Evaluates `program` as the generated Rust does (libm's functions, taut-core's
/// scalar helpers), so the recorded outputs are the Rust's bit for bit.
pub fn eval_as_rust(program: &Program, inputs: &[f64]) -> Vec<f64> {
    use taut_core::{math, scalar};
    let mut v: Vec<f64> = Vec::with_capacity(program.instrs.len());
    for instr in &program.instrs {
        let s = |x: Slot| v[x.index()];
        let r = match *instr {
            Instr::Const(c) => c,
            Instr::Input(i) => inputs.get(i).copied().unwrap_or(f64::NAN),
            Instr::Add(a, b) => s(a) + s(b),
            Instr::Sub(a, b) => s(a) - s(b),
            Instr::Mul(a, b) => s(a) * s(b),
            Instr::Div(a, b) => s(a) / s(b),
            Instr::Neg(a) => -s(a),
            Instr::Sqrt(a) => math::sqrt(s(a)),
            Instr::Sin(a) => math::sin(s(a)),
            Instr::Cos(a) => math::cos(s(a)),
            Instr::Exp(a) => math::exp(s(a)),
            Instr::Ln(a) => math::ln(s(a)),
            Instr::Abs(a) => scalar::abs(s(a)),
            Instr::Sign(a) => scalar::sign(s(a)),
            Instr::Min(a, b) => scalar::min(s(a), s(b)),
            Instr::Max(a, b) => scalar::max(s(a), s(b)),
            Instr::Select {
                cond,
                then,
                otherwise,
            } => scalar::select(s(cond), s(then), s(otherwise)),
        };
        v.push(r);
    }
    program.outputs.iter().map(|(_, s)| v[s.index()]).collect()
}

/// Recorded input `v` (0-based) of `f`: poses near home, small rates, forces inside the
/// box, the description's gains; consistent where it matters (lengths and J of a pose).
fn suite_inputs(code: &RobotCode, args: &[Param], v: usize) -> Vec<f64> {
    let find = |name: &str| code.functions.iter().find(|f| f.name == name);
    let constant = |name: &str| {
        code.constants
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|c| c.1)
    };
    let d = code.controller.as_ref();
    let home = d
        .map(|d| d.home.clone())
        .unwrap_or_else(|| vec![0.0; code.n]);
    let wobble = |k: usize, scale: f64| scale * [0.0, 1.0, -1.5][v % 3] * (1.0 + 0.3 * k as f64);
    let translations = if code.n == 3 { 2 } else { 3 };
    let q: Vec<f64> = home
        .iter()
        .enumerate()
        .map(|(k, h)| h + wobble(k, if k < translations { 0.004 } else { 0.01 }))
        .collect();
    let qd: Vec<f64> = (0..code.n).map(|k| wobble(k, 0.05)).collect();
    let run = |name: &str, inputs: &[f64]| {
        find(name)
            .map(|f| eval_as_rust(&f.program, inputs))
            .unwrap_or_default()
    };
    let (u_min, u_max) = (
        constant("u_min").unwrap_or(0.0),
        constant("u_max").unwrap_or(1.0),
    );
    let mid: Vec<f64> = (0..code.m)
        .map(|i| u_min + (u_max - u_min) * (0.3 + 0.1 * ((i + v) % 4) as f64))
        .collect();
    let mut out = Vec::new();
    for p in args {
        let len = p.shape.len();
        let gain = |name: &str| -> Option<Vec<f64>> {
            let d = d?;
            if let Some((_, values, _)) = d.vectors.iter().find(|(n, _, _)| n == name) {
                return Some(values.clone());
            }
            d.scalars
                .iter()
                .find(|(n, _, _)| n == name)
                .map(|(_, x, _)| vec![*x])
        };
        let value: Vec<f64> = match p.name.as_str() {
            "q" | "initial" => q.clone(),
            "qd" => qd.clone(),
            "lengths" => {
                let truth: Vec<f64> = q
                    .iter()
                    .enumerate()
                    .map(|(k, x)| x + wobble(k, 0.002))
                    .collect();
                run("cable_lengths", &truth)
            }
            "ld" => [q.clone(), qd.clone()].concat(),
            "j" => run("jacobian", &q),
            "w" => match v {
                0 => run("gravity", &q),
                1 => {
                    let j = run("jacobian", &q);
                    (0..code.n)
                        .map(|k| -(0..code.m).map(|i| j[i * code.n + k] * mid[i]).sum::<f64>())
                        .collect()
                }
                _ => (0..code.n).map(|k| 400.0 * (1.0 + k as f64)).collect(),
            },
            "u_min" => vec![u_min],
            "u_max" => vec![u_max],
            "xd" => q
                .iter()
                .enumerate()
                .map(|(k, x)| x + wobble(k, 0.001))
                .collect(),
            "xd_d" => (0..len).map(|k| wobble(k, 0.02)).collect(),
            "xd_dd" => (0..len).map(|k| wobble(k, 0.2)).collect(),
            "xd_ddd" => (0..len).map(|k| wobble(k, 2.0)).collect(),
            "z1" => (0..len).map(|k| wobble(k, 0.01)).collect(),
            "z2" => (0..len).map(|k| wobble(k, 1.0)).collect(),
            "u_prev" | "u_s" => mid.clone(),
            "u_meas" => mid.iter().map(|u| u + 0.5).collect(),
            "ubar" => (0..len).map(|k| wobble(k, 0.5)).collect(),
            "init" => vec![if v == 0 { 1.0 } else { 0.0 }],
            "ld_d" => (0..len).map(|k| wobble(k, 0.01)).collect(),
            "pi" => (0..len).map(|k| wobble(k, 0.001)).collect(),
            "period" => vec![constant("period").unwrap_or(1e-3)],
            other => {
                gain(other).unwrap_or_else(|| (0..len).map(|k| 0.01 * (k + 1) as f64).collect())
            }
        };
        // The velocity estimate wants cable rates: those of (q, qd).
        let value = if p.name == "ld" {
            run("cable_rates", &value)
        } else {
            value
        };
        let mut value = value;
        value.resize(len, 0.0);
        out.extend(value);
    }
    out
}

/// One block of the TcUnit suite: name, arguments, results, and how the Rust computes it.
type SuiteCase<'a> = (
    String,
    Vec<Param>,
    Vec<Param>,
    Box<dyn Fn(&[f64]) -> Vec<f64> + 'a>,
);

/// The generated TcUnit suite `FB_TautTests` (one test METHOD per block, recorded vectors
/// from `GVL_TautVectors`) and the vectors, so that a user with TwinCAT and TcUnit can
/// repeat the equivalence check on the PLC.
fn test_suite(code: &RobotCode, version: &str) -> Result<(Pou, Vec<Var>), StError> {
    let mut methods = Vec::new();
    let mut vectors = vec![Var {
        name: "fTolerance".into(),
        ty: Ty::LReal,
        init: Some(vec![literal(SUITE_TOLERANCE).unwrap_or_default()]),
        doc: "the relative tolerance of the Delta of every assertion: fTolerance * (1 + |expected|), rounded up"
            .into(),
    }];
    let mut cases: Vec<SuiteCase<'_>> = Vec::new();
    for f in &code.functions {
        cases.push((
            f.name.clone(),
            f.args.clone(),
            f.results.clone(),
            Box::new(move |x: &[f64]| eval_as_rust(&f.program, x)),
        ));
    }
    if let Some(step) = code.functions.iter().find(|f| f.name == "fk_step") {
        let (n, m) = (code.n, code.m);
        cases.push((
            "forward_kinematics".into(),
            vec![
                Param::new("lengths", Shape::Vector(m), "measured cable lengths (m)"),
                Param::new("initial", Shape::Vector(n), "the pose to start from"),
            ],
            vec![Param::new("q", Shape::Vector(n), "the pose")],
            Box::new(move |x: &[f64]| {
                let (lengths, mut q) = (x[..m].to_vec(), x[m..].to_vec());
                for _ in 0..super::rust::FK_ITERATIONS {
                    q = eval_as_rust(&step.program, &[q.clone(), lengths.clone()].concat());
                }
                q
            }),
        ));
    }
    for (name, args, results, run) in &cases {
        let block = fb_name(name);
        let base = camel(name);
        let (nin, nout): (usize, usize) = (
            args.iter().map(|p| p.shape.len()).sum(),
            results.iter().map(|p| p.shape.len()).sum(),
        );
        // One scalar constant per recorded value: long array initializers are slow for
        // some IEC parsers (blark's time grows with the cube of a list's length).
        let mut locals = vec![Var::new("fbUnderTest", Ty::Derived(block.clone()), "")];
        locals.extend(
            args.iter()
                .map(|p| Var::new(param_name(p), Ty::of(p.shape), "")),
        );
        let mut body = vec![format!("TEST('{block}');")];
        for v in 1..=SUITE_VECTORS {
            let x = suite_inputs(code, args, v - 1);
            let y = run(&x);
            if x.len() != nin || y.len() != nout || x.iter().chain(&y).any(|t| !t.is_finite()) {
                return Err(error(&block, "a recorded vector is not finite"));
            }
            let mut column = 0;
            for p in args {
                for k in 0..p.shape.len() {
                    let name = format!("f{base}In{v}_{}", column + 1);
                    vectors.push(Var {
                        name: name.clone(),
                        ty: Ty::LReal,
                        init: Some(vec![literal(x[column]).unwrap_or_default()]),
                        doc: String::new(),
                    });
                    body.push(format!("{} := {VECTORS_GVL}.{name};", element(p, k)));
                    column += 1;
                }
            }
            let call: Vec<String> = args
                .iter()
                .map(|p| format!("{0} := {0}", param_name(p)))
                .collect();
            body.push(format!("fbUnderTest({});", call.join(", ")));
            let mut column = 0;
            for p in results {
                for k in 0..p.shape.len() {
                    let name = format!("f{base}Out{v}_{}", column + 1);
                    vectors.push(Var {
                        name: name.clone(),
                        ty: Ty::LReal,
                        init: Some(vec![literal(y[column]).unwrap_or_default()]),
                        doc: String::new(),
                    });
                    body.push(format!(
                        "AssertEquals_LREAL(Expected := {VECTORS_GVL}.{name}, Actual := \
                         fbUnderTest.{}, Delta := {}, Message := '{} #{v}');",
                        element(p, k),
                        suite_delta(y[column]),
                        element(p, k)
                    ));
                    column += 1;
                }
            }
        }
        body.push("TEST_FINISHED();".into());
        methods.push(Method {
            name: format!("Test{base}"),
            comment: vec![format!(
                "Test{base}: {block} on the {SUITE_VECTORS} recorded vectors of {VECTORS_GVL}."
            )],
            inputs: Vec::new(),
            locals,
            temps: Vec::new(),
            body,
        });
    }
    let mut comment =
        vec!["FB_TautTests: a TcUnit test suite of the generated blocks.".to_string()];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(format!(
        "Each test method runs one block on {SUITE_VECTORS} recorded input vectors and \
         compares every output with the Rust's result (GVL_TautVectors, computed by the \
         generator with the Rust's arithmetic and libm), within GVL_TautVectors.fTolerance \
         relative (each Delta): the \
         project's own ST interpreter reproduces them bit for bit, a PLC's SIN, COS, EXP and \
         LN may differ from libm by an ulp. Needs the TcUnit library; run it from a test \
         program: VAR fbTests : FB_TautTests; END_VAR and TcUnit.RUN();"
    ));
    let pou = Pou {
        name: "FB_TautTests".into(),
        kind: Kind::FunctionBlock,
        extends: Some("TcUnit.FB_TestSuite".into()),
        comment,
        inputs: Vec::new(),
        outputs: Vec::new(),
        locals: Vec::new(),
        temps: Vec::new(),
        body: methods.iter().map(|m| format!("{}();", m.name)).collect(),
        methods,
    };
    pou.check()?;
    let mut seen = Vec::new();
    for v in &vectors {
        check_identifier(&v.name).map_err(|m| error(VECTORS_GVL, m))?;
        let upper = v.name.to_ascii_uppercase();
        if seen.contains(&upper) {
            return Err(error(
                VECTORS_GVL,
                format!("`{}` is declared twice", v.name),
            ));
        }
        seen.push(upper);
    }
    Ok((pou, vectors))
}

/// The helper functions `F_Sign`, `F_Min`, `F_Max`.
fn helpers(code: &RobotCode, version: &str) -> Vec<Pou> {
    let input = |name: &str| Var::new(name, Ty::LReal, "");
    let helper = |name: &str, what: &str, inputs: Vec<Var>, body: &[&str]| {
        let mut comment = vec![format!("{name}: {what}")];
        comment.extend(provenance(code, version));
        Pou {
            name: name.into(),
            kind: Kind::Function,
            extends: None,
            comment,
            inputs,
            outputs: Vec::new(),
            locals: Vec::new(),
            temps: Vec::new(),
            body: body.iter().map(|s| s.to_string()).collect(),
            methods: Vec::new(),
        }
    };
    vec![
        helper(
            "F_Max",
            "the larger of fA and fB as Rust's f64::max on x86-64: fB when fA is NaN or \
             fB > fA, else fA (a NaN operand yields the other one; ties give fA).",
            vec![input("fA"), input("fB")],
            &[
                "IF fA <> fA OR fB > fA THEN",
                "    F_Max := fB;",
                "ELSE",
                "    F_Max := fA;",
                "END_IF",
            ],
        ),
        helper(
            "F_Min",
            "the smaller of fA and fB as Rust's f64::min on x86-64: fB when fA is NaN or \
             fB < fA, else fA (a NaN operand yields the other one; ties give fA).",
            vec![input("fA"), input("fB")],
            &[
                "IF fA <> fA OR fB < fA THEN",
                "    F_Min := fB;",
                "ELSE",
                "    F_Min := fA;",
                "END_IF",
            ],
        ),
        helper(
            "F_Sign",
            "sign(fX): 1.0 if fX > 0, -1.0 if fX < 0, else 0.0 (also for NaN), as \
             taut_core::scalar::sign.",
            vec![input("fX")],
            &[
                "IF fX > 0.0 THEN",
                "    F_Sign := 1.0;",
                "ELSIF fX < 0.0 THEN",
                "    F_Sign := -1.0;",
                "ELSE",
                "    F_Sign := 0.0;",
                "END_IF",
            ],
        ),
    ]
}

/// The constants of `GVL_Robot`.
fn gvl_vars(code: &RobotCode) -> Result<Vec<Var>, StError> {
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
            super::rust::FK_ITERATIONS,
            "Gauss-Newton steps of FB_ForwardKinematics",
        ),
    ];
    for (name, value, doc) in &code.constants {
        vars.push(Var {
            name: format!("f{}", camel(name)),
            ty: Ty::LReal,
            init: Some(vec![lit(name, *value)?]),
            doc: doc.clone(),
        });
    }
    if let Some(d) = &code.controller {
        let law = if d.robust {
            2
        } else if d.integral_law {
            0
        } else {
            1
        };
        vars.push(Var {
            name: "nLaw".into(),
            ty: Ty::Int,
            init: Some(vec![law.to_string()]),
            doc: "the description's default law: 0 law B (integral), 1 law A (terminal), \
                  2 law C (compliant, the robust mode)"
                .into(),
        });
        let mut vector = |name: &str, values: &[f64], doc: &str| -> Result<(), StError> {
            vars.push(Var {
                name: format!("a{}", camel(name)),
                ty: Ty::Array(vec![values.len()]),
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
                name: format!("f{}", camel(name)),
                ty: Ty::LReal,
                init: Some(vec![lit(name, *value)?]),
                doc: doc.clone(),
            });
        }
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
fn summary(code: &RobotCode, version: &str) -> Vec<String> {
    let mut lines = vec![format!(
        "Structured Text (IEC 61131-3, TwinCAT 3) for the robot {}.",
        code.robot
    )];
    lines.extend(provenance(code, version));
    lines.push(String::new());
    lines.push("Operations per function block:".into());
    for f in &code.functions {
        lines.push(format!("- {}: {}", fb_name(&f.name), super::rust::ops(f)));
    }
    lines.push(format!(
        "- FB_ForwardKinematics: {} x FB_FkStep",
        super::rust::FK_ITERATIONS
    ));
    lines
}

#[derive(Template)]
#[template(path = "st/pou.TcPOU.txt", escape = "none")]
struct PouTemplate {
    name: String,
    id: String,
    declaration: String,
    body: String,
    methods: Vec<MethodText>,
}

struct MethodText {
    name: String,
    id: String,
    declaration: String,
    body: String,
}

#[derive(Template)]
#[template(path = "st/gvl.TcGVL.txt", escape = "none")]
struct GvlTemplate {
    name: String,
    id: String,
    declaration: String,
}

fn tc_pou(module: &str, pou: &Pou) -> Result<String, StError> {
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

fn gvl_declaration(code: &RobotCode, version: &str, vars: &[Var]) -> String {
    let mut out = comment_block(&summary(code, version));
    out.push("{attribute 'qualified_only'}".into());
    out.push("VAR_GLOBAL CONSTANT".into());
    out.extend(vars.iter().map(Var::line));
    out.push("END_VAR".into());
    joined(&out)
}

/// XML text escaping (element content and attribute values).
fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A minimal indenting XML writer for the PLCopen file.
struct Xml {
    lines: Vec<String>,
    depth: usize,
}

impl Xml {
    fn line(&mut self, text: impl AsRef<str>) {
        self.lines
            .push(format!("{}{}", "  ".repeat(self.depth), text.as_ref()));
    }

    fn open(&mut self, tag: impl AsRef<str>) {
        self.line(format!("<{}>", tag.as_ref()));
        self.depth += 1;
    }

    fn close(&mut self, name: &str) {
        self.depth -= 1;
        self.line(format!("</{name}>"));
    }

    /// `<xhtml>` with `text` verbatim (escaped), as PLCopen holds ST and documentation.
    fn xhtml(&mut self, text: &str) {
        let pad = "  ".repeat(self.depth);
        self.lines.push(format!(
            "{pad}<xhtml xmlns=\"http://www.w3.org/1999/xhtml\">{}</xhtml>",
            xml(text)
        ));
    }

    fn ty(&mut self, ty: &Ty) {
        self.open("type");
        match ty {
            Ty::LReal => self.line("<LREAL />"),
            Ty::Bool => self.line("<BOOL />"),
            Ty::Int => self.line("<INT />"),
            Ty::Derived(name) => self.line(format!("<derived name=\"{}\" />", xml(name))),
            Ty::Array(dims) => {
                self.open("array");
                for d in dims {
                    self.line(format!("<dimension lower=\"1\" upper=\"{d}\" />"));
                }
                self.open("baseType");
                self.line("<LREAL />");
                self.close("baseType");
                self.close("array");
            }
        }
        self.close("type");
    }

    fn variable(&mut self, v: &Var) {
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
            if matches!(v.ty, Ty::Array(_)) && !is_reference(values) {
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

    fn vars(&mut self, tag: &str, vars: &[Var]) {
        if vars.is_empty() {
            return;
        }
        self.open(tag);
        for v in vars {
            self.variable(v);
        }
        self.close(tag);
    }

    fn body(&mut self, body: &str) {
        self.open("body");
        self.open("ST");
        self.xhtml(body);
        self.close("ST");
        self.close("body");
    }
}

/// The PLCopen TC6 XML project holding `pous` and the GVL.
fn plcopen(code: &RobotCode, version: &str, pous: &[Pou], gvl: &[Var]) -> String {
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
    x.line("<dataTypes />");
    x.open("pous");
    for pou in pous {
        let kind = match pou.kind {
            Kind::Function => "function",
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
    x.open("instances");
    x.line("<configurations />");
    x.close("instances");
    x.open("addData");
    x.open(
        "data name=\"http://www.3s-software.com/plcopenxml/globalvars\" \
         handleUnknown=\"implementation\"",
    );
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
    x.close("data");
    x.close("addData");
    x.close("project");
    joined(&x.lines)
}

/// The name of the PLCopen file of robot module `module`.
pub fn plcopen_file(module: &str) -> String {
    format!("{module}_plcopen.xml")
}

/// Every file of `generated/st/<module>/` for one robot, by generator `version`: file name
/// → content, in a fixed order (helpers, one FB per function, FB_ForwardKinematics, the
/// GVL, the PLCopen XML).
pub fn robot_files(code: &RobotCode, version: &str) -> Result<Vec<(String, String)>, StError> {
    let mut pous = helpers(code, version);
    for f in &code.functions {
        pous.push(function_block(code, f, version)?);
    }
    pous.push(forward_kinematics(code, version)?);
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
    let mut files = Vec::new();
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
    let (suite, vectors) = test_suite(code, version)?;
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
        plcopen(code, version, &pous, &gvl),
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
