//! The supervisor's reaction to an injected fault ([`Reaction`], taut-runtime's
//! measurement on a run's log), with the fault's occurrence and broken cable from the
//! fault's kind.

use crate::plant::faults::{Fault, FaultKind};
use taut_runtime::runner::RunResult;
pub use taut_runtime::runner::reaction::Reaction;

/// The reaction of `result` to `fault` (a fault of its scenario; a cable it breaks is
/// left out of the tension extremes after the start). `None` when the run has no
/// simulated truth or ended before the fault started.
///
/// The fault occurred, for the latency, one period before its start for a sensor or the
/// loop (its first faulty report is at the start), at the start itself for the plant and
/// the drives (they change from the start on, the first report to show it is one period
/// later).
pub fn of(result: &RunResult, fault: &Fault) -> Option<Reaction> {
    let occurred = match fault.kind {
        FaultKind::CableBreak | FaultKind::DriveSign | FaultKind::DriveStall => fault.start,
        _ => fault.start - result.period,
    };
    let broken = if fault.kind == FaultKind::CableBreak {
        fault.cable
    } else {
        None
    };
    Reaction::after(result, fault.start, occurred, broken)
}
