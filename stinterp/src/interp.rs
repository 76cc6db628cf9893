//! Checking and running parsed ST: names resolved to slots, types checked, the gate's
//! static rules enforced, then a tree-walking executor with TwinCAT's run-time rules.

use std::collections::HashMap;

use crate::ast::{self, BinOp, Expr, Init, PouKind, Section, Stmt, TypeName};
use crate::error::{Error, Rule};
use crate::keywords;

/// A static type.
#[derive(Clone, Debug, PartialEq)]
pub enum Ty {
    /// LREAL.
    Real,
    /// BOOL.
    Bool,
    /// INT (loop counters, sizes).
    Int,
    /// ARRAY[lo..hi, …] OF LREAL, INT or BOOL (the element type).
    Array(Vec<(i64, i64)>, Box<Ty>),
    /// An instance of the function block with this index.
    Fb(usize),
    /// LWORD (64 bits).
    Word,
    /// The ENUM with this index (values are INT, but an INT is not an ENUM).
    Enum(usize),
    /// The UNION with this index (64-bit members sharing one storage).
    Union(usize),
}

impl Ty {
    fn len(&self) -> usize {
        match self {
            Ty::Array(dims, _) => dims.iter().map(|(lo, hi)| (hi - lo + 1) as usize).product(),
            Ty::Fb(_) => 0,
            _ => 1,
        }
    }
}

/// A run-time value.
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    /// LREAL.
    Real(f64),
    /// BOOL.
    Bool(bool),
    /// INT.
    Int(i64),
    /// Array elements, row-major (INT and BOOL elements stored as exact `f64`, 0/1).
    Array(Vec<f64>),
    /// A function-block instance.
    Fb(Box<Instance>),
    /// LWORD, or the storage of a UNION.
    Word(u64),
}

/// Where a variable lives: the instance of the running FB (or method's FB), or the frame
/// of the running function or method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scope {
    Inst,
    Local,
}

#[derive(Clone, Debug)]
struct Index {
    expr: Cx,
    lo: i64,
    hi: i64,
    stride: usize,
}

#[derive(Clone, Debug)]
struct Place {
    scope: Scope,
    var: usize,
    /// A member of the FB instance in `var`.
    member: Option<usize>,
    /// A member of the UNION in `var`, of this type: the storage's bits viewed as it.
    view: Option<Ty>,
    index: Vec<Index>,
    ty: Ty,
    text: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Builtin {
    Sqrt,
    Sin,
    Cos,
    Exp,
    Ln,
    Abs,
}

#[derive(Clone, Debug)]
enum Cx {
    Const(Val),
    /// An element of a constant array (a GVL constant) at run-time indices.
    ConstIndex(Vec<f64>, Vec<Index>, String),
    Load(Box<Place>),
    /// A whole variable (no index, member or view): the fast path of `Load`, small enough
    /// to keep the compiled blocks in cache.
    Var(Scope, usize),
    /// `+ − * /` of two LREAL variables or constants: the fast path of `Bin` (the
    /// statements of the straight-line blocks), without boxed operands.
    Arith(BinOp, Operand, Operand),
    Neg(Box<Cx>),
    Not(Box<Cx>),
    Bin(BinOp, Box<Cx>, Box<Cx>),
    Builtin(Builtin, Box<Cx>),
    Func(usize, Vec<Cx>),
}

/// An operand of [`Cx::Arith`].
#[derive(Clone, Copy, Debug)]
enum Operand {
    Var(Scope, usize),
    Real(f64),
}

impl Operand {
    fn of(c: &Cx) -> Option<Operand> {
        match c {
            Cx::Var(scope, var) => Some(Operand::Var(*scope, *var)),
            Cx::Const(Val::Real(x)) => Some(Operand::Real(*x)),
            _ => None,
        }
    }
}

#[derive(Clone, Debug)]
enum Cs {
    Assign(Place, Cx),
    If(Vec<(Cx, Vec<Cs>)>, Vec<Cs>),
    For {
        var: Place,
        from: Cx,
        to: Cx,
        by: Cx,
        body: Vec<Cs>,
    },
    CallFb {
        scope: Scope,
        var: usize,
        inputs: Vec<(usize, Cx)>,
        outputs: Vec<(usize, Place)>,
    },
    CallMethod {
        /// The instance variable, or `None` for the FB's own method.
        target: Option<(Scope, usize)>,
        fb: usize,
        method: usize,
        inputs: Vec<(usize, Cx)>,
    },
    Return,
    /// `EXIT`: leaves the innermost `FOR`.
    Exit,
    /// TcUnit's `AssertEquals_LREAL`.
    Assert {
        expected: Cx,
        actual: Cx,
        delta: Cx,
        message: String,
    },
    /// TcUnit's `AssertTrue`.
    AssertTrue {
        condition: Cx,
        message: String,
    },
    /// TcUnit's `TEST('…')` and `TEST_FINISHED()`: bookkeeping only.
    Nop,
}

#[derive(Clone, Debug)]
struct Var {
    name: String,
    section: Section,
    ty: Ty,
    init: Val,
}

/// A checked POU or method.
#[derive(Clone, Debug)]
struct Unit {
    name: String,
    kind: PouKind,
    /// Instance variables (FB) or frame variables (function, method).
    vars: Vec<Var>,
    body: Vec<Cs>,
    /// The frame slot of a function's result.
    ret: Option<usize>,
    methods: Vec<Unit>,
    /// A `METHOD PRIVATE`.
    private: bool,
}

impl Unit {
    fn template(&self) -> Vec<Val> {
        self.vars.iter().map(|v| v.init.clone()).collect()
    }
}

/// A function-block instance: its variables, which keep their values between calls
/// (except `VAR_TEMP`, reset at every call, as on the PLC).
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    fb: usize,
    vars: Vec<Val>,
}

/// A loaded, checked set of POUs and global variable lists.
#[derive(Clone, Debug, Default)]
pub struct Program {
    /// TcUnit assertions evaluated so far.
    assertions: std::cell::Cell<usize>,
    /// Ordered comparisons (`<`, `<=`, `>`, `>=`) of LREALs with a NaN operand so far:
    /// each would raise IEEE invalid-operation on a PLC with that exception enabled.
    nan_ordered: std::cell::Cell<usize>,
    /// Equality tests (`=`, `<>`) of LREALs with a NaN operand so far (quiet in IEEE 754).
    nan_equality: std::cell::Cell<usize>,
    /// Where the first NaN comparison happened.
    nan_first: std::cell::RefCell<Option<String>>,
    /// LREAL operations executed so far: `+ − * /`, negation, comparisons and the
    /// standard functions (`SQRT`, `ABS`, …), wherever they run.
    operations: std::cell::Cell<u64>,
    units: Vec<Unit>,
    by_name: HashMap<String, usize>,
    globals: HashMap<String, HashMap<String, (Ty, Val)>>,
    /// The names declared by global variable lists (not ENUM members), upper case.
    gvl_names: Vec<String>,
    /// Named types of the DUTs, by upper-case name.
    types: HashMap<String, TypeDef>,
    /// ENUMs: name, members.
    enums: Vec<(String, Vec<(String, i64)>)>,
    /// UNIONs: name, members.
    unions: Vec<(String, Vec<(String, Ty)>)>,
    /// Checked in the strict profile.
    strict: bool,
}

/// A named type of a DUT.
#[derive(Clone, Debug)]
enum TypeDef {
    Alias(TypeName),
    Enum(usize),
    Union(usize),
}

/// Parsed sources, before checking.
#[derive(Clone, Debug, Default)]
pub struct Sources {
    pub(crate) pous: Vec<(String, ast::Pou)>,
    pub(crate) gvls: Vec<(String, ast::Gvl)>,
    pub(crate) duts: Vec<(String, ast::Dut)>,
    pub(crate) strict: bool,
}

type R<T> = Result<T, Error>;

fn upper(s: &str) -> String {
    s.to_ascii_uppercase()
}

/// Checks one declared identifier (the gate's identifier rule).
fn check_name(place: &str, name: &str) -> R<()> {
    keywords::check_identifier(name).map_err(|m| Error::new(Rule::Identifier, place, m))
}

struct Compiler<'a> {
    program: &'a Program,
    /// Signatures of every POU, by index: kind and variables.
    place: String,
    /// The scopes searched, innermost first: (scope, unit variables).
    frames: Vec<(Scope, Vec<Var>)>,
    /// Divisors known non-zero here (canonical text).
    guards: Vec<String>,
    /// The FB whose method is compiled (for calls of sibling methods).
    this_fb: Option<usize>,
    /// `FOR` loops around the statement being compiled (`EXIT` needs one).
    loops: usize,
}

