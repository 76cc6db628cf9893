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
    /// The parameters in force break [`Params::validate`] (a zero period, pushing cables,
    /// a NaN gain — set through the public field after construction): the controller held
    /// and kept its state; it runs again once they are valid.
    ParamsFault = 5,
    /// A cable length moved more than its drive can wind in the time since the last
    /// accepted sample ([`LENGTH_SPIKE_TOLERANCE`]): a single-sample spike of an encoder.
    /// The sample was rejected: the controller held and kept its state.
    LengthSpike = 6,
    /// A load-cell reading outside `[FORCE_READING_MIN·u_max, FORCE_READING_MAX·u_max]`,
    /// or changed by more than [`FORCE_JUMP`]` · u_max` since the last accepted sample: a
    /// spike. The sample was rejected: the controller held and kept its state.
    ForceSpike = 7,
    /// No pose explains the measured lengths: the forward kinematics' residual exceeds
    /// [`FK_RESIDUAL_MAX`]. The sample was rejected: the controller held and kept its state.
    LengthResidual = 8,
    /// The pose estimate moved more than the body can in the time since the last accepted
    /// sample ([`POSE_JUMP_LENGTH`], [`POSE_JUMP_ANGLE`]). The sample was rejected: the
    /// controller held and kept its state.
    PoseJump = 9,
}

impl Status {
    /// Every status, in code order.
    pub const ALL: [Status; 10] = [
        Status::Ok,
        Status::Infeasible,
        Status::Degenerate,
        Status::InputFault,
        Status::OutputFault,
        Status::ParamsFault,
        Status::LengthSpike,
        Status::ForceSpike,
        Status::LengthResidual,
        Status::PoseJump,
    ];

    /// Whether the step is a fault (the output is a hold, not a command): every status
    /// from [`Status::InputFault`] on.
    pub const fn is_fault(self) -> bool {
        (self as u8) >= (Status::InputFault as u8)
    }

    /// The status of code `code` (`self as u8`), `None` for an unknown code.
    pub const fn from_code(code: u8) -> Option<Status> {
        if (code as usize) < Status::ALL.len() {
            Some(Status::ALL[code as usize])
        } else {
            None
        }
    }

    /// The status's name in logs and CSV files: `ok`, `infeasible`, `degenerate`,
    /// `input-fault`, `output-fault`, `params-fault`, `length-spike`, `force-spike`,
    /// `length-residual`, `pose-jump`.
    pub const fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Infeasible => "infeasible",
            Status::Degenerate => "degenerate",
            Status::InputFault => "input-fault",
            Status::OutputFault => "output-fault",
            Status::ParamsFault => "params-fault",
            Status::LengthSpike => "length-spike",
            Status::ForceSpike => "force-spike",
            Status::LengthResidual => "length-residual",
            Status::PoseJump => "pose-jump",
        }
    }

    /// The status of the generated `plausibility` function's `check` result: 0 none
    /// (`Ok`), 1 [`Status::ForceSpike`], 2 [`Status::LengthSpike`], 3
    /// [`Status::LengthResidual`], 4 [`Status::PoseJump`] (what the cycle holds with).
    pub fn of_check(check: f64) -> Status {
        if check < 0.5 {
            Status::Ok
        } else if check < 1.5 {
            Status::ForceSpike
        } else if check < 2.5 {
            Status::LengthSpike
        } else if check < 3.5 {
            Status::LengthResidual
        } else {
            Status::PoseJump
        }
    }
}

