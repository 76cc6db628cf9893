//! The supervisor's configuration and the worst-case latency of its checks.

use super::cia402::SequencerConfig;
use super::governor::GovernorConfig;
use super::plausibility::PlausibilityConfig;
use super::report::load_cell_bits;

/// The safe hold must be in effect within this time of a fault's occurrence (ns).
pub const MAX_HOLD_LATENCY_NS: u64 = 10_000_000;

/// The plausibility checks ([`super::plausibility`]) compare signals over several
/// reports; their worst-case latency for a fault above the threshold must stay within
/// this (ns).
pub const MAX_PLAUSIBILITY_LATENCY_NS: u64 = 100_000_000;

/// The documented margin of the tension governor and the hold (N): no true tension should
/// exceed u_max by more.
pub const TENSION_MARGIN: f64 = 10.0;

/// The fault reaction's hold: per cable a speed ramped from the drive's measured speed
/// (the last command when the bus is lost) towards `gain · (u − u_release)` above
/// `u_release`, `gain · (u − u_hold)` below `u_hold`, and 0 in between (positive pays out:
/// a tight cable is paid out, a loose one reeled in). A cable a fault made suspect
/// ([`super::Cause::suspects_cable`]) ramps to 0 instead. A hold that began because a
/// cable lost its tension pays out by [`CatchConfig`] instead above its release.
///
/// With `u_release = u_hold` this is the plain law `gain · (u − u_hold)` on every cable.
/// The band (default `[u_min, u_max]`) keeps the body where it is as long as every cable
/// is between the limits, instead of lowering it until all cables are at `u_hold`.
///
/// The ramp never changes the command by more than `decel_limit · period` per cycle and
/// the target never exceeds `speed_limit`. [`Config::new`]'s defaults (gain 0.001, 0.05
/// m/s, 2 m/s²) know no drive: the ramp follows the law without overshoot when
/// `gain · k_cable · speed_limit < decel_limit`, `k_cable` the cable's stiffness EA/L
/// (paper robot: 20 kN / 0.7 m ≈ 29 kN/m, so 0.001 · 29 000 · 0.05 ≈ 1.4 m/s² < 2 m/s²).
/// [`Config::with_drive`] (what `taut run` uses) sets the drives' real deceleration and a
/// faster law (0.003 (m/s)/N, 0.5 m/s) for dynamic loads such as a cable break's swing; its
/// loop gain on the stiffest cable, `gain · k_cable · (2T + τ)`, stays below 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldConfig {
    /// Tension the hold keeps at least (N). Default u_min.
    pub u_hold: f64,
    /// Tension above which the hold pays out (N). Default u_max.
    pub u_release: f64,
    /// (m/s)/N. Default 0.001 (the paper robot's drive force gain is 0.0018).
    pub gain: f64,
    /// Largest hold speed (m/s). Default 0.05.
    pub speed_limit: f64,
    /// Largest change of the commanded speed (m/s², applied per cycle as
    /// `decel_limit · period`). Default 2.0.
    pub decel_limit: f64,
    /// Time in the hold before disabling the drives (ns). Default 2 s.
    pub hold_time_ns: u64,
    /// The pay-out law of a hold that began because a cable lost its tension.
    pub catch: CatchConfig,
}

/// The hold's pay-out after a cable lost its tension (a Slack fault, or a ForceStep to
/// below the slack threshold: perhaps a snapped cable, the body falling onto the
/// others): above its release a cable is paid out at `gain · (u − release)`, at most
/// `speed_limit`, instead of the hold's own law. Defaults: the hold's own law (u_max,
/// its gain and speed limit). [`Config::with_drive`] releases two margins below u_max,
/// the cables anchored below (`below`, which the runner sets from the geometry) from
/// 0.45 u_max, at 0.03 (m/s)/N up to 1.5 m/s. The catch's tension overshoots the
/// release by 20–40 N on the paper robot whatever the gain beyond 0.03; a cable anchored
/// below cannot lift the body and what it pulls loads the others, so it is let go
/// early, but not so early that the body swings into the frame's post (50 N let it
/// swing 32 mm past the post under a push, 60 N peaked at 130.2 N;
/// docs/hardware-checklist.md, "The top-cable break"). Paying out only lowers a tension,
/// so the loop gain above 1 makes no overload. Other holds keep their law: a load cell
/// reading high would have its cable paid out the earlier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CatchConfig {
    /// Tension above which the catch pays out (N).
    pub u_release: f64,
    /// Cables anchored below their attachment (bit i: cable i): they cannot lift the
    /// body, and what they pull adds to the load of the others. Default none.
    pub below: u64,
    /// Their release (N). Default `u_release`.
    pub u_release_below: f64,
    /// (m/s)/N.
    pub gain: f64,
    /// Largest pay-out speed (m/s).
    pub speed_limit: f64,
}

