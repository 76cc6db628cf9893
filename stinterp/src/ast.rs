//! The syntax tree of the ST subset, with names as written.

/// A declared type.
#[derive(Clone, Debug, PartialEq)]
pub enum TypeName {
    /// `LREAL`, `BOOL`, `INT`, or a POU/struct name, as written.
    Named(String),
    /// `ARRAY[lo..hi, …] OF <element>`.
    Array(Vec<(Expr, Expr)>, Box<TypeName>),
}

/// An initial value.
#[derive(Clone, Debug, PartialEq)]
pub enum Init {
    /// `:= expr`.
    Expr(Expr),
    /// `:= [e1, e2, …]`.
    List(Vec<Expr>),
}

/// One declared variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Decl {
    /// The name as written.
    pub name: String,
    /// Its type.
    pub ty: TypeName,
    /// Its initial value.
    pub init: Option<Init>,
    /// The line.
    pub line: usize,
}

/// Which `VAR…` section a declaration is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// `VAR_INPUT`.
    Input,
    /// `VAR_OUTPUT`.
    Output,
    /// `VAR_IN_OUT` (parsed, rejected).
    InOut,
    /// `VAR`.
    Local,
    /// `VAR_TEMP`.
    Temp,
    /// `VAR_GLOBAL` (`CONSTANT` or not).
    Global,
    /// A `STRUCT` member.
    Member,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A real literal.
    Real(f64),
    /// An integer literal.
    Int(i64),
    /// A bit-string literal (`16#…`, LWORD).
    Word(u64),
    /// `TRUE` / `FALSE`.
    Bool(bool),
    /// A string literal (TcUnit arguments only).
    Str(String),
    /// A name, possibly dotted and indexed: `a`, `a[i, j]`, `fb.out`, `GVL.x[2]`.
    Path(Path),
    /// `-e`.
    Neg(Box<Expr>),
    /// `NOT e`.
    Not(Box<Expr>),
    /// A binary operation.
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// A function call with positional or named (`name := e`) arguments.
    Call(String, Vec<(Option<String>, Expr)>, usize),
}

/// A dotted, indexed name.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// The parts, each with its indices (empty when not indexed).
    pub parts: Vec<(String, Vec<Expr>)>,
    /// The line.
    pub line: usize,
}

impl Path {
    /// The path as written without indices (`fb.out`), for messages and guard matching.
    pub fn text(&self) -> String {
        self.parts
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(".")
    }
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`.
    Add,
    /// `-`.
    Sub,
    /// `*`.
    Mul,
    /// `/`.
    Div,
    /// `MOD`.
    Mod,
    /// `=`.
    Eq,
    /// `<>`.
    Ne,
    /// `<`.
    Lt,
    /// `<=`.
    Le,
    /// `>`.
    Gt,
    /// `>=`.
    Ge,
    /// `AND`.
    And,
    /// `OR`.
    Or,
    /// `XOR`.
    Xor,
}

/// A statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// `place := expr;`.
    Assign(Path, Expr),
    /// `IF c THEN … ELSIF c THEN … ELSE … END_IF`.
    If(Vec<(Expr, Vec<Stmt>)>, Vec<Stmt>),
    /// `FOR v := a TO b [BY s] DO … END_FOR`.
    For {
        /// The counter.
        var: Path,
        /// Start.
        from: Expr,
        /// End (inclusive).
        to: Expr,
        /// Step (1 when absent).
        by: Option<Expr>,
        /// The body.
        body: Vec<Stmt>,
    },
    /// `fb(in := e, out => place);` or `fb.Method(…);`.
    Call {
        /// The instance (and method).
        target: Path,
        /// `name := expr` inputs.
        inputs: Vec<(String, Expr)>,
        /// `name => place` outputs.
        outputs: Vec<(String, Path)>,
        /// Positional arguments (TcUnit's `TEST('name')`).
        positional: Vec<Expr>,
    },
    /// `RETURN;`.
    Return,
    /// `EXIT;`: leaves the innermost `FOR`.
    Exit,
}

/// Kinds of POU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PouKind {
    /// `FUNCTION f : T`.
    Function,
    /// `FUNCTION_BLOCK`.
    FunctionBlock,
    /// `METHOD`.
    Method,
}

/// A parsed POU (or method) declaration with its body.
#[derive(Clone, Debug, PartialEq)]
pub struct Pou {
    /// Kind.
    pub kind: PouKind,
    /// Name.
    pub name: String,
    /// Return type of a function.
    pub ret: Option<TypeName>,
    /// `EXTENDS base` of a function block, as written.
    pub extends: Option<String>,
    /// Declarations by section, in order.
    pub decls: Vec<(Section, Decl)>,
    /// The body.
    pub body: Vec<Stmt>,
    /// Methods (of a function block).
    pub methods: Vec<Pou>,
    /// `METHOD PRIVATE`: callable from the block's own code only.
    pub private: bool,
}

/// A parsed global variable list.
#[derive(Clone, Debug, PartialEq)]
pub struct Gvl {
    /// Name.
    pub name: String,
    /// Whether `VAR_GLOBAL CONSTANT`.
    pub constant: bool,
    /// The variables.
    pub decls: Vec<Decl>,
}

/// A parsed `TYPE … : STRUCT … END_STRUCT END_TYPE`.
#[derive(Clone, Debug, PartialEq)]
pub struct Struct {
    /// Name.
    pub name: String,
    /// Members.
    pub members: Vec<Decl>,
}

/// A parsed data unit type (`TYPE … END_TYPE`).
#[derive(Clone, Debug, PartialEq)]
pub enum Dut {
    /// `TYPE name : STRUCT … END_STRUCT END_TYPE`.
    Struct(Struct),
    /// `TYPE name : <type>; END_TYPE` (a named array type).
    Alias(String, TypeName),
    /// `TYPE name : (A := 0, B := 1, …) [base]; END_TYPE`: members and values.
    Enum(String, Vec<(String, i64)>),
    /// `TYPE name : UNION … END_UNION END_TYPE`.
    Union(String, Vec<Decl>),
}

impl Dut {
    /// The declared type's name.
    pub fn name(&self) -> &str {
        match self {
            Dut::Struct(s) => &s.name,
            Dut::Alias(n, _) | Dut::Enum(n, _) | Dut::Union(n, _) => n,
        }
    }
}
