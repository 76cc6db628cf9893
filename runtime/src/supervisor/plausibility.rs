//! Plausibility checks: the sensors against each other, against the drives and against
//! the model, each cycle while Running.
//!
//! The supervisor itself knows no model. The runner computes what needs one (the
//! controller's estimate, the description's geometry and dynamics) into a
//! [`ModelReport`] and hands it in with the [`super::CycleReport`]; the checks here only
//! compare, count and latch. They run when the report carries a model report (the
//! runner always sends one; a report without, as from a test rig, runs the checks of
//! [`super::Config::latencies_ns`] only).
//!
//! | check | compares | trips when |
//! |---|---|---|
//! | length consistency | each stretch-compensated encoder length with the span at the controller's pose estimate | \|residual\| > `length_tolerance` for `length_cycles` reports |
//! | length drift (only with `length_drift` set: a calibrated description) | each cable's length residual with its value at the end of the enable window | \|change\| > `length_drift` for `length_cycles` reports |
//! | encoder / drive speed | each encoder's change with the drive's own speed integrated over the same cycles (leaky window of `encoder_window` cycles) | \|difference\| > `encoder_tolerance` |
//! | load-cell wrench | the load cells' resultant `−Jᵀu − Cẋ − G − Mẍ_d` (the disturbance they imply) with the observer's estimate T̂_d, and its size | force part: \|r − T̂_d\| > `wrench_jump` or \|r\| > `wrench_force`; moment part: both above `wrench_moment`; for `wrench_cycles` reports |
//! | load-cell wrench at enable | the same resultant in the first `enable_time` of Running, when nothing but the model acts on the body (law C's tare window: the tare would take a sensor error for model error and hide it) | force part \|r\| > `wrench_at_enable` + `wrench_at_enable_relative` · Σ\|u_meas\| for `wrench_cycles` reports |
//! | force step | each load cell with its previous reading | \|Δu\| > `force_step` in one report |
//! | stuck load cell | each load cell's readings over `stuck_cycles` reports, and the controller's force set-point | range ≤ `stuck_band` while the set-point differs from the reading by ≥ `stuck_error` |
//! | drive response | each drive's measured speed with a model of its speed loop following the speeds sent (time constant, acceleration limit) | \|difference\| > `drive_tolerance` + `drive_relative` · \|expected\| for `drive_cycles` reports |
//! | tracking error | the estimate with the desired pose | a length error > `tracking_position` or an angle error > `tracking_angle` for `tracking_cycles` reports |
//! | workspace | the estimate with the workspace box (the anchors' bounding box) and the angle bound | outside by more than `workspace_margin`, or an angle > `max_angle` |
//! | controller fault | the controller's status | a fault status (it refused an input or a computed value and held) |
//! | command | each speed the controller commands with the rate the plan moves its span at (`ModelReport::planned_span_rates`) | \|difference\| > `command_departure` for `command_cycles` reports |

// `!(x <= bound)` on purpose: a NaN reading is out of bounds (an ordered comparison with
// NaN is false, so the negated form flags it); per-cable loops index several arrays.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