impl CatchConfig {
    /// The release of cable `i`: `u_release_below` for a cable in `below`, else
    /// `u_release`.
    pub fn release(&self, i: usize) -> f64 {
        if i < 64 && self.below & (1 << i) != 0 {
            self.u_release_below
        } else {
            self.u_release
        }
    }
}

/// Everything the supervisor needs to know. Build with [`Config::new`] from the robot's
/// limits and the period, then adjust fields; [`Config::validate`] before use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Nominal cycle period (ns). Default 1 ms.
    pub period_ns: u64,
    /// The robot's lower force limit u_min (N).
    pub u_min: f64,
    /// The robot's upper force limit u_max (N).
    pub u_max: f64,
    /// No report for longer than this → [`super::Check::Watchdog`] (ns). Default 4 periods.
    pub watchdog_ns: u64,
    /// A load cell whose toggle bit is unchanged for more than this many consecutive
    /// reports is stale. Default 5 (the EL3356 updates at least every cycle at 1 ms with
    /// its fast filter settings; raise it for slow filters).
    pub stale_cycles: u32,
    /// Load-cell status bits that count as an error. Default
    /// [`load_cell_bits::DEFAULT_ERROR_MASK`].
    pub load_cell_error_mask: u16,
    /// Consecutive overruns tolerated; one more is a fault. Default 2.
    pub overrun_tolerance: u32,
    /// A force below this (N) is slack. Default u_min / 2.
    pub slack_force: f64,
    /// Consecutive slack reports that make a fault. Default 3.
    pub slack_cycles: u32,
    /// A force above this (N) is over-force. Default u_max + u_max / 4.
    pub over_force: f64,
    /// Consecutive over-force reports that make a fault. Default 2.
    pub over_force_cycles: u32,
    /// A measured cable speed above this (m/s, absolute) is over-speed. Default ∞ (off).
    /// A non-finite measured speed counts as over-speed whatever the limit.
    pub max_cable_speed: f64,
    /// Consecutive over-speed reports that make a fault. Default 3.
    pub over_speed_cycles: u32,
    /// The hold.
    pub hold: HoldConfig,
    /// The drives' enable sequencer.
    pub sequencer: SequencerConfig,
    /// Time allowed in Disabling for the drives to confirm the power stage off (ns).
    /// Default 500 ms.
    pub disable_timeout_ns: u64,
    /// Consecutive lost reports (every exchange returned nothing) after which the safe
    /// hold gives up and the supervisor goes to Disabling: the hold cannot reach the
    /// drives any more, their own sync-manager watchdog is the backstop. The first lost
    /// report starts the hold like any other fault; a bus that comes back before this
    /// count keeps the hold running. At least 1. Default 10 (10 ms at 1 ms).
    pub bus_lost_cycles: u32,
    /// The plausibility checks (they run when the report carries a
    /// [`super::ModelReport`]; the model-free ones always).
    pub plausibility: PlausibilityConfig,
    /// The tension governor on every speed sent ([`super::governor`]); off until
    /// [`Config::with_drive`].
    pub governor: GovernorConfig,
}

/// A configuration the supervisor refuses.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A field that must be positive and finite is not.
    #[error("supervisor config: {field} = {value} must be positive and finite")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// u_min ≥ u_max, or u_hold / u_release outside the order u_hold ≤ u_release.
    #[error("supervisor config: {0}")]
    Order(&'static str),
    /// A count that must be at least 1 is 0.
    #[error("supervisor config: {field} must be at least 1")]
    Zero {
        /// The field.
        field: &'static str,
    },
    /// The worst-case latency of some check exceeds [`MAX_HOLD_LATENCY_NS`].
    #[error("supervisor config: {check} reacts in up to {latency_ns} ns, more than 10 ms")]
    TooSlow {
        /// The check.
        check: &'static str,
        /// Its worst-case latency (ns).
        latency_ns: u64,
    },
}

