//! The dry run: the real-time loop of taut-runtime ([`Runner`]: the generated controller
//! and the safety supervisor) over the simulated plant ([`SimIo`]) on a simulated clock,
//! along a [`Scenario`] — what `taut run --dry-run` runs, and `taut sim` for a scenario
//! with injected faults ([`supervised`]).

use crate::error::SimError;
use crate::plant::Plant;
use crate::reaction;
use crate::scenario::Scenario;
use crate::sim_io::SimIo;
use taut_core::control::{CableController, ControllerVisitor};
use taut_runtime::error::RunError;
use taut_runtime::log::SimResult;
use taut_runtime::runner::{RunOptions, RunResult, Runner, SimClock};

/// The simulated plant of `scenario` (its plant options, mismatch, disturbances and
/// injected faults) as an [`Io`](taut_runtime::io::Io) at control period `period` (s),
/// the drives emulated as CiA 402 devices that start in switch-on disabled.
pub fn sim_io<const M: usize>(scenario: &Scenario, period: f64) -> Result<SimIo<M>, SimError> {
    sim_io_pretensioned(scenario, period, 0.0)
}

/// [`sim_io`] with the plant pretensioned for a controller whose drive layer keeps every
/// cable at `slack_floor` (N) or more: the plant starts on the static load's forces in
/// `[max(u_min, slack_floor), u_max]`, as an operator pretensions the robot before a
/// supervised run (a floor of 0: [`sim_io`]). The unsupervised closed loop
/// ([`crate::run`]) starts on the run's own limits.
pub fn sim_io_pretensioned<const M: usize>(
    scenario: &Scenario,
    period: f64,
    slack_floor: f64,
) -> Result<SimIo<M>, SimError> {
    let home = scenario.robot.home_coordinates();
    let limits = taut_runtime::runner::planned_limits(scenario.limits, slack_floor);
    let plant = Plant::new(&scenario.robot, &home, limits, &scenario.plant).map_err(|source| {
        SimError::Plant {
            file: scenario.file.clone(),
            source,
        }
    })?;
    Ok(SimIo::new(plant, period, scenario.disturbances.clone()).with_faults(&scenario.faults))
}

/// The pre-motion check of `scenario`'s trajectory against the wrench-feasible workspace
/// ([`crate::trajectory::check_feasible`]): before a closed loop, a dry run and a run on
/// hardware.
pub fn check_trajectory(scenario: &Scenario) -> Result<(), SimError> {
    crate::trajectory::check_feasible(
        &scenario.trajectory,
        &scenario.robot,
        scenario.limits,
        scenario.check_step,
    )
    .map_err(|source| SimError::Trajectory {
        file: scenario.file.clone(),
        source,
    })
}

struct DryRun<'a> {
    scenario: &'a Scenario,
    options: &'a RunOptions,
}

impl ControllerVisitor for DryRun<'_> {
    type Output = Result<RunResult, SimError>;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output {
        let slack_floor = controller.params().slack_floor;
        let runner = Runner::<N, M, C>::new(self.scenario.plan(), controller, self.options)?;
        let period = runner.period();
        let mut io = sim_io_pretensioned::<M>(self.scenario, period, slack_floor)?;
        let mut clock = SimClock::new(runner.config().period_ns);
        let mut result = runner.run(&mut io, &mut clock);
        add_injected(&mut result, self.scenario);
        Ok(result)
    }
}

/// Adds the scenario's injected faults and the reaction to the first one to the run's
/// [`Supervision`](taut_runtime::log::Supervision).
fn add_injected(result: &mut RunResult, scenario: &Scenario) {
    let reaction = scenario
        .faults
        .first()
        .and_then(|f| reaction::of(result, f));
    if let Some(supervision) = result.sim.supervision.as_mut() {
        let cables = &result.sim.log.cables;
        supervision.injected = scenario.faults.iter().map(|f| f.describe(cables)).collect();
        supervision.reaction = reaction;
    }
}

/// `taut sim` of a scenario with injected faults: the dry run with the default options,
/// as a [`SimResult`] whose [`SimResult::supervision`] says what the supervisor did
/// (the log starts with the drives' enable sequence, a few ms; every run of the loop
/// fills it).
pub fn supervised(scenario: &Scenario) -> Result<SimResult, SimError> {
    let result = dry_run(scenario, &RunOptions::default()).map_err(|e| match e {
        SimError::Run(
            e @ (RunError::Supervisor(_)
            | RunError::Bus(_)
            | RunError::Duration(_)
            | RunError::TooLong { .. }),
        ) => SimError::Supervised {
            file: scenario.file.clone(),
            message: e.to_string(),
        },
        other => other,
    })?;
    Ok(result.sim)
}

/// The dry run: the scenario's trajectory checked against the wrench-feasible workspace,
/// then the robot's generated controller (with the scenario's overrides, as `taut sim`)
/// and the supervisor over the simulated plant ([`SimIo`], drives enabled through their
/// CiA 402 sequence), on a simulated clock.
pub fn dry_run(scenario: &Scenario, options: &RunOptions) -> Result<RunResult, SimError> {
    check_trajectory(scenario)?;
    let overrides = scenario.controller_overrides();
    taut_runtime::controllers::dispatch_validated(
        &scenario.robot,
        &overrides,
        DryRun { scenario, options },
    )?
}