/// What the runner derives each cycle from the model and the controller's estimate, for
/// the plausibility checks. Full-pose vectors are indexed `(x, y, z, α, β, γ)`, inactive
/// coordinates 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelReport<const M: usize> {
    /// Raw encoder lengths (m), before the stretch compensation.
    pub encoder_lengths: [f64; M],
    /// The forces the controller's redistribution asks for, u_s (N): the force PI's
    /// set-points.
    pub commanded_forces: [f64; M],
    /// Per cable: the stretch-compensated measured length minus the span `l_i(x̂)` at the
    /// controller's pose estimate (m); what forward kinematics could not fit.
    pub length_residual: [f64; M],
    /// What the load cells imply: `T_d = −Jᵀu_meas − C ẋ̂ − G − M ẍ_d` at the estimate
    /// (eq. 5; N, N·m), full pose.
    pub residual: [f64; 6],
    /// The controller's observer estimate T̂_d (N, N·m), full pose.
    pub disturbance_estimate: [f64; 6],
    /// Largest |estimated − desired| of a length coordinate (m).
    pub position_error: f64,
    /// Largest |estimated − desired| of an angle coordinate (rad).
    pub angle_error: f64,
    /// How far the estimated position is outside the workspace box along the robot's
    /// translational coordinates (m; ≤ 0 inside).
    pub workspace_excess: f64,
    /// Largest |angle| of the estimate (rad).
    pub angle: f64,
    /// Whether the controller's redistribution was infeasible this cycle.
    pub infeasible: bool,
    /// The controller's status code when it is a fault (it held: an input or a computed
    /// quantity it refused, `taut_core::control::Status::is_fault`), else `None`.
    pub controller_fault: Option<u8>,
    /// How fast each cable's span changes along the reference trajectory, `d/dt l_i(x_d)`
    /// (m/s, positive lengthening): the motion the tension governor lets the cables
    /// follow while Running ([`super::governor::govern_moving`]).
    pub planned_span_rates: [f64; M],
}

impl<const M: usize> ModelReport<M> {
    /// A report that satisfies every check: zero residuals and errors, inside the box.
    pub const fn nominal(encoder_lengths: [f64; M]) -> Self {
        ModelReport {
            encoder_lengths,
            commanded_forces: [0.0; M],
            length_residual: [0.0; M],
            residual: [0.0; 6],
            disturbance_estimate: [0.0; 6],
            position_error: 0.0,
            angle_error: 0.0,
            workspace_excess: -1.0,
            angle: 0.0,
            infeasible: false,
            controller_fault: None,
            planned_span_rates: [0.0; M],
        }
    }
}

