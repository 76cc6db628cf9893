//! The simulated clock that drives every emulated ESC's local time.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// A shared, monotonic simulated clock in nanoseconds.
///
/// The segment derives every SubDevice's DC local time from it, and the CiA 402 / load-cell
/// applications receive times derived from it. Nothing in this crate reads the wall clock.
///
/// Cloning is cheap (the clones share one counter). Pass a closure reading it (or, where a
/// plain `fn() -> u64` is needed, [`thread_clock_now`] after [`install_thread_clock`]) as
/// the `now` function of `MainDevice::init`, so that ethercrab's DC offset computation
/// uses the same time base.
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
        self.ns.fetch_add(ns, Ordering::AcqRel).saturating_add(ns)
    }

    /// Set the clock to `ns` if that is later than now (the clock never goes backwards).
    pub fn advance_to(&self, ns: u64) {
        self.ns.fetch_max(ns, Ordering::AcqRel);
    }
}

thread_local! {
    static THREAD_CLOCK: std::cell::RefCell<Option<SimClock>> = const { std::cell::RefCell::new(None) };
}

/// Makes `clock` the clock that [`thread_clock_now`] reads on the calling thread.
///
/// ethercrab's `MainDevice::init` (and taut's `BringUpOptions::now`) take a plain
/// `fn() -> u64`; install the segment's clock on the thread that runs the bring-up and
/// pass [`thread_clock_now`].
pub fn install_thread_clock(clock: &SimClock) {
    THREAD_CLOCK.with(|c| *c.borrow_mut() = Some(clock.clone()));
}

/// The time of the clock installed on this thread by [`install_thread_clock`] (0 if none).
pub fn thread_clock_now() -> u64 {
    THREAD_CLOCK.with(|c| c.borrow().as_ref().map_or(0, SimClock::now_ns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advance_and_thread_clock() {
        let c = SimClock::new(10);
        assert_eq!(c.advance(5), 15);
        c.advance_to(12);
        assert_eq!(c.now_ns(), 15);
        c.advance_to(20);
        install_thread_clock(&c);
        assert_eq!(thread_clock_now(), 20);
        std::thread::spawn(|| assert_eq!(thread_clock_now(), 0))
            .join()
            .unwrap();
    }
}
