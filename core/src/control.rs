//! Types shared by every generated controller: which law runs, and what a step reports.

/// The tracking law a controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Law {
    /// Law B: the integral, chattering-free sliding mode of eqs. (23–33).
    Integral,
    /// Law A: the nonsingular fast terminal sliding mode of eqs. (17–18).
    Terminal,
    /// Law C, taut's robust mode: an admittance layer driven by the observer's
    /// disturbance estimate (compliance as a designed stiffness and damping per
    /// coordinate) on an observer-compensated linear tracking law
    /// (`modelgen/src/control.rs`, docs/compliance.md).
    Compliant,
}

impl Law {
    /// The code the Structured Text `FB_Controller` takes as `nLaw`.
    pub const fn code(self) -> u8 {
        match self {
            Law::Integral => 0,
            Law::Terminal => 1,
            Law::Compliant => 2,
        }
    }
}

/// Which controller a generated module's `params(mode)` sets up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// taut's robust mode: law C with the designed compliance, the observer on the
    /// description's choice of forces, the drive layer's slack floor.
    Robust,
    /// The paper's controller as printed (the description's law B or A, the observer on
    /// the commanded forces, no slack floor), for reproduction.
    Paper,
}

/// Which cable forces the extended-state observer (eq. 14) is fed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObserverInput {
    /// The forces the redistribution commanded in the last cycle (the paper's Fig. 5).
    Commanded,
    /// The load cells of this cycle: the forces that actually acted over the last period.
    Measured,
}

impl ObserverInput {
    /// The value of the generated laws' `observer_measured` argument (1 for measured).
    pub const fn flag(self) -> f64 {
        match self {
            ObserverInput::Commanded => 0.0,
            ObserverInput::Measured => 1.0,
        }
    }
}

/// The tare window of law C (s): for this long after a reset the controller takes the
/// observer's force estimate as the tare F̂₀ (the body at rest: model error such as a
/// wrong mass, not a push), and the compliance then moves with F̂ − F̂₀ only. A push that
/// is already on the body at a reset is tared away with it.
pub const TARE_TIME: f64 = 0.5;

/// Runtime parameters of every generated controller: gains, limits, period and the robust
/// mode's compliance (geometry, mass and inertia are baked into the generated code). One
/// type for every robot, so generic code (the simulator's scenario overrides, a tuning
/// tool) reads and sets them whatever the robot; each generated module gives its
/// description's defaults (`default_params()`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params<const N: usize> {
    /// The tracking law.
    pub law: Law,
    /// Which forces the observer sees.
    pub observer: ObserverInput,
    /// Control period T (s).
    pub period: f64,
    /// Lower cable-force limit u_min (N).
    pub u_min: f64,
    /// Upper cable-force limit u_max (N).
    pub u_max: f64,
    /// α of S (eq. 18).
    pub alpha: [f64; N],
    /// β of S (eq. 18).
    pub beta: [f64; N],
    /// ᾱ of S̄ (eq. 24).
    pub alpha_bar: [f64; N],
    /// β̄ of S̄ (eq. 24).
    pub beta_bar: [f64; N],
    /// Observer gain β₁ (eq. 14).
    pub beta1: [f64; N],
    /// Observer gain β₂ (eq. 14).
    pub beta2: [f64; N],
    /// ρ̄ = ε̄ + γ̄ (eq. 31).
    pub rho_bar: [f64; N],
    /// Terminal exponent γ₁.
    pub gamma1: f64,
    /// Terminal exponent γ₂.
    pub gamma2: f64,
    /// K₁ of law A.
    pub k1: [f64; N],
    /// K₂ of law A.
    pub k2: [f64; N],
    /// Exponent ρ of law A.
    pub rho: f64,
    /// Metres per length unit of the sliding surfaces (1e-3: millimetres).
    pub unit: f64,
    /// Law C: stiffness of the body's designed compliance per coordinate (N/m for
    /// lengths, N·m/rad for angles): under a constant push F the body settles F/K off
    /// the path.
    pub stiffness: [f64; N],
    /// Law C: damping ratio of the compliance (1 = critically damped).
    pub damping_ratio: [f64; N],
    /// Law C: bandwidth of the tracking loop that follows the compliant reference (rad/s).
    pub bandwidth: [f64; N],
    /// Force PI proportional gain ((m/s)/N).
    pub force_kp: f64,
    /// Force PI integral gain ((m/s)/(N·s)).
    pub force_ki: f64,
    /// Cable speed limit (m/s).
    pub max_cable_speed: f64,
    /// Slack floor of the drive layer (N): a cable that reads less is never paid out and
    /// its force set-point is raised to the floor, so encoder lengths stay spans. 0 turns
    /// it off (the paper's drive layer).
    pub slack_floor: f64,
}

