//! What a supervised run did about a fault (injected into the simulated plant by taut-sim,
//! which says when it occurred and which cable it breaks: `taut_sim::reaction`): when the
//! supervisor saw it, how fast the hold went out, and what the true tensions and the body
//! did from the fault on. The numbers of the fault-injection table
//! (docs/hardware-checklist.md) and of its test.

use super::{Phase, RunResult};
pub use crate::log::Reaction;
use crate::supervisor::Check;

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
        // Measured from where the body was at the start, carried along with the path
        // until the hold began (the hold keeps the body where it is): before a slow
        // fault is seen the path itself moves (the circle descends by up to 60 mm), which
        // is no fall, and the tracking error the run had at the start is not the fault's.
        let at_start = log.pose_at(first).to_vec();
        let desired = |k: usize| -> Option<&[f64]> {
            let d = log.desired_at(k);
            (d.len() == at_start.len() && d.iter().all(|v| v.is_finite())).then_some(d)
        };
        let path_from = desired(first);
        let (mut drop, mut excursion) = (0.0f64, 0.0f64);
        for k in first..log.len() {
            let p = log.pose_at(k);
            let now = desired(hold_row.map_or(k, |h| k.min(h)));
            let moved = |c: usize| match (path_from, now) {
                (Some(from), Some(now)) => now[c] - from[c],
                _ => 0.0,
            };
            drop = drop.max(at_start[z] + moved(z) - p[z]);
            let d: f64 = lengths
                .iter()
                .map(|&c| (p[c] - at_start[c] - moved(c)).powi(2))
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
