//! Cycle-time statistics: duration min / max / mean, period jitter histogram, overruns.

/// Upper edges (inclusive, ns) of the jitter histogram's bins; the last bin collects
/// everything above the last edge. Jitter is |Δt − period| between consecutive reports.
pub const JITTER_BIN_EDGES_NS: [u64; 8] = [
    1_000, 5_000, 10_000, 50_000, 100_000, 250_000, 500_000, 1_000_000,
];

/// Number of bins of the jitter histogram (the edges plus one overflow bin).
pub const JITTER_BINS: usize = JITTER_BIN_EDGES_NS.len() + 1;

/// Cycle-time statistics over all reports since the supervisor was made (or restarted).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CycleStats {
    /// Reports seen.
    pub cycles: u64,
    /// Cycles without a report ([`super::Supervisor::check_watchdog`] calls).
    pub missed: u64,
    /// Shortest cycle duration (ns); `u64::MAX` before the first report.
    pub min_duration_ns: u64,
    /// Longest cycle duration (ns).
    pub max_duration_ns: u64,
    /// Sum of cycle durations (ns, saturating), for the mean.
    pub total_duration_ns: u64,
    /// Cycles that overran (flagged by the runner or longer than the period).
    pub overruns: u64,
    /// Period jitter histogram, bins [`JITTER_BIN_EDGES_NS`].
    pub jitter_histogram: [u64; JITTER_BINS],
    /// Largest period jitter seen (ns).
    pub max_jitter_ns: u64,
}

impl CycleStats {
    /// No cycles yet.
    pub const fn new() -> Self {
        CycleStats {
            cycles: 0,
            missed: 0,
            min_duration_ns: u64::MAX,
            max_duration_ns: 0,
            total_duration_ns: 0,
            overruns: 0,
            jitter_histogram: [0; JITTER_BINS],
            max_jitter_ns: 0,
        }
    }

    /// Mean cycle duration (ns); 0 before the first report.
    pub fn mean_duration_ns(&self) -> f64 {
        if self.cycles == 0 {
            0.0
        } else {
            self.total_duration_ns as f64 / self.cycles as f64
        }
    }

    /// The bin of a jitter value.
    pub fn bin(jitter_ns: u64) -> usize {
        JITTER_BIN_EDGES_NS
            .iter()
            .position(|&edge| jitter_ns <= edge)
            .unwrap_or(JITTER_BINS - 1)
    }

    /// Adds one cycle's duration and whether it overran.
    pub fn record_duration(&mut self, duration_ns: u64, overran: bool) {
        self.cycles = self.cycles.saturating_add(1);
        self.min_duration_ns = self.min_duration_ns.min(duration_ns);
        self.max_duration_ns = self.max_duration_ns.max(duration_ns);
        self.total_duration_ns = self.total_duration_ns.saturating_add(duration_ns);
        if overran {
            self.overruns = self.overruns.saturating_add(1);
        }
    }

    /// Adds the interval between two consecutive reports, given the nominal period.
    pub fn record_interval(&mut self, interval_ns: u64, period_ns: u64) {
        let jitter = interval_ns.abs_diff(period_ns);
        self.max_jitter_ns = self.max_jitter_ns.max(jitter);
        if let Some(b) = self.jitter_histogram.get_mut(Self::bin(jitter)) {
            *b = b.saturating_add(1);
        }
    }
}

impl Default for CycleStats {
    fn default() -> Self {
        CycleStats::new()
    }
}
