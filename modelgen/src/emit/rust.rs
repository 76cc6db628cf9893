//! The Rust printer: a [`RobotCode`] as one `no_std` module of `taut-generated`
//! ([`robot_module`]), and that crate's `lib.rs`, the registry of every module
//! ([`registry`]).
//!
//! Instructions are printed here, one `let t<slot> = …;` per operation in program order
//! (slot numbers are those of the [`Program`] listing), with constants and inputs inlined
//! as operands; the file structure comes from the askama templates in `templates/rust/`.
//!
//! The output is laid out as rustfmt (style edition 2024, default widths) lays it out, so
//! `cargo fmt --all -- --check` accepts the checked-in files as generated and a reviewer
//! reads them like hand-written code. Statements are short by construction; the two
//! constructs that can outgrow a line follow rustfmt's rules: signatures ([`signature`]:
//! one line up to 100 columns, else one parameter per line) and result arrays (one line
//! up to 60 columns of content, else several short items per line, else one item per
//! line). An array shape outside those rules (a one-row matrix, which rustfmt formats
//! specially) marks its function `#[rustfmt::skip]` instead of guessing.

use askama::Template;

use crate::codegen::{Function, Param, RobotCode, Shape};
use crate::ir::{Instr, Program, Slot};

/// Gauss–Newton steps of the generated `forward_kinematics`.
pub const FK_ITERATIONS: usize = 4;

/// rustfmt's `max_width`.
const MAX_WIDTH: usize = 100;
/// rustfmt's `array_width` (60 % of `max_width`): the widest one-line array content.
const ARRAY_WIDTH: usize = 60;
/// rustfmt's `short_array_element_width_threshold`: items this short are packed.
const SHORT_ITEM: usize = 10;

/// Clippy lints that straight-line generated code trips by design, allowed per module.
const ALLOWED_LINTS: &[&str] = &[
    "clippy::approx_constant",
    "clippy::eq_op",
    "clippy::excessive_precision",
    "clippy::many_single_char_names",
    "clippy::similar_names",
    "clippy::too_many_arguments",
    "clippy::too_many_lines",
    "clippy::type_complexity",
    "clippy::unreadable_literal",
];

/// Names a generated module defines itself, which no function or constant may take.
const RESERVED: &[&str] = &[
    "model",
    "forward_kinematics",
    "NAME",
    "N",
    "M",
    "FK_ITERATIONS",
    "Model",
];

/// Rust keywords (strict and reserved), which are not valid plain identifiers.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
];

/// A [`RobotCode`] that cannot be printed as Rust: which item, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EmitError {
    /// The robot, function or constant at fault.
    pub item: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for EmitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}`: {}", self.item, self.message)
    }
}

impl std::error::Error for EmitError {}

fn error(item: &str, message: impl Into<String>) -> EmitError {
    EmitError {
        item: item.to_string(),
        message: message.into(),
    }
}

/// An `f64` as the shortest Rust literal that reads back to the same bits (`0.1`, `1.0`,
/// `1e-7`, `-2.5`; always with a `.` or an exponent, so it never types as an integer), or
/// `f64::NAN`/`f64::INFINITY`/`f64::NEG_INFINITY`.
pub fn literal(x: f64) -> String {
    if x.is_nan() {
        "f64::NAN".into()
    } else if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        // `{:?}` is the shortest round-trip representation and keeps `.0` on integers.
        format!("{x:?}")
    }
}

/// Whether `name` is a plain lower-case Rust identifier that generated code may use for a
/// function, argument or result (not a keyword, not `t<digits>` which names slots).
fn is_plain_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_lowercase() || c == '_');
    let rest_ok = chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    let slot_like =
        name.len() > 1 && name.starts_with('t') && name[1..].chars().all(|c| c.is_ascii_digit());
    first_ok && rest_ok && name != "_" && !slot_like && !KEYWORDS.contains(&name)
}

/// The size `k` as written in a type: `N` or `M` where it is the robot's n or m.
fn dim(k: usize, n: usize, m: usize) -> String {
    if k == n {
        "N".into()
    } else if k == m {
        "M".into()
    } else {
        k.to_string()
    }
}

/// The type of a value of `shape`: `f64`, `[f64; N]`, `[[f64; N]; M]`.
fn value_type(shape: Shape, n: usize, m: usize) -> String {
    match shape {
        Shape::Scalar => "f64".into(),
        Shape::Vector(k) => format!("[f64; {}]", dim(k, n, m)),
        Shape::Matrix(r, c) => format!("[[f64; {}]; {}]", dim(c, n, m), dim(r, n, m)),
    }
}

/// The type of an argument: scalars by value, arrays by reference.
fn arg_type(shape: Shape, n: usize, m: usize) -> String {
    match shape {
        Shape::Scalar => "f64".into(),
        _ => format!("&{}", value_type(shape, n, m)),
    }
}

/// A doc-comment line: `marker` (`///`, `//!`) and the text, without trailing blanks.
fn doc_line(indent: &str, marker: &str, text: &str) -> String {
    let text = text.trim_end();
    if text.is_empty() {
        format!("{indent}{marker}")
    } else {
        format!("{indent}{marker} {text}")
    }
}

/// Doc-comment lines for `texts`, each text split at its own line breaks.
fn doc_lines<'a>(
    indent: &str,
    marker: &str,
    texts: impl IntoIterator<Item = &'a str>,
) -> Vec<String> {
    texts
        .into_iter()
        .flat_map(|t| t.split('\n').map(|l| doc_line(indent, marker, l)))
        .collect()
}