/// Thresholds of the plausibility checks (module docs). Defaults: [`Self::default`],
/// chosen from the paper robot's nominal runs and robustness sweep
/// (docs/hardware-checklist.md, "Sensor plausibility").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlausibilityConfig {
    /// Largest length residual (m). Default 10 mm (the robustness sweep's ±2 mm anchors
    /// and attachments give up to 6.7 mm on the paper robot).
    pub length_tolerance: f64,
    /// Reports in a row above it (or above `length_drift`). Default 3.
    pub length_cycles: u32,
    /// Largest change of a length residual from its value at the end of the enable
    /// window (m), or `None` (the default): no length-drift check. What a load-cell
    /// offset or gain drifting in after enable changes besides the wrench is the stretch
    /// compensation of its cable: the forward kinematics cannot fit a length that is
    /// `δu · l / EA` off, and the residuals move. So does model error as the body moves
    /// (the ±2 mm sweep: up to 4.8 mm), so the check is only for a description whose
    /// geometry and EA are known (calibrated): the description's `[supervision]
    /// length_drift` sets it (docs/hardware-checklist.md, "Length drift").
    pub length_drift: Option<f64>,
    /// Largest difference between an encoder's change and its drive's integrated speed
    /// (m). Default 0.5 mm (13 counts of the paper robot's encoders).
    pub encoder_tolerance: f64,
    /// Cycles of the leaky window the difference is summed over. Default 100.
    pub encoder_window: u32,
    /// Largest change of the load cells' disturbance force against the observer's,
    /// |r − T̂_d| (N). Default 40 N.
    pub wrench_jump: f64,
    /// Largest disturbance force the load cells may imply, |r| (N): the largest push the
    /// robot is expected to take, plus model error. Default 50 N (the paper scenarios'
    /// 20 N push with the sweep's model error reaches 29 N, and up to 49 N where the
    /// tension governor holds a cable near u_max).
    pub wrench_force: f64,
    /// Largest moment the load cells may imply, the smaller of |r| and |r − T̂_d| of the
    /// moment part (N·m). Default 10 N·m (the moments depend on the pitch estimate, which
    /// the paper robot's short moment arms make poor).
    pub wrench_moment: f64,
    /// Largest disturbance force the load cells may imply in the first `enable_time` of
    /// Running (N), the part independent of the tensions: the body at rest, untouched, so
    /// only model error acts. Default 10 N; [`crate::runner::default_config`] sets
    /// 0.2 · m g (2 × a 10 % mass error; docs/hardware-checklist.md, "Sensor
    /// plausibility").
    pub wrench_at_enable: f64,
    /// The part of that bound per newton of the load cells' sum Σ|u_meas| (a load-cell
    /// gain error's share). Default 0.06 (2 × a 3 % gain tolerance).
    pub wrench_at_enable_relative: f64,
    /// How long after Running begins `wrench_at_enable` applies (s). Default 0.5 s, law
    /// C's tare window (`taut_core::control::TARE_TIME`).
    pub enable_time: f64,
    /// Reports in a row above either wrench bound. Default 2.
    pub wrench_cycles: u32,
    /// Largest change of one load-cell reading between two reports (N). Default 20 N.
    pub force_step: f64,
    /// A load cell whose readings stay within this band (N)… Default 1 mN.
    pub stuck_band: f64,
    /// …for this many reports… Default 50.
    pub stuck_cycles: u32,
    /// …while the controller's force set-point differs from it by at least this much (N)
    /// is stuck. Default 1 N.
    pub stuck_error: f64,
    /// Drive response: absolute tolerance (m/s). Default 0.02.
    pub drive_tolerance: f64,
    /// Drive response: tolerance relative to the expected speed. Default 0.3.
    pub drive_relative: f64,
    /// Reports in a row outside the tolerance. Default 10.
    pub drive_cycles: u32,
    /// The drives' speed-loop time constant the expected speed follows (s). Default 2 ms.
    pub drive_time_constant: f64,
    /// The drives' acceleration limit the expected speed follows (cable m/s²). Default
    /// 13.09 (the paper robot's 10 000 rpm/s on its 12.5 mm drum).
    pub drive_acceleration: f64,
    /// Largest tracking error of a length coordinate (m). Default 40 mm.
    pub tracking_position: f64,
    /// Largest tracking error of an angle (rad). Default 20° (the paper robot's pitch is
    /// poorly observable: 11° with the sweep's model error).
    pub tracking_angle: f64,
    /// Reports in a row above a tracking bound. Default 10.
    pub tracking_cycles: u32,
    /// Largest difference between a commanded cable speed and its span's planned rate
    /// (m/s). Default 0.5 m/s: the force loop's corrections of the paper scenarios and
    /// their pushes stay below 0.2 m/s; a runaway command (full speed, 2.19 m/s on the
    /// paper robot) is seen in `command_cycles` reports.
    pub command_departure: f64,
    /// Reports in a row above `command_departure`. Default 2.
    pub command_cycles: u32,
    /// How far outside the workspace box the estimate may be (m). Default 0.
    pub workspace_margin: f64,
    /// Largest |angle| of the estimate (rad). Default 30°.
    pub max_angle: f64,
}

impl Default for PlausibilityConfig {
    fn default() -> Self {
        PlausibilityConfig {
            length_tolerance: 10e-3,
            length_cycles: 3,
            length_drift: None,
            encoder_tolerance: 0.5e-3,
            encoder_window: 100,
            wrench_jump: 40.0,
            wrench_force: 50.0,
            wrench_moment: 10.0,
            wrench_at_enable: 10.0,
            wrench_at_enable_relative: 0.06,
            enable_time: taut_core::control::TARE_TIME,
            wrench_cycles: 2,
            force_step: 20.0,
            stuck_band: 1e-3,
            stuck_cycles: 50,
            stuck_error: 1.0,
            drive_tolerance: 0.02,
            drive_relative: 0.3,
            drive_cycles: 10,
            drive_time_constant: 2e-3,
            drive_acceleration: 13.09,
            tracking_position: 0.04,
            tracking_angle: 20f64.to_radians(),
            tracking_cycles: 10,
            command_departure: 0.5,
            command_cycles: 2,
            workspace_margin: 0.0,
            max_angle: 30f64.to_radians(),
        }
    }
}

