//! The closed loop: a generated controller driving the simulated plant along a scenario.
//!
//! Each control period T (the controller's `Params::period`, 1 ms for the paper's robot):
//!
//! 1. read the plant's sensors into [`Measurements`] (encoder lengths, drive speeds, load
//!    cells), optionally correcting the lengths for stretch
//!    ([`Sensing`](crate::scenario::Sensing));
//! 2. sample the trajectory at t as the [`Reference`] (pose, velocity, acceleration, jerk
//!    of the active coordinates);
//! 3. call [`CableController::step`] — generic over the robot: its compiled controller when
//!    current, else the interpreted one ([`taut_runtime::controllers`]), through a
//!    [`ControllerVisitor`];
//! 4. convert the cable speed commands (m/s, positive pays out) to motor speed commands,
//!    `ω_cmd = v / effective_radius · gear_ratio`, and hold them (zero-order hold) while
//!    the plant integrates T in steps of at most [`PlantOptions::step`](crate::plant::PlantOptions);
//! 5. log the cycle and count events.
//!
//! The command computed from the sensors at t acts from t on (no extra transport delay).
//!
//! Metrics follow the paper's Tables II–V: per coordinate the maximum |error| and the RMSE
//! of `error = true pose − desired pose` (what the laser tracker measured against the
//! plan), lengths in mm, angles in degrees; and the smallest and largest true cable
//! tension over the run (every plant step). The log and the metrics are taut-runtime's
//! ([`taut_runtime::log`]): the real-time loop records the same.

use crate::error::SimError;
use crate::plant::{Plant, StepFlags};
use crate::scenario::Scenario;
use std::path::Path;
use taut_core::control::{CableController, ControllerVisitor, Measurements, Reference, Status};
use taut_runtime::error::RunError;
use taut_runtime::log::{Events, Log, Metrics, SimResult, law_name};
use taut_runtime::sensing::StretchCompensation;

/// Loads the scenario at `path` and runs it.
pub fn run_scenario(path: &Path) -> Result<SimResult, SimError> {
    let scenario = Scenario::load(path)?;
    run(&scenario)
}

/// Runs a loaded scenario: checks its trajectory against the wrench-feasible workspace,
/// builds the plant and the robot's generated controller (with the scenario's overrides),
/// and closes the loop for [`Scenario::duration`] seconds.
///
/// A scenario with injected faults (`[[fault]]`) runs **supervised**: the loop of
/// `taut run --dry-run` ([`crate::dry_run::dry_run`]: the safety supervisor, its checks,
/// hold and disable, the drives' enable sequence first), so that what detects a fault and
/// what the hold does shows; [`SimResult::supervision`] says it.
pub fn run(scenario: &Scenario) -> Result<SimResult, SimError> {
    if !scenario.faults.is_empty() {
        return crate::dry_run::supervised(scenario);
    }
    crate::dry_run::check_trajectory(scenario)?;
    let overrides = scenario.controller_overrides();
    taut_runtime::controllers::dispatch_validated(
        &scenario.robot,
        &overrides,
        ClosedLoop { scenario },
    )?
}

struct ClosedLoop<'a> {
    scenario: &'a Scenario,
}

impl ControllerVisitor for ClosedLoop<'_> {
    type Output = Result<SimResult, SimError>;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output {
        simulate::<N, M, C>(self.scenario, controller)
    }
}

