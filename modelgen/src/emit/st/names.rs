//! Names: the IEC/TwinCAT keyword list, identifier rules, literals, GUIDs, and the ST
//! names of parameters, blocks and temporaries.

use super::*;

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
pub(super) const NAMESPACE_URL: [u8; 16] = [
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

/// The ST name of a parameter: `a<Name>` for arrays, `f<Name>` for scalars.
pub(super) fn param_name(p: &Param) -> String {
    if p.shape == Shape::Scalar && p.name == "status" {
        return "eStatus".into();
    }
    let prefix = if p.shape == Shape::Scalar { "f" } else { "a" };
    let base = INTERFACE_NAMES
        .iter()
        .find(|(rust, _)| *rust == p.name)
        .map_or_else(|| camel(&p.name), |(_, st)| st.to_string());
    format!("{prefix}{base}")
}

/// The ST names (after the `a`/`f` prefix) of the Rust parameter names that would read
/// badly camel-cased: one scheme for the pose, rate, acceleration and jerk of the
/// estimate and of the reference across every block, and no two names that differ only
/// by case (`xd_d` and `xdd` would both be `aXdd` to a case-insensitive reader).
pub const INTERFACE_NAMES: &[(&str, &str)] = &[
    ("q", "Pose"),
    ("qd", "Vel"),
    ("q_next", "PoseNext"),
    ("initial", "PoseStart"),
    ("xd", "PoseRef"),
    ("xd_d", "VelRef"),
    ("xd_dd", "AccRef"),
    ("xd_ddd", "JerkRef"),
    ("ld", "CableRates"),
    ("ld_d", "CableRatesRef"),
    ("jd", "JDot"),
    ("u", "Forces"),
    ("u_s", "ForcesSet"),
    ("u_prev", "ForcesPrev"),
    ("u_meas", "ForcesMeas"),
    ("w", "Wrench"),
    ("g", "Gravity"),
    ("c", "Coriolis"),
    ("v", "NullSpace"),
    ("delta_d", "DeltaRate"),
    ("delta_d_next", "DeltaRateNext"),
    ("q_last", "PoseLast"),
    ("qd_last", "VelLast"),
    ("q_branch", "PoseBranch"),
];

/// The ST expression of element `k` (row-major) of parameter `p`.
pub(super) fn element(p: &Param, k: usize) -> String {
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
pub(super) fn temp(i: usize) -> String {
    format!("fT{i}")
}

/// The `GVL_Robot` name of the description's default of runtime parameter `st` (`fUMin`
/// → `fUMinDefault`): never the name of a block's input, so no name in a block equals a
/// GVL name, even ignoring case. `param` false: `st` itself (a constant of the robot).
pub(super) fn gvl_name(st: &str, param: bool) -> String {
    if param {
        format!("{st}Default")
    } else {
        st.to_string()
    }
}

/// The Rust names of the runtime parameters among the robot's constants (their GVL
/// names take [`gvl_name`]'s `Default`).
pub(super) const RUNTIME_CONSTANTS: &[&str] = &["period", "u_min", "u_max"];