impl Compiler<'_> {
    fn err(&self, rule: Rule, line: usize, m: impl Into<String>) -> Error {
        Error::new(rule, format!("{}:{line}", self.place), m)
    }

    fn lookup(&self, name: &str) -> Option<(Scope, usize, &Var)> {
        for (scope, vars) in &self.frames {
            if let Some((i, v)) = vars
                .iter()
                .enumerate()
                .find(|(_, v)| v.name.eq_ignore_ascii_case(name))
            {
                return Some((*scope, i, v));
            }
        }
        None
    }

    fn int_const(&self, e: &Expr, line: usize) -> R<i64> {
        match self.constant(e, line)? {
            Val::Int(k) => Ok(k),
            v => Err(self.err(
                Rule::Type,
                line,
                format!("expected an integer constant, got {v:?}"),
            )),
        }
    }

    /// Evaluates a constant expression (literals, negation, GVL constants).
    fn constant(&self, e: &Expr, line: usize) -> R<Val> {
        match e {
            Expr::Real(v) => Ok(Val::Real(*v)),
            Expr::Int(v) => Ok(Val::Int(*v)),
            Expr::Bool(b) => Ok(Val::Bool(*b)),
            Expr::Neg(inner) => match self.constant(inner, line)? {
                Val::Real(v) => Ok(Val::Real(-v)),
                Val::Int(v) => Ok(Val::Int(-v)),
                v => Err(self.err(Rule::Type, line, format!("cannot negate {v:?}"))),
            },
            Expr::Path(p) => match self.global(p)? {
                Some((_, v)) => Ok(v),
                None => Err(self.err(
                    Rule::Name,
                    line,
                    format!("`{}` is not a constant", p.text()),
                )),
            },
            _ => Err(self.err(Rule::Syntax, line, "not a constant expression")),
        }
    }

    /// A qualified GVL constant, if `p` names one.
    fn global(&self, p: &ast::Path) -> R<Option<(Ty, Val)>> {
        let Some(gvl) = self.program.globals.get(&upper(&p.parts[0].0)) else {
            return Ok(None);
        };
        if p.parts.len() != 2 || !p.parts[0].1.is_empty() {
            return Err(self.err(Rule::Name, p.line, format!("`{}`: use GVL.name", p.text())));
        }
        match gvl.get(&upper(&p.parts[1].0)) {
            Some(tv) => Ok(Some(tv.clone())),
            None => Err(self.err(
                Rule::Name,
                p.line,
                format!("`{}` is not declared", p.text()),
            )),
        }
    }

    fn ty(&self, t: &TypeName, line: usize) -> R<Ty> {
        match t {
            TypeName::Named(n) => match upper(n).as_str() {
                "LREAL" => Ok(Ty::Real),
                "BOOL" => Ok(Ty::Bool),
                "INT" => Ok(Ty::Int),
                "LWORD" => Ok(Ty::Word),
                "REAL" => Err(self.err(Rule::Type, line, "REAL is not allowed: LREAL only")),
                other if self.program.types.contains_key(other) => {
                    match &self.program.types[other] {
                        TypeDef::Alias(t) => match t {
                            TypeName::Array(..) => self.ty(t, line),
                            _ => Err(self.err(
                                Rule::Type,
                                line,
                                format!("`{n}`: only array aliases are in the subset"),
                            )),
                        },
                        TypeDef::Enum(i) => Ok(Ty::Enum(*i)),
                        TypeDef::Union(i) => Ok(Ty::Union(*i)),
                    }
                }
                other => match self.program.by_name.get(other) {
                    Some(&i) if self.program.units[i].kind == PouKind::FunctionBlock => {
                        Ok(Ty::Fb(i))
                    }
                    _ => Err(self.err(
                        Rule::Type,
                        line,
                        format!("type `{n}` is outside the subset"),
                    )),
                },
            },
            TypeName::Array(dims, element) => {
                let element = self.ty(element, line)?;
                if !matches!(element, Ty::Real | Ty::Int | Ty::Bool) {
                    return Err(self.err(Rule::Type, line, "arrays must be of LREAL, INT or BOOL"));
                }
                let mut out = Vec::new();
                for (lo, hi) in dims {
                    let (lo, hi) = (self.int_const(lo, line)?, self.int_const(hi, line)?);
                    if hi < lo {
                        return Err(self.err(Rule::Type, line, "empty array range"));
                    }
                    out.push((lo, hi));
                }
                Ok(Ty::Array(out, Box::new(element)))
            }
        }
    }

    fn default_value(&self, ty: &Ty) -> Val {
        match ty {
            Ty::Word | Ty::Union(_) => Val::Word(0),
            // An ENUM starts at its first member.
            Ty::Enum(i) => Val::Int(self.program.enums[*i].1.first().map_or(0, |m| m.1)),
            Ty::Real => Val::Real(0.0),
            Ty::Bool => Val::Bool(false),
            Ty::Int => Val::Int(0),
            Ty::Array(..) => Val::Array(vec![0.0; ty.len()]),
            Ty::Fb(i) => Val::Fb(Box::new(Instance {
                fb: *i,
                vars: self.program.units[*i].template(),
            })),
        }
    }

    fn var(&self, section: Section, d: &ast::Decl) -> R<Var> {
        check_name(&format!("{}:{}", self.place, d.line), &d.name)?;
        let ty = self.ty(&d.ty, d.line)?;
        let init = match &d.init {
            None => self.default_value(&ty),
            Some(Init::Expr(e)) => {
                let v = self.constant(e, d.line)?;
                self.coerce(&ty, v, d.line)?
            }
            Some(Init::List(items)) => {
                let values = items
                    .iter()
                    .map(|e| match self.constant(e, d.line)? {
                        Val::Real(v) => Ok(v),
                        Val::Int(_) => Err(self.err(
                            Rule::Literal,
                            d.line,
                            "integer literal where a real is expected",
                        )),
                        v => Err(self.err(Rule::Type, d.line, format!("{v:?} in an LREAL array"))),
                    })
                    .collect::<R<Vec<f64>>>()?;
                if !matches!(&ty, Ty::Array(_, e) if **e == Ty::Real) || values.len() != ty.len() {
                    return Err(self.err(
                        Rule::Type,
                        d.line,
                        "the initializer does not fit the array",
                    ));
                }
                Val::Array(values)
            }
        };
        Ok(Var {
            name: d.name.clone(),
            section,
            ty,
            init,
        })
    }

    fn coerce(&self, ty: &Ty, v: Val, line: usize) -> R<Val> {
        match (ty, v) {
            (Ty::Real, Val::Real(x)) => Ok(Val::Real(x)),
            (Ty::Real, Val::Int(_)) => Err(self.err(
                Rule::Literal,
                line,
                "integer literal where a real is expected",
            )),
            (Ty::Bool, Val::Bool(b)) => Ok(Val::Bool(b)),
            (Ty::Int, Val::Int(k)) => Ok(Val::Int(k)),
            (Ty::Enum(_), Val::Int(k)) => Ok(Val::Int(k)),
            (Ty::Word, Val::Word(k)) => Ok(Val::Word(k)),
            (Ty::Array(..), Val::Array(a)) if a.len() == ty.len() => Ok(Val::Array(a)),
            (t, v) => Err(self.err(Rule::Type, line, format!("{v:?} does not fit {t:?}"))),
        }
    }

    /// A variable reference `a`, `a[i, j]`, `fb.out`, `fb.out[i]`.
    fn place(&self, p: &ast::Path) -> R<Place> {
        let (first, first_index) = &p.parts[0];
        let (scope, var, v) = self
            .lookup(first)
            .ok_or_else(|| self.err(Rule::Name, p.line, format!("`{first}` is not declared")))?;
        let mut view = None;
        let (member, ty, index) = match (&v.ty, p.parts.len()) {
            (_, 1) => (None, v.ty.clone(), first_index),
            (Ty::Union(u), 2) if first_index.is_empty() && p.parts[1].1.is_empty() => {
                let (uname, members) = &self.program.unions[*u];
                let name = &p.parts[1].0;
                let (_, mty) = members
                    .iter()
                    .find(|(m, _)| m.eq_ignore_ascii_case(name))
                    .ok_or_else(|| {
                        self.err(Rule::Name, p.line, format!("`{uname}` has no `{name}`"))
                    })?;
                view = Some(mty.clone());
                (None, mty.clone(), &p.parts[1].1)
            }
            (Ty::Fb(fb), 2) if first_index.is_empty() => {
                let unit = &self.program.units[*fb];
                let (name, index) = &p.parts[1];
                let (m, mv) = unit
                    .vars
                    .iter()
                    .enumerate()
                    .find(|(_, mv)| mv.name.eq_ignore_ascii_case(name))
                    .ok_or_else(|| {
                        self.err(
                            Rule::Name,
                            p.line,
                            format!("`{}` has no `{name}`", unit.name),
                        )
                    })?;
                if !matches!(mv.section, Section::Input | Section::Output) {
                    return Err(self.err(
                        Rule::Name,
                        p.line,
                        format!("`{}` is not an input or output", p.text()),
                    ));
                }
                (Some(m), mv.ty.clone(), index)
            }
            _ => {
                return Err(self.err(
                    Rule::Name,
                    p.line,
                    format!("`{}` cannot be accessed", p.text()),
                ));
            }
        };
        let mut idx = Vec::new();
        let ty = if index.is_empty() {
            ty
        } else {
            let Ty::Array(dims, element) = &ty else {
                return Err(self.err(
                    Rule::Type,
                    p.line,
                    format!("`{}` is not an array", p.text()),
                ));
            };
            if dims.len() != index.len() {
                return Err(self.err(
                    Rule::OutOfBounds,
                    p.line,
                    format!("`{}` has {} dimensions", p.text(), dims.len()),
                ));
            }
            let mut stride = 1;
            let mut strides = vec![0; dims.len()];
            for k in (0..dims.len()).rev() {
                strides[k] = stride;
                stride *= (dims[k].1 - dims[k].0 + 1) as usize;
            }
            for (k, e) in index.iter().enumerate() {
                let (expr, t) = self.expr(e, p.line)?;
                if t != Ty::Int {
                    return Err(self.err(Rule::Type, p.line, "an index must be an integer"));
                }
                let (lo, hi) = dims[k];
                if let Expr::Int(i) = e
                    && (*i < lo || *i > hi)
                {
                    return Err(self.err(
                        Rule::OutOfBounds,
                        p.line,
                        format!("index {i} of `{}` is outside {lo}..{hi}", p.text()),
                    ));
                }
                idx.push(Index {
                    expr,
                    lo,
                    hi,
                    stride: strides[k],
                });
            }
            (**element).clone()
        };
        Ok(Place {
            scope,
            var,
            member,
            view,
            index: idx,
            ty,
            text: canonical_path(p),
        })
    }

    /// An element of an array constant at (possibly run-time) indices: `GVL.a[nV, 2]`.
    fn const_index(&self, p: &ast::Path, ty: &Ty, v: Val) -> R<(Cx, Ty)> {
        let (Ty::Array(dims, _), Val::Array(values)) = (ty, v) else {
            return Err(self.err(
                Rule::Type,
                p.line,
                format!("`{}` is not an array", p.text()),
            ));
        };
        let index = &p.parts[1].1;
        if dims.len() != index.len() {
            return Err(self.err(
                Rule::OutOfBounds,
                p.line,
                format!("`{}` has {} dimensions", p.text(), dims.len()),
            ));
        }
        let mut strides = vec![0; dims.len()];
        let mut stride = 1;
        for k in (0..dims.len()).rev() {
            strides[k] = stride;
            stride *= (dims[k].1 - dims[k].0 + 1) as usize;
        }
        let mut idx = Vec::new();
        for (k, e) in index.iter().enumerate() {
            let (expr, t) = self.expr(e, p.line)?;
            if t != Ty::Int {
                return Err(self.err(Rule::Type, p.line, "an index must be an integer"));
            }
            let (lo, hi) = dims[k];
            if let Expr::Int(i) = e
                && (*i < lo || *i > hi)
            {
                return Err(self.err(
                    Rule::OutOfBounds,
                    p.line,
                    format!("index {i} of `{}` is outside {lo}..{hi}", p.text()),
                ));
            }
            idx.push(Index {
                expr,
                lo,
                hi,
                stride: strides[k],
            });
        }
        Ok((Cx::ConstIndex(values, idx, p.text()), Ty::Real))
    }

    fn expr(&self, e: &Expr, line: usize) -> R<(Cx, Ty)> {
        Ok(match e {
            Expr::Real(v) => (Cx::Const(Val::Real(*v)), Ty::Real),
            Expr::Int(v) => (Cx::Const(Val::Int(*v)), Ty::Int),
            Expr::Word(v) => (Cx::Const(Val::Word(*v)), Ty::Word),
            Expr::Bool(b) => (Cx::Const(Val::Bool(*b)), Ty::Bool),
            Expr::Str(_) => {
                return Err(self.err(Rule::Type, line, "a string outside a TcUnit call"));
            }
            Expr::Path(p) => {
                if let Some((ty, v)) = self.global(p)? {
                    if p.parts[1].1.is_empty() {
                        (Cx::Const(v), ty)
                    } else {
                        self.const_index(p, &ty, v)?
                    }
                } else {
                    let place = self.place(p)?;
                    let ty = place.ty.clone();
                    let simple =
                        place.member.is_none() && place.view.is_none() && place.index.is_empty();
                    if simple {
                        (Cx::Var(place.scope, place.var), ty)
                    } else {
                        (Cx::Load(Box::new(place)), ty)
                    }
                }
            }
            Expr::Neg(inner) => {
                let (c, t) = self.expr(inner, line)?;
                if !matches!(t, Ty::Real | Ty::Int) {
                    return Err(self.err(Rule::Type, line, "`-` needs a number"));
                }
                (Cx::Neg(Box::new(c)), t)
            }
            Expr::Not(inner) => {
                let (c, t) = self.expr(inner, line)?;
                if t != Ty::Bool {
                    return Err(self.err(Rule::Type, line, "NOT needs a BOOL"));
                }
                (Cx::Not(Box::new(c)), Ty::Bool)
            }
            Expr::Bin(op, a, b) => {
                let (ca, ta) = self.expr(a, line)?;
                let (cb, tb) = self.expr(b, line)?;
                let mixed = |lit: &Expr| matches!(lit, Expr::Int(_));
                if ta != tb {
                    let rule = if (ta == Ty::Real && mixed(b)) || (tb == Ty::Real && mixed(a)) {
                        Rule::Literal
                    } else {
                        Rule::Type
                    };
                    return Err(self.err(rule, line, format!("{op:?} of {ta:?} and {tb:?}")));
                }
                let ty = match op {
                    BinOp::Add | BinOp::Sub | BinOp::Mul if matches!(ta, Ty::Real | Ty::Int) => ta,
                    BinOp::Mod if ta == Ty::Int => Ty::Int,
                    BinOp::Div if ta == Ty::Real => {
                        self.check_divisor(b, line)?;
                        Ty::Real
                    }
                    BinOp::Eq | BinOp::Ne | BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge
                        if matches!(ta, Ty::Real | Ty::Int | Ty::Word) =>
                    {
                        Ty::Bool
                    }
                    BinOp::Eq | BinOp::Ne if matches!(ta, Ty::Enum(_)) => Ty::Bool,
                    BinOp::And | BinOp::Or | BinOp::Xor if ta == Ty::Bool => Ty::Bool,
                    BinOp::And | BinOp::Or | BinOp::Xor if ta == Ty::Word => Ty::Word,
                    _ => return Err(self.err(Rule::Type, line, format!("{op:?} of {ta:?}"))),
                };
                let arith = matches!(op, BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div);
                match (Operand::of(&ca), Operand::of(&cb)) {
                    (Some(x), Some(y)) if arith && tb == Ty::Real => (Cx::Arith(*op, x, y), ty),
                    _ => (Cx::Bin(*op, Box::new(ca), Box::new(cb)), ty),
                }
            }
            Expr::Call(name, args, line) => self.call(name, args, *line)?,
        })
    }

    /// The gate's division rule: a non-zero literal, or a divisor that an enclosing
    /// `IF <divisor> <> 0.0 THEN` guards.
    fn check_divisor(&self, d: &Expr, line: usize) -> R<()> {
        if let Expr::Real(v) = d
            && *v != 0.0
        {
            return Ok(());
        }
        match canonical(d) {
            Some(text) if self.guards.contains(&text) => Ok(()),
            _ => Err(self.err(
                Rule::UnguardedDivision,
                line,
                "a division outside `IF <divisor> <> 0.0 THEN` (a floating-point exception on the PLC)",
            )),
        }
    }

    fn call(&self, name: &str, args: &[(Option<String>, Expr)], line: usize) -> R<(Cx, Ty)> {
        let builtin = match upper(name).as_str() {
            "SQRT" => Some(Builtin::Sqrt),
            "SIN" => Some(Builtin::Sin),
            "COS" => Some(Builtin::Cos),
            "EXP" => Some(Builtin::Exp),
            "LN" => Some(Builtin::Ln),
            "ABS" => Some(Builtin::Abs),
            "EXPT" => {
                return Err(self.err(
                    Rule::Power,
                    line,
                    "EXPT is not allowed (use products and SQRT, as the Rust)",
                ));
            }
            "SEL" => {
                return Err(self.err(Rule::Function, line, "SEL evaluates both inputs: use IF"));
            }
            _ => None,
        };
        if let Some(b) = builtin {
            let [(None, arg)] = args else {
                return Err(self.err(
                    Rule::Function,
                    line,
                    format!("{name} takes one positional argument"),
                ));
            };
            let (c, t) = self.expr(arg, line)?;
            if t != Ty::Real {
                let rule = if matches!(arg, Expr::Int(_)) {
                    Rule::Literal
                } else {
                    Rule::Type
                };
                return Err(self.err(rule, line, format!("{name} of {t:?}")));
            }
            return Ok((Cx::Builtin(b, Box::new(c)), Ty::Real));
        }
        let Some(&f) = self.program.by_name.get(&upper(name)) else {
            return Err(self.err(
                Rule::Function,
                line,
                format!("`{name}` is not a function of the subset"),
            ));
        };
        let unit = &self.program.units[f];
        if unit.kind != PouKind::Function {
            return Err(self.err(Rule::Name, line, format!("`{name}` is not a FUNCTION")));
        }
        let inputs: Vec<(usize, &Var)> = unit
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.section == Section::Input)
            .collect();
        if args.len() != inputs.len() {
            return Err(self.err(
                Rule::Name,
                line,
                format!("`{name}` takes {} arguments", inputs.len()),
            ));
        }
        let mut compiled: Vec<Option<Cx>> = vec![None; inputs.len()];
        for (k, (arg_name, e)) in args.iter().enumerate() {
            let slot = match arg_name {
                None => k,
                Some(n) => inputs
                    .iter()
                    .position(|(_, v)| v.name.eq_ignore_ascii_case(n))
                    .ok_or_else(|| {
                        self.err(Rule::Name, line, format!("`{name}` has no input `{n}`"))
                    })?,
            };
            let (c, t) = self.expr(e, line)?;
            if t != inputs[slot].1.ty {
                let rule = if matches!(e, Expr::Int(_)) {
                    Rule::Literal
                } else {
                    Rule::Type
                };
                return Err(self.err(
                    rule,
                    line,
                    format!("argument {} of `{name}` has type {t:?}", k + 1),
                ));
            }
            compiled[slot] = Some(c);
        }
        let compiled = compiled
            .into_iter()
            .collect::<Option<Vec<Cx>>>()
            .ok_or_else(|| {
                self.err(
                    Rule::Name,
                    line,
                    format!("`{name}`: an argument is given twice"),
                )
            })?;
        let ret = unit
            .ret
            .map(|r| unit.vars[r].ty.clone())
            .unwrap_or(Ty::Real);
        Ok((Cx::Func(f, compiled), ret))
    }

    fn stmts(&mut self, stmts: &[Stmt]) -> R<Vec<Cs>> {
        stmts.iter().map(|s| self.stmt(s)).collect()
    }

    fn invalidate(&mut self, place: &Place) {
        let base = place
            .text
            .split(['[', '.'])
            .next()
            .unwrap_or("")
            .to_string();
        self.guards
            .retain(|g| g.split(['[', '.']).next().unwrap_or("") != base);
    }

    fn stmt(&mut self, s: &Stmt) -> R<Cs> {
        Ok(match s {
            Stmt::Assign(target, value) => {
                if self.global(target)?.is_some() {
                    return Err(self.err(
                        Rule::Name,
                        target.line,
                        format!("`{}` is a constant", target.text()),
                    ));
                }
                let place = self.place(target)?;
                if place.member.is_some() {
                    return Err(self.err(Rule::Name, target.line, "assign FB inputs in the call"));
                }
                let (c, t) = self.expr(value, target.line)?;
                if t != place.ty || matches!(t, Ty::Fb(_)) {
                    let rule = if matches!(value, Expr::Int(_)) && place.ty == Ty::Real {
                        Rule::Literal
                    } else {
                        Rule::Type
                    };
                    return Err(self.err(
                        rule,
                        target.line,
                        format!("`{}` := {t:?}", target.text()),
                    ));
                }
                self.invalidate(&place);
                Cs::Assign(place, c)
            }
            Stmt::If(arms, otherwise) => {
                let mut out = Vec::new();
                for (cond, body) in arms {
                    let (c, t) = self.expr(cond, 0)?;
                    if t != Ty::Bool {
                        return Err(self.err(Rule::Type, 0, "an IF condition must be BOOL"));
                    }
                    let saved = self.guards.clone();
                    if let Expr::Bin(BinOp::Ne, a, z) = cond
                        && matches!(**z, Expr::Real(v) if v == 0.0)
                        && let Some(text) = canonical(a)
                    {
                        self.guards.push(text);
                    }
                    let body = self.stmts(body)?;
                    self.guards = saved;
                    out.push((c, body));
                }
                let saved = self.guards.clone();
                let otherwise = self.stmts(otherwise)?;
                self.guards = saved;
                Cs::If(out, otherwise)
            }
            Stmt::For {
                var,
                from,
                to,
                by,
                body,
            } => {
                let var = self.place(var)?;
                if var.ty != Ty::Int || var.member.is_some() {
                    return Err(self.err(Rule::Type, 0, "a FOR counter must be an INT variable"));
                }
                let int = |c: &Compiler, e: &Expr| -> R<Cx> {
                    let (cx, t) = c.expr(e, 0)?;
                    if t != Ty::Int {
                        return Err(c.err(Rule::Type, 0, "FOR bounds must be INT"));
                    }
                    Ok(cx)
                };
                let (from, to) = (int(self, from)?, int(self, to)?);
                let by = match by {
                    Some(e) => int(self, e)?,
                    None => Cx::Const(Val::Int(1)),
                };
                let saved = self.guards.clone();
                self.loops += 1;
                let body = self.stmts(body);
                self.loops -= 1;
                let body = body?;
                self.guards = saved;
                Cs::For {
                    var,
                    from,
                    to,
                    by,
                    body,
                }
            }
            Stmt::Call {
                target,
                inputs,
                outputs,
                positional,
            } => {
                if let Some(cs) = self.tcunit(target, inputs, positional)? {
                    cs
                } else if !positional.is_empty() {
                    return Err(self.err(
                        Rule::Syntax,
                        target.line,
                        "a call statement takes named arguments",
                    ));
                } else {
                    self.call_stmt(target, inputs, outputs)?
                }
            }
            Stmt::Return => Cs::Return,
            Stmt::Exit => {
                if self.loops == 0 {
                    return Err(self.err(Rule::Syntax, 0, "EXIT outside a FOR loop"));
                }
                Cs::Exit
            }
        })
    }

    /// TcUnit's `TEST('name')`, `TEST_FINISHED()` and `AssertEquals_LREAL(Expected :=,
    /// Actual :=, Delta :=, Message :=)`, when `target` names one and nothing declared.
    fn tcunit(
        &self,
        target: &ast::Path,
        inputs: &[(String, Expr)],
        positional: &[Expr],
    ) -> R<Option<Cs>> {
        let [(name, idx)] = target.parts.as_slice() else {
            return Ok(None);
        };
        if !idx.is_empty() || self.lookup(name).is_some() {
            return Ok(None);
        }
        let line = target.line;
        match upper(name).as_str() {
            "TEST" => match (positional, inputs) {
                ([Expr::Str(_)], []) => Ok(Some(Cs::Nop)),
                _ => Err(self.err(Rule::Syntax, line, "TEST takes one string")),
            },
            "TEST_FINISHED" => match (positional, inputs) {
                ([], []) => Ok(Some(Cs::Nop)),
                _ => Err(self.err(Rule::Syntax, line, "TEST_FINISHED takes nothing")),
            },
            "ASSERTTRUE" => {
                let arg = |n: &str| {
                    inputs
                        .iter()
                        .find(|(k, _)| k.eq_ignore_ascii_case(n))
                        .map(|(_, e)| e)
                        .ok_or_else(|| {
                            self.err(Rule::Syntax, line, format!("AssertTrue needs {n}"))
                        })
                };
                let (condition, t) = self.expr(arg("Condition")?, line)?;
                if t != Ty::Bool {
                    return Err(self.err(Rule::Type, line, "Condition must be BOOL"));
                }
                let message = match arg("Message")? {
                    Expr::Str(m) => m.clone(),
                    _ => return Err(self.err(Rule::Type, line, "Message must be a string")),
                };
                if inputs.len() != 2 || !positional.is_empty() {
                    return Err(self.err(
                        Rule::Syntax,
                        line,
                        "AssertTrue takes Condition, Message",
                    ));
                }
                Ok(Some(Cs::AssertTrue { condition, message }))
            }
            "ASSERTEQUALS_LREAL" => {
                let arg = |n: &str| {
                    inputs
                        .iter()
                        .find(|(k, _)| k.eq_ignore_ascii_case(n))
                        .map(|(_, e)| e)
                        .ok_or_else(|| {
                            self.err(Rule::Syntax, line, format!("AssertEquals_LREAL needs {n}"))
                        })
                };
                let real = |n: &str| -> R<Cx> {
                    let (c, t) = self.expr(arg(n)?, line)?;
                    if t != Ty::Real {
                        return Err(self.err(Rule::Type, line, format!("{n} must be LREAL")));
                    }
                    Ok(c)
                };
                let message = match arg("Message")? {
                    Expr::Str(m) => m.clone(),
                    _ => return Err(self.err(Rule::Type, line, "Message must be a string")),
                };
                if inputs.len() != 4 || !positional.is_empty() {
                    return Err(self.err(
                        Rule::Syntax,
                        line,
                        "AssertEquals_LREAL takes Expected, Actual, Delta, Message",
                    ));
                }
                Ok(Some(Cs::Assert {
                    expected: real("Expected")?,
                    actual: real("Actual")?,
                    delta: real("Delta")?,
                    message,
                }))
            }
            _ => Ok(None),
        }
    }

    fn call_stmt(
        &mut self,
        target: &ast::Path,
        inputs: &[(String, Expr)],
        outputs: &[(String, ast::Path)],
    ) -> R<Cs> {
        let line = target.line;
        let (instance, method) = match target.parts.as_slice() {
            [(name, idx)] if idx.is_empty() => (Some(name.as_str()), None),
            [(name, i1), (method, i2)] if i1.is_empty() && i2.is_empty() => {
                if upper(name) == "THIS^" {
                    (None, Some(method.as_str()))
                } else {
                    (Some(name.as_str()), Some(method.as_str()))
                }
            }
            _ => return Err(self.err(Rule::Syntax, line, "expected `fb(…)` or `fb.Method(…)`")),
        };
        // A bare name that is one of this FB's methods calls it.
        let own_method = match (instance, method, self.this_fb) {
            (Some(n), None, Some(fb)) if self.lookup(n).is_none() => self.program.units[fb]
                .methods
                .iter()
                .position(|m| m.name.eq_ignore_ascii_case(n))
                .map(|m| (fb, m)),
            _ => None,
        };
        let (fb, target_var, callee_vars): (usize, Option<(Scope, usize)>, Vec<Var>) =
            if let Some((fb, m)) = own_method {
                (fb, None, self.program.units[fb].methods[m].vars.clone())
            } else {
                let name = instance
                    .ok_or_else(|| self.err(Rule::Syntax, line, "THIS^ is not supported"))?;
                let (scope, var, v) = self.lookup(name).ok_or_else(|| {
                    self.err(Rule::Name, line, format!("`{name}` is not declared"))
                })?;
                let Ty::Fb(fb) = v.ty else {
                    return Err(self.err(
                        Rule::Type,
                        line,
                        format!("`{name}` is not a function block instance"),
                    ));
                };
                let vars = match method {
                    None => self.program.units[fb].vars.clone(),
                    Some(m) => self.program.units[fb]
                        .methods
                        .iter()
                        .find(|u| u.name.eq_ignore_ascii_case(m))
                        .ok_or_else(|| self.err(Rule::Name, line, format!("no method `{m}`")))?
                        .vars
                        .clone(),
                };
                (fb, Some((scope, var)), vars)
            };
        let find = |n: &str, section: Section| {
            callee_vars
                .iter()
                .position(|v| v.name.eq_ignore_ascii_case(n) && v.section == section)
        };
        let mut ins = Vec::new();
        for (n, e) in inputs {
            let k = find(n, Section::Input)
                .ok_or_else(|| self.err(Rule::Name, line, format!("no input `{n}`")))?;
            let (c, t) = self.expr(e, line)?;
            if t != callee_vars[k].ty {
                let rule = if matches!(e, Expr::Int(_)) {
                    Rule::Literal
                } else {
                    Rule::Type
                };
                return Err(self.err(rule, line, format!("input `{n}` has type {t:?}")));
            }
            ins.push((k, c));
        }
        let method_index = match (own_method, method) {
            (Some((_, m)), _) => Some(m),
            (None, Some(m)) => self.program.units[fb]
                .methods
                .iter()
                .position(|u| u.name.eq_ignore_ascii_case(m)),
            (None, None) => None,
        };
        if let Some(m) = method_index {
            if target_var.is_some() && self.program.units[fb].methods[m].private {
                return Err(self.err(
                    Rule::Name,
                    line,
                    format!(
                        "`{}.{}` is PRIVATE: only the block's own code calls it",
                        self.program.units[fb].name, self.program.units[fb].methods[m].name
                    ),
                ));
            }
            if !outputs.is_empty() {
                return Err(self.err(Rule::Syntax, line, "methods here have no outputs"));
            }
            return Ok(Cs::CallMethod {
                target: target_var,
                fb,
                method: m,
                inputs: ins,
            });
        }
        let mut outs = Vec::new();
        for (n, p) in outputs {
            let k = find(n, Section::Output)
                .ok_or_else(|| self.err(Rule::Name, line, format!("no output `{n}`")))?;
            let place = self.place(p)?;
            if place.ty != callee_vars[k].ty {
                return Err(self.err(Rule::Type, line, format!("output `{n}` does not fit")));
            }
            self.invalidate(&place);
            outs.push((k, place));
        }
        let (scope, var) = target_var.ok_or_else(|| self.err(Rule::Syntax, line, "no instance"))?;
        Ok(Cs::CallFb {
            scope,
            var,
            inputs: ins,
            outputs: outs,
        })
    }
}

