//! What the interpreter needs of a robot: [`ControllerProgram`], its functions as
//! [`Tape`]s in the calling convention of [`SIGNATURES`] and the description's defaults.
//!
//! `taut_modelgen::interpreted::controller_program` builds one from a description in
//! milliseconds, from the very programs the emitters print; this crate only runs it, so
//! the runtime can execute any robot's controller without linking the symbolic engine.

use core::fmt;

use taut_core::control::{Law, Mode, ObserverInput, Params, ParamsError};

use crate::tape::{Tape, TapeError};

/// The size of one argument or result, in terms of the robot's n (coordinates) and m
/// (cables).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// One scalar.
    Scalar,
    /// n scalars.
    N,
    /// m scalars.
    M,
    /// An m × n matrix (J), row-major.
    MxN,
}

impl Dim {
    /// Number of scalars for a robot with `n` coordinates and `m` cables.
    pub const fn len(self, n: usize, m: usize) -> usize {
        match self {
            Dim::Scalar => 1,
            Dim::N => n,
            Dim::M => m,
            Dim::MxN => m * n,
        }
    }
}

/// A generated function as the interpreter calls it: its name, its arguments in order
/// (name and size) and the sizes of its results in order.
#[derive(Clone, Copy, Debug)]
pub struct Signature {
    /// The generated function's name.
    pub name: &'static str,
    /// Arguments: (name, size), in calling order.
    pub args: &'static [(&'static str, Dim)],
    /// Result sizes, in order.
    pub results: &'static [Dim],
}

impl Signature {
    /// Total input scalars.
    pub fn input_len(&self, n: usize, m: usize) -> usize {
        self.args.iter().map(|(_, d)| d.len(n, m)).sum()
    }

    /// Total output scalars.
    pub fn output_len(&self, n: usize, m: usize) -> usize {
        self.results.iter().map(|d| d.len(n, m)).sum()
    }
}

use Dim::{M, MxN, N, Scalar};

/// `fk_step(q, lengths) -> q_next`.
pub const FK_STEP: Signature = Signature {
    name: "fk_step",
    args: &[("q", N), ("lengths", M)],
    results: &[N],
};
/// `velocity(q, ld) -> qd`.
pub const VELOCITY: Signature = Signature {
    name: "velocity",
    args: &[("q", N), ("ld", M)],
    results: &[N],
};
/// `jacobian(q) -> j`.
pub const JACOBIAN: Signature = Signature {
    name: "jacobian",
    args: &[("q", N)],
    results: &[MxN],
};
/// `gravity(q) -> g`.
pub const GRAVITY: Signature = Signature {
    name: "gravity",
    args: &[("q", N)],
    results: &[N],
};
/// `cable_rates(q, qd) -> ld`.
pub const CABLE_RATES: Signature = Signature {
    name: "cable_rates",
    args: &[("q", N), ("qd", N)],
    results: &[M],
};
/// The drive layer: `(cable_speed, pi_next)`.
pub const DRIVE: Signature = Signature {
    name: "drive",
    args: &[
        ("u_s", M),
        ("u_meas", M),
        ("ld_d", M),
        ("pi", M),
        ("force_kp", Scalar),
        ("force_ki", Scalar),
        ("max_cable_speed", Scalar),
        ("period", Scalar),
        ("slack_floor", Scalar),
    ],
    results: &[M, M],
};
/// Law B: `(w, ubar_next, s_bar, j, z1_next, z2_next, disturbance)`.
pub const LAW_INTEGRAL: Signature = Signature {
    name: "law_integral",
    args: &[
        ("q", N),
        ("qd", N),
        ("xd", N),
        ("xd_d", N),
        ("xd_dd", N),
        ("xd_ddd", N),
        ("z1", N),
        ("z2", N),
        ("u_prev", M),
        ("u_meas", M),
        ("observer_measured", Scalar),
        ("beta1", N),
        ("beta2", N),
        ("alpha", N),
        ("beta", N),
        ("gamma1", Scalar),
        ("gamma2", Scalar),
        ("unit", Scalar),
        ("period", Scalar),
        ("alpha_bar", N),
        ("beta_bar", N),
        ("rho_bar", N),
        ("ubar", N),
        ("init", Scalar),
    ],
    results: &[N, N, N, MxN, N, N, N],
};
/// Law A: `(w, s, j, z1_next, z2_next, disturbance)`.
pub const LAW_TERMINAL: Signature = Signature {
    name: "law_terminal",
    args: &[
        ("q", N),
        ("qd", N),
        ("xd", N),
        ("xd_d", N),
        ("xd_dd", N),
        ("xd_ddd", N),
        ("z1", N),
        ("z2", N),
        ("u_prev", M),
        ("u_meas", M),
        ("observer_measured", Scalar),
        ("beta1", N),
        ("beta2", N),
        ("alpha", N),
        ("beta", N),
        ("gamma1", Scalar),
        ("gamma2", Scalar),
        ("unit", Scalar),
        ("period", Scalar),
        ("k1", N),
        ("k2", N),
        ("rho", Scalar),
    ],
    results: &[N, N, MxN, N, N, N],
};
/// Law C: `(w, delta_next, delta_d_next, j, z1_next, z2_next, disturbance, tare_next)`.
pub const LAW_COMPLIANT: Signature = Signature {
    name: "law_compliant",
    args: &[
        ("q", N),
        ("qd", N),
        ("xd", N),
        ("xd_d", N),
        ("xd_dd", N),
        ("z1", N),
        ("z2", N),
        ("u_prev", M),
        ("u_meas", M),
        ("observer_measured", Scalar),
        ("beta1", N),
        ("beta2", N),
        ("period", Scalar),
        ("stiffness", N),
        ("damping_ratio", N),
        ("bandwidth", N),
        ("delta", N),
        ("delta_d", N),
        ("tare", N),
        ("taring", Scalar),
    ],
    results: &[N, N, N, MxN, N, N, N, N],
};
/// Redundancy 1, the weighted fallback: `(u, status)`.
pub const REDISTRIBUTE: Signature = Signature {
    name: "redistribute",
    args: &[("j", MxN), ("w", N), ("u_min", Scalar), ("u_max", Scalar)],
    results: &[M, Scalar],
};
/// Redundancy 1, the closed form: `(u, status)`.
pub const REDISTRIBUTE_CLOSED_FORM: Signature = Signature {
    name: "redistribute_closed_form",
    args: &[("j", MxN), ("w", N), ("u_min", Scalar), ("u_max", Scalar)],
    results: &[M, Scalar],
};