/// A function signature laid out as rustfmt does: `<indent><head>(<params>) -> <ret> {`
/// on one line when it fits in 100 columns, else one parameter per line (with a trailing
/// comma) and `) -> <ret> {` on the last. `ret` empty means no return type.
pub fn signature(indent: usize, head: &str, params: &[String], ret: &str) -> Vec<String> {
    let pad = " ".repeat(indent);
    let arrow = if ret.is_empty() {
        String::new()
    } else {
        format!(" -> {ret}")
    };
    let one = format!("{pad}{head}({}){arrow} {{", params.join(", "));
    if one.len() <= MAX_WIDTH || params.is_empty() {
        return vec![one];
    }
    let mut lines = vec![format!("{pad}{head}(")];
    lines.extend(params.iter().map(|p| format!("{pad}    {p},")));
    let last = format!("{pad}){arrow} {{");
    match tuple_elements(ret) {
        // rustfmt breaks a return tuple one element per line when the line does not fit
        // or the tuple's content is wider than its short-item width (60 columns).
        Some(elements) if last.len() > MAX_WIDTH || elements.join(", ").len() > ARRAY_WIDTH => {
            lines.push(format!("{pad}) -> ("));
            lines.extend(elements.iter().map(|e| format!("{pad}    {e},")));
            lines.push(format!("{pad}) {{"));
        }
        _ => lines.push(last),
    }
    lines
}

/// The elements of a tuple type `(a, b, c)` (split at top-level commas), or `None`.
fn tuple_elements(ty: &str) -> Option<Vec<String>> {
    let inner = ty.strip_prefix('(')?.strip_suffix(')')?;
    let mut elements = Vec::new();
    let (mut depth, mut start) = (0usize, 0usize);
    for (i, c) in inner.char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth = depth.saturating_sub(1),
            ',' if depth == 0 => {
                elements.push(inner[start..i].trim().to_string());
                start = i + 1;
            }
            _ => {}
        }
    }
    elements.push(inner[start..].trim().to_string());
    Some(elements)
}

/// An array literal's element: a leaf expression or a nested array.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// A simple expression (a slot name, an input element, a literal, a path).
    Leaf(String),
    /// A nested array.
    Array(Vec<Item>),
}

impl Item {
    fn one_line(&self) -> Option<String> {
        match self {
            Item::Leaf(s) => Some(s.clone()),
            Item::Array(items) => {
                let parts = items
                    .iter()
                    .map(Item::one_line)
                    .collect::<Option<Vec<_>>>()?;
                let content = parts.join(", ");
                (content.len() <= ARRAY_WIDTH).then(|| format!("[{content}]"))
            }
        }
    }
}

/// The lines of the array `items` laid out as rustfmt does. The first line continues a
/// line already `used` columns wide; `suffix` columns (`;`, `,`) follow the last line;
/// continuation lines are relative to `indent`. Returns `false` as well when the shape is
/// one rustfmt treats specially (a single nested array), whose layout is then a guess.
pub fn array_lines(
    items: &[Item],
    indent: usize,
    used: usize,
    suffix: usize,
) -> (Vec<String>, bool) {
    let whole = Item::Array(items.to_vec());
    if let Some(one) = whole.one_line()
        && used + one.len() + suffix <= MAX_WIDTH
    {
        return (vec![one], true);
    }
    let inner = indent + 4;
    let pad = " ".repeat(inner);
    let mut verified = !(items.len() == 1 && matches!(items[0], Item::Array(_)));
    let mut lines = vec!["[".to_string()];
    let leaves: Option<Vec<&str>> = items
        .iter()
        .map(|i| match i {
            Item::Leaf(s) if s.len() <= SHORT_ITEM => Some(s.as_str()),
            _ => None,
        })
        .collect();
    if let Some(leaves) = leaves {
        // Mixed: as many short items per line as fit, each with its comma.
        let mut line = String::new();
        for leaf in leaves {
            if !line.is_empty() && line.len() + 1 + leaf.len() + 1 > MAX_WIDTH - inner {
                lines.push(format!("{pad}{line}"));
                line.clear();
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(leaf);
            line.push(',');
        }
        lines.push(format!("{pad}{line}"));
    } else {
        for item in items {
            match item {
                Item::Leaf(s) => lines.push(format!("{pad}{s},")),
                Item::Array(sub) => {
                    let (mut sub_lines, ok) = array_lines(sub, inner, inner, 1);
                    verified &= ok;
                    if let Some(first) = sub_lines.first_mut() {
                        *first = format!("{pad}{first}");
                    }
                    if let Some(last) = sub_lines.last_mut() {
                        last.push(',');
                    }
                    lines.extend(sub_lines);
                }
            }
        }
    }
    lines.push(format!("{}]", " ".repeat(indent)));
    (lines, verified)
}

/// `<prefix><array><suffix>` as lines, the prefix starting at `indent`.
fn array_statement(
    indent: usize,
    prefix: &str,
    items: &[Item],
    suffix: &str,
) -> (Vec<String>, bool) {
    let pad = " ".repeat(indent);
    let (mut lines, ok) = array_lines(items, indent, indent + prefix.len(), suffix.len());
    if let Some(first) = lines.first_mut() {
        *first = format!("{pad}{prefix}{first}");
    }
    if let Some(last) = lines.last_mut() {
        last.push_str(suffix);
    }
    (lines, ok)
}

/// Prints operands of one program.
struct Operands<'a> {
    program: &'a Program,
}

