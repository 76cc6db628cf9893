//! What a supervised run did about a fault (injected into the simulated plant by taut-sim,
//! which says when it occurred and which cable it breaks: `taut_sim::reaction`): when the
//! supervisor saw it, how fast the hold went out, and what the true tensions and the body
//! did from the fault on. The numbers of the fault-injection table
//! (docs/hardware-checklist.md) and of its test.

use super::{Phase, RunResult};
use crate::supervisor::Check;

/// The supervisor's reaction to the first fault of a run, measured on its log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Reaction {
    /// The fault's start (s, run time).
    pub start: f64,
    /// When the fault occurred for the latency (s): the last report that could not show
    /// it — one period before the start for a sensor or the loop (its first faulty report
    /// is at the start), the start itself for the plant and the drives (they change from
    /// the start on, the first report to show it is one period later).
    pub occurred: f64,
    /// The check that stopped the robot and when it logged it (s), if any did.
    pub detected: Option<(Check, f64)>,
    /// Every check logged from the start on, in order, with its time (s).
    pub logged: Vec<(Check, f64)>,
    /// Time of the first cycle in the safe hold (s).
    pub hold_from: Option<f64>,
    /// From the fault's occurrence to the first frame carrying the hold (s): the hold's
    /// report time plus one period, minus [`Self::occurred`].
    pub latency: Option<f64>,
    /// Largest true tension from the start to the end of the log (N), over the unbroken
    /// cables, and its cable (index).
    pub peak_tension: (f64, usize),
    /// Smallest true tension from the start to the end of the log (N), over the unbroken
    /// cables, and its cable.
    pub least_tension: (f64, usize),
    /// Smallest true tension over the unbroken cables from the hold's first frame to the
    /// end (N).
    pub least_tension_in_hold: f64,
    /// How far the body fell: the largest drop of the true z (or the last length
    /// coordinate for a robot without z) below its value at the start (m; 0 if it never
    /// went lower).
    pub drop: f64,
    /// Largest distance of the true position from where it was at the start (m).
    pub excursion: f64,
    /// Largest true tension before the start (N): the run's own level without the fault.
    pub peak_before: f64,
}

impl Reaction {
    /// The reaction of `result` to a fault that starts at `start` (s, run time) and
    /// occurred, for the latency, at `occurred` ([`Self::occurred`]); a cable it breaks
    /// (`broken`) is left out of the tension extremes after the start. `None` when the run
    /// has no simulated truth or ended before the fault started.
    pub fn after(
        result: &RunResult,
        start: f64,
        occurred: f64,
        broken: Option<usize>,
    ) -> Option<Reaction> {
        if !result.has_truth {
            return None;
        }
        let log = &result.sim.log;
        let period = result.period;
        let first = log.time.iter().position(|&t| t + 0.5 * period >= start)?;
        let broken = |i: usize| broken == Some(i);
        let logged: Vec<(Check, f64)> = result
            .faults
            .iter()
            .map(|r| (r.cause.check(), r.time_ns as f64 * 1e-9))
            .filter(|&(_, t)| t + 0.5 * period >= occurred)
            .collect();
        let detected = result
            .stop_cause
            .map(|r| (r.cause.check(), r.time_ns as f64 * 1e-9));
        let hold_row = (first..log.len()).find(|&k| result.phase_at(k) == Phase::SafeHold);
        let hold_from = hold_row.map(|k| log.time[k]);
        let latency = hold_from.map(|t| t + period - occurred);
        let m = log.cables.len();
        let mut peak = (f64::NEG_INFINITY, 0);
        let mut least = (f64::INFINITY, 0);
        let mut least_hold = f64::INFINITY;
        let mut peak_before = f64::NEG_INFINITY;
        for k in 0..log.len() {
            for (i, &u) in log.tension_at(k).iter().enumerate().take(m) {
                if k < first {
                    peak_before = peak_before.max(u);
                    continue;
                }
                if broken(i) {
                    continue;
                }
                if u > peak.0 {
                    peak = (u, i);
                }
                if u < least.0 {
                    least = (u, i);
                }
                if hold_row.is_some_and(|h| k >= h) {
                    least_hold = least_hold.min(u);
                }
            }
        }
        let z = log
            .coordinates
            .iter()
            .position(|c| c == "z")
            .or_else(|| (0..log.coordinates.len()).rev().find(|&c| !log.angular[c]))
            .unwrap_or(0);
        let lengths: Vec<usize> = (0..log.coordinates.len())
            .filter(|&c| !log.angular[c])
            .collect();
        let at_start = log.pose_at(first).to_vec();
        let (mut drop, mut excursion) = (0.0f64, 0.0f64);
        for k in first..log.len() {
            let p = log.pose_at(k);
            drop = drop.max(at_start[z] - p[z]);
            let d: f64 = lengths
                .iter()
                .map(|&c| (p[c] - at_start[c]).powi(2))
                .sum::<f64>()
                .sqrt();
            excursion = excursion.max(d);
        }
        Some(Reaction {
            start,
            occurred,
            detected,
            logged,
            hold_from,
            latency,
            peak_tension: peak,
            least_tension: least,
            least_tension_in_hold: least_hold,
            drop,
            excursion,
            peak_before,
        })
    }
}