/// The largest value each plausibility signal reached while the checks were armed (for
/// choosing thresholds and documenting their margins). Lengths m, forces N, speeds m/s,
/// angles rad.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PlausibilityStats {
    /// Reports the checks ran on.
    pub reports: u64,
    /// Largest |length residual|.
    pub length_residual: f64,
    /// Largest |length residual − its value at the end of the enable window| (computed
    /// whether or not the length-drift check is on).
    pub length_drift: f64,
    /// Largest |encoder change − integrated drive speed| (leaky window).
    pub encoder_error: f64,
    /// Largest |r − T̂_d|, force part.
    pub wrench_jump: f64,
    /// Largest |r|, force part.
    pub wrench_force: f64,
    /// Largest moment part of r and of r − T̂_d.
    pub wrench_moment: f64,
    /// Largest |r|, force part, in the first `enable_time` of Running.
    pub wrench_at_enable: f64,
    /// Largest change of a load-cell reading in one report.
    pub force_step: f64,
    /// Longest run of reports of a load cell within the stuck band, counted where the
    /// set-point differed from it by at least `stuck_error`.
    pub stuck_run: u32,
    /// Largest |measured − expected drive speed|.
    pub drive_error: f64,
    /// Largest position tracking error.
    pub position_error: f64,
    /// Largest angle tracking error.
    pub angle_error: f64,
    /// Largest workspace excess (negative: always inside).
    pub workspace_excess: f64,
    /// Largest |angle|.
    pub angle: f64,
    /// Longest run of infeasible redistributions (not a check: the robust mode rides
    /// through seconds of them under model error).
    pub infeasible_run: u32,
    /// Largest |commanded speed − planned span rate| (m/s).
    pub command_departure: f64,
}

/// A plausibility finding, before the supervisor turns it into a [`super::Cause`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Finding {
    Length {
        cable: usize,
        residual: f64,
    },
    LengthDrift {
        cable: usize,
        drift: f64,
    },
    Encoder {
        cable: usize,
        error: f64,
    },
    Wrench {
        residual: f64,
        jump: f64,
        moment: f64,
        at_enable: bool,
    },
    ForceStep {
        cable: usize,
        from: f64,
        to: f64,
    },
    Stuck {
        cable: usize,
        force: f64,
    },
    Drive {
        cable: usize,
        expected: f64,
        measured: f64,
    },
    Tracking {
        position: f64,
        angle: f64,
    },
    Workspace {
        excess: f64,
        angle: f64,
        infeasible: u32,
    },
    Controller {
        status: u8,
    },
    Command {
        cable: usize,
        commanded: f64,
        planned: f64,
    },
}

/// The checks' memory (counters, previous values, latches: each check reports on its
/// rising edge only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Plausibility<const M: usize> {
    primed: bool,
    /// Reports while Running since the checks were armed (saturating).
    running_reports: u32,
    last_force: [f64; M],
    /// Each trusted load cell's change since the last report (N), NaN where there is
    /// none to trust (the first report, an untrusted or non-finite reading, a step above
    /// `force_step`): the stretch rate the tension governor reads
    /// (`Supervisor::measured_span_rates`).
    pub(crate) force_change: [f64; M],
    last_length: [f64; M],
    /// Each cable's length residual at the end of the enable window (NaN until then):
    /// the length-drift check's reference.
    length_baseline: [f64; M],
    last_speed: [f64; M],
    encoder_error: [f64; M],
    expected_speed: [f64; M],
    stuck_low: [f64; M],
    stuck_high: [f64; M],
    stuck_count: [u32; M],
    length_count: [u32; M],
    drift_count: [u32; M],
    drive_count: [u32; M],
    command_count: [u32; M],
    wrench_count: u32,
    tracking_count: u32,
    infeasible_count: u32,
    latch_length: [bool; M],
    latch_drift: [bool; M],
    latch_encoder: [bool; M],
    latch_step: [bool; M],
    latch_stuck: [bool; M],
    latch_drive: [bool; M],
    latch_command: [bool; M],
    latch_wrench: bool,
    latch_tracking: bool,
    latch_workspace: bool,
    latch_controller: bool,
    pub(crate) stats: PlausibilityStats,
}