impl Operands<'_> {
    /// A slot as an operand: its `t<slot>` name, or the inlined input element or literal.
    /// `in_operator` parenthesises negative literals (`t3 * (-0.5)`).
    fn value(&self, s: Slot, in_operator: bool) -> String {
        match self.program.instrs.get(s.index()) {
            Some(Instr::Const(c)) => {
                let lit = literal(*c);
                if in_operator && lit.starts_with('-') {
                    format!("({lit})")
                } else {
                    lit
                }
            }
            Some(Instr::Input(i)) => self.program.inputs[*i].clone(),
            _ => format!("t{}", s.0),
        }
    }

    fn op(&self, s: Slot) -> String {
        self.value(s, true)
    }

    fn arg(&self, s: Slot) -> String {
        self.value(s, false)
    }

    /// The right-hand side of instruction `instr`, `None` for constants and inputs (which
    /// are inlined where used).
    fn expression(&self, instr: &Instr) -> Option<String> {
        let call = |f: &str, args: &[Slot]| {
            let args: Vec<String> = args.iter().map(|&a| self.arg(a)).collect();
            format!("taut_core::{f}({})", args.join(", "))
        };
        Some(match *instr {
            Instr::Const(_) | Instr::Input(_) => return None,
            Instr::Add(a, b) => format!("{} + {}", self.op(a), self.op(b)),
            Instr::Sub(a, b) => format!("{} - {}", self.op(a), self.op(b)),
            Instr::Mul(a, b) => format!("{} * {}", self.op(a), self.op(b)),
            Instr::Div(a, b) => format!("{} / {}", self.op(a), self.op(b)),
            Instr::Neg(a) => format!("-{}", self.op(a)),
            Instr::Sqrt(a) => call("math::sqrt", &[a]),
            Instr::Sin(a) => call("math::sin", &[a]),
            Instr::Cos(a) => call("math::cos", &[a]),
            Instr::Exp(a) => call("math::exp", &[a]),
            Instr::Ln(a) => call("math::ln", &[a]),
            Instr::Abs(a) => call("scalar::abs", &[a]),
            Instr::Sign(a) => call("scalar::sign", &[a]),
            Instr::Min(a, b) => call("scalar::min", &[a, b]),
            Instr::Max(a, b) => call("scalar::max", &[a, b]),
            Instr::Select {
                cond,
                then,
                otherwise,
            } => call("scalar::select", &[cond, then, otherwise]),
        })
    }
}

/// Role of an instruction in a fused sine/cosine pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SinCos {
    /// The first of the pair in program order: print `let (t_sin, t_cos) = sin_cos(arg)`.
    First {
        /// Slot of the sine.
        sin: usize,
        /// Slot of the cosine.
        cos: usize,
        /// The common argument.
        arg: Slot,
    },
    /// The second: already defined by the first.
    Second,
}

/// Instructions that are the sine and the cosine of the same slot, by instruction index.
fn sin_cos_pairs(program: &crate::ir::Program) -> std::collections::BTreeMap<usize, SinCos> {
    use std::collections::BTreeMap;
    let mut sines: BTreeMap<Slot, usize> = BTreeMap::new();
    let mut cosines: BTreeMap<Slot, usize> = BTreeMap::new();
    for (i, instr) in program.instrs.iter().enumerate() {
        match *instr {
            Instr::Sin(a) => {
                sines.entry(a).or_insert(i);
            }
            Instr::Cos(a) => {
                cosines.entry(a).or_insert(i);
            }
            _ => {}
        }
    }
    let mut roles = BTreeMap::new();
    for (arg, &sin) in &sines {
        if let Some(&cos) = cosines.get(arg) {
            let (first, second) = (sin.min(cos), sin.max(cos));
            roles.insert(
                first,
                SinCos::First {
                    sin,
                    cos,
                    arg: *arg,
                },
            );
            roles.insert(second, SinCos::Second);
        }
    }
    roles
}

/// `f`'s operation count as in its doc comment: `150 ops (add 25, …)`, or `0 ops`.
pub fn ops(f: &Function) -> String {
    let count = f.program.op_count();
    if count.total() == 0 {
        "0 ops".into()
    } else {
        count.to_string()
    }
}

/// Checks that `f`'s signature and program agree and that its names are usable.
fn check_function(f: &Function) -> Result<(), EmitError> {
    let item = f.name.as_str();
    if !is_plain_identifier(item) || RESERVED.contains(&item) {
        return Err(error(item, "is not a usable function name"));
    }
    for p in f.args.iter().chain(&f.results) {
        if !is_plain_identifier(&p.name) {
            return Err(error(item, format!("`{}` is not a usable name", p.name)));
        }
    }
    let mut names: Vec<&str> = f.args.iter().map(|p| p.name.as_str()).collect();
    if f.results.len() > 1 {
        names.extend(f.results.iter().map(|p| p.name.as_str()));
    }
    let mut sorted = names.clone();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(error(item, format!("the name `{}` is used twice", w[0])));
    }
    if f.results.is_empty() {
        return Err(error(item, "has no result"));
    }
    let inputs: Vec<String> = f.args.iter().flat_map(Param::element_names).collect();
    if inputs != f.program.inputs {
        return Err(error(
            item,
            "the program's inputs are not the arguments' elements in order",
        ));
    }
    let outputs: Vec<String> = f.results.iter().flat_map(Param::element_names).collect();
    let program_outputs: Vec<&str> = f.program.outputs.iter().map(|(n, _)| n.as_str()).collect();
    if outputs != program_outputs {
        return Err(error(
            item,
            "the program's outputs are not the results' elements in order",
        ));
    }
    f.program
        .validate()
        .map_err(|e| error(item, format!("invalid program: {e}")))
}