/// The canonical text of a path with literal (or no) indices: `AQ[1,2]`, `FB.X`.
fn canonical_path(p: &ast::Path) -> String {
    p.parts
        .iter()
        .map(|(n, idx)| {
            if idx.is_empty() {
                upper(n)
            } else {
                let parts: Vec<String> = idx
                    .iter()
                    .map(|e| match e {
                        Expr::Int(k) => k.to_string(),
                        _ => "?".into(),
                    })
                    .collect();
                format!("{}[{}]", upper(n), parts.join(","))
            }
        })
        .collect::<Vec<_>>()
        .join(".")
}

/// The canonical text of a divisor that can be guarded: a path with literal indices.
fn canonical(e: &Expr) -> Option<String> {
    match e {
        Expr::Path(p) => {
            let text = canonical_path(p);
            (!text.contains('?')).then_some(text)
        }
        _ => None,
    }
}

impl Sources {
    /// Checks everything and builds the [`Program`]: the gate's static rules apply here.
    pub fn check(self) -> Result<Program, Error> {
        let mut program = Program {
            strict: self.strict,
            ..Program::default()
        };
        // The DUTs' names first (their array bounds may name GVL constants: resolved
        // where used); ENUM members are qualified constants (`E_TautStatus.Ok`).
        for (place, dut) in &self.duts {
            check_name(place, dut.name())?;
            let key = upper(dut.name());
            let def = match dut {
                ast::Dut::Alias(_, t) => TypeDef::Alias(t.clone()),
                ast::Dut::Enum(name, members) => {
                    let mut values = HashMap::new();
                    for (m, v) in members {
                        check_name(place, m)?;
                        if values
                            .insert(upper(m), (Ty::Enum(program.enums.len()), Val::Int(*v)))
                            .is_some()
                        {
                            return Err(Error::new(
                                Rule::Name,
                                place,
                                format!("`{m}` declared twice"),
                            ));
                        }
                    }
                    program.globals.insert(key.clone(), values);
                    program.enums.push((name.clone(), members.clone()));
                    TypeDef::Enum(program.enums.len() - 1)
                }
                ast::Dut::Union(name, members) => {
                    let mut checked = Vec::new();
                    for m in members {
                        check_name(place, &m.name)?;
                        let ty = match &m.ty {
                            TypeName::Named(t) if upper(t) == "LREAL" => Ty::Real,
                            TypeName::Named(t) if upper(t) == "LWORD" => Ty::Word,
                            _ => {
                                return Err(Error::new(
                                    Rule::Type,
                                    place,
                                    "UNION members here are LREAL or LWORD (64 bits)",
                                ));
                            }
                        };
                        checked.push((m.name.clone(), ty));
                    }
                    program.unions.push((name.clone(), checked));
                    TypeDef::Union(program.unions.len() - 1)
                }
                ast::Dut::Struct(_) => continue,
            };
            if program.types.insert(key, def).is_some() {
                return Err(Error::new(Rule::Name, place, "two DUTs have this name"));
            }
        }
        // Global constants next (POU types never appear in them), each visible to the
        // ones after it (array types sized by `GVL.nX`).
        for (place, g) in &self.gvls {
            check_name(place, &g.name)?;
            program.globals.insert(upper(&g.name), HashMap::new());
            for d in &g.decls {
                let c = Compiler {
                    program: &program,
                    place: place.clone(),
                    frames: Vec::new(),
                    guards: Vec::new(),
                    this_fb: None,
                    loops: 0,
                };
                let v = c.var(Section::Global, d)?;
                let vars = program
                    .globals
                    .get_mut(&upper(&g.name))
                    .expect("inserted above");
                if vars.insert(upper(&d.name), (v.ty, v.init)).is_some() {
                    return Err(Error::new(
                        Rule::Name,
                        place,
                        format!("`{}` declared twice", d.name),
                    ));
                }
                program.gvl_names.push(upper(&d.name));
            }
        }
        // Register every POU (signatures need the FB types, so in dependency order:
        // functions, then FBs whose instance types are known, repeatedly).
        let mut pending: Vec<&(String, ast::Pou)> = self.pous.iter().collect();
        for (place, p) in &pending {
            check_name(place, &p.name)?;
        }
        let mut placeholders = HashMap::new();
        for (i, (_, p)) in pending.iter().enumerate() {
            if placeholders.insert(upper(&p.name), i).is_some() {
                return Err(Error::new(Rule::Name, &p.name, "two POUs have this name"));
            }
        }
        // Declarations that name FBs must see those FBs' variables: resolve in rounds.
        let mut done = 0;
        while !pending.is_empty() {
            let mut progressed = false;
            let mut i = 0;
            while i < pending.len() {
                let (place, p) = pending[i];
                let needs: Vec<String> = p
                    .decls
                    .iter()
                    .chain(p.methods.iter().flat_map(|m| m.decls.iter()))
                    .filter_map(|(_, d)| match &d.ty {
                        TypeName::Named(n) => Some(upper(n)),
                        _ => None,
                    })
                    .filter(|n| placeholders.contains_key(n) && !program.by_name.contains_key(n))
                    .collect();
                if needs.is_empty() {
                    let unit = signature(&program, place, p)?;
                    program.by_name.insert(upper(&p.name), program.units.len());
                    program.units.push(unit);
                    pending.remove(i);
                    progressed = true;
                    done += 1;
                } else {
                    i += 1;
                }
            }
            if !progressed {
                return Err(Error::new(
                    Rule::Type,
                    "",
                    "function blocks contain each other",
                ));
            }
        }
        let _ = done;
        // Bodies.
        for (place, p) in &self.pous {
            let index = program.by_name[&upper(&p.name)];
            let unit = program.units[index].clone();
            let body = compile_body(&program, place, &unit, None, &p.body)?;
            let mut methods = Vec::new();
            for (m_unit, m_ast) in unit.methods.iter().zip(&p.methods) {
                let mplace = format!("{place}.{}", m_ast.name);
                let mbody =
                    compile_body(&program, &mplace, m_unit, Some((index, &unit)), &m_ast.body)?;
                let mut m_unit = m_unit.clone();
                m_unit.body = mbody;
                methods.push(m_unit);
            }
            let u = &mut program.units[index];
            u.body = body;
            u.methods = methods;
        }
        Ok(program)
    }
}

