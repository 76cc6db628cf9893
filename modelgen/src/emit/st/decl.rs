//! Types and declarations: variables, POUs and METHODs, their `VAR` sections, comments
//! and headers.

use super::*;

/// The type of a declared variable.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Ty {
    LReal,
    Bool,
    Int,
    /// `LWORD` (the bit view of [`BITS_UNION`]).
    Word,
    /// A named array type of LREAL ([`array_type`]): the dimensions and the robot's
    /// (coordinates, cables), which name it.
    Array(Vec<usize>, (usize, usize)),
    /// An anonymous `ARRAY[1..d1, …] OF` LREAL, INT or BOOL: a block's working storage
    /// (`VAR`/`VAR_TEMP` only, never in an interface, never assigned whole).
    Work(Vec<usize>, Box<Ty>),
    /// The status ENUM [`STATUS_ENUM`].
    Status,
    /// A function block, struct or union type.
    Derived(String),
}

/// The status ENUM of every block that reports one.
pub(super) const STATUS_ENUM: &str = "E_TautStatus";

/// The members of [`STATUS_ENUM`] with their values, as `taut_core::control::Status`
/// (and the redistribution's 0 solved, 1 infeasible, 2 degenerate).
pub(super) const STATUS_VALUES: [(&str, i32); 10] = [
    ("Ok", 0),
    ("Infeasible", 1),
    ("Degenerate", 2),
    ("InputFault", 3),
    ("OutputFault", 4),
    ("ParamsFault", 5),
    ("LengthSpike", 6),
    ("ForceSpike", 7),
    ("LengthResidual", 8),
    ("PoseJump", 9),
];

/// `E_TautStatus.<member>` of status code `code` (`Degenerate` for anything unknown).
pub(super) fn status_member(code: i32) -> String {
    let name = STATUS_VALUES
        .iter()
        .find(|(_, v)| *v == code)
        .map_or("Degenerate", |(n, _)| n);
    format!("{STATUS_ENUM}.{name}")
}

/// The UNION of an LREAL and its bits, for trap-free finiteness tests.
pub(super) const BITS_UNION: &str = "U_LrealBits";

/// The named array type of `dims` for a robot of `n` coordinates and `m` cables: its name
/// and the upper bound of each dimension as written in the DUT (a `GVL_Robot` size
/// constant where one names it, else the literal).
pub(super) fn array_type(dims: &[usize], (n, m): (usize, usize)) -> (String, Vec<String>) {
    let bound = |d: usize| {
        if d == n {
            format!("{GVL}.nCoordinates")
        } else if d == m {
            format!("{GVL}.nCables")
        } else {
            d.to_string()
        }
    };
    let name = match dims {
        [d] if *d == n => "T_CoordVector".to_string(),
        [d] if *d == m => "T_CableVector".to_string(),
        [r, c] if *r == m && *c == n => "T_CableCoordMatrix".to_string(),
        [r, c] if *r == n && *c == n => "T_CoordMatrix".to_string(),
        _ => format!(
            "T_Array{}",
            dims.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("x")
        ),
    };
    (name, dims.iter().map(|&d| bound(d)).collect())
}

impl Ty {
    /// The type of a parameter of `shape` of `code`'s robot.
    pub(super) fn of(code: &RobotCode, shape: Shape) -> Ty {
        match shape {
            Shape::Scalar => Ty::LReal,
            Shape::Vector(k) => Ty::array(code, &[k]),
            Shape::Matrix(r, c) => Ty::array(code, &[r, c]),
        }
    }

    /// The named array type of `dims` of `code`'s robot.
    pub(super) fn array(code: &RobotCode, dims: &[usize]) -> Ty {
        Ty::Array(dims.to_vec(), (code.n, code.m))
    }