/// One printed function: its lines (doc comment through closing brace).
struct Printed {
    lines: Vec<String>,
}

/// Prints `f` as a `pub fn` of a module whose robot has `n` coordinates and `m` cables.
fn print_function(f: &Function, n: usize, m: usize) -> Result<Printed, EmitError> {
    check_function(f)?;
    let mut lines = doc_lines("", "///", f.doc.iter().map(String::as_str));
    let list = |params: &[Param]| -> Vec<String> {
        params
            .iter()
            .map(|p| format!("- `{}`: {}", p.name, p.doc))
            .collect()
    };
    if !f.args.is_empty() {
        lines.extend(doc_lines("", "///", ["", "# Arguments", ""]));
        lines.extend(doc_lines(
            "",
            "///",
            list(&f.args).iter().map(String::as_str),
        ));
    }
    lines.extend(doc_lines("", "///", ["", "# Returns", ""]));
    lines.extend(doc_lines(
        "",
        "///",
        list(&f.results).iter().map(String::as_str),
    ));
    lines.extend(doc_lines(
        "",
        "///",
        ["", &format!("Operations: {}.", ops(f))],
    ));

    let params: Vec<String> = f
        .args
        .iter()
        .map(|p| format!("{}: {}", p.name, arg_type(p.shape, n, m)))
        .collect();
    let ret = if let [one] = f.results.as_slice() {
        value_type(one.shape, n, m)
    } else {
        let types: Vec<String> = f
            .results
            .iter()
            .map(|p| value_type(p.shape, n, m))
            .collect();
        format!("({})", types.join(", "))
    };
    let header = signature(0, &format!("pub fn {}", f.name), &params, &ret);

    let mut body = Vec::new();
    // Arguments that no output depends on (a constant G, say) are still part of the
    // signature; mark them used.
    let mut first_input = 0;
    for p in &f.args {
        let range = first_input..first_input + p.shape.len();
        first_input = range.end;
        let used = f
            .program
            .instrs
            .iter()
            .any(|i| matches!(i, Instr::Input(k) if range.contains(k)));
        if !used {
            body.push(format!("    let _ = {};", p.name));
        }
    }
    let ops = Operands {
        program: &f.program,
    };
    // Sine and cosine of one argument: one `sin_cos` call where the first of the two is
    // defined (bit-identical to separate calls, cheaper).
    let pairs = sin_cos_pairs(&f.program);
    for (i, instr) in f.program.instrs.iter().enumerate() {
        match pairs.get(&i) {
            Some(&SinCos::First { sin, cos, arg }) => body.push(format!(
                "    let (t{sin}, t{cos}) = taut_core::math::sin_cos({});",
                ops.arg(arg)
            )),
            Some(SinCos::Second) => {}
            None => {
                if let Some(rhs) = ops.expression(instr) {
                    body.push(format!("    let t{i} = {rhs};"));
                }
            }
        }
    }

    let mut verified = true;
    let mut outputs = f.program.outputs.iter().map(|&(_, s)| ops.arg(s));
    let mut values: Vec<(&Param, Item)> = Vec::new();
    for p in &f.results {
        let mut next = || Item::Leaf(outputs.next().unwrap_or_default());
        let item = match p.shape {
            Shape::Scalar => next(),
            Shape::Vector(k) => Item::Array((0..k).map(|_| next()).collect()),
            Shape::Matrix(r, c) => Item::Array(
                (0..r)
                    .map(|_| Item::Array((0..c).map(|_| next()).collect()))
                    .collect(),
            ),
        };
        values.push((p, item));
    }
    let mut emit_value =
        |prefix: &str, item: &Item, suffix: &str, body: &mut Vec<String>| match item {
            Item::Leaf(s) => body.push(format!("    {prefix}{s}{suffix}")),
            Item::Array(items) => {
                let (lines, ok) = array_statement(4, prefix, items, suffix);
                verified &= ok;
                body.extend(lines);
            }
        };
    let last_let = format!("    let t{} = ", f.program.instrs.len().saturating_sub(1));
    if let [(_, Item::Leaf(s))] = values.as_slice()
        && body.last().is_some_and(|l| l.starts_with(&last_let))
        && *s == format!("t{}", f.program.instrs.len() - 1)
    {
        // A scalar result computed last: return the expression itself, not
        // `let t = …; t` (clippy's `let_and_return`).
        if let Some(last) = body.pop() {
            let rhs = last[last_let.len()..].trim_end_matches(';');
            body.push(format!("    {rhs}"));
        }
    } else if let [(_, item)] = values.as_slice() {
        emit_value("", item, "", &mut body);
    } else {
        for (p, item) in &values {
            emit_value(&format!("let {} = ", p.name), item, ";", &mut body);
        }
        let names: Vec<&str> = values.iter().map(|(p, _)| p.name.as_str()).collect();
        let one = names.join(", ");
        if one.len() > ARRAY_WIDTH {
            // rustfmt's width heuristic for a tuple: one element per line.
            body.push("    (".into());
            body.extend(names.iter().map(|n| format!("        {n},")));
            body.push("    )".into());
        } else {
            body.push(format!("    ({one})"));
        }
    }

    if !verified {
        lines.push("#[rustfmt::skip]".into());
    }
    lines.push("#[inline]".into());
    lines.extend(header);
    lines.extend(body);
    lines.push("}".into());
    Ok(Printed { lines })
}