/// The plausibility checks: `(q_branch, check)`.
pub const PLAUSIBILITY: Signature = Signature {
    name: "plausibility",
    args: &[
        ("q", N),
        ("lengths", M),
        ("u_meas", M),
        ("lengths_last", M),
        ("forces_last", M),
        ("q_last", N),
        ("qd_last", N),
        ("xd", N),
        ("first", Scalar),
        ("cycles", Scalar),
        ("period", Scalar),
        ("u_max", Scalar),
        ("max_cable_speed", Scalar),
    ],
    results: &[N, Scalar],
};

/// Every function the interpreter calls (the two redistribution functions only for
/// redundancy 1).
pub const SIGNATURES: &[Signature] = &[
    PLAUSIBILITY,
    FK_STEP,
    VELOCITY,
    JACOBIAN,
    GRAVITY,
    CABLE_RATES,
    DRIVE,
    LAW_INTEGRAL,
    LAW_TERMINAL,
    LAW_COMPLIANT,
    REDISTRIBUTE,
    REDISTRIBUTE_CLOSED_FORM,
];

/// The description's controller defaults, as the generated module's `defaults` holds them
/// (per-coordinate vectors have n elements).
#[derive(Clone, Debug, PartialEq)]
pub struct Defaults {
    /// The description's mode (`[control] mode`).
    pub mode: Mode,
    /// The paper mode's law (B or A).
    pub paper_law: Law,
    /// The robust mode's observer input.
    pub robust_observer: ObserverInput,
    /// The robust mode's slack floor (N).
    pub robust_slack_floor: f64,
    /// Home pose.
    pub home: Vec<f64>,
    /// Control period (s).
    pub period: f64,
    /// Cable-force limits (N).
    pub u_min: f64,
    /// Upper limit (N).
    pub u_max: f64,
    /// α.
    pub alpha: Vec<f64>,
    /// β.
    pub beta: Vec<f64>,
    /// ᾱ.
    pub alpha_bar: Vec<f64>,
    /// β̄.
    pub beta_bar: Vec<f64>,
    /// β₁.
    pub beta1: Vec<f64>,
    /// β₂.
    pub beta2: Vec<f64>,
    /// ρ̄.
    pub rho_bar: Vec<f64>,
    /// K₁.
    pub k1: Vec<f64>,
    /// K₂.
    pub k2: Vec<f64>,
    /// Law C stiffness.
    pub stiffness: Vec<f64>,
    /// Law C damping ratio.
    pub damping_ratio: Vec<f64>,
    /// Law C bandwidth.
    pub bandwidth: Vec<f64>,
    /// γ₁.
    pub gamma1: f64,
    /// γ₂.
    pub gamma2: f64,
    /// ρ.
    pub rho: f64,
    /// Metres per sliding-surface length unit.
    pub unit: f64,
    /// Force PI gains.
    pub force_kp: f64,
    /// Force PI integral gain.
    pub force_ki: f64,
    /// Cable speed limit (m/s).
    pub max_cable_speed: f64,
}