/// The variables of a POU and its methods (bodies compiled later).
fn signature(program: &Program, place: &str, p: &ast::Pou) -> R<Unit> {
    if let Some(base) = &p.extends
        && !matches!(upper(base).as_str(), "TCUNIT.FB_TESTSUITE" | "FB_TESTSUITE")
    {
        return Err(Error::new(
            Rule::Type,
            place,
            format!("EXTENDS {base}: only TcUnit's FB_TestSuite is in the subset"),
        ));
    }
    let c = Compiler {
        program,
        place: place.to_string(),
        frames: Vec::new(),
        guards: Vec::new(),
        this_fb: None,
        loops: 0,
    };
    let mut vars = Vec::new();
    let mut ret = None;
    if p.kind == PouKind::Function {
        let ty = c.ty(
            p.ret.as_ref().unwrap_or(&TypeName::Named("LREAL".into())),
            0,
        )?;
        ret = Some(0);
        vars.push(Var {
            name: p.name.clone(),
            section: Section::Output,
            init: c.default_value(&ty),
            ty,
        });
    }
    for (section, d) in &p.decls {
        if *section == Section::InOut {
            return Err(Error::new(
                Rule::Type,
                place,
                "VAR_IN_OUT is outside the subset",
            ));
        }
        if p.kind == PouKind::Function && *section == Section::Output {
            return Err(Error::new(
                Rule::Type,
                place,
                "functions here have no VAR_OUTPUT",
            ));
        }
        strict_decl(program, place, *section, d)?;
        vars.push(c.var(*section, d)?);
    }
    check_unique(place, p.kind == PouKind::Function, &vars, &[])?;
    let mut methods = Vec::new();
    for m in &p.methods {
        let mplace = format!("{place}.{}", m.name);
        check_name(&mplace, &m.name)?;
        let mut mvars = Vec::new();
        for (section, d) in &m.decls {
            if !matches!(section, Section::Input | Section::Temp | Section::Local) {
                return Err(Error::new(
                    Rule::Type,
                    &mplace,
                    "methods here have VAR_INPUT and VAR_TEMP only",
                ));
            }
            strict_decl(program, &mplace, *section, d)?;
            mvars.push(c.var(*section, d)?);
        }
        check_unique(&mplace, false, &mvars, &vars)?;
        methods.push(Unit {
            name: m.name.clone(),
            kind: PouKind::Method,
            vars: mvars,
            body: Vec::new(),
            ret: None,
            methods: Vec::new(),
            private: m.private,
        });
    }
    Ok(Unit {
        name: p.name.clone(),
        kind: p.kind,
        vars,
        body: Vec::new(),
        ret,
        methods,
        private: false,
    })
}

