//! Which controller runs a robot: its compiled module when that is current, else the
//! interpreter.
//!
//! The runtime does not depend on the generated code: the binary installs the registry of
//! its compiled controllers ([`set_compiled`], [`Compiled`]; the `taut` CLI installs
//! `taut_generated`'s), so an edit of one robot rebuilds that robot's crate and the
//! registry, not the runtime. A description loaded from a file carries the FNV-1a 64 hash
//! of its bytes (`Robot::source_hash`); every generated crate carries the hash of the
//! description it was generated from. [`source`] compares them:
//!
//! - equal: the compiled controller ([`Source::Compiled`]);
//! - different (the description was edited since `taut-gen`), or no module for the name:
//!   the controller interpreted from the description's own IR ([`Source::Interpreted`]),
//!   built in-process by the program builder the binary installed
//!   ([`set_program_builder`]; the `taut` CLI installs the generator's) and cached per
//!   description hash. It is bit-identical to what the compiled code would be after
//!   regenerating and rebuilding (tests/interpreted_controller.rs).
//!
//! Simulation and dry runs take either ([`dispatch`]); a run on hardware takes only a
//! current compiled controller ([`dispatch_compiled`]) and refuses anything else with the
//! commands that fix it.

use std::sync::{Arc, Mutex, OnceLock};

use taut_core::control::{
    CableController, ControllerVisitor, Law, Mode, ObserverInput, ParamsError,
};
use taut_interp::{AnyController, ControllerProgram};
use taut_model::Robot;

use crate::error::RunError;

/// Builds a description's interpreted controller (the generator's
/// `controller_program`), or says why it cannot.
pub type ProgramBuilder = fn(&Robot) -> Result<ControllerProgram, String>;

static BUILDER: OnceLock<ProgramBuilder> = OnceLock::new();

/// The compiled controllers of a binary: what the generated registry (`taut_generated`)
/// offers, as plain functions so the runtime need not depend on it.
#[derive(Clone, Copy, Debug)]
pub struct Compiled {
    /// The description hash the robot called `name` was compiled from (`None`: no
    /// compiled controller of that name).
    pub source_hash: fn(&str) -> Option<u64>,
    /// A fresh controller of the robot called `name`, default parameters.
    pub controller: fn(&str) -> Option<AnyController>,
}

static COMPILED: OnceLock<Compiled> = OnceLock::new();

/// Installs the binary's compiled controllers (first call wins); without them every robot
/// runs interpreted, and runs on hardware are refused.
pub fn set_compiled(compiled: Compiled) {
    let _ = COMPILED.set(compiled);
}

fn compiled_hash(name: &str) -> Option<u64> {
    COMPILED.get().and_then(|c| (c.source_hash)(name))
}

fn compiled_controller(name: &str) -> Option<AnyController> {
    COMPILED.get().and_then(|c| (c.controller)(name))
}
static CACHE: Mutex<Vec<Arc<ControllerProgram>>> = Mutex::new(Vec::new());

/// The command that regenerates and rebuilds the compiled controllers.
pub const REGENERATE: &str =
    "cargo run -p taut-modelgen --bin taut-gen -- --all && cargo build --release";

/// Installs the builder of interpreted controllers (first call wins); without one, robots
/// without a current compiled controller cannot run.
pub fn set_program_builder(builder: ProgramBuilder) {
    let _ = BUILDER.set(builder);
}

/// Why a robot runs interpreted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reason {
    /// No module of that name was generated into this binary.
    NotCompiled,
    /// The module was generated from another version of the description.
    Stale {
        /// Hash the compiled module was generated from.
        compiled: u64,
        /// Hash of the loaded description.
        description: u64,
    },
}

/// Where a robot's controller comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The compiled module, generated from exactly this description.
    Compiled,
    /// The interpreter, for this reason.
    Interpreted(Reason),
}

/// Where `robot`'s controller comes from (see the [module docs](self)).
pub fn source(robot: &Robot) -> Source {
    match compiled_hash(&robot.name) {
        Some(h) if h == robot.source_hash => Source::Compiled,
        Some(compiled) => Source::Interpreted(Reason::Stale {
            compiled,
            description: robot.source_hash,
        }),
        None => Source::Interpreted(Reason::NotCompiled),
    }
}

impl std::fmt::Display for Reason {
    /// The reason as a predicate of "robot `name`": "has no compiled controller …".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reason::NotCompiled => write!(f, "has no compiled controller in this binary"),
            Reason::Stale {
                compiled,
                description,
            } => write!(
                f,
                "has a stale compiled controller (generated from fnv1a64 {compiled:016x}, the \
                 description is {description:016x})"
            ),
        }
    }
}