impl Config {
    /// The defaults derived from the robot's force limits and the period (see each field).
    pub fn new(u_min: f64, u_max: f64, period_ns: u64) -> Self {
        Config {
            period_ns,
            u_min,
            u_max,
            watchdog_ns: 4 * period_ns,
            stale_cycles: 5,
            load_cell_error_mask: load_cell_bits::DEFAULT_ERROR_MASK,
            overrun_tolerance: 2,
            slack_force: 0.5 * u_min,
            slack_cycles: 3,
            over_force: u_max + 0.25 * u_max,
            over_force_cycles: 2,
            max_cable_speed: f64::INFINITY,
            over_speed_cycles: 3,
            hold: HoldConfig {
                u_hold: u_min,
                u_release: u_max,
                gain: 0.001,
                speed_limit: 0.05,
                decel_limit: 2.0,
                hold_time_ns: 2_000_000_000,
                catch: CatchConfig {
                    u_release: u_max,
                    below: 0,
                    u_release_below: u_max,
                    gain: 0.001,
                    speed_limit: 0.05,
                },
            },
            sequencer: SequencerConfig::default(),
            disable_timeout_ns: 500_000_000,
            bus_lost_cycles: 10,
            plausibility: PlausibilityConfig::default(),
            governor: GovernorConfig {
                enabled: false,
                axial_stiffness: f64::INFINITY,
                // Half the margin: the governor stops reel-in there, leaving the other
                // half for what the body does meanwhile (a still winch whose neighbours
                // move, the drive's lag).
                u_limit: u_max + 0.5 * TENSION_MARGIN,
                u_floor: 0.5 * u_min,
                u_slack: 0.75 * u_min,
                u_max,
                deceleration: 2.0,
                reaction_time: 2.0 * period_ns as f64 * 1e-9,
                length: 1.0,
            },
        }
    }

    /// The configuration for a controller that keeps a taut cable at no less than
    /// `slack_floor` (N: its drive layer's floor, `Params::slack_floor`, at which the
    /// robust mode holds a cable a push unloads below u_min): the slack check's threshold
    /// becomes at most half of it, so that a cable the controller holds at its floor is
    /// not called slack. A floor of 0 (the paper mode has none) or a non-finite one
    /// changes nothing. What the higher threshold also did — stop a runaway pay-out
    /// before the cables go slack — the command check does first
    /// (`PlausibilityConfig::command_departure`).
    pub fn with_slack_floor(mut self, slack_floor: f64) -> Self {
        if slack_floor.is_finite() && slack_floor > 0.0 {
            self.slack_force = self.slack_force.min(0.5 * slack_floor);
        }
        self
    }

    /// The configuration for cables of axial stiffness `axial_stiffness` (N), the
    /// shortest `shortest_cable` m long, on drives that accelerate and decelerate at most
    /// `acceleration` (cable m/s²) with a speed loop of time constant `time_constant` (s):
    /// the hold decelerates at the drives' limit and steers faster (gain 0.003 (m/s)/N,
    /// up to 0.5 m/s), the tension governor is on, the drive-response check
    /// follows their speed loop. The governor's reaction time is three periods (the
    /// reading's age, the report, the frame) plus the speed loop's time constant.
    pub fn with_drive(
        mut self,
        axial_stiffness: f64,
        shortest_cable: f64,
        acceleration: f64,
        time_constant: f64,
    ) -> Self {
        self.hold.decel_limit = acceleration;
        // A hold that can catch a dynamic load (a cable break's swing): pay out at up to
        // 0.5 m/s, 0.003 (m/s)/N beyond the band. Its loop gain on the shortest cable,
        // gain · EA/l · (2T + τ), stays below 1 (paper robot: 0.003 × 57 kN/m × 4 ms =
        // 0.69).
        self.hold.gain = 0.003;
        self.hold.speed_limit = 0.5;
        // After a cable lost its tension (CatchConfig): from two margins below u_max (not
        // below the band's middle), the cables anchored below from 0.45 u_max (the
        // runner marks them, runner::default_config), 0.03 (m/s)/N up to 1.5 m/s (the
        // paper robot's top-cable break, either top cable, in any paper scenario: at
        // most 129 N; 165 N with the hold's law).
        let release = (self.u_max - 2.0 * TENSION_MARGIN)
            .max(0.5 * (self.u_min + self.u_max))
            .max(self.hold.u_hold);
        self.hold.catch = CatchConfig {
            u_release: release,
            below: self.hold.catch.below,
            u_release_below: (0.45 * self.u_max).min(release).max(self.hold.u_hold),
            gain: 0.03,
            speed_limit: 1.5,
        };
        self.governor.enabled = true;
        self.governor.axial_stiffness = axial_stiffness;
        self.governor.length = shortest_cable;
        self.governor.deceleration = acceleration;
        self.governor.reaction_time = 3.0 * self.period_s() + time_constant;
        self.plausibility.drive_acceleration = acceleration;
        self.plausibility.drive_time_constant = time_constant;
        self
    }