/// The strict profile's rules on one declaration: a named type in an interface, and a
/// name no GVL declares (ignoring case).
fn strict_decl(program: &Program, place: &str, section: Section, d: &ast::Decl) -> R<()> {
    if !program.strict {
        return Ok(());
    }
    let place = format!("{place}:{}", d.line);
    if matches!(section, Section::Input | Section::Output | Section::InOut)
        && matches!(d.ty, TypeName::Array(..))
    {
        return Err(Error::new(
            Rule::AnonymousType,
            place,
            format!(
                "`{}` has an anonymous ARRAY type in the interface: strict IEC matches named types only (declare a DUT)",
                d.name
            ),
        ));
    }
    if program.gvl_names.contains(&upper(&d.name)) {
        return Err(Error::new(
            Rule::GlobalClash,
            place,
            format!(
                "`{}` is also declared by a global variable list (names are case-insensitive)",
                d.name
            ),
        ));
    }
    Ok(())
}

fn check_unique(place: &str, skip_first: bool, vars: &[Var], outer: &[Var]) -> R<()> {
    let mut seen: Vec<String> = outer.iter().map(|v| upper(&v.name)).collect();
    for v in vars.iter().skip(usize::from(skip_first)) {
        let key = upper(&v.name);
        if seen.contains(&key) {
            return Err(Error::new(
                Rule::Name,
                place,
                format!("`{}` is declared twice", v.name),
            ));
        }
        seen.push(key);
    }
    Ok(())
}

