//! The TOML robot description: schema, unit conversion, and errors located by line and field.
//!
//! (Being written: see the foundation issue.)

use crate::error::DescriptionError;
use crate::robot::Robot;
use std::path::Path;

/// Reads, converts and validates the description at `path`.
pub fn load(path: &Path) -> Result<Robot, DescriptionError> {
    let text = std::fs::read_to_string(path).map_err(|e| DescriptionError {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
        field: String::new(),
        message: format!("cannot read the description: {e}"),
    })?;
    from_str(&text, path)
}

/// Parses, converts and validates description text; `path` is used in error messages.
pub fn from_str(text: &str, path: &Path) -> Result<Robot, DescriptionError> {
    let _ = text;
    Err(DescriptionError {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
        field: String::new(),
        message: "description parsing is not implemented yet".into(),
    })
}