    pub(super) fn text(&self) -> String {
        match self {
            Ty::LReal => "LREAL".into(),
            Ty::Bool => "BOOL".into(),
            Ty::Int => "INT".into(),
            Ty::Word => "LWORD".into(),
            Ty::Array(dims, sizes) => array_type(dims, *sizes).0,
            Ty::Work(dims, elem) => format!(
                "ARRAY[{}] OF {}",
                dims.iter()
                    .map(|d| format!("1..{d}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                elem.text()
            ),
            Ty::Status => STATUS_ENUM.into(),
            Ty::Derived(name) => name.clone(),
        }
    }
}

/// A declared variable.
#[derive(Clone, Debug)]
pub(super) struct Var {
    pub(super) name: String,
    pub(super) ty: Ty,
    /// Initial value: one literal, or the elements of an array.
    pub(super) init: Option<Vec<String>>,
    pub(super) doc: String,
}

impl Var {
    pub(super) fn new(name: impl Into<String>, ty: Ty, doc: impl Into<String>) -> Var {
        Var {
            name: name.into(),
            ty,
            init: None,
            doc: doc.into(),
        }
    }

    pub(super) fn line(&self) -> String {
        let init = match &self.init {
            None => String::new(),
            Some(values) if matches!(self.ty, Ty::Array(..)) && !is_reference(values) => {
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
pub(super) fn is_reference(values: &[String]) -> bool {
    matches!(values, [one] if one.starts_with("GVL_"))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    /// `FUNCTION <name> : LREAL`.
    Function,
    /// `FUNCTION <name> : BOOL`.
    Predicate,
    FunctionBlock,
}

/// A method of a function block.
#[derive(Clone, Debug)]
pub(super) struct Method {
    pub(super) name: String,
    /// `METHOD PRIVATE`: callable from the block's own code only.
    pub(super) private: bool,
    pub(super) comment: Vec<String>,
    pub(super) inputs: Vec<Var>,
    pub(super) locals: Vec<Var>,
    pub(super) temps: Vec<Var>,
    pub(super) body: Vec<String>,
}

/// One program organisation unit, printed twice (TcPOU and PLCopen) from this.
#[derive(Clone, Debug)]
pub(super) struct Pou {
    pub(super) name: String,
    pub(super) kind: Kind,
    /// `EXTENDS` base of a function block (the TcUnit suite's `TcUnit.FB_TestSuite`).
    pub(super) extends: Option<String>,
    pub(super) comment: Vec<String>,
    pub(super) inputs: Vec<Var>,
    pub(super) outputs: Vec<Var>,
    pub(super) locals: Vec<Var>,
    pub(super) temps: Vec<Var>,
    pub(super) body: Vec<String>,
    pub(super) methods: Vec<Method>,
}

/// Comment text that cannot end or nest a comment or end a CDATA section.
pub(super) fn comment_text(text: &str) -> String {
    text.replace("(*", "( *")
        .replace("*)", "* )")
        .replace("]]>", "]] >")
}

/// The widest comment line (text after the indentation), where words allow.
pub(super) const COMMENT_WIDTH: usize = 92;

/// `text` broken at spaces into lines of at most [`COMMENT_WIDTH`] characters (a longer
/// word stays whole); list items (`- `) continue indented by two.
pub(super) fn wrap(text: &str) -> Vec<String> {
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
pub(super) fn comment_block(lines: &[String]) -> Vec<String> {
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
pub(super) fn section(keyword: &str, vars: &[Var], out: &mut Vec<String>) {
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

pub(super) fn joined(lines: &[String]) -> String {
    let mut text = lines.join("\n");
    text.push('\n');
    text
}

impl Pou {
    pub(super) fn declaration(&self) -> String {
        let mut out = comment_block(&self.comment);
        out.push(match self.kind {
            Kind::Function => format!("FUNCTION {} : LREAL", self.name),
            Kind::Predicate => format!("FUNCTION {} : BOOL", self.name),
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

    pub(super) fn body_text(&self) -> String {
        joined(&self.body)
    }

    /// Every name this POU declares, for the identifier and clash checks.
    pub(super) fn check(&self) -> Result<(), StError> {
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
    pub(super) fn declaration(&self) -> String {
        let mut out = comment_block(&self.comment);
        out.push(if self.private {
            format!("METHOD PRIVATE {}", self.name)
        } else {
            format!("METHOD {}", self.name)
        });
        section("VAR_INPUT", &self.inputs, &mut out);
        section("VAR", &self.locals, &mut out);
        section("VAR_TEMP", &self.temps, &mut out);
        joined(&out)
    }
}

/// The lines that open every file's header: what it is and where it came from.
pub(super) fn provenance(code: &RobotCode, version: &str) -> Vec<String> {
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