/// The one-line notice for a robot that runs interpreted (`None` when compiled).
pub fn notice(robot: &Robot) -> Option<String> {
    match source(robot) {
        Source::Compiled => None,
        Source::Interpreted(reason) => Some(format!(
            "note: robot `{}` {reason}: running its controller interpreted from the \
             description (bit-identical; to compile it: {REGENERATE})",
            robot.name
        )),
    }
}

/// Why a run on hardware must not start with `robot` (`None`: its compiled controller is
/// current). [`dispatch_compiled`] refuses with it; the CLI asks before it touches the
/// hardware file or the network.
pub fn hardware_refusal(robot: &Robot) -> Option<ControllerError> {
    match source(robot) {
        Source::Compiled => None,
        Source::Interpreted(reason) => Some(ControllerError::NotForHardware {
            robot: robot.name.clone(),
            reason,
        }),
    }
}

/// Why no controller can run.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// No compiled controller and no builder installed.
    #[error(
        "no generated controller for robot `{0}` and no interpreter in this program: add its \
         description to robots/ and run `{REGENERATE}`"
    )]
    Unavailable(String),
    /// The interpreter cannot build this robot's controller.
    #[error("robot `{robot}`: no interpreted controller: {message}")]
    Interpreter {
        /// The robot.
        robot: String,
        /// Why.
        message: String,
    },
    /// A hardware run refuses a robot without a current compiled controller.
    #[error(
        "robot `{robot}` {reason}: a run on hardware uses only a current compiled controller \
         (simulation and `--dry-run` use the interpreter); regenerate and rebuild: \
         {REGENERATE}"
    )]
    NotForHardware {
        /// The robot.
        robot: String,
        /// Why its compiled controller cannot run.
        reason: Reason,
    },
}

/// The interpreted program of `robot`, built on first use and cached by description hash.
pub fn program(robot: &Robot) -> Result<Arc<ControllerProgram>, ControllerError> {
    let builder = BUILDER
        .get()
        .ok_or_else(|| ControllerError::Unavailable(robot.name.clone()))?;
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = cache
        .iter()
        .find(|p| p.source_hash() == robot.source_hash && p.robot() == robot.name)
    {
        return Ok(Arc::clone(p));
    }
    let program = Arc::new(
        builder(robot).map_err(|message| ControllerError::Interpreter {
            robot: robot.name.clone(),
            message,
        })?,
    );
    cache.push(Arc::clone(&program));
    Ok(program)
}

/// Calls `visitor` with `robot`'s controller (compiled if current, else interpreted), its
/// parameters overridden by `overrides`.
pub fn dispatch<V: ControllerVisitor>(
    robot: &Robot,
    overrides: &ControllerOverrides,
    visitor: V,
) -> Result<V::Output, ControllerError> {
    let visitor = WithOverrides { overrides, visitor };
    if source(robot) == Source::Compiled {
        // `source` found the robot, so the registry has it (unless its dimensions are
        // outside the dispatch's, which the generator's tests rule out).
        return compiled_controller(&robot.name)
            .map(|c| c.visit(visitor))
            .ok_or_else(|| ControllerError::Unavailable(robot.name.clone()));
    }
    let program = program(robot)?;
    AnyController::interpreted(program)
        .map(|c| c.visit(visitor))
        .map_err(|e| ControllerError::Interpreter {
            robot: robot.name.clone(),
            message: e.to_string(),
        })
}

/// [`dispatch`] for a run on hardware: only a current compiled controller.
pub fn dispatch_compiled<V: ControllerVisitor>(
    robot: &Robot,
    overrides: &ControllerOverrides,
    visitor: V,
) -> Result<V::Output, ControllerError> {
    if let Some(refusal) = hardware_refusal(robot) {
        return Err(refusal);
    }
    compiled_controller(&robot.name)
        .map(|c| c.visit(WithOverrides { overrides, visitor }))
        .ok_or_else(|| ControllerError::Unavailable(robot.name.clone()))
}