/// What a control step did. Read it: anything but [`Status::Ok`] means the output is a
/// fallback or a hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Status {
    /// Every stage succeeded; the forces realise the law's wrench.
    Ok = 0,
    /// The wrench is outside the wrench-feasible set: the forces are the redistribution's
    /// documented fallback (inside `[u_min, u_max]`, wrench not met).
    Infeasible = 1,
    /// J lost rank (or the redistribution could not certify a solution): every cable at
    /// `u_min`.
    Degenerate = 2,
    /// An input was NaN or infinite: the controller held (zero cable speed) and kept its
    /// state.
    InputFault = 3,
    /// A computed quantity was not finite (an input far outside its physical range): the
    /// controller held and kept its state.
    OutputFault = 4,
}

impl Status {
    /// Whether the step is a fault (the output is a hold, not a command).
    pub const fn is_fault(self) -> bool {
        matches!(self, Status::InputFault | Status::OutputFault)
    }
}

/// Whether every entry is finite.
#[inline]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// What the hardware gives a controller each cycle, in SI units (the runtime converts
/// encoder counts, rpm and load-cell values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurements<const M: usize> {
    /// Cable lengths from the motor encoders (m).
    pub lengths: [f64; M],
    /// Cable rates from the motor speeds (m/s).
    pub cable_rates: [f64; M],
    /// Cable forces from the load cells (N).
    pub forces: [f64; M],
}

/// The desired trajectory at one cycle, smooth to the jerk (law B needs x⃛_d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<const N: usize> {
    /// Desired pose x_d (m, rad).
    pub x: [f64; N],
    /// ẋ_d.
    pub xd: [f64; N],
    /// ẍ_d.
    pub xdd: [f64; N],
    /// x⃛_d.
    pub xddd: [f64; N],
}

impl<const N: usize> Reference<N> {
    /// Standing still at `x`.
    pub fn at_rest(x: [f64; N]) -> Self {
        Reference {
            x,
            xd: [0.0; N],
            xdd: [0.0; N],
            xddd: [0.0; N],
        }
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        all_finite(&self.x)
            && all_finite(&self.xd)
            && all_finite(&self.xdd)
            && all_finite(&self.xddd)
    }
}

impl<const M: usize> Measurements<M> {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        all_finite(&self.lengths) && all_finite(&self.cable_rates) && all_finite(&self.forces)
    }
}

/// One control cycle's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<const N: usize, const M: usize> {
    /// Cable speed commands for the drives (m/s, positive pays out).
    pub cable_speed: [f64; M],
    /// Cable forces from the redistribution (N).
    pub forces: [f64; M],
    /// The law's wrench −Jᵀu (N, N·m).
    pub wrench: [f64; N],
    /// Estimated pose from forward kinematics (m, rad).
    pub pose: [f64; N],
    /// Estimated rates (m/s, rad/s).
    pub rate: [f64; N],
    /// The observer's disturbance estimate T̂_d (N, N·m).
    pub disturbance: [f64; N],
    /// What happened. Read it.
    pub status: Status,
}

/// A generated controller with its dimensions in the type: what the runtime and the
/// simulator drive, whatever the robot.
pub trait CableController<const N: usize, const M: usize> {
    /// The parameters in force.
    fn params(&self) -> &Params<N>;

    /// The parameters, to tune between steps.
    fn params_mut(&mut self) -> &mut Params<N>;

    /// The robot's parameters for `mode`, with its description's values.
    fn params_for(&self, mode: Mode) -> Params<N>;

    /// The control period of the parameters in force (s).
    fn period(&self) -> f64;

    /// Restarts with the body at rest at `pose`.
    fn reset(&mut self, pose: [f64; N]);

    /// The current pose estimate.
    fn pose(&self) -> [f64; N];

    /// One control cycle.
    fn step(&mut self, measured: &Measurements<M>, reference: &Reference<N>) -> Output<N, M>;
}

/// Code that works with any controller (generated or interpreted): the registries call
/// [`ControllerVisitor::visit`] with the robot's controller.
pub trait ControllerVisitor {
    /// What the visit returns.
    type Output;

    /// Called with a fresh controller (default parameters).
    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output;
}
