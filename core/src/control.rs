//! Types shared by every generated controller: which law runs, and what a step reports.

/// The tracking law a controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Law {
    /// Law B: the integral, chattering-free sliding mode of eqs. (23–33).
    Integral,
    /// Law A: the nonsingular fast terminal sliding mode of eqs. (17–18).
    Terminal,
}

/// What a control step did. Read it: anything but [`Status::Ok`] means the output is a
/// fallback or a hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Status {
    /// Every stage succeeded; the forces realise the law's wrench.
    Ok = 0,
    /// The wrench is outside the wrench-feasible set: the forces are the redistribution's
    /// documented fallback (inside `[u_min, u_max]`, wrench not met).
    Infeasible = 1,
    /// J lost rank (or the redistribution could not certify a solution): every cable at
    /// `u_min`.
    Degenerate = 2,
    /// An input was NaN or infinite: the controller held (zero cable speed) and kept its
    /// state.
    InputFault = 3,
    /// A computed quantity was not finite (an input far outside its physical range): the
    /// controller held and kept its state.
    OutputFault = 4,
}

impl Status {
    /// Whether the step is a fault (the output is a hold, not a command).
    pub const fn is_fault(self) -> bool {
        matches!(self, Status::InputFault | Status::OutputFault)
    }
}

/// Whether every entry is finite.
#[inline]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}