/// The tapes of one robot's controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Tapes {
    /// [`PLAUSIBILITY`].
    pub plausibility: Tape,
    /// [`FK_STEP`].
    pub fk_step: Tape,
    /// [`VELOCITY`].
    pub velocity: Tape,
    /// [`JACOBIAN`].
    pub jacobian: Tape,
    /// [`GRAVITY`].
    pub gravity: Tape,
    /// [`CABLE_RATES`].
    pub cable_rates: Tape,
    /// [`DRIVE`].
    pub drive: Tape,
    /// [`LAW_INTEGRAL`].
    pub law_integral: Tape,
    /// [`LAW_TERMINAL`].
    pub law_terminal: Tape,
    /// [`LAW_COMPLIANT`].
    pub law_compliant: Tape,
    /// Redundancy 1: [`REDISTRIBUTE_CLOSED_FORM`] and [`REDISTRIBUTE`]; otherwise `None`
    /// (the core's active-set solver runs).
    pub redundancy_one: Option<(Tape, Tape)>,
}

/// Why a [`ControllerProgram`] cannot be assembled, or an [`Interpreted`](crate::Interpreted)
/// controller not built.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgramError {
    /// A tape is malformed.
    Tape(TapeError),
    /// A tape does not have the size its signature asks for.
    Size {
        /// The function.
        function: &'static str,
        /// What differs (inputs or outputs).
        what: &'static str,
        /// Expected scalars.
        expected: usize,
        /// Found.
        found: usize,
    },
    /// A per-coordinate default does not have n elements.
    Defaults(&'static str),
    /// The parameters break [`Params::validate`]: the controller is not built.
    Params(ParamsError),
    /// The interpreter has no instance for these dimensions.
    Dimensions {
        /// Coordinates.
        n: usize,
        /// Cables.
        m: usize,
    },
}

impl fmt::Display for ProgramError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProgramError::Tape(e) => write!(f, "{e}"),
            ProgramError::Size {
                function,
                what,
                expected,
                found,
            } => write!(f, "{function}: {found} {what}, expected {expected}"),
            ProgramError::Defaults(name) => write!(f, "default `{name}` has the wrong length"),
            ProgramError::Params(e) => write!(f, "invalid controller parameters: {e}"),
            ProgramError::Dimensions { n, m } => write!(
                f,
                "the interpreter has no controller for n = {n} coordinates and m = {m} cables \
                 (supported: {})",
                crate::dispatch::SUPPORTED
            ),
        }
    }
}

impl std::error::Error for ProgramError {}

impl From<TapeError> for ProgramError {
    fn from(e: TapeError) -> Self {
        ProgramError::Tape(e)
    }
}

/// One robot's controller for the interpreter: see the [module docs](self).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerProgram {
    robot: String,
    n: usize,
    m: usize,
    source_hash: u64,
    fk_iterations: usize,
    weights: Vec<f64>,
    defaults: Defaults,
    tapes: Tapes,
}