/// The closed loop with a controller of known dimensions.
fn simulate<const N: usize, const M: usize, C: CableController<N, M>>(
    scenario: &Scenario,
    mut controller: C,
) -> Result<SimResult, SimError> {
    let robot = &scenario.robot;
    if robot.n() != N || robot.m() != M {
        return Err(RunError::Dimensions {
            robot: robot.name.clone(),
            n: N,
            m: M,
            n_description: robot.n(),
            m_description: robot.m(),
        }
        .into());
    }
    let active = robot.dof.active();
    let home = robot.home_coordinates();
    let home_q: [f64; N] = core::array::from_fn(|k| home[k]);
    let mut plant =
        Plant::new(robot, &home, scenario.limits, &scenario.plant).map_err(|source| {
            SimError::Plant {
                file: scenario.file.clone(),
                source,
            }
        })?;
    controller.reset(home_q);

    let period = controller.period();
    let substeps = ((period / scenario.plant.step) * (1.0 - 1e-12))
        .ceil()
        .max(1.0) as usize;
    let h = period / substeps as f64;
    let cycles = (scenario.duration / period).round() as usize;
    let drive = plant.robot().drive;
    let to_motor = drive.gear_ratio / drive.effective_radius();

    let mut log = Log::preallocated(robot, cycles);

    let mut events = Events {
        slack_cycles_per_cable: vec![0; M],
        ..Events::default()
    };
    let (mut force_min, mut force_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut cmd_min, mut cmd_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut measured = Measurements {
        lengths: [0.0; M],
        cable_rates: [0.0; M],
        forces: [0.0; M],
    };
    let mut motor = [0.0; M];
    let ea = robot.cable_stiffness;
    let mut stretch: Option<StretchCompensation<M>> = None;
    let mut td = vec![0.0; N];
    log.encoder_zero
        .extend((0..M).map(|i| plant.encoder_zero(i)));

    for k in 0..cycles {
        let t = k as f64 * period;
        plant.read_sensors(
            &mut measured.lengths,
            &mut measured.cable_rates,
            &mut measured.forces,
        );
        log.encoder_length.extend_from_slice(&measured.lengths);
        if scenario.sensing.stretch_compensation {
            // The encoders were zeroed at home under the first load-cell readings.
            stretch
                .get_or_insert_with(|| {
                    StretchCompensation::zeroed_at(measured.lengths, measured.forces, ea)
                })
                .apply(&mut measured.lengths, &measured.forces);
        }
        let point = scenario.trajectory.sample(t);
        let (x, xd, xdd, xddd) = point.restrict::<N>(active);
        let reference = Reference { x, xd, xdd, xddd };
        let out = controller.step(&measured, &reference);
        for (w, v) in motor.iter_mut().zip(&out.cable_speed) {
            *w = v * to_motor;
        }

        // Log the cycle (state at t, what the controller saw and decided).
        let push = scenario.disturbance_at(t, &plant.pose());
        log.time.push(t);
        log.pose.extend_from_slice(plant.q());
        log.desired.extend_from_slice(&x);
        log.estimated.extend_from_slice(&out.pose);
        log.tension.extend_from_slice(plant.tensions());
        log.commanded_force.extend_from_slice(&out.forces);
        log.measured_force.extend_from_slice(&measured.forces);
        log.cable_speed.extend_from_slice(&out.cable_speed);
        log.wrench.extend_from_slice(&out.wrench);
        log.disturbance.extend(active.iter().map(|&c| push[c]));
        log.disturbance_estimate.extend_from_slice(&out.disturbance);
        log.status.push(out.status as u8);

        match out.status {
            Status::Ok => {}
            Status::Infeasible => {
                events.infeasible_cycles += 1;
                events.first_infeasible.get_or_insert(t);
            }
            Status::Degenerate => events.degenerate_cycles += 1,
            _ => {
                events.fault_cycles += 1;
                events.first_fault.get_or_insert(t);
            }
        }
        if !out.status.is_fault() {
            for &u in &out.forces {
                cmd_min = cmd_min.min(u);
                cmd_max = cmd_max.max(u);
            }
        }

        // Zero-order hold over the period.
        let mut flags = StepFlags::default();
        for s in 0..substeps {
            let ts = t + s as f64 * h;
            let push = scenario.disturbance_at(ts, &plant.pose());
            for (d, &c) in td.iter_mut().zip(active) {
                *d = -push[c]; // eq. (5): T_d on the left-hand side
            }
            flags = flags.merge(plant.step_by(h, &motor, &td));
            for &u in plant.tensions() {
                force_min = force_min.min(u);
                force_max = force_max.max(u);
            }
        }
        if !plant.is_finite() {
            return Err(SimError::Diverged { time: t + period });
        }
        events.cycles += 1;
        if flags.slack != 0 {
            events.slack_cycles += 1;
            events.first_slack.get_or_insert(t);
            for (i, c) in events.slack_cycles_per_cable.iter_mut().enumerate() {
                if flags.slack & (1 << i) != 0 {
                    *c += 1;
                }
            }
        }
        if flags.speed_saturated != 0 {
            events.speed_saturation_cycles += 1;
        }
        if flags.acceleration_saturated != 0 {
            events.acceleration_saturation_cycles += 1;
        }
    }

    let (errors, samples) = log.errors(scenario.metrics_from);
    let finite_or_nan = |v: f64| if v.is_finite() { v } else { f64::NAN };
    let metrics = Metrics {
        errors,
        force_min: finite_or_nan(force_min),
        force_max: finite_or_nan(force_max),
        commanded_force_min: finite_or_nan(cmd_min),
        commanded_force_max: finite_or_nan(cmd_max),
        from: scenario.metrics_from,
        samples,
    };
    Ok(SimResult {
        scenario: scenario.name.clone(),
        robot: robot.name.clone(),
        trajectory: scenario.trajectory.description.clone(),
        limits: (scenario.limits.u_min, scenario.limits.u_max),
        law: law_name(controller.params().law).to_string(),
        metrics,
        events,
        supervision: None,
        log,
    })
}
