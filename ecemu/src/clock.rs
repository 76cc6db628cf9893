//! The simulated clock that drives every emulated ESC's local time.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// A shared, monotonic simulated clock in nanoseconds.
///
/// The segment derives every SubDevice's DC local time from it, and the CiA 402 / load-cell
/// applications receive times derived from it. Nothing in this crate reads the wall clock.
///
/// Cloning is cheap (the clones share one counter). Pass `move || clock.now_ns()` (with `clock`
/// a `&SimClock`, which is `Copy`) as the `now` function of `MainDevice::init` so that
/// ethercrab's DC offset computation uses the same time base.
#[derive(Clone, Debug, Default)]
pub struct SimClock {
    ns: Arc<AtomicU64>,
}

impl SimClock {
    /// A clock starting at `start_ns`.
    pub fn new(start_ns: u64) -> Self {
        Self {
            ns: Arc::new(AtomicU64::new(start_ns)),
        }
    }

    /// Current simulated time in nanoseconds.
    pub fn now_ns(&self) -> u64 {
        self.ns.load(Ordering::Acquire)
    }

    /// Advance the clock by `ns` nanoseconds; returns the new time.
    pub fn advance(&self, ns: u64) -> u64 {
        self.ns
            .fetch_add(ns, Ordering::AcqRel)
            .saturating_add(ns)
    }

    /// Set the clock to `ns` if that is later than now (the clock never goes backwards).
    pub fn advance_to(&self, ns: u64) {
        self.ns.fetch_max(ns, Ordering::AcqRel);
    }
}