fn rising(latch: &mut bool, condition: bool) -> bool {
    let r = condition && !*latch;
    *latch = condition;
    r
}

/// A condition that must hold for `cycles` reports in a row: counts the run in `count`
/// (0 when it breaks) and returns the rising edge of "`cycles` in a row" ([`rising`]).
fn persists(count: &mut u32, latch: &mut bool, condition: bool, cycles: u32) -> bool {
    *count = if condition {
        count.saturating_add(1)
    } else {
        0
    };
    rising(latch, *count >= cycles.max(1))
}

/// Norms of the translational part (N) and of the rotational part (N·m).
fn wrench_parts(v: &[f64; 6]) -> (f64, f64) {
    let f = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let m = (v[3] * v[3] + v[4] * v[4] + v[5] * v[5]).sqrt();
    (f, m)
}

/// Whether `v` is past `bound` (NaN counts as past: a value that cannot be judged).
fn exceeds(v: f64, bound: f64) -> bool {
    v.is_nan() || v > bound
}

/// NaN as ∞ (a statistic that saw a non-finite value keeps it).
fn finite_or_inf(v: f64) -> f64 {
    if v.is_nan() { f64::INFINITY } else { v }
}

/// The next expected drive speed: a first-order lag of `tau` towards `sent` over `dt`
/// (exact for a held command), its change limited to `a · dt` (the acceleration limit):
/// the plant's drive model.
fn follow(expected: f64, sent: f64, tau: f64, a: f64, dt: f64) -> f64 {
    let target = sent - (sent - expected) * (-dt / tau.max(1e-9)).exp();
    let step = (target - expected).clamp(-a * dt, a * dt);
    expected + step
}

impl<const M: usize> Plausibility<M> {
    pub(crate) const fn new() -> Self {
        Plausibility {
            primed: false,
            running_reports: 0,
            last_force: [0.0; M],
            force_change: [f64::NAN; M],
            last_length: [0.0; M],
            length_baseline: [f64::NAN; M],
            last_speed: [0.0; M],
            encoder_error: [0.0; M],
            expected_speed: [0.0; M],
            stuck_low: [0.0; M],
            stuck_high: [0.0; M],
            stuck_count: [0; M],
            length_count: [0; M],
            drift_count: [0; M],
            drive_count: [0; M],
            command_count: [0; M],
            wrench_count: 0,
            tracking_count: 0,
            infeasible_count: 0,
            latch_length: [false; M],
            latch_drift: [false; M],
            latch_encoder: [false; M],
            latch_step: [false; M],
            latch_stuck: [false; M],
            latch_drive: [false; M],
            latch_command: [false; M],
            latch_wrench: false,
            latch_tracking: false,
            latch_workspace: false,
            latch_controller: false,
            stats: PlausibilityStats {
                reports: 0,
                length_residual: 0.0,
                length_drift: 0.0,
                encoder_error: 0.0,
                wrench_jump: 0.0,
                wrench_force: 0.0,
                wrench_moment: 0.0,
                wrench_at_enable: 0.0,
                force_step: 0.0,
                stuck_run: 0,
                drive_error: 0.0,
                position_error: 0.0,
                angle_error: 0.0,
                workspace_excess: f64::NEG_INFINITY,
                angle: 0.0,
                infeasible_run: 0,
                command_departure: 0.0,
            },
        }
    }