fn compile_body(
    program: &Program,
    place: &str,
    unit: &Unit,
    fb: Option<(usize, &Unit)>,
    body: &[Stmt],
) -> R<Vec<Cs>> {
    let frames = match (unit.kind, fb) {
        (PouKind::FunctionBlock, _) => vec![(Scope::Inst, unit.vars.clone())],
        (PouKind::Method, Some((_, fb_unit))) => vec![
            (Scope::Local, unit.vars.clone()),
            (Scope::Inst, fb_unit.vars.clone()),
        ],
        _ => vec![(Scope::Local, unit.vars.clone())],
    };
    let this_fb = match (unit.kind, fb) {
        (PouKind::FunctionBlock, _) => program.by_name.get(&upper(&unit.name)).copied(),
        (_, Some((i, _))) => Some(i),
        _ => None,
    };
    let mut c = Compiler {
        program,
        place: place.to_string(),
        frames,
        guards: Vec::new(),
        this_fb,
        loops: 0,
    };
    c.stmts(body)
}

// ---------------------------------------------------------------------------------------
// Execution

enum Flow {
    Next,
    Return,
    /// `EXIT`: the innermost `FOR` ends.
    Exit,
}

struct Frames<'a> {
    inst: &'a mut Vec<Val>,
    local: &'a mut Vec<Val>,
}

impl Frames<'_> {
    fn slot(&mut self, scope: Scope, var: usize) -> &mut Val {
        match scope {
            Scope::Inst => &mut self.inst[var],
            Scope::Local => &mut self.local[var],
        }
    }

    fn get(&self, scope: Scope, var: usize) -> &Val {
        match scope {
            Scope::Inst => &self.inst[var],
            Scope::Local => &self.local[var],
        }
    }
}

fn run_err(rule: Rule, place: &str, m: impl Into<String>) -> Error {
    Error::new(rule, place.to_string(), m)
}

/// The result of an operation whose operands are not NaN must not be NaN (TwinCAT's
/// invalid-operation exception).
fn checked(place: &str, r: f64, a: f64, b: f64, what: &str) -> R<f64> {
    if r.is_nan() && !a.is_nan() && !b.is_nan() {
        return Err(run_err(
            Rule::InvalidOperation,
            place,
            format!("{what} of {a:e} and {b:e} is NaN"),
        ));
    }
    Ok(r)
}

impl Program {
    fn offset(&self, place: &Place, f: &Frames, unit: &str) -> R<usize> {
        let mut off = 0usize;
        for ix in &place.index {
            let Val::Int(i) = self.eval(&ix.expr, f, unit)? else {
                return Err(run_err(Rule::Type, unit, "index is not an integer"));
            };
            if i < ix.lo || i > ix.hi {
                return Err(run_err(
                    Rule::OutOfBounds,
                    unit,
                    format!(
                        "index {i} of `{}` is outside {}..{}",
                        place.text, ix.lo, ix.hi
                    ),
                ));
            }
            off += (i - ix.lo) as usize * ix.stride;
        }
        Ok(off)
    }

    fn load(&self, place: &Place, f: &Frames, unit: &str) -> R<Val> {
        let base = f.get(place.scope, place.var);
        let v = match (place.member, base) {
            (None, v) => v,
            (Some(m), Val::Fb(inst)) => &inst.vars[m],
            _ => return Err(run_err(Rule::Type, unit, "not an instance")),
        };
        if let (Some(view), Val::Word(bits)) = (&place.view, v) {
            return Ok(match view {
                Ty::Real => Val::Real(f64::from_bits(*bits)),
                _ => Val::Word(*bits),
            });
        }
        if place.index.is_empty() {
            return Ok(v.clone());
        }
        let off = self.offset(place, f, unit)?;
        match v {
            Val::Array(a) => Ok(match place.ty {
                Ty::Int => Val::Int(a[off] as i64),
                Ty::Bool => Val::Bool(a[off] != 0.0),
                _ => Val::Real(a[off]),
            }),
            _ => Err(run_err(Rule::Type, unit, "not an array")),
        }
    }

    fn store(&self, place: &Place, value: Val, f: &mut Frames, unit: &str) -> R<()> {
        if place.view.is_some() {
            let bits = match value {
                Val::Real(x) => x.to_bits(),
                Val::Word(b) => b,
                v => return Err(run_err(Rule::Type, unit, format!("{v:?} in a UNION"))),
            };
            *f.slot(place.scope, place.var) = Val::Word(bits);
            return Ok(());
        }
        if place.index.is_empty() {
            *f.slot(place.scope, place.var) = value;
            return Ok(());
        }
        let off = self.offset(place, f, unit)?;
        let x = match value {
            Val::Real(x) => x,
            Val::Int(k) => k as f64,
            Val::Bool(b) => f64::from(u8::from(b)),
            _ => return Err(run_err(Rule::Type, unit, "an array element expected")),
        };
        match f.slot(place.scope, place.var) {
            Val::Array(a) => {
                a[off] = x;
                Ok(())
            }
            _ => Err(run_err(Rule::Type, unit, "not an array")),
        }
    }

    fn real(&self, c: &Cx, f: &Frames, unit: &str) -> R<f64> {
        match self.eval(c, f, unit)? {
            Val::Real(x) => Ok(x),
            v => Err(run_err(
                Rule::Type,
                unit,
                format!("expected LREAL, got {v:?}"),
            )),
        }
    }

