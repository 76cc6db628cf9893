//! What the emitters print: a robot's generated functions, each a straight-line
//! [`Program`] with a typed signature.
//!
//! [`crate::derive`] builds a [`RobotCode`] from a [`taut_model::Robot`]; the Rust emitter
//! (and later the Structured Text emitter) prints it. Both print the same programs, so
//! both compute the same operations in the same order.

use crate::ir::Program;

/// The shape of an argument or a result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// One `f64`.
    Scalar,
    /// `[f64; len]`.
    Vector(usize),
    /// `[[f64; cols]; rows]`, row-major.
    Matrix(usize, usize),
}

impl Shape {
    /// Number of scalars.
    pub fn len(self) -> usize {
        match self {
            Shape::Scalar => 1,
            Shape::Vector(n) => n,
            Shape::Matrix(r, c) => r * c,
        }
    }

    /// Whether it holds no scalar.
    pub fn is_empty(self) -> bool {
        self.len() == 0
    }
}

/// One argument or result of a generated function.
///
/// Its scalars are, in row-major order, the program inputs (for an argument) or outputs
/// (for a result) named [`Param::element_name`]`(k)`: `q[0]`, `j[2][1]`, `h`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Param {
    /// Rust identifier, e.g. `q`, `qd`, `lengths`.
    pub name: String,
    /// Its shape.
    pub shape: Shape,
    /// One line saying what it is and its unit, for the doc comment.
    pub doc: String,
}

impl Param {
    /// A new parameter.
    pub fn new(name: &str, shape: Shape, doc: &str) -> Param {
        Param {
            name: name.into(),
            shape,
            doc: doc.into(),
        }
    }

    /// The program input/output name of scalar `k` (row-major).
    pub fn element_name(&self, k: usize) -> String {
        match self.shape {
            Shape::Scalar => self.name.clone(),
            Shape::Vector(_) => format!("{}[{k}]", self.name),
            Shape::Matrix(_, c) => format!("{}[{}][{}]", self.name, k / c, k % c),
        }
    }

    /// All element names, row-major.
    pub fn element_names(&self) -> Vec<String> {
        (0..self.shape.len())
            .map(|k| self.element_name(k))
            .collect()
    }
}

/// One generated function: `fn name(args…) -> results`.
#[derive(Clone, Debug, PartialEq)]
pub struct Function {
    /// Rust identifier.
    pub name: String,
    /// Doc comment lines (without `///`): what it computes and the equation it implements.
    pub doc: Vec<String>,
    /// Arguments, in order; their element names are exactly `program.inputs`, in order.
    pub args: Vec<Param>,
    /// Results, in order; their element names are exactly the names of `program.outputs`,
    /// in order. One result is returned as is, several as a tuple.
    pub results: Vec<Param>,
    /// The straight-line body.
    pub program: Program,
}

/// Everything generated for one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotCode {
    /// Robot name from the description (`paper-config1`).
    pub robot: String,
    /// Rust module name (`paper_config1`).
    pub module: String,
    /// The description path as given to the generator, `/`-separated and relative to
    /// the workspace root when it lies inside it (no absolute paths in generated files).
    pub source: String,
    /// FNV-1a 64 hash of the description bytes.
    pub source_hash: u64,
    /// Number of generalized coordinates.
    pub n: usize,
    /// Number of cables.
    pub m: usize,
    /// Names of the generalized coordinates (`x`, `z`, `beta`).
    pub coordinates: Vec<String>,
    /// Named scalar constants (`name`, value, doc), e.g. the mass and default limits.
    pub constants: Vec<(String, f64, String)>,
    /// Named per-coordinate constants (`name`, n values, doc), e.g. the weights of the
    /// redistribution fallback; printed as `[f64; N]` constants of the Rust module (the
    /// Structured Text has no consumer for them and leaves them out).
    pub vector_constants: Vec<(String, Vec<f64>, String)>,
    /// The functions.
    pub functions: Vec<Function>,
    /// The controller's defaults, when the functions include the control laws (the
    /// emitter then adds the `Controller` that chains them).
    pub controller: Option<ControllerDefaults>,
}

/// Defaults of a generated `Controller` (from the description) and how it redistributes.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerDefaults {
    /// The paper mode's law: `true` for law B (integral), `false` for law A (terminal).
    pub integral_law: bool,
    /// Whether the description's default mode is the robust one (law C).
    pub robust: bool,
    /// The robust mode's slack floor (N).
    pub robust_slack_floor: f64,
    /// Whether the robust mode's observer sees the load cells.
    pub robust_observer_measured: bool,
    /// Home pose, generalized coordinates.
    pub home: Vec<f64>,
    /// Per-coordinate gains: (name, values, doc).
    pub vectors: Vec<(String, Vec<f64>, String)>,
    /// Scalar parameters: (name, value, doc).
    pub scalars: Vec<(String, f64, String)>,
}