/// One trait method the emitter maps onto a generated function.
struct Adapter {
    /// The `RobotModel` method.
    method: &'static str,
    /// The generated function it calls.
    function: &'static str,
    /// The method's slice arguments, one per argument of the function.
    args: &'static [&'static str],
    /// Which of the function's results it writes to `out`.
    result: usize,
}

/// `RobotModel` methods that are plain adapters of one generated function.
const ADAPTERS: &[Adapter] = &[
    Adapter {
        method: "cable_lengths",
        function: "cable_lengths",
        args: &["q"],
        result: 0,
    },
    Adapter {
        method: "jacobian",
        function: "jacobian",
        args: &["q"],
        result: 0,
    },
    Adapter {
        method: "jacobian_rate",
        function: "kinematics",
        args: &["q", "qd"],
        result: 2,
    },
    Adapter {
        method: "mass_matrix",
        function: "mass_matrix",
        args: &["q"],
        result: 0,
    },
    Adapter {
        method: "coriolis",
        function: "coriolis",
        args: &["q", "qd"],
        result: 0,
    },
    Adapter {
        method: "gravity",
        function: "gravity",
        args: &["q"],
        result: 0,
    },
    Adapter {
        method: "velocity",
        function: "velocity",
        args: &["q", "ld"],
        result: 0,
    },
];

/// The lines of one trait method: signature, slice checks, the call, the write.
fn adapter_method(method: &str, args: &[&str], ok: &str, body: &[String]) -> Vec<String> {
    let mut params = vec!["&self".to_string()];
    params.extend(args.iter().map(|a| format!("{a}: &[f64]")));
    params.push("out: &mut [f64]".into());
    let ret = format!("Result<{ok}, model::DimensionError>");
    let mut lines = signature(4, &format!("fn {method}"), &params, &ret);
    lines.extend(body.iter().map(|l| format!("        {l}")));
    lines.push("    }".into());
    lines
}

fn slice_checks(args: &[&str]) -> Vec<String> {
    args.iter()
        .map(|a| format!("let {a} = model::vector({a}, {a:?})?;"))
        .collect()
}

fn writer(shape: Shape) -> Option<&'static str> {
    match shape {
        Shape::Scalar => None,
        Shape::Vector(_) => Some("model::write_vector"),
        Shape::Matrix(..) => Some("model::write_matrix"),
    }
}

/// The `impl RobotModel for Model` methods after `name`, `n` and `m`, in trait order.
fn adapters(code: &RobotCode) -> Result<Vec<Vec<String>>, EmitError> {
    let find = |name: &str| code.functions.iter().find(|f| f.name == name);
    let missing = |name: &str| {
        error(
            name,
            "is required by `RobotModel` but is not among the functions",
        )
    };
    let vector_args = |f: &Function, k: usize| {
        f.args.len() == k && f.args.iter().all(|p| matches!(p.shape, Shape::Vector(_)))
    };
    let mut methods = Vec::new();
    let standard = |a: &Adapter| -> Result<Vec<String>, EmitError> {
        let f = find(a.function).ok_or_else(|| missing(a.function))?;
        if !vector_args(f, a.args.len()) {
            return Err(error(
                &f.name,
                format!("`{}` needs {} vector arguments", a.method, a.args.len()),
            ));
        }
        let result = f
            .results
            .get(a.result)
            .ok_or_else(|| error(&f.name, format!("`{}` needs result {}", a.method, a.result)))?;
        let write = writer(result.shape)
            .ok_or_else(|| error(&f.name, format!("`{}` needs an array result", a.method)))?;
        let mut body = slice_checks(a.args);
        let call = format!("{}({})", f.name, a.args.join(", "));
        if f.results.len() == 1 {
            body.push(format!("{write}(out, &{call})"));
        } else {
            let pattern: Vec<&str> = (0..f.results.len())
                .map(|k| {
                    if k == a.result {
                        result.name.as_str()
                    } else {
                        "_"
                    }
                })
                .collect();
            body.push(format!("let ({}) = {call};", pattern.join(", ")));
            body.push(format!("{write}(out, &{})", result.name));
        }
        Ok(adapter_method(a.method, a.args, "()", &body))
    };
    let by_method = |m: &str| ADAPTERS.iter().find(|a| a.method == m);
    for method in [
        "cable_lengths",
        "jacobian",
        "jacobian_rate",
        "mass_matrix",
        "coriolis",
        "gravity",
    ] {
        if let Some(a) = by_method(method) {
            methods.push(standard(a)?);
        }
    }

    let null_space = match find("null_space") {
        Some(f) => {
            let ok = vector_args(f, 1)
                && matches!(f.results.as_slice(), [r] if matches!(r.shape, Shape::Vector(_)));
            if !ok {
                return Err(error(&f.name, "must map one vector to one vector"));
            }
            let mut body = slice_checks(&["q"]);
            body.push("model::write_vector(out, &null_space(q))?;".into());
            body.push("Ok(true)".into());
            body
        }
        None => vec![
            "model::check(q, \"q\", N)?;".into(),
            "model::check(out, \"out\", M)?;".into(),
            "Ok(false)".into(),
        ],
    };
    methods.push(adapter_method("null_space", &["q"], "bool", &null_space));

    let mut fk = slice_checks(&["lengths", "initial"]);
    fk.push("model::write_vector(out, &forward_kinematics(lengths, initial))".into());
    methods.push(adapter_method(
        "forward_kinematics",
        &["lengths", "initial"],
        "()",
        &fk,
    ));

    if let Some(a) = by_method("velocity") {
        methods.push(standard(a)?);
    }
    Ok(methods)
}

