//! From a program's run-time dimensions to the const-generic [`Interpreted`] controller.
//!
//! [`CableController`](taut_core::control::CableController) is generic over n and m; an
//! interpreted robot's dimensions are known only at run time, so [`visit`] matches them
//! against the instances compiled here ([`SUPPORTED`]). Each instance costs compile time
//! in every crate that visits controllers, so the list covers the robots a lab builds
//! rather than every pair: planar robots with 4–8 cables and spatial robots with 7–12.

use std::sync::Arc;

use taut_core::control::ControllerVisitor;

use crate::controller::Interpreted;
use crate::program::{ControllerProgram, ProgramError};

/// The dimensions [`visit`] supports, in words.
pub const SUPPORTED: &str = "n = 3 with m = 4..=8, n = 6 with m = 7..=12";

macro_rules! dispatch {
    ($program:ident, $visitor:ident; $($n:literal => [$($m:literal),*]);* $(;)?) => {
        match ($program.n(), $program.m()) {
            $($(($n, $m) => Ok($visitor.visit(Interpreted::<$n, $m>::new($program)?)),)*)*
            (n, m) => Err(ProgramError::Dimensions { n, m }),
        }
    };
}

/// Calls `visitor` with an interpreted controller of `program` (the description's default
/// parameters); an error for dimensions outside [`SUPPORTED`].
pub fn visit<V: ControllerVisitor>(
    program: Arc<ControllerProgram>,
    visitor: V,
) -> Result<V::Output, ProgramError> {
    dispatch!(program, visitor;
        3 => [4, 5, 6, 7, 8];
        6 => [7, 8, 9, 10, 11, 12];
    )
}

/// Whether [`visit`] has an instance for `n` coordinates and `m` cables.
pub fn supports(n: usize, m: usize) -> bool {
    matches!((n, m), (3, 4..=8) | (6, 7..=12))
}