    /// The period in seconds.
    pub fn period_s(&self) -> f64 {
        self.period_ns as f64 * 1e-9
    }

    /// Worst-case time (ns) from a fault's occurrence to the first output frame carrying
    /// the safe hold, per check: detection (reports until the check trips, each report
    /// at most one period after the previous) plus one period for the frame that sends
    /// the override. The watchdog assumes the runner calls
    /// [`super::Supervisor::check_watchdog`] once per period when it has no report.
    ///
    /// A lost bus starts the hold after one report like a working-counter mismatch (the
    /// frame with the hold goes out; whether it arrives is up to the bus). Giving up the
    /// hold after [`Config::bus_lost_cycles`] lost reports is not a hold latency and is
    /// not listed. Over-speed is listed (and bounded by [`Config::validate`]) also while
    /// it is off. The enable sequencer's give-up (timeout, fault resets exhausted) is not
    /// listed: it happens while starting, with every cable speed 0.
    pub fn latencies_ns(&self) -> [(&'static str, u64); 11] {
        let p = self.period_ns;
        let cycles = |n: u32| u64::from(n).saturating_mul(p).saturating_add(p);
        [
            ("working counter / bus lost", cycles(1)),
            ("AL state", cycles(1)),
            ("drive fault / left operation", cycles(1)),
            ("load-cell error bits / NaN", cycles(1)),
            (
                "load-cell stale",
                cycles(self.stale_cycles.saturating_add(1)),
            ),
            ("slack", cycles(self.slack_cycles.max(1))),
            ("over-force", cycles(self.over_force_cycles.max(1))),
            ("over-speed", cycles(self.over_speed_cycles.max(1))),
            ("command NaN", cycles(1)),
            ("overrun", cycles(self.overrun_tolerance.saturating_add(1))),
            (
                "watchdog",
                self.watchdog_ns.saturating_add(p).saturating_add(p),
            ),
        ]
    }

    /// Worst-case time (ns) from a fault's occurrence to the first frame with the hold
    /// for the plausibility checks ([`super::plausibility`]), for a fault that puts the
    /// compared signal past its threshold at once: the reports each needs in a row, plus
    /// the frame. A signal that grows into its threshold (a drifting gain, a frozen encoder
    /// on a slowly moving cable) is seen later, when it crosses it; the stuck load cell
    /// needs the controller's set-point to differ from the stuck reading by `stuck_error`.
    pub fn plausibility_latencies_ns(&self) -> [(&'static str, u64); 12] {
        let p = self.period_ns;
        let c = &self.plausibility;
        let cycles = |n: u32| u64::from(n.max(1)).saturating_mul(p).saturating_add(p);
        [
            ("length consistency", cycles(c.length_cycles)),
            ("length drift", cycles(c.length_cycles)),
            ("encoder / drive speed", cycles(1)),
            ("load-cell wrench", cycles(c.wrench_cycles)),
            ("load-cell wrench at enable", cycles(c.wrench_cycles)),
            ("force step", cycles(1)),
            ("stuck load cell", cycles(c.stuck_cycles)),
            ("drive response", cycles(c.drive_cycles)),
            ("tracking error", cycles(c.tracking_cycles)),
            ("workspace", cycles(1)),
            ("controller fault", cycles(1)),
            ("command", cycles(c.command_cycles)),
        ]
    }

    /// The largest of [`Config::latencies_ns`].
    pub fn worst_case_latency_ns(&self) -> u64 {
        self.latencies_ns()
            .iter()
            .map(|&(_, l)| l)
            .max()
            .unwrap_or(0)
    }

    /// Checks signs, order and the 10 ms latency bound.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = [
            ("period_ns", self.period_ns as f64),
            ("u_min", self.u_min),
            ("u_max", self.u_max),
            ("watchdog_ns", self.watchdog_ns as f64),
            ("over_force", self.over_force),
            ("hold.u_hold", self.hold.u_hold),
            ("hold.u_release", self.hold.u_release),
            ("hold.gain", self.hold.gain),
            ("hold.speed_limit", self.hold.speed_limit),
            ("hold.decel_limit", self.hold.decel_limit),
            ("hold.catch.u_release", self.hold.catch.u_release),
            (
                "hold.catch.u_release_below",
                self.hold.catch.u_release_below,
            ),
            ("hold.catch.gain", self.hold.catch.gain),
            ("hold.catch.speed_limit", self.hold.catch.speed_limit),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::NotPositive { field, value });
            }
        }
        if !(self.slack_force.is_finite() && self.slack_force >= 0.0) {
            return Err(ConfigError::NotPositive {
                field: "slack_force",
                value: self.slack_force,
            });
        }
        if self.max_cable_speed.is_nan() || self.max_cable_speed <= 0.0 {
            return Err(ConfigError::NotPositive {
                field: "max_cable_speed",
                value: self.max_cable_speed,
            });
        }
        if self.bus_lost_cycles == 0 {
            return Err(ConfigError::Zero {
                field: "bus_lost_cycles",
            });
        }
        if self.u_min >= self.u_max {
            return Err(ConfigError::Order("u_min must be below u_max"));
        }
        if self.hold.u_hold > self.hold.u_release {
            return Err(ConfigError::Order(
                "hold.u_hold must not exceed hold.u_release",
            ));
        }
        if self.hold.u_hold
            > self
                .hold
                .catch
                .u_release
                .min(self.hold.catch.u_release_below)
        {
            return Err(ConfigError::Order(
                "hold.u_hold must not exceed hold.catch.u_release or u_release_below",
            ));
        }
        if self.slack_force >= self.hold.u_hold {
            return Err(ConfigError::Order("slack_force must be below hold.u_hold"));
        }
        for (check, latency_ns) in self.latencies_ns() {
            if latency_ns > MAX_HOLD_LATENCY_NS {
                return Err(ConfigError::TooSlow { check, latency_ns });
            }
        }
        for (check, latency_ns) in self.plausibility_latencies_ns() {
            if latency_ns > MAX_PLAUSIBILITY_LATENCY_NS {
                return Err(ConfigError::TooSlow { check, latency_ns });
            }
        }
        let c = &self.plausibility;
        let plausibility = [
            ("plausibility.length_tolerance", c.length_tolerance),
            ("plausibility.encoder_tolerance", c.encoder_tolerance),
            ("plausibility.wrench_jump", c.wrench_jump),
            ("plausibility.wrench_force", c.wrench_force),
            ("plausibility.wrench_moment", c.wrench_moment),
            ("plausibility.wrench_at_enable", c.wrench_at_enable),
            ("plausibility.force_step", c.force_step),
            ("plausibility.stuck_band", c.stuck_band),
            ("plausibility.stuck_error", c.stuck_error),
            ("plausibility.drive_tolerance", c.drive_tolerance),
            ("plausibility.drive_time_constant", c.drive_time_constant),
            ("plausibility.drive_acceleration", c.drive_acceleration),
            ("plausibility.tracking_position", c.tracking_position),
            ("plausibility.tracking_angle", c.tracking_angle),
            ("plausibility.max_angle", c.max_angle),
            ("plausibility.command_departure", c.command_departure),
        ];
        for (field, value) in plausibility {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::NotPositive { field, value });
            }
        }
        for (field, value) in [
            ("plausibility.drive_relative", c.drive_relative),
            ("plausibility.enable_time", c.enable_time),
            (
                "plausibility.wrench_at_enable_relative",
                c.wrench_at_enable_relative,
            ),
            ("plausibility.workspace_margin", c.workspace_margin),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ConfigError::NotPositive { field, value });
            }
        }
        if let Some(value) = c.length_drift
            && !(value.is_finite() && value > 0.0)
        {
            return Err(ConfigError::NotPositive {
                field: "plausibility.length_drift",
                value,
            });
        }
        if c.encoder_window == 0 {
            return Err(ConfigError::Zero {
                field: "plausibility.encoder_window",
            });
        }
        let g = &self.governor;
        if g.enabled {
            for (field, value) in [
                ("governor.axial_stiffness", g.axial_stiffness),
                ("governor.u_limit", g.u_limit),
                ("governor.deceleration", g.deceleration),
                ("governor.length", g.length),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(ConfigError::NotPositive { field, value });
                }
            }
            for (field, value) in [
                ("governor.u_floor", g.u_floor),
                ("governor.reaction_time", g.reaction_time),
            ] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(ConfigError::NotPositive { field, value });
                }
            }
            if g.u_floor >= g.u_limit {
                return Err(ConfigError::Order(
                    "governor.u_floor must be below governor.u_limit",
                ));
            }
        }
        Ok(())
    }
}

impl Default for Config {
    /// The paper's robot: u ∈ [15, 120] N, 1 ms.
    fn default() -> Self {
        Config::new(15.0, 120.0, 1_000_000)
    }
}