/// Checks that `fk_step` has the shape `forward_kinematics` iterates.
fn check_fk_step(code: &RobotCode) -> Result<(), EmitError> {
    let f = code
        .functions
        .iter()
        .find(|f| f.name == "fk_step")
        .ok_or_else(|| {
            error(
                "fk_step",
                "is required for `forward_kinematics` but missing",
            )
        })?;
    let shapes: Vec<Shape> = f.args.iter().map(|p| p.shape).collect();
    let results: Vec<Shape> = f.results.iter().map(|p| p.shape).collect();
    if shapes != [Shape::Vector(code.n), Shape::Vector(code.m)]
        || results != [Shape::Vector(code.n)]
    {
        return Err(error(
            "fk_step",
            "must map (q: [n], lengths: [m]) to q_next: [n]",
        ));
    }
    Ok(())
}

/// A named constant of the module.
struct Constant {
    doc: Vec<String>,
    name: String,
    value: String,
    ty: &'static str,
}

impl Constant {
    fn lines(&self) -> String {
        let mut lines = self.doc.clone();
        let line = format!("pub const {}: {} = {};", self.name, self.ty, self.value);
        // rustfmt's layout of an array that does not fit on one line: one item per line.
        match self
            .value
            .strip_prefix('[')
            .and_then(|v| v.strip_suffix(']'))
        {
            Some(items) if line.chars().count() > 100 => {
                lines.push(format!("pub const {}: {} = [", self.name, self.ty));
                lines.extend(items.split(", ").map(|item| format!("    {item},")));
                lines.push("];".into());
            }
            _ => lines.push(line),
        }
        lines.join("\n")
    }
}

#[derive(Template)]
#[template(path = "rust/robot.rs.txt", escape = "none")]
struct RobotTemplate<'a> {
    header: Vec<String>,
    allows: &'a [&'a str],
    robot: String,
    source_hash: String,
    coordinates: String,
    n: usize,
    m: usize,
    constants: Vec<String>,
    functions: Vec<String>,
    fk_iterations: usize,
    methods: Vec<String>,
}

/// The header of a robot module: what it is, where it came from, the op counts.
fn header(code: &RobotCode, version: &str) -> Vec<String> {
    let mut text = vec![
        format!(
            "Generated code for the robot `{}`: {} coordinate{} ({}), {} cable{}.",
            code.robot,
            code.n,
            if code.n == 1 { "" } else { "s" },
            code.coordinates.join(", "),
            code.m,
            if code.m == 1 { "" } else { "s" },
        ),
        String::new(),
        format!(
            "Generated by taut-gen {version} from `{}` (fnv1a64 {:016x}).",
            code.source, code.source_hash
        ),
        "Do not edit: regenerate with `taut-gen --all`.".into(),
        String::new(),
        "Operation counts:".into(),
        String::new(),
    ];
    text.extend(
        code.functions
            .iter()
            .map(|f| format!("- `{}`: {}", f.name, ops(f))),
    );
    doc_lines("", "//!", text.iter().map(String::as_str))
}

/// The Rust source of one robot's crate (`generated/robots/<module>/src/lib.rs`), by
/// generator `version`.
pub fn robot_module(code: &RobotCode, version: &str) -> Result<String, EmitError> {
    if !is_plain_identifier(&code.module) {
        return Err(error(&code.module, "is not a usable module name"));
    }
    check_fk_step(code)?;
    let mut names: Vec<&str> = code.functions.iter().map(|f| f.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(error(w[0], "is defined twice"));
    }
    let mut constants = Vec::new();
    for (name, value, doc) in &code.constants {
        let upper = name.to_ascii_uppercase();
        let lower_ok = is_plain_identifier(name);
        if !lower_ok
            || RESERVED.contains(&upper.as_str())
            || constants.iter().any(|c: &Constant| c.name == upper)
        {
            return Err(error(name, "is not a usable constant name"));
        }
        constants.push(Constant {
            doc: doc_lines("", "///", [doc.as_str()]),
            name: upper,
            value: literal(*value),
            ty: "f64",
        });
    }
    for (name, values, doc) in &code.vector_constants {
        let upper = name.to_ascii_uppercase();
        if !is_plain_identifier(name)
            || RESERVED.contains(&upper.as_str())
            || constants.iter().any(|c: &Constant| c.name == upper)
            || values.len() != code.n
        {
            return Err(error(
                name,
                "is not a usable constant name or has not n values",
            ));
        }
        let items: Vec<String> = values.iter().map(|&v| literal(v)).collect();
        constants.push(Constant {
            doc: doc_lines("", "///", [doc.as_str()]),
            name: upper,
            value: format!("[{}]", items.join(", ")),
            ty: "[f64; N]",
        });
    }
    let functions = code
        .functions
        .iter()
        .map(|f| print_function(f, code.n, code.m).map(|p| p.lines))
        .collect::<Result<Vec<_>, _>>()?;
    let template = RobotTemplate {
        header: header(code, version),
        allows: ALLOWED_LINTS,
        robot: format!("{:?}", code.robot),
        source_hash: format!("0x{:016x}", code.source_hash),
        coordinates: code.coordinates.join(", "),
        n: code.n,
        m: code.m,
        constants: constants.iter().map(Constant::lines).collect(),
        functions: functions.iter().map(|f| f.join("\n")).collect(),
        fk_iterations: FK_ITERATIONS,
        methods: adapters(code)?.iter().map(|m| m.join("\n")).collect(),
    };
    // askama drops the template's final newline; files end with exactly one.
    let mut text = template
        .render()
        .map_err(|e| error(&code.robot, format!("template: {e}")))?;
    if let Some(defaults) = &code.controller {
        text.push('\n');
        text.push_str(&controller(code, defaults)?);
    }
    Ok(text + "\n")
}