impl ControllerProgram {
    /// Assembles a program, checking every tape's size against its signature and the
    /// defaults' lengths against n.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        robot: &str,
        n: usize,
        m: usize,
        source_hash: u64,
        fk_iterations: usize,
        weights: Vec<f64>,
        defaults: Defaults,
        tapes: Tapes,
    ) -> Result<ControllerProgram, ProgramError> {
        let check = |sig: &Signature, tape: &Tape| -> Result<(), ProgramError> {
            let (inputs, outputs) = (sig.input_len(n, m), sig.output_len(n, m));
            if tape.inputs() != inputs {
                return Err(ProgramError::Size {
                    function: sig.name,
                    what: "inputs",
                    expected: inputs,
                    found: tape.inputs(),
                });
            }
            if tape.outputs() != outputs {
                return Err(ProgramError::Size {
                    function: sig.name,
                    what: "outputs",
                    expected: outputs,
                    found: tape.outputs(),
                });
            }
            Ok(())
        };
        check(&PLAUSIBILITY, &tapes.plausibility)?;
        check(&FK_STEP, &tapes.fk_step)?;
        check(&VELOCITY, &tapes.velocity)?;
        check(&JACOBIAN, &tapes.jacobian)?;
        check(&GRAVITY, &tapes.gravity)?;
        check(&CABLE_RATES, &tapes.cable_rates)?;
        check(&DRIVE, &tapes.drive)?;
        check(&LAW_INTEGRAL, &tapes.law_integral)?;
        check(&LAW_TERMINAL, &tapes.law_terminal)?;
        check(&LAW_COMPLIANT, &tapes.law_compliant)?;
        if let Some((closed_form, fallback)) = &tapes.redundancy_one {
            check(&REDISTRIBUTE_CLOSED_FORM, closed_form)?;
            check(&REDISTRIBUTE, fallback)?;
        }
        let d = &defaults;
        let vectors: [(&'static str, &Vec<f64>); 13] = [
            ("home", &d.home),
            ("alpha", &d.alpha),
            ("beta", &d.beta),
            ("alpha_bar", &d.alpha_bar),
            ("beta_bar", &d.beta_bar),
            ("beta1", &d.beta1),
            ("beta2", &d.beta2),
            ("rho_bar", &d.rho_bar),
            ("k1", &d.k1),
            ("k2", &d.k2),
            ("stiffness", &d.stiffness),
            ("damping_ratio", &d.damping_ratio),
            ("bandwidth", &d.bandwidth),
        ];
        if let Some((name, _)) = vectors.iter().find(|(_, v)| v.len() != n) {
            return Err(ProgramError::Defaults(name));
        }
        if weights.len() != n {
            return Err(ProgramError::Defaults("redistribution_weights"));
        }
        Ok(ControllerProgram {
            robot: robot.into(),
            n,
            m,
            source_hash,
            fk_iterations,
            weights,
            defaults,
            tapes,
        })
    }

    /// The robot's name.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Number of generalized coordinates.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of cables.
    pub fn m(&self) -> usize {
        self.m
    }

    /// FNV-1a 64 hash of the description bytes it was built from.
    pub fn source_hash(&self) -> u64 {
        self.source_hash
    }

    /// Gauss–Newton steps of forward kinematics.
    pub fn fk_iterations(&self) -> usize {
        self.fk_iterations
    }

    /// Weights of the redistribution fallback's wrench error.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The description's defaults.
    pub fn defaults(&self) -> &Defaults {
        &self.defaults
    }

    /// The tapes.
    pub fn tapes(&self) -> &Tapes {
        &self.tapes
    }

    /// Total instructions of one robust-mode cycle's tapes (FK counted once per iteration),
    /// for reports.
    pub fn instructions(&self) -> usize {
        let t = &self.tapes;
        t.fk_step.len() * self.fk_iterations
            + t.velocity.len()
            + t.law_compliant.len()
            + t.cable_rates.len()
            + t.drive.len()
            + t.redundancy_one.as_ref().map_or(0, |(c, _)| c.len())
    }

    /// The parameters of `mode` with the description's values, exactly as the generated
    /// module's `params(mode)`; `None` if `N` is not this robot's n.
    pub fn params<const K: usize>(&self, mode: Mode) -> Option<Params<K>> {
        if K != self.n {
            return None;
        }
        let d = &self.defaults;
        let (law, observer, slack_floor) = match mode {
            Mode::Robust => (Law::Compliant, d.robust_observer, d.robust_slack_floor),
            Mode::Paper => (d.paper_law, ObserverInput::Commanded, 0.0),
        };
        let a =
            |v: &[f64]| -> [f64; K] { core::array::from_fn(|k| v.get(k).copied().unwrap_or(0.0)) };
        Some(Params {
            law,
            observer,
            period: d.period,
            u_min: d.u_min,
            u_max: d.u_max,
            alpha: a(&d.alpha),
            beta: a(&d.beta),
            alpha_bar: a(&d.alpha_bar),
            beta_bar: a(&d.beta_bar),
            beta1: a(&d.beta1),
            beta2: a(&d.beta2),
            rho_bar: a(&d.rho_bar),
            gamma1: d.gamma1,
            gamma2: d.gamma2,
            k1: a(&d.k1),
            k2: a(&d.k2),
            rho: d.rho,
            unit: d.unit,
            stiffness: a(&d.stiffness),
            damping_ratio: a(&d.damping_ratio),
            bandwidth: a(&d.bandwidth),
            force_kp: d.force_kp,
            force_ki: d.force_ki,
            max_cable_speed: d.max_cable_speed,
            slack_floor,
        })
    }
}
