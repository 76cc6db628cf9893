//! What the interpreter rejects or fails on.

use std::fmt;

/// Which rule an [`Error`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// The text does not parse (as the emitted subset of ST).
    Syntax,
    /// An identifier is an IEC 61131-3/TwinCAT keyword (case-insensitive), is longer than
    /// 31 characters, or is not an IEC identifier.
    Identifier,
    /// `REAL` (or another type outside LREAL, BOOL, INT, arrays of LREAL and POU types).
    Type,
    /// `**` or `EXPT`.
    Power,
    /// `SEL` (evaluates both inputs) or another function outside the subset.
    Function,
    /// A real literal without digits on both sides of the point, or an integer literal
    /// where a real is expected.
    Literal,
    /// A division by something other than a non-zero literal outside the `THEN` branch of
    /// an `IF <divisor> <> 0.0`.
    UnguardedDivision,
    /// An array index outside the declared bounds (found statically or at run time).
    OutOfBounds,
    /// A division by zero at run time (TwinCAT's floating-point exception).
    DivisionByZero,
    /// `SQRT` of a negative number at run time.
    SqrtOfNegative,
    /// `LN` of zero or a negative number at run time.
    LnOfNonPositive,
    /// An operation made NaN of non-NaN operands (∞ − ∞, 0 · ∞, …): an invalid operation.
    InvalidOperation,
    /// A name that is not declared, declared twice, or used against its kind.
    Name,
    /// A TcUnit assertion (`AssertEquals_LREAL`, `AssertTrue`) failed.
    Assertion,
    /// Strict mode: a structured statement's end (`END_IF`, `END_FOR`) without its `;`.
    Terminator,
    /// Strict mode: an anonymous `ARRAY[…] OF …` in an interface (`VAR_INPUT`,
    /// `VAR_OUTPUT`, a method's `VAR_INPUT`): strict IEC matches named types only.
    AnonymousType,
    /// Strict mode: a name of a block (input, output, local, temporary, method variable)
    /// equal to a name of a global variable list, ignoring case.
    GlobalClash,
}

/// A rejected program or a failed execution: the rule, where, and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The rule.
    pub rule: Rule,
    /// The POU (and line, where known).
    pub place: String,
    /// What happened.
    pub message: String,
}

impl Error {
    pub(crate) fn new(rule: Rule, place: impl Into<String>, message: impl Into<String>) -> Error {
        Error {
            rule,
            place: place.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {:?}: {}", self.place, self.rule, self.message)
    }
}

impl std::error::Error for Error {}