// ---------------------------------------------------------------------------------------
// Plausibility of the measurements (the generated `plausibility` function)
// ---------------------------------------------------------------------------------------
//
// Every control cycle, after the finiteness test and the forward kinematics, the
// generated controller (Rust, interpreted and Structured Text alike) rejects a sample that
// no physical motion explains and holds (zero cable speed, the state kept, the sample not
// accepted), with its own status. "Elapsed" counts the control periods since the last
// accepted sample (1 in normal running; each held cycle adds one, so the sample after a
// rejected one is compared over two periods). The comparisons with the last accepted
// sample are skipped on the first cycle after a reset (there is none); the length residual
// and the pose jump are judged only when every load cell reads at least [`TAUT_READING`]
// (a slack cable's encoder length is longer than its span: no pose need fit the lengths,
// and the fit may jump).
//
// What the bounds must allow, measured every cycle (`tests/plausibility.rs`,
// `measure_what_the_bounds_must_allow`) over the 16 paper scenarios in both modes, nominal
// and 10 samples each of the robustness sweep at ±2 mm and at ±5 mm (and 20 at ±2 mm for
// configuration 1): a length changed by at most 0.63 mm per period; a reading by at most
// 31 N; readings from −0.24 to 335 N (u_max 120 N; the peaks in the paper mode's
// u_min = 0 collapse); with every cable taut the FK residual stayed ≤ 0.1 mm nominal,
// 6.6 mm at ±2 mm and 27 mm at ±5 mm, and the estimate moved by at most 0.3 mm / 5 mrad
// per period nominal, 2.7 mm / 0.28 rad at ±2 mm and 7.6 mm / 0.76 rad at ±5 mm (the
// estimate, not the body: the paper robot's cables nearly pass through the centre of
// mass, its pitch is weakly determined in a plant whose geometry is off); with a slack
// cable (the paper mode's u_min = 0 collapse) the residual reached 130 mm and the pitch
// estimate jumped by 1.35 rad. With the bounds below no check fires in any of these runs:
// the 32 logs of `taut sim --all` and the sweep summaries are byte-identical to those
// without the checks.

/// Length spike: a measured cable length may change by at most
/// `max_cable_speed · period + LENGTH_SPIKE_TOLERANCE` per elapsed period (m): what the
/// drive can wind, plus 1 mm for the encoder quantum and the stretch compensation's share
/// of a force change (measured: at most 0.63 mm per period; the bound is 3.2 mm for the
/// paper robot at 1 ms).
pub const LENGTH_SPIKE_TOLERANCE: f64 = 1e-3;

/// Force spike: a load-cell reading may change by at most `FORCE_JUMP · u_max` since the
/// last accepted sample (measured: 31 N per period with u_max = 120 N, in the collapse of
/// the paper mode with u_min = 0).
pub const FORCE_JUMP: f64 = 1.0;

/// Force spike: the lowest plausible reading, `FORCE_READING_MIN · u_max` (a cable cannot
/// push; a slack cable reads its noise, −0.24 N at worst in the scenarios).
pub const FORCE_READING_MIN: f64 = -1.0;

/// Force spike: the highest plausible reading, `FORCE_READING_MAX · u_max` (measured: 2.8
/// u_max in the paper mode's u_min = 0 collapse with a perturbed plant). A reading above
/// it is a broken load cell or a cable overloaded fivefold: either way a hold.
pub const FORCE_READING_MAX: f64 = 5.0;

/// Length residual: the largest `|l_i(q̂) − l_measured,i|` (m) the forward kinematics may
/// leave, judged with every cable taut (measured: 27 mm in a plant 5 mm off its
/// description). A single cable's error δ leaves about `n_i² δ` (n the unit null vector
/// of Jᵀ; 0.25 δ on the paper robot: the fit absorbs the rest into the pose), so on the
/// first cycle after a reset, with no sample to compare with, a cable reading 0, its
/// negative length or 0.3 m too long is caught, 0.05 m is not (the pitch takes it), and
/// between them it depends on where the four Gauss–Newton steps from the reset pose end;
/// after the first cycle the length spike catches 3.2 mm.
pub const FK_RESIDUAL_MAX: f64 = 0.05;

/// Length residual and pose jump: judged only when every load cell reads at least this
/// (N). A slack cable's encoder length is longer than its span, so no pose need fit the
/// lengths, and the fit may jump (the paper mode's u_min = 0 collapse: residuals up to
/// 130 mm, pitch jumps of 1.35 rad). A load cell that reads below it (broken, or a slack
/// cable) switches the two checks off; the spikes are checked whatever the readings.
pub const TAUT_READING: f64 = 1.0;

/// Pose jump: a length coordinate of the estimate may move by at most
/// `|q̇| · period + POSE_JUMP_LENGTH` per elapsed period (m), q̇ the last accepted rate
/// estimate. The body cannot move that far in a period; the estimate can where the pose is
/// weakly determined by the lengths and the description is off (measured: 7.6 mm per
/// period in the scenarios' plants 5 mm off; 33 and 45 mm on the calibration tour of
/// configuration 1 with A4 moved by (20, −20) and (1.8, −16) mm — the run `taut
/// calibrate` needs, `tests/calibrate_accuracy.rs` — where 20 mm stopped the tour). What
/// it catches: a diverging or wildly wrong estimate (a length 3.2 mm off in a period is
/// the length spike's).
pub const POSE_JUMP_LENGTH: f64 = 0.1;