    fn eval(&self, c: &Cx, f: &Frames, unit: &str) -> R<Val> {
        Ok(match c {
            Cx::Const(v) => v.clone(),
            Cx::ConstIndex(values, index, text) => {
                let mut off = 0usize;
                for ix in index {
                    let Val::Int(i) = self.eval(&ix.expr, f, unit)? else {
                        return Err(run_err(Rule::Type, unit, "index is not an integer"));
                    };
                    if i < ix.lo || i > ix.hi {
                        return Err(run_err(
                            Rule::OutOfBounds,
                            unit,
                            format!("index {i} of `{text}` is outside {}..{}", ix.lo, ix.hi),
                        ));
                    }
                    off += (i - ix.lo) as usize * ix.stride;
                }
                Val::Real(values[off])
            }
            Cx::Load(p) => self.load(p, f, unit)?,
            Cx::Var(scope, var) => f.get(*scope, *var).clone(),
            Cx::Arith(op, a, b) => {
                let value = |o: &Operand| match o {
                    Operand::Real(x) => Ok(*x),
                    Operand::Var(scope, var) => match f.get(*scope, *var) {
                        Val::Real(x) => Ok(*x),
                        v => Err(run_err(
                            Rule::Type,
                            unit,
                            format!("expected LREAL, got {v:?}"),
                        )),
                    },
                };
                let (x, y) = (value(a)?, value(b)?);
                self.count();
                Val::Real(match op {
                    BinOp::Add => checked(unit, x + y, x, y, "+")?,
                    BinOp::Sub => checked(unit, x - y, x, y, "-")?,
                    BinOp::Mul => checked(unit, x * y, x, y, "*")?,
                    _ => {
                        if y == 0.0 {
                            return Err(run_err(
                                Rule::DivisionByZero,
                                unit,
                                format!("{x:e} / {y:e}"),
                            ));
                        }
                        checked(unit, x / y, x, y, "/")?
                    }
                })
            }
            Cx::Neg(a) => match self.eval(a, f, unit)? {
                Val::Real(x) => {
                    self.count();
                    Val::Real(-x)
                }
                Val::Int(k) => Val::Int(-k),
                v => return Err(run_err(Rule::Type, unit, format!("-{v:?}"))),
            },
            Cx::Not(a) => match self.eval(a, f, unit)? {
                Val::Bool(b) => Val::Bool(!b),
                v => return Err(run_err(Rule::Type, unit, format!("NOT {v:?}"))),
            },
            Cx::Bin(op, a, b) => {
                let (va, vb) = (self.eval(a, f, unit)?, self.eval(b, f, unit)?);
                match (va, vb) {
                    (Val::Real(x), Val::Real(y)) => {
                        self.count();
                        match op {
                            BinOp::Add => Val::Real(checked(unit, x + y, x, y, "+")?),
                            BinOp::Sub => Val::Real(checked(unit, x - y, x, y, "-")?),
                            BinOp::Mul => Val::Real(checked(unit, x * y, x, y, "*")?),
                            BinOp::Div => {
                                if y == 0.0 {
                                    return Err(run_err(
                                        Rule::DivisionByZero,
                                        unit,
                                        format!("{x:e} / {y:e}"),
                                    ));
                                }
                                Val::Real(checked(unit, x / y, x, y, "/")?)
                            }
                            BinOp::Eq | BinOp::Ne => {
                                self.note_nan(false, x, y, unit);
                                Val::Bool((x == y) == (*op == BinOp::Eq))
                            }
                            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
                                self.note_nan(true, x, y, unit);
                                Val::Bool(match op {
                                    BinOp::Lt => x < y,
                                    BinOp::Le => x <= y,
                                    BinOp::Gt => x > y,
                                    _ => x >= y,
                                })
                            }
                            _ => return Err(run_err(Rule::Type, unit, format!("{op:?} of LREAL"))),
                        }
                    }
                    (Val::Word(x), Val::Word(y)) => match op {
                        BinOp::And => Val::Word(x & y),
                        BinOp::Or => Val::Word(x | y),
                        BinOp::Xor => Val::Word(x ^ y),
                        BinOp::Eq => Val::Bool(x == y),
                        BinOp::Ne => Val::Bool(x != y),
                        BinOp::Lt => Val::Bool(x < y),
                        BinOp::Le => Val::Bool(x <= y),
                        BinOp::Gt => Val::Bool(x > y),
                        BinOp::Ge => Val::Bool(x >= y),
                        _ => return Err(run_err(Rule::Type, unit, format!("{op:?} of LWORD"))),
                    },
                    (Val::Int(x), Val::Int(y)) => match op {
                        BinOp::Add => Val::Int(x + y),
                        BinOp::Sub => Val::Int(x - y),
                        BinOp::Mul => Val::Int(x * y),
                        BinOp::Mod if y != 0 => Val::Int(x % y),
                        BinOp::Eq => Val::Bool(x == y),
                        BinOp::Ne => Val::Bool(x != y),
                        BinOp::Lt => Val::Bool(x < y),
                        BinOp::Le => Val::Bool(x <= y),
                        BinOp::Gt => Val::Bool(x > y),
                        BinOp::Ge => Val::Bool(x >= y),
                        _ => {
                            return Err(run_err(
                                Rule::DivisionByZero,
                                unit,
                                format!("{op:?} of INT"),
                            ));
                        }
                    },
                    (Val::Bool(x), Val::Bool(y)) => match op {
                        BinOp::And => Val::Bool(x & y),
                        BinOp::Or => Val::Bool(x | y),
                        BinOp::Xor => Val::Bool(x ^ y),
                        BinOp::Eq => Val::Bool(x == y),
                        BinOp::Ne => Val::Bool(x != y),
                        _ => return Err(run_err(Rule::Type, unit, format!("{op:?} of BOOL"))),
                    },
                    (x, y) => {
                        return Err(run_err(
                            Rule::Type,
                            unit,
                            format!("{op:?} of {x:?} and {y:?}"),
                        ));
                    }
                }
            }
            Cx::Builtin(b, a) => {
                let x = self.real(a, f, unit)?;
                self.count();
                let r = match b {
                    Builtin::Sqrt => {
                        if x < 0.0 {
                            return Err(run_err(
                                Rule::SqrtOfNegative,
                                unit,
                                format!("SQRT({x:e})"),
                            ));
                        }
                        libm::sqrt(x)
                    }
                    Builtin::Ln => {
                        if x <= 0.0 {
                            return Err(run_err(Rule::LnOfNonPositive, unit, format!("LN({x:e})")));
                        }
                        libm::log(x)
                    }
                    Builtin::Sin => libm::sin(x),
                    Builtin::Cos => libm::cos(x),
                    Builtin::Exp => libm::exp(x),
                    Builtin::Abs => x.abs(),
                };
                Val::Real(checked(unit, r, x, 0.0, &format!("{b:?}"))?)
            }
            Cx::Func(fi, args) => {
                let callee = &self.units[*fi];
                let mut frame = callee.template();
                let inputs = callee
                    .vars
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.section == Section::Input)
                    .map(|(i, _)| i);
                for (slot, a) in inputs.zip(args) {
                    frame[slot] = self.eval(a, f, unit)?;
                }
                let mut none = Vec::new();
                let mut frames = Frames {
                    inst: &mut none,
                    local: &mut frame,
                };
                self.exec(&callee.body, &mut frames, &callee.name)?;
                frame[callee.ret.unwrap_or(0)].clone()
            }
        })
    }

    fn exec(&self, stmts: &[Cs], f: &mut Frames, unit: &str) -> R<Flow> {
        for s in stmts {
            match s {
                Cs::Assign(place, value) => {
                    let v = self.eval(value, f, unit)?;
                    self.store(place, v, f, unit)?;
                }
                Cs::If(arms, otherwise) => {
                    let mut taken = false;
                    for (cond, body) in arms {
                        if self.eval(cond, f, unit)? == Val::Bool(true) {
                            taken = true;
                            match self.exec(body, f, unit)? {
                                Flow::Next => {}
                                flow => return Ok(flow),
                            }
                            break;
                        }
                    }
                    if !taken {
                        match self.exec(otherwise, f, unit)? {
                            Flow::Next => {}
                            flow => return Ok(flow),
                        }
                    }
                }
                Cs::For {
                    var,
                    from,
                    to,
                    by,
                    body,
                } => {
                    let int = |c: &Cx, f: &Frames| match self.eval(c, f, unit)? {
                        Val::Int(k) => Ok(k),
                        v => Err(run_err(Rule::Type, unit, format!("FOR bound {v:?}"))),
                    };
                    let (mut i, to, by) = (int(from, f)?, int(to, f)?, int(by, f)?);
                    if by == 0 {
                        return Err(run_err(Rule::Type, unit, "FOR … BY 0"));
                    }
                    while (by > 0 && i <= to) || (by < 0 && i >= to) {
                        self.store(var, Val::Int(i), f, unit)?;
                        match self.exec(body, f, unit)? {
                            Flow::Next => {}
                            Flow::Exit => break,
                            Flow::Return => return Ok(Flow::Return),
                        }
                        i += by;
                    }
                }
                Cs::CallFb {
                    scope,
                    var,
                    inputs,
                    outputs,
                } => {
                    let values = inputs
                        .iter()
                        .map(|(k, c)| Ok((*k, self.eval(c, f, unit)?)))
                        .collect::<R<Vec<_>>>()?;
                    let slot = f.slot(*scope, *var);
                    let mut taken = std::mem::replace(slot, Val::Bool(false));
                    let result = match &mut taken {
                        Val::Fb(inst) => {
                            for (k, v) in values {
                                inst.vars[k] = v;
                            }
                            self.run_fb(inst)
                        }
                        _ => Err(run_err(Rule::Type, unit, "not an instance")),
                    };
                    let outs: Vec<(usize, Val)> = match &taken {
                        Val::Fb(inst) => outputs
                            .iter()
                            .map(|(k, _)| (*k, inst.vars[*k].clone()))
                            .collect(),
                        _ => Vec::new(),
                    };
                    *f.slot(*scope, *var) = taken;
                    result?;
                    for ((_, place), (_, v)) in outputs.iter().zip(outs) {
                        self.store(place, v, f, unit)?;
                    }
                }
                Cs::CallMethod {
                    target,
                    fb,
                    method,
                    inputs,
                } => {
                    let m = &self.units[*fb].methods[*method];
                    let mut frame = m.template();
                    for (k, c) in inputs {
                        frame[*k] = self.eval(c, f, unit)?;
                    }
                    match target {
                        None => {
                            let mut frames = Frames {
                                inst: &mut *f.inst,
                                local: &mut frame,
                            };
                            self.exec(&m.body, &mut frames, &m.name)?;
                        }
                        Some((scope, var)) => {
                            let slot = f.slot(*scope, *var);
                            let mut taken = std::mem::replace(slot, Val::Bool(false));
                            let result = match &mut taken {
                                Val::Fb(inst) => {
                                    let mut frames = Frames {
                                        inst: &mut inst.vars,
                                        local: &mut frame,
                                    };
                                    self.exec(&m.body, &mut frames, &m.name).map(|_| ())
                                }
                                _ => Err(run_err(Rule::Type, unit, "not an instance")),
                            };
                            *f.slot(*scope, *var) = taken;
                            result?;
                        }
                    }
                }
                Cs::Return => return Ok(Flow::Return),
                Cs::Exit => return Ok(Flow::Exit),
                Cs::Nop => {}
                Cs::AssertTrue { condition, message } => {
                    self.assertions.set(self.assertions.get() + 1);
                    if self.eval(condition, f, unit)? != Val::Bool(true) {
                        return Err(run_err(
                            Rule::Assertion,
                            unit,
                            format!("{message}: the condition is FALSE"),
                        ));
                    }
                }
                Cs::Assert {
                    expected,
                    actual,
                    delta,
                    message,
                } => {
                    let e = self.real(expected, f, unit)?;
                    let a = self.real(actual, f, unit)?;
                    let d = self.real(delta, f, unit)?;
                    self.assertions.set(self.assertions.get() + 1);
                    // TcUnit: |expected − actual| ≤ delta (NaN never passes).
                    let passed = (e - a).abs() <= d;
                    if !passed {
                        return Err(run_err(
                            Rule::Assertion,
                            unit,
                            format!("{message}: expected {e:e}, actual {a:e}, delta {d:e}"),
                        ));
                    }
                }
            }
        }
        Ok(Flow::Next)
    }

    fn run_fb(&self, inst: &mut Instance) -> R<()> {
        let unit = &self.units[inst.fb];
        // VAR_TEMP starts from its initial value at every call.
        for (k, v) in unit.vars.iter().enumerate() {
            if v.section == Section::Temp {
                inst.vars[k] = v.init.clone();
            }
        }
        let mut none = Vec::new();
        let mut frames = Frames {
            inst: &mut inst.vars,
            local: &mut none,
        };
        self.exec(&unit.body, &mut frames, &unit.name).map(|_| ())
    }

    fn fb_index(&self, fb: &str) -> R<usize> {
        match self.by_name.get(&upper(fb)) {
            Some(&i) if self.units[i].kind == PouKind::FunctionBlock => Ok(i),
            _ => Err(Error::new(Rule::Name, fb, "no such function block")),
        }
    }

    /// A fresh instance of function block `fb` (variables at their initial values).
    pub fn instance(&self, fb: &str) -> Result<Instance, Error> {
        let i = self.fb_index(fb)?;
        Ok(Instance {
            fb: i,
            vars: self.units[i].template(),
        })
    }

    /// The `VAR_INPUT` (or `VAR_OUTPUT`) names of `fb` and their sizes in scalars.
    pub fn interface(&self, fb: &str, outputs: bool) -> Result<Vec<(String, usize)>, Error> {
        let section = if outputs {
            Section::Output
        } else {
            Section::Input
        };
        let i = self.fb_index(fb)?;
        Ok(self.units[i]
            .vars
            .iter()
            .filter(|v| v.section == section)
            .map(|v| (v.name.clone(), v.ty.len()))
            .collect())
    }

    /// The value of a global constant, flattened (BOOL as 0/1).
    pub fn global(&self, gvl: &str, name: &str) -> Option<Vec<f64>> {
        let (_, v) = self.globals.get(&upper(gvl))?.get(&upper(name))?;
        Some(flatten(v))
    }

    /// The number of TcUnit assertions evaluated so far (all passed: a failing one is an
    /// error of the run).
    pub fn assertions(&self) -> usize {
        self.assertions.get()
    }

    /// Ordered comparisons (`<`, `<=`, `>`, `>=`) of LREALs with a NaN operand evaluated
    /// so far — each one an IEEE invalid-operation exception on a PLC that enables it —
    /// and equality tests (`=`, `<>`, quiet in IEEE 754) with one, and where the first
    /// of either happened.
    pub fn nan_comparisons(&self) -> (usize, usize, Option<String>) {
        (
            self.nan_ordered.get(),
            self.nan_equality.get(),
            self.nan_first.borrow().clone(),
        )
    }

    /// The LREAL operations executed so far by every call of this program (`+ − * /`,
    /// negation, comparisons, `SQRT`, `ABS` and the other standard functions), for cycle
    /// cost measurements.
    pub fn operations(&self) -> u64 {
        self.operations.get()
    }

    fn count(&self) {
        self.operations.set(self.operations.get() + 1);
    }

    fn note_nan(&self, ordered: bool, x: f64, y: f64, unit: &str) {
        if !(x.is_nan() || y.is_nan()) {
            return;
        }
        let counter = if ordered {
            &self.nan_ordered
        } else {
            &self.nan_equality
        };
        counter.set(counter.get() + 1);
        let mut first = self.nan_first.borrow_mut();
        if first.is_none() {
            *first = Some(format!(
                "{unit}: {} comparison of {x:e} and {y:e}",
                if ordered { "an ordered" } else { "an equality" }
            ));
        }
    }

    /// The names of the function blocks.
    pub fn function_blocks(&self) -> Vec<String> {
        self.units
            .iter()
            .filter(|u| u.kind == PouKind::FunctionBlock)
            .map(|u| u.name.clone())
            .collect()
    }
}

