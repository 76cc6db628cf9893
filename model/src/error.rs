//! Errors that point at the place in a description that is wrong.

use std::fmt;
use std::path::PathBuf;

/// A description that cannot describe a working robot: where, which field, and why.
///
/// Displays as `file:line:column: field: message`, the form editors and CI logs link.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct DescriptionError {
    /// The description file.
    pub file: PathBuf,
    /// 1-based line of the offending value (or of the table that lacks a field).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Field path such as `cable[2].anchor` or `limits.u_min` (`""` for a syntax error
    /// that is not inside any field).
    pub field: String,
    /// What is wrong, in words a user can act on.
    pub message: String,
}

impl fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: ", self.file.display(), self.line, self.column)?;
        if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        f.write_str(&self.message)
    }
}