#[derive(Template)]
#[template(path = "rust/controller.rs.txt", escape = "none")]
struct ControllerTemplate {
    defaults: Vec<String>,
    redundancy_one: bool,
}

/// The `Controller` chaining the law, redistribution and drive functions.
fn controller(
    code: &RobotCode,
    d: &crate::codegen::ControllerDefaults,
) -> Result<String, EmitError> {
    for needed in [
        "law_integral",
        "law_terminal",
        "law_compliant",
        "drive",
        "cable_rates",
        "velocity",
        "jacobian",
        "gravity",
    ] {
        if !code.functions.iter().any(|f| f.name == needed) {
            return Err(error(
                needed,
                "is needed by the controller but not generated",
            ));
        }
    }
    let redundancy_one = code.m == code.n + 1;
    if redundancy_one && !code.functions.iter().any(|f| f.name == "redistribute") {
        return Err(error(
            "redistribute",
            "is needed for redundancy 1 but not generated",
        ));
    }
    let mut lines = Vec::new();
    let law = if d.integral_law {
        "Integral"
    } else {
        "Terminal"
    };
    lines.push(
        "    /// The paper mode's tracking law (the description's `control.law`).".to_string(),
    );
    lines.push(format!(
        "    pub const LAW: taut_core::control::Law = taut_core::control::Law::{law};"
    ));
    let mode = if d.robust { "Robust" } else { "Paper" };
    lines.push(String::new());
    lines.push("    /// The description's default mode (`control.mode`).".to_string());
    lines.push(format!(
        "    pub const MODE: taut_core::control::Mode = taut_core::control::Mode::{mode};"
    ));
    let observer = if d.robust_observer_measured {
        "Measured"
    } else {
        "Commanded"
    };
    lines.push(String::new());
    lines.push("    /// The robust mode's observer input (`compliance.observer`).".to_string());
    lines.push("    pub const ROBUST_OBSERVER: taut_core::control::ObserverInput =".to_string());
    lines.push(format!(
        "        taut_core::control::ObserverInput::{observer};"
    ));
    lines.push(String::new());
    lines.push("    /// The robust mode's slack floor (N, `compliance.slack_floor`).".to_string());
    lines.push(format!(
        "    pub const ROBUST_SLACK_FLOOR: f64 = {};",
        literal(d.robust_slack_floor)
    ));
    let vector = |name: &str, values: &[f64], doc: &str, lines: &mut Vec<String>| {
        lines.push(String::new());
        lines.extend(doc_lines("    ", "///", [doc]));
        let items: Vec<Item> = values.iter().map(|&v| Item::Leaf(literal(v))).collect();
        let (statement, _) = array_statement(
            4,
            &format!(
                "pub const {}: [f64; super::N] = ",
                name.to_ascii_uppercase()
            ),
            &items,
            ";",
        );
        lines.extend(statement);
    };
    vector(
        "home",
        &d.home,
        "Home pose (m, rad): where `Controller::new` starts.",
        &mut lines,
    );
    for (name, values, doc) in &d.vectors {
        vector(name, values, doc, &mut lines);
    }
    for (name, value, doc) in &d.scalars {
        lines.push(String::new());
        lines.extend(doc_lines("    ", "///", [doc.as_str()]));
        lines.push(format!(
            "    pub const {}: f64 = {};",
            name.to_ascii_uppercase(),
            literal(*value)
        ));
    }
    ControllerTemplate {
        defaults: lines,
        redundancy_one,
    }
    .render()
    .map_err(|e| error(&code.robot, format!("controller template: {e}")))
}

/// The package name of a robot's generated crate: `taut-robot-` and the module name with
/// `-` for `_` (`paper_config1` → `taut-robot-paper-config1`).
pub fn robot_crate_name(module: &str) -> String {
    format!("taut-robot-{}", module.replace('_', "-"))
}

/// `(module, package name, crate identifier)` of each module, sorted and deduplicated.
fn crates(modules: &[String]) -> Vec<(String, String, String)> {
    let mut modules = modules.to_vec();
    modules.sort();
    modules.dedup();
    modules
        .into_iter()
        .map(|m| {
            let name = robot_crate_name(&m);
            let ident = name.replace('-', "_");
            (m, name, ident)
        })
        .collect()
}

#[derive(Template)]
#[template(path = "rust/robot-Cargo.toml.txt", escape = "none")]
struct RobotManifestTemplate<'a> {
    version: &'a str,
    robot: &'a str,
    source: &'a str,
    name: String,
}

/// The `Cargo.toml` of one robot's crate (`generated/robots/<module>/Cargo.toml`): a
/// workspace member that depends on `taut-core` alone.
pub fn robot_manifest(code: &RobotCode, version: &str) -> String {
    RobotManifestTemplate {
        version,
        robot: &code.robot,
        source: &code.source,
        name: robot_crate_name(&code.module),
    }
    .render()
    .map(|text| text + "\n")
    .unwrap_or_else(|e| format!("# template error: {e}\n"))
}