fn flatten(v: &Val) -> Vec<f64> {
    match v {
        Val::Word(b) => vec![*b as f64],
        Val::Real(x) => vec![*x],
        Val::Int(k) => vec![*k as f64],
        Val::Bool(b) => vec![if *b { 1.0 } else { 0.0 }],
        Val::Array(a) => a.clone(),
        Val::Fb(inst) => inst.vars.iter().flat_map(flatten).collect(),
    }
}

fn from_flat(ty: &Ty, values: &[f64]) -> Val {
    match ty {
        Ty::Real => Val::Real(values[0]),
        Ty::Int => Val::Int(values[0] as i64),
        Ty::Bool => Val::Bool(values[0] != 0.0),
        Ty::Array(..) => Val::Array(values.to_vec()),
        Ty::Fb(_) => Val::Bool(false),
        Ty::Enum(_) => Val::Int(values[0] as i64),
        Ty::Word => Val::Word(values[0] as u64),
        Ty::Union(_) => Val::Word(values[0].to_bits()),
    }
}

impl Instance {
    fn section_vars<'p>(&self, program: &'p Program, section: Section) -> Vec<(usize, &'p Var)> {
        program.units[self.fb]
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.section == section)
            .collect()
    }

    /// Sets the inputs from `inputs` (every `VAR_INPUT` flattened, in declaration order),
    /// runs the body once, and returns every `VAR_OUTPUT` flattened, in order.
    pub fn call(&mut self, program: &Program, inputs: &[f64]) -> Result<Vec<f64>, Error> {
        let ins = self.section_vars(program, Section::Input);
        let total: usize = ins.iter().map(|(_, v)| v.ty.len()).sum();
        if total != inputs.len() {
            return Err(Error::new(
                Rule::Name,
                &program.units[self.fb].name,
                format!("{} input scalars given, {total} declared", inputs.len()),
            ));
        }
        let mut at = 0;
        for (k, v) in ins {
            let n = v.ty.len();
            self.vars[k] = from_flat(&v.ty, &inputs[at..at + n]);
            at += n;
        }
        program.run_fb(self)?;
        Ok(self.outputs(program))
    }

    /// Sets the input `name` (flattened; BOOL from 0/1) without running anything; inputs
    /// keep their values between calls, as on the PLC.
    pub fn set(&mut self, program: &Program, name: &str, values: &[f64]) -> Result<(), Error> {
        let unit = &program.units[self.fb];
        let (k, v) = unit
            .vars
            .iter()
            .enumerate()
            .find(|(_, v)| v.section == Section::Input && v.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| Error::new(Rule::Name, &unit.name, format!("no input `{name}`")))?;
        if values.len() != v.ty.len() {
            return Err(Error::new(
                Rule::Name,
                &unit.name,
                format!("`{name}` takes {} scalars", v.ty.len()),
            ));
        }
        self.vars[k] = from_flat(&v.ty, values);
        Ok(())
    }

    /// Runs the body once with the inputs as they are; returns every `VAR_OUTPUT`.
    pub fn run(&mut self, program: &Program) -> Result<Vec<f64>, Error> {
        program.run_fb(self)?;
        Ok(self.outputs(program))
    }

    /// Every `VAR_OUTPUT`, flattened, in order.
    pub fn outputs(&self, program: &Program) -> Vec<f64> {
        self.section_vars(program, Section::Output)
            .iter()
            .flat_map(|(k, _)| flatten(&self.vars[*k]))
            .collect()
    }

    /// The persistent state: every `VAR` (not `VAR_TEMP`) by name, flattened (nested
    /// instances included).
    pub fn state(&self, program: &Program) -> Vec<(String, Vec<f64>)> {
        self.section_vars(program, Section::Local)
            .iter()
            .map(|(k, v)| (v.name.clone(), flatten(&self.vars[*k])))
            .collect()
    }

    /// Reads the variable `name` of this instance, flattened.
    pub fn get(&self, program: &Program, name: &str) -> Option<Vec<f64>> {
        let unit = &program.units[self.fb];
        let k = unit
            .vars
            .iter()
            .position(|v| v.name.eq_ignore_ascii_case(name))?;
        Some(flatten(&self.vars[k]))
    }

    /// Runs method `method` with `inputs` (its `VAR_INPUT`s flattened, in order).
    pub fn call_method(
        &mut self,
        program: &Program,
        method: &str,
        inputs: &[f64],
    ) -> Result<(), Error> {
        let unit = &program.units[self.fb];
        let m = unit
            .methods
            .iter()
            .find(|m| m.name.eq_ignore_ascii_case(method))
            .ok_or_else(|| Error::new(Rule::Name, &unit.name, format!("no method `{method}`")))?;
        if m.private {
            return Err(Error::new(
                Rule::Name,
                &unit.name,
                format!("`{method}` is PRIVATE: only the block's own code calls it"),
            ));
        }
        let mut frame = m.template();
        let mut at = 0;
        for (k, v) in m.vars.iter().enumerate() {
            if v.section == Section::Input {
                let n = v.ty.len();
                let values = inputs
                    .get(at..at + n)
                    .ok_or_else(|| Error::new(Rule::Name, &m.name, "too few inputs"))?;
                frame[k] = from_flat(&v.ty, values);
                at += n;
            }
        }
        if at != inputs.len() {
            return Err(Error::new(Rule::Name, &m.name, "too many inputs"));
        }
        let mut frames = Frames {
            inst: &mut self.vars,
            local: &mut frame,
        };
        program.exec(&m.body, &mut frames, &m.name).map(|_| ())
    }
}