/// Pose jump: an angle of the estimate may move by at most `|q̇| · period +
/// POSE_JUMP_ANGLE` per elapsed period (rad). The body cannot (from rest the paper robot's
/// pitch moves < 0.4 mrad per period at full cable force); the estimate can, in a plant
/// whose geometry is off (0.76 rad measured), and a robot that tracks must not be stopped
/// for that. What it catches: a jump to another branch (2π) or a diverging estimate.
pub const POSE_JUMP_ANGLE: f64 = core::f64::consts::FRAC_PI_2;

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

// ---------------------------------------------------------------------------------------
// Validation of `Params`
// ---------------------------------------------------------------------------------------

/// Smallest control period [`Params::validate`] accepts (s): 10 µs, below any EtherCAT
/// cycle the runtime can keep.
pub const PERIOD_MIN: f64 = 1e-5;

/// Largest control period [`Params::validate`] accepts (s): 1 s. A cable robot closed at
/// less than 1 Hz is not controlled; the observer and laws are tuned for milliseconds.
pub const PERIOD_MAX: f64 = 1.0;

/// Largest cable force limit [`Params::validate`] accepts (N): 1 MN, beyond any winch.
pub const FORCE_MAX: f64 = 1e6;

/// Largest magnitude of any gain, stiffness, bandwidth or speed in [`Params`]: 1e9 (in
/// the field's own SI unit). The paper's largest gain is ᾱ = 17 000; a value past 1e9 is
/// a typing error whose products overflow long before it means anything.
pub const GAIN_MAX: f64 = 1e9;

/// Largest terminal exponent γ₁ and law-A exponent ρ [`Params::validate`] accepts: 10
/// (the paper's γ₁ is 7/3; `|e|^γ` with a larger exponent under- or overflows for any
/// error that is not close to 1).
pub const EXPONENT_MAX: f64 = 10.0;

/// A [`Params`] field outside its range: which field, which entry, and the rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamsError {
    /// The field of [`Params`] (`"period"`, `"u_min"`, `"alpha"`, …).
    pub field: &'static str,
    /// The entry of a per-coordinate field (0-based), `None` for a scalar.
    pub index: Option<usize>,
    /// The offending value.
    pub value: f64,
    /// The rule it breaks, in words (`"must be at least 0 (cables can only pull)"`).
    pub rule: &'static str,
}

impl core::fmt::Display for ParamsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.field)?;
        if let Some(i) = self.index {
            write!(f, "[{i}]")?;
        }
        write!(f, " = {} {}", self.value, self.rule)
    }
}

impl core::error::Error for ParamsError {}

impl<const N: usize> Params<N> {
    /// Whether [`Params::validate`] accepts these parameters: the same rules, evaluated
    /// together without early exits (every comparison, no error built), so that the
    /// controller can check its parameters every cycle for a few nanoseconds (validate's
    /// first-failure search cost 100–145 ns on the paper robot, loaded machine). `tests`
    /// below check the two agree on every rule's boundary.
    #[inline]
    pub fn is_valid(&self) -> bool {
        // Positive (`zero_ok` false) or non-negative (−0 included), at most GAIN_MAX: two
        // comparisons, false for NaN and ±∞ (as validate's finiteness test).
        let gain =
            |v: f64, zero_ok: bool| (v <= GAIN_MAX) & if zero_ok { v >= 0.0 } else { v > 0.0 };
        let mut ok = (self.period >= PERIOD_MIN)
            & (self.period <= PERIOD_MAX)
            & self.u_min.is_finite()
            & (self.u_min >= 0.0)
            & self.u_max.is_finite()
            & (self.u_max <= FORCE_MAX)
            & (self.u_min < self.u_max)
            & (self.gamma2 > 1.0)
            & (self.gamma2 < 2.0)
            & (self.gamma1 > self.gamma2)
            & (self.gamma1 <= EXPONENT_MAX)
            & (self.rho > 0.0)
            & (self.rho <= EXPONENT_MAX)
            & gain(self.unit, false)
            & gain(self.force_kp, true)
            & gain(self.force_ki, true)
            & gain(self.max_cable_speed, false)
            & (self.slack_floor >= 0.0)
            & (self.slack_floor < self.u_max);
        for k in 0..N {
            ok &= gain(self.alpha[k], false)
                & gain(self.beta[k], false)
                & gain(self.alpha_bar[k], false)
                & gain(self.beta_bar[k], false)
                & gain(self.beta1[k], false)
                & gain(self.beta2[k], false)
                & gain(self.rho_bar[k], true)
                & gain(self.k1[k], false)
                & gain(self.k2[k], false)
                & gain(self.stiffness[k], false)
                & gain(self.damping_ratio[k], true)
                & gain(self.bandwidth[k], false);
        }
        ok
    }

