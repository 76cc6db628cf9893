//! Types shared by every generated controller: which law runs, and what a step reports.

/// The tracking law a controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Law {
    /// Law B: the integral, chattering-free sliding mode of eqs. (23–33).
    Integral,
    /// Law A: the nonsingular fast terminal sliding mode of eqs. (17–18).
    Terminal,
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
    /// The robot's runtime parameters (gains, limits, period).
    type Params: Copy;

    /// The parameters in force.
    fn params(&self) -> &Self::Params;

    /// The parameters, to tune between steps.
    fn params_mut(&mut self) -> &mut Self::Params;

    /// The control period of the parameters in force (s).
    fn period(&self) -> f64;

    /// Restarts with the body at rest at `pose`.
    fn reset(&mut self, pose: [f64; N]);

    /// The current pose estimate.
    fn pose(&self) -> [f64; N];

    /// One control cycle.
    fn step(&mut self, measured: &Measurements<M>, reference: &Reference<N>) -> Output<N, M>;
}

/// Code that works with any generated controller: the registry calls
/// [`ControllerVisitor::visit`] with the robot's controller and model.
pub trait ControllerVisitor {
    /// What the visit returns.
    type Output;

    /// Called with a fresh controller (default parameters) and the robot's model.
    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
        model: &'static dyn crate::model::RobotModel,
    ) -> Self::Output;
}