#[derive(Template)]
#[template(path = "rust/registry-Cargo.toml.txt", escape = "none")]
struct RegistryManifestTemplate<'a> {
    version: &'a str,
    crates: &'a [(String, String, String)],
}

/// The registry's `Cargo.toml` (`generated/Cargo.toml`): a path dependency on every
/// robot's crate.
pub fn registry_manifest(modules: &[String], version: &str) -> String {
    RegistryManifestTemplate {
        version,
        crates: &crates(modules),
    }
    .render()
    .map(|text| text + "\n")
    .unwrap_or_else(|e| format!("# template error: {e}\n"))
}

/// `s` cut into runs of digits (compared as numbers) and of other characters: the "version
/// sort" rustfmt orders `use` items by (`spatial_7` before `spatial_12`).
fn version_key(s: &str) -> Vec<(String, u128)> {
    let mut key = Vec::new();
    let mut rest = s;
    while !rest.is_empty() {
        let digits = rest.len() - rest.trim_start_matches(|c: char| c.is_ascii_digit()).len();
        if digits > 0 {
            key.push((String::new(), rest[..digits].parse().unwrap_or(u128::MAX)));
            rest = &rest[digits..];
        } else {
            let text = rest.len() - rest.trim_start_matches(|c: char| !c.is_ascii_digit()).len();
            key.push((rest[..text].to_string(), 0));
            rest = &rest[text..];
        }
    }
    key
}

#[derive(Template)]
#[template(path = "rust/registry.rs.txt", escape = "none")]
struct RegistryTemplate<'a> {
    version: &'a str,
    crates: &'a [(String, String, String)],
    /// `crates` in rustfmt's order of `use` items, for the re-exports.
    uses: &'a [(String, String, String)],
    robots: String,
    models: String,
}

/// The registry's `lib.rs` (`generated/src/lib.rs`): each robot's crate re-exported
/// under its module name (sorted), the robot names, their models, `by_name`,
/// `source_hash`, `controller` and `visit_controller`.
pub fn registry(modules: &[String], version: &str) -> String {
    let crates = crates(modules);
    let leaves = |f: &dyn Fn(&String) -> String| -> Vec<Item> {
        crates.iter().map(|(m, _, _)| Item::Leaf(f(m))).collect()
    };
    let (robots, _) = array_statement(
        0,
        "pub const ROBOTS: &[&str] = &",
        &leaves(&|m| format!("{m}::NAME")),
        ";",
    );
    let (models, _) = array_statement(
        0,
        "pub static MODELS: &[&dyn RobotModel] = &",
        &leaves(&|m| format!("&{m}::Model")),
        ";",
    );
    let mut uses = crates.clone();
    uses.sort_by_key(|(_, _, ident)| version_key(ident));
    RegistryTemplate {
        version,
        crates: &crates,
        uses: &uses,
        robots: robots.join("\n"),
        models: models.join("\n"),
    }
    .render()
    .map(|text| text + "\n")
    .unwrap_or_else(|e| format!("// template error: {e}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_read_back_exactly_and_always_type_as_f64() {
        for x in [
            0.1,
            1.0,
            -2.5,
            1e-7,
            1e16,
            0.09550390000000001,
            7.8,
            f64::MIN_POSITIVE,
        ] {
            let s = literal(x);
            assert!(s.contains('.') || s.contains('e'), "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(literal(f64::NAN), "f64::NAN");
        assert_eq!(literal(f64::NEG_INFINITY), "f64::NEG_INFINITY");
    }

    #[test]
    fn slot_names_and_keywords_are_not_plain_identifiers() {
        assert!(is_plain_identifier("q_next"));
        assert!(is_plain_identifier("t"));
        assert!(is_plain_identifier("tx1"));
        assert!(!is_plain_identifier("t12"));
        assert!(!is_plain_identifier("fn"));
        assert!(!is_plain_identifier("Q"));
        assert!(!is_plain_identifier("_"));
        assert!(!is_plain_identifier(""));
    }

    #[test]
    fn long_signatures_put_one_parameter_per_line() {
        let p = vec!["q: &[f64; N]".to_string(), "qd: &[f64; N]".to_string()];
        assert_eq!(
            signature(0, "pub fn f", &p, "f64"),
            vec!["pub fn f(q: &[f64; N], qd: &[f64; N]) -> f64 {"]
        );
        let long = signature(0, &format!("pub fn {}", "x".repeat(60)), &p, "[f64; M]");
        assert_eq!(long.len(), 4);
        assert_eq!(long[3], ") -> [f64; M] {");
    }

    #[test]
    fn short_items_are_packed_and_long_ones_stacked() {
        let leaves = |n: usize, w: &str| {
            (0..n)
                .map(|k| Item::Leaf(format!("{w}{k}")))
                .collect::<Vec<_>>()
        };
        let (one, ok) = array_lines(&leaves(3, "t"), 4, 12, 1);
        assert_eq!((one, ok), (vec!["[t0, t1, t2]".to_string()], true));
        let (mixed, _) = array_lines(&leaves(30, "t1234"), 4, 12, 1);
        assert!(mixed[1].starts_with("        t12340, t12341,"), "{mixed:?}");
        let (vertical, _) = array_lines(&leaves(5, "paper_config_long::NAME"), 0, 10, 1);
        assert_eq!(vertical.len(), 7);
        let (_, ok) = array_lines(&[Item::Array(leaves(20, "t1234"))], 4, 12, 1);
        assert!(!ok, "a single nested array is rustfmt's special case");
    }
}