    /// Checks every field against its documented range, the first broken rule or `Ok`:
    ///
    /// - `period` in [[`PERIOD_MIN`], [`PERIOD_MAX`]] s (so never 0: a zero period is a
    ///   controller that silently does nothing);
    /// - `0 ≤ u_min < u_max ≤` [`FORCE_MAX`] (cables can only pull);
    /// - every gain finite and at most [`GAIN_MAX`] in magnitude; `alpha`, `beta`,
    ///   `alpha_bar`, `beta_bar`, `beta1`, `beta2`, `k1`, `k2`, `stiffness`, `bandwidth`
    ///   positive; `rho_bar`, `damping_ratio` at least 0; `1 < gamma2 < 2` and
    ///   `gamma1 > gamma2`; `gamma1` and `rho` in (0, [`EXPONENT_MAX`]]; `unit > 0`;
    /// - `force_kp`, `force_ki` at least 0, `max_cable_speed` positive, `slack_floor` in
    ///   `[0, u_max)`.
    ///
    /// Never panics, allocates nothing (`no_std`). [`Params::is_valid`] is the same test
    /// without the error, for the step.
    pub fn validate(&self) -> Result<(), ParamsError> {
        if self.is_valid() {
            return Ok(());
        }
        self.first_violation()
    }

    /// The first broken rule, in the order [`Params::validate`] documents (`Ok` when none:
    /// exactly when [`Params::is_valid`], which the tests check rule by rule).
    fn first_violation(&self) -> Result<(), ParamsError> {
        let fail = |field, index, value, rule| {
            Err(ParamsError {
                field,
                index,
                value,
                rule,
            })
        };
        if !(self.period >= PERIOD_MIN && self.period <= PERIOD_MAX) {
            return fail(
                "period",
                None,
                self.period,
                "must be in [1e-5, 1] s (10 µs to 1 s)",
            );
        }
        if !(self.u_min.is_finite() && self.u_min >= 0.0) {
            return fail(
                "u_min",
                None,
                self.u_min,
                "must be at least 0 N (cables can only pull)",
            );
        }
        if !(self.u_max.is_finite() && self.u_max <= FORCE_MAX) {
            return fail(
                "u_max",
                None,
                self.u_max,
                "must be finite and at most 1e6 N",
            );
        }
        if self.u_min >= self.u_max {
            return fail("u_min", None, self.u_min, "must be below u_max");
        }
        // Positive (`zero_ok` false) or non-negative, finite, at most GAIN_MAX.
        let check = |field: &'static str, value: f64, index, zero_ok: bool| {
            let ok = value.is_finite()
                && value <= GAIN_MAX
                && (value > 0.0 || (zero_ok && value == 0.0));
            if ok {
                Ok(())
            } else if zero_ok {
                fail(field, index, value, "must be at least 0 and at most 1e9")
            } else {
                fail(field, index, value, "must be positive and at most 1e9")
            }
        };
        for (field, values, zero_ok) in [
            ("alpha", &self.alpha, false),
            ("beta", &self.beta, false),
            ("alpha_bar", &self.alpha_bar, false),
            ("beta_bar", &self.beta_bar, false),
            ("beta1", &self.beta1, false),
            ("beta2", &self.beta2, false),
            ("rho_bar", &self.rho_bar, true),
            ("k1", &self.k1, false),
            ("k2", &self.k2, false),
            ("stiffness", &self.stiffness, false),
            ("damping_ratio", &self.damping_ratio, true),
            ("bandwidth", &self.bandwidth, false),
        ] {
            for (i, &v) in values.iter().enumerate() {
                check(field, v, Some(i), zero_ok)?;
            }
        }
        if !(self.gamma2 > 1.0 && self.gamma2 < 2.0) {
            return fail(
                "gamma2",
                None,
                self.gamma2,
                "must lie strictly between 1 and 2",
            );
        }
        if !(self.gamma1 > self.gamma2 && self.gamma1 <= EXPONENT_MAX) {
            return fail(
                "gamma1",
                None,
                self.gamma1,
                "must be greater than gamma2 and at most 10",
            );
        }
        if !(self.rho > 0.0 && self.rho <= EXPONENT_MAX) {
            return fail("rho", None, self.rho, "must be positive and at most 10");
        }
        check("unit", self.unit, None, false)?;
        check("force_kp", self.force_kp, None, true)?;
        check("force_ki", self.force_ki, None, true)?;
        check("max_cable_speed", self.max_cable_speed, None, false)?;
        if !(self.slack_floor >= 0.0 && self.slack_floor < self.u_max) {
            return fail(
                "slack_floor",
                None,
                self.slack_floor,
                "must be at least 0 N and below u_max",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod params_validate_tests {
    use super::*;

    /// Parameters of the paper's robot (n = 3), as the generated defaults.
    fn paper() -> Params<3> {
        Params {
            law: Law::Integral,
            observer: ObserverInput::Commanded,
            period: 1e-3,
            u_min: 15.0,
            u_max: 120.0,
            alpha: [5.0; 3],
            beta: [1.5; 3],
            alpha_bar: [15000.0, 17000.0, 12.0],
            beta_bar: [12000.0, 15000.0, 10.0],
            beta1: [10.0; 3],
            beta2: [150.0; 3],
            rho_bar: [0.2, 0.002, 0.011],
            gamma1: 7.0 / 3.0,
            gamma2: 5.0 / 3.0,
            k1: [0.5, 0.5, 0.05],
            k2: [5.0, 5.0, 0.5],
            rho: 0.5,
            unit: 1e-3,
            stiffness: [2000.0, 2000.0, 25.0],
            damping_ratio: [1.0; 3],
            bandwidth: [10.0, 10.0, 3.0],
            force_kp: 0.0018,
            force_ki: 0.02,
            max_cable_speed: 2.2,
            slack_floor: 2.0,
        }
    }

    fn error(edit: impl FnOnce(&mut Params<3>)) -> ParamsError {
        let mut p = paper();
        edit(&mut p);
        p.validate().expect_err("must be rejected")
    }

    /// `is_valid` (the step's test) and `first_violation` (the error) agree with every
    /// field, alone, at every boundary value, and on random combinations of them.
    #[test]
    fn is_valid_agrees_with_the_detailed_rules_at_every_boundary() {
        let values = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            -0.0,
            0.0,
            5e-324,
            1e-6,
            PERIOD_MIN,
            0.5,
            1.0,
            1.5,
            5.0 / 3.0,
            2.0,
            2.5,
            EXPONENT_MAX,
            11.0,
            120.0,
            FORCE_MAX,
            GAIN_MAX,
            2e9,
            1e308,
        ];
        type Field = fn(&mut Params<3>) -> &mut f64;
        let fields: [Field; 21] = [
            |p| &mut p.period,
            |p| &mut p.u_min,
            |p| &mut p.u_max,
            |p| &mut p.gamma1,
            |p| &mut p.gamma2,
            |p| &mut p.rho,
            |p| &mut p.unit,
            |p| &mut p.force_kp,
            |p| &mut p.force_ki,
            |p| &mut p.max_cable_speed,
            |p| &mut p.slack_floor,
            |p| &mut p.alpha[0],
            |p| &mut p.beta[1],
            |p| &mut p.alpha_bar[2],
            |p| &mut p.beta_bar[0],
            |p| &mut p.beta1[1],
            |p| &mut p.beta2[2],
            |p| &mut p.rho_bar[0],
            |p| &mut p.k1[1],
            |p| &mut p.k2[2],
            |p| &mut p.damping_ratio[0],
        ];
        let mut checked = (0, 0);
        let mut agree = |p: &Params<3>| {
            assert_eq!(p.is_valid(), p.first_violation().is_ok(), "{p:?}");
            assert_eq!(p.is_valid(), p.validate().is_ok());
            if p.is_valid() {
                checked.0 += 1;
            } else {
                checked.1 += 1;
            }
        };
        for field in fields {
            for &v in &values {
                let mut p = paper();
                *field(&mut p) = v;
                agree(&p);
            }
        }
        for k in [0, 2] {
            for &v in &values {
                let mut p = paper();
                p.stiffness[k] = v;
                p.bandwidth[2 - k] = v;
                agree(&p);
            }
        }
        // Random pairs of fields at boundary values (a fixed LCG: reproducible).
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = |n: usize| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as usize % n
        };
        for _ in 0..20_000 {
            let mut p = paper();
            for _ in 0..2 {
                *fields[next(fields.len())](&mut p) = values[next(values.len())];
            }
            agree(&p);
        }
        assert!(checked.0 > 1000 && checked.1 > 1000, "{checked:?}");
    }

    #[test]
    fn the_paper_parameters_are_valid() {
        assert_eq!(paper().validate(), Ok(()));
        let mut p = paper();
        p.u_min = 0.0;
        p.slack_floor = 0.0;
        p.force_kp = 0.0;
        p.rho_bar = [0.0; 3];
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn pushing_cables_are_rejected() {
        // The example: u_min = -50 gave pushing cables with status Ok.
        let e = error(|p| p.u_min = -50.0);
        assert_eq!((e.field, e.value), ("u_min", -50.0));
        assert!(e.rule.contains("at least 0"));
        assert_eq!(error(|p| p.u_min = 120.0).field, "u_min");
        assert_eq!(error(|p| p.u_max = f64::NAN).field, "u_max");
        assert_eq!(error(|p| p.u_max = 1e7).field, "u_max");
    }

    #[test]
    fn a_period_out_of_range_is_rejected() {
        // The example: period = 0 gave a controller that silently did nothing.
        for bad in [
            0.0,
            -1e-3,
            1e-6,
            2.0,
            1e308,
            f64::NAN,
            f64::INFINITY,
            5e-324,
        ] {
            let e = error(|p| p.period = bad);
            assert_eq!(e.field, "period", "{bad}");
        }
        for good in [PERIOD_MIN, 1e-3, PERIOD_MAX] {
            let mut p = paper();
            p.period = good;
            assert_eq!(p.validate(), Ok(()), "{good}");
        }
    }

    #[test]
    fn non_finite_or_absurd_gains_name_the_field_and_entry() {
        let e = error(|p| p.alpha[2] = 1e308);
        assert_eq!((e.field, e.index), ("alpha", Some(2)));
        let e = error(|p| p.beta2[1] = f64::NAN);
        assert_eq!((e.field, e.index), ("beta2", Some(1)));
        let e = error(|p| p.stiffness[0] = 0.0);
        assert_eq!((e.field, e.index), ("stiffness", Some(0)));
        let e = error(|p| p.damping_ratio[0] = -1.0);
        assert_eq!(e.field, "damping_ratio");
        assert_eq!(error(|p| p.gamma2 = 2.0).field, "gamma2");
        assert_eq!(error(|p| p.gamma1 = 1.5).field, "gamma1");
        assert_eq!(error(|p| p.rho = 0.0).field, "rho");
        assert_eq!(error(|p| p.rho = 11.0).field, "rho");
        assert_eq!(error(|p| p.gamma1 = 1e308).field, "gamma1");
        assert_eq!(error(|p| p.force_ki = -0.1).field, "force_ki");
        assert_eq!(error(|p| p.max_cable_speed = 0.0).field, "max_cable_speed");
        assert_eq!(error(|p| p.slack_floor = 120.0).field, "slack_floor");
        assert_eq!(error(|p| p.unit = f64::INFINITY).field, "unit");
    }

    #[test]
    fn the_error_displays_field_entry_value_and_rule() {
        extern crate std;
        use std::string::ToString;
        let e = error(|p| p.alpha[1] = -2.0);
        assert_eq!(
            e.to_string(),
            "alpha[1] = -2 must be positive and at most 1e9"
        );
    }
}