/// Calls `visitor` with robot `robot`'s controller (compiled when current, else
/// interpreted: [`dispatch`]) with `overrides` applied to its parameters (every
/// robot: the parameters are one type, [`taut_core::control::Params`]).
pub fn dispatch_validated<V: ControllerVisitor>(
    robot: &Robot,
    overrides: &ControllerOverrides,
    visitor: V,
) -> Result<V::Output, RunError> {
    // The parameters after the overrides first, validated (`Params::validate`): an error
    // instead of a silently broken controller; then the run itself.
    dispatch(robot, overrides, ValidateParams)?.map_err(|source| RunError::Params { source })?;
    Ok(dispatch(robot, overrides, visitor)?)
}

/// A visitor that only checks the controller's parameters (after [`WithOverrides`]).
pub struct ValidateParams;

impl ControllerVisitor for ValidateParams {
    type Output = Result<(), taut_core::control::ParamsError>;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output {
        controller.params().validate()
    }
}

/// A visitor that applies overrides to the controller before handing it on. Parameters
/// that the overrides make invalid are refused by [`dispatch_validated`] before any run
/// ([`ValidateParams`]).
pub struct WithOverrides<'a, V> {
    /// The overrides.
    pub overrides: &'a ControllerOverrides,
    /// The visitor handed the overridden controller.
    pub visitor: V,
}

impl<V: ControllerVisitor> ControllerVisitor for WithOverrides<'_, V> {
    type Output = V::Output;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        mut controller: C,
    ) -> Self::Output {
        // An error leaves the overridden (invalid) parameters in place, so that
        // `ValidateParams` sees and reports them; `dispatch_validated` never runs past it.
        let _checked = self.overrides.apply(&mut controller);
        self.visitor.visit(controller)
    }
}

/// Controller parameters a scenario sets instead of the generated defaults.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControllerOverrides {
    /// The mode whose parameters the others start from (the description's by default).
    pub mode: Option<Mode>,
    /// Lower force limit u_min (N).
    pub u_min: Option<f64>,
    /// Upper force limit u_max (N).
    pub u_max: Option<f64>,
    /// The tracking law.
    pub law: Option<Law>,
    /// Force PI proportional gain ((m/s)/N).
    pub force_kp: Option<f64>,
    /// Force PI integral gain ((m/s)/(N·s)).
    pub force_ki: Option<f64>,
    /// Control period (s).
    pub period: Option<f64>,
    /// Law C's stiffness per coordinate, SI (N/m, N·m/rad).
    pub stiffness: Option<Vec<f64>>,
    /// Law C's damping ratio per coordinate.
    pub damping_ratio: Option<Vec<f64>>,
    /// Law C's tracking bandwidth per coordinate (rad/s).
    pub bandwidth: Option<Vec<f64>>,
    /// The drive layer's slack floor (N).
    pub slack_floor: Option<f64>,
    /// Which forces the observer sees.
    pub observer: Option<ObserverInput>,
}

impl ControllerOverrides {
    /// Whether nothing is overridden.
    pub fn is_empty(&self) -> bool {
        *self == ControllerOverrides::default()
    }

    /// Sets `controller`'s parameters: those of [`Self::mode`] (when given), then every
    /// other override, then checks the result with
    /// [`Params::validate`](taut_core::control::Params::validate). On an error the
    /// parameters stay as set, for the caller to report (the simulator's and the dry
    /// run's dispatch refuses to run them). Vectors of the wrong length (checked when the
    /// scenario is loaded) are ignored.
    pub fn apply<const N: usize, const M: usize, C: CableController<N, M>>(
        &self,
        controller: &mut C,
    ) -> Result<(), ParamsError> {
        self.set(controller);
        controller.params().validate()
    }

    fn set<const N: usize, const M: usize, C: CableController<N, M>>(&self, controller: &mut C) {
        if let Some(mode) = self.mode {
            *controller.params_mut() = controller.params_for(mode);
        }
        let p = controller.params_mut();
        let set = |target: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *target = v;
            }
        };
        set(&mut p.u_min, self.u_min);
        set(&mut p.u_max, self.u_max);
        set(&mut p.force_kp, self.force_kp);
        set(&mut p.force_ki, self.force_ki);
        set(&mut p.period, self.period);
        set(&mut p.slack_floor, self.slack_floor);
        if let Some(law) = self.law {
            p.law = law;
        }
        if let Some(observer) = self.observer {
            p.observer = observer;
        }
        for (target, v) in [
            (&mut p.stiffness, &self.stiffness),
            (&mut p.damping_ratio, &self.damping_ratio),
            (&mut p.bandwidth, &self.bandwidth),
        ] {
            if let Some(v) = v.as_deref().and_then(|v| <[f64; N]>::try_from(v).ok()) {
                *target = v;
            }
        }
    }
}