    /// Forgets the previous report (the checks start over on the next one), keeping the
    /// statistics.
    pub(crate) fn disarm(&mut self) {
        let stats = self.stats;
        *self = Plausibility::new();
        self.stats = stats;
    }

    /// Runs the checks on one report (`running`: all of them; in the hold only those
    /// that need neither the trajectory nor the controller: force step, drive response,
    /// encoder / drive speed): `forces` (the load cells, trusted ones only count),
    /// `measured_speed` (the drives' cable speeds), `sent` (the speeds sent in the last
    /// frame, which the drives followed since), the optional model report; calls `found`
    /// with each finding on its rising edge.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn check(
        &mut self,
        cfg: &PlausibilityConfig,
        period: f64,
        forces: &[f64; M],
        trusted: &[bool; M],
        measured_speed: &[f64; M],
        sent: &[f64; M],
        commanded: &[f64; M],
        model: Option<&ModelReport<M>>,
        running: bool,
        mut found: impl FnMut(Finding),
    ) {
        // The statistics are of Running (the hold's own transients are not the margins).
        let mut scratch = self.stats;
        let stats = if running {
            &mut self.stats
        } else {
            &mut scratch
        };
        stats.reports = stats.reports.saturating_add(1);
        let first = !self.primed;
        self.primed = true;
        // The drives followed what was sent in the last frame.
        for i in 0..M {
            let v = measured_speed[i];
            self.expected_speed[i] = if first {
                if v.is_finite() { v } else { 0.0 }
            } else {
                let s = if sent[i].is_finite() { sent[i] } else { 0.0 };
                follow(
                    self.expected_speed[i],
                    s,
                    cfg.drive_time_constant,
                    cfg.drive_acceleration,
                    period,
                )
            };
        }

        for i in 0..M {
            let f = forces[i];
            let ok = trusted[i] && f.is_finite();
            // Force step.
            let change = if ok && !first && self.last_force[i].is_finite() {
                f - self.last_force[i]
            } else {
                f64::NAN
            };
            let step = if change.is_nan() { 0.0 } else { change.abs() };
            self.force_change[i] = if step <= cfg.force_step {
                change
            } else {
                f64::NAN
            };
            stats.force_step = stats.force_step.max(step);
            if rising(&mut self.latch_step[i], step > cfg.force_step) {
                found(Finding::ForceStep {
                    cable: i,
                    from: self.last_force[i],
                    to: f,
                });
            }

            // Stuck: the readings' range over the run of reports since the band was
            // left, while the controller asks for another force (the force PI then winds
            // up against a reading that does not answer).
            if ok {
                let lo = self.stuck_low[i].min(f);
                let hi = self.stuck_high[i].max(f);
                if first || self.stuck_count[i] == 0 || hi - lo > cfg.stuck_band {
                    self.stuck_low[i] = f;
                    self.stuck_high[i] = f;
                    self.stuck_count[i] = 1;
                } else {
                    self.stuck_low[i] = lo;
                    self.stuck_high[i] = hi;
                    self.stuck_count[i] = self.stuck_count[i].saturating_add(1);
                }
            } else {
                self.stuck_count[i] = 0;
            }
            // (Running only: the hold has no set-points.)
            let asked = match model {
                Some(m) if running => (m.commanded_forces[i] - f).abs(),
                _ => 0.0,
            };
            let stuck_run = if asked >= cfg.stuck_error {
                self.stuck_count[i]
            } else {
                0
            };
            stats.stuck_run = stats.stuck_run.max(stuck_run);
            if rising(
                &mut self.latch_stuck[i],
                stuck_run >= cfg.stuck_cycles.max(1),
            ) {
                found(Finding::Stuck { cable: i, force: f });
            }
            if ok {
                self.last_force[i] = f;
            }

            // Drive response against the model of its speed loop.
            let v = measured_speed[i];
            let expected = self.expected_speed[i];
            let allowed = cfg.drive_tolerance + cfg.drive_relative * expected.abs();
            let excess = if v.is_finite() {
                (v - expected).abs() - allowed
            } else {
                f64::INFINITY
            };
            if !first {
                stats.drive_error = stats.drive_error.max((v - expected).abs());
            }
            if persists(
                &mut self.drive_count[i],
                &mut self.latch_drive[i],
                !first && excess > 0.0,
                cfg.drive_cycles,
            ) {
                found(Finding::Drive {
                    cable: i,
                    expected,
                    measured: v,
                });
            }
        }

        let Some(m) = model else {
            self.last_speed = *measured_speed;
            return;
        };
        // The enable window: the reports before this one cover less than `enable_time`.
        let at_enable = f64::from(self.running_reports) * period < cfg.enable_time;
        let all_trusted = trusted.iter().all(|&t| t);

        for (i, &v) in measured_speed.iter().enumerate() {
            // Encoder against the drive's own speed (trapezoid over the period), summed in
            // a leaky window.
            let l = m.encoder_lengths[i];
            if first {
                self.encoder_error[i] = 0.0;
            } else {
                let travel = 0.5 * (v + self.last_speed[i]) * period;
                let e = (l - self.last_length[i]) - travel;
                let keep = 1.0 - 1.0 / f64::from(cfg.encoder_window.max(1));
                let acc = keep * self.encoder_error[i] + e;
                self.encoder_error[i] = if acc.is_finite() { acc } else { f64::INFINITY };
            }
            self.last_length[i] = l;
            let err = self.encoder_error[i].abs();
            stats.encoder_error = stats.encoder_error.max(err);
            if rising(&mut self.latch_encoder[i], err > cfg.encoder_tolerance) {
                found(Finding::Encoder {
                    cable: i,
                    error: self.encoder_error[i],
                });
            }

            if !running {
                continue;
            }
            // Length consistency.
            let r = m.length_residual[i];
            let big = exceeds(r.abs(), cfg.length_tolerance);
            stats.length_residual = stats.length_residual.max(r.abs());
            if persists(
                &mut self.length_count[i],
                &mut self.latch_length[i],
                big,
                cfg.length_cycles,
            ) {
                found(Finding::Length {
                    cable: i,
                    residual: r,
                });
            }

            // Length drift: the residual's change since the enable window, judged with
            // every load cell trusted (the stretch compensation reads them all through
            // the pose estimate).
            if !(all_trusted && r.is_finite()) {
                continue;
            }
            if at_enable || self.length_baseline[i].is_nan() {
                self.length_baseline[i] = r;
                continue;
            }
            let drift = r - self.length_baseline[i];
            stats.length_drift = stats.length_drift.max(drift.abs());
            let Some(bound) = cfg.length_drift else {
                continue;
            };
            if persists(
                &mut self.drift_count[i],
                &mut self.latch_drift[i],
                drift.abs() > bound,
                cfg.length_cycles,
            ) {
                found(Finding::LengthDrift { cable: i, drift });
            }
        }
        self.last_speed = *measured_speed;
        if !running {
            return;
        }

        // The load cells' wrench: the force part against its bounds, the moment part
        // against its own.
        let mut jump_v = [0.0; 6];
        for (j, v) in jump_v.iter_mut().enumerate() {
            *v = m.residual[j] - m.disturbance_estimate[j];
        }
        let (force, moment) = wrench_parts(&m.residual);
        let (jump_force, jump_moment) = wrench_parts(&jump_v);
        self.running_reports = self.running_reports.saturating_add(1);
        if all_trusted {
            if at_enable {
                stats.wrench_at_enable = stats.wrench_at_enable.max(finite_or_inf(force));
            }
            stats.wrench_force = stats.wrench_force.max(finite_or_inf(force));
            stats.wrench_jump = stats.wrench_jump.max(finite_or_inf(jump_force));
            stats.wrench_moment = stats
                .wrench_moment
                .max(finite_or_inf(moment.max(jump_moment)));
        }
        let bad = all_trusted
            && (exceeds(force, cfg.wrench_force)
                || (at_enable
                    && exceeds(
                        force,
                        cfg.wrench_at_enable
                            + cfg.wrench_at_enable_relative
                                * forces.iter().map(|f| f.abs()).sum::<f64>(),
                    ))
                || exceeds(jump_force, cfg.wrench_jump)
                || exceeds(moment.min(jump_moment), cfg.wrench_moment));
        if persists(
            &mut self.wrench_count,
            &mut self.latch_wrench,
            bad,
            cfg.wrench_cycles,
        ) {
            found(Finding::Wrench {
                residual: force,
                jump: jump_force,
                moment,
                at_enable,
            });
        }

        // Tracking.
        stats.position_error = stats.position_error.max(m.position_error);
        stats.angle_error = stats.angle_error.max(m.angle_error);
        let off = exceeds(m.position_error, cfg.tracking_position)
            || exceeds(m.angle_error, cfg.tracking_angle);
        if persists(
            &mut self.tracking_count,
            &mut self.latch_tracking,
            off,
            cfg.tracking_cycles,
        ) {
            found(Finding::Tracking {
                position: m.position_error,
                angle: m.angle_error,
            });
        }

        // The controller's command against the plan (a non-finite one is the
        // supervisor's command check's).
        for i in 0..M {
            let (v, p) = (commanded[i], m.planned_span_rates[i]);
            if !v.is_finite() {
                continue;
            }
            let departure = (v - p).abs();
            stats.command_departure = stats.command_departure.max(finite_or_inf(departure));
            if persists(
                &mut self.command_count[i],
                &mut self.latch_command[i],
                exceeds(departure, cfg.command_departure),
                cfg.command_cycles,
            ) {
                found(Finding::Command {
                    cable: i,
                    commanded: v,
                    planned: p,
                });
            }
        }

        // The controller's own verdict.
        if rising(&mut self.latch_controller, m.controller_fault.is_some()) {
            found(Finding::Controller {
                status: m.controller_fault.unwrap_or(0),
            });
        }

        // Workspace.
        stats.workspace_excess = stats.workspace_excess.max(m.workspace_excess);
        stats.angle = stats.angle.max(m.angle);
        self.infeasible_count = if m.infeasible {
            self.infeasible_count.saturating_add(1)
        } else {
            0
        };
        stats.infeasible_run = stats.infeasible_run.max(self.infeasible_count);
        let outside =
            exceeds(m.workspace_excess, cfg.workspace_margin) || exceeds(m.angle, cfg.max_angle);
        if rising(&mut self.latch_workspace, outside) {
            found(Finding::Workspace {
                excess: m.workspace_excess,
                angle: m.angle,
                infeasible: self.infeasible_count,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_expected_drive_speed_follows_the_plant_model() {
        // From rest to 0.1 m/s: the acceleration limit (13 m/s²) for the first cycles,
        // then the lag; never past the command.
        let mut v = 0.0;
        let mut trace = Vec::new();
        for _ in 0..40 {
            v = follow(v, 0.1, 2e-3, 13.0, 1e-3);
            trace.push(v);
        }
        assert!((trace[0] - 0.013).abs() < 1e-12);
        assert!(trace.iter().all(|&x| x <= 0.1));
        assert!((trace[39] - 0.1).abs() < 1e-6);
    }

    #[test]
    fn wrench_parts_split_forces_and_moments() {
        assert_eq!(wrench_parts(&[3.0, 0.0, 4.0, 0.0, 2.0, 0.0]), (5.0, 2.0));
    }
}
