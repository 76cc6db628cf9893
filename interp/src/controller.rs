//! [`Interpreted`]: a robot's controller run from its [`ControllerProgram`].
//!
//! The cycle is the generated `Controller::step` (templates/rust/controller.rs.txt)
//! statement for statement: the parameters' validation, the finiteness test, forward
//! kinematics, the plausibility checks, velocity estimate, the law of
//! `params.law`, redistribution (closed form with the weighted fallback for redundancy 1,
//! the core's active-set solver otherwise), cable rates of the tracked reference, the drive
//! layer, the finiteness checks and the state update. Each generated function is a
//! [`Tape`](crate::Tape) evaluated with the same floating-point operations in the same
//! order, so the outputs are bit-identical to the compiled controller's (tested over
//! closed-loop runs of every robot in `robots/`).

use std::sync::Arc;

use taut_core::control::{
    CableController, Law, Measurements, Mode, Output, Params, Reference, Status, TARE_TIME,
    all_finite,
};
use taut_core::redistribution::{self, ActiveSet};

use crate::program::{ControllerProgram, ProgramError};
use crate::tape::Tape;

/// Scratch space of the interpreter: argument and result buffers and the tape's values,
/// sized on construction so a step never allocates.
#[derive(Clone, Debug, Default)]
struct Scratch {
    input: Vec<f64>,
    values: Vec<f64>,
    out: Vec<f64>,
}

impl Scratch {
    /// Calls `tape` with the concatenation of `args`; the results are in `self.out`.
    fn call(&mut self, tape: &Tape, args: &[&[f64]]) {
        self.input.clear();
        for a in args {
            self.input.extend_from_slice(a);
        }
        self.out.clear();
        self.out.resize(tape.outputs(), f64::NAN);
        tape.eval(&self.input, &mut self.values, &mut self.out);
    }
}

/// Reads consecutive results out of a call's output buffer.
struct Results<'a> {
    out: &'a [f64],
    at: usize,
}

impl Results<'_> {
    fn next(&mut self) -> f64 {
        let v = self.out.get(self.at).copied().unwrap_or(f64::NAN);
        self.at += 1;
        v
    }

    fn vector<const K: usize>(&mut self) -> [f64; K] {
        core::array::from_fn(|_| self.next())
    }

    fn matrix<const R: usize, const C: usize>(&mut self) -> [[f64; C]; R] {
        core::array::from_fn(|_| self.vector::<C>())
    }
}

fn results(out: &[f64]) -> Results<'_> {
    Results { out, at: 0 }
}

/// A robot's controller interpreted from its [`ControllerProgram`]; `N` coordinates, `M`
/// cables. Behaves exactly like the generated `Controller` of the same description.
#[derive(Clone, Debug)]
pub struct Interpreted<const N: usize, const M: usize> {
    program: Arc<ControllerProgram>,
    /// The parameters in force; change them between steps to tune online.
    pub params: Params<N>,
    weights: [f64; N],
    home: [f64; N],
    pose: [f64; N],
    rate: [f64; N],
    lengths_last: [f64; M],
    forces_last: [f64; M],
    stale: f64,
    z1: [f64; N],
    z2: [f64; N],
    ubar: [f64; N],
    delta: [f64; N],
    delta_d: [f64; N],
    tare: [f64; N],
    since_reset: f64,
    forces: [f64; M],
    pi: [f64; M],
    first: bool,
    active_set: ActiveSet<M>,
    scratch: Scratch,
}

impl<const N: usize, const M: usize> Interpreted<N, M> {
    /// The controller at the home pose with the description's default parameters; an error
    /// if `N`, `M` are not the program's dimensions or the defaults break
    /// [`Params::validate`].
    pub fn new(program: Arc<ControllerProgram>) -> Result<Self, ProgramError> {
        let mode = program.defaults().mode;
        let params = program.params::<N>(mode);
        Self::build(program, params)
    }

    /// The controller at the home pose with `params`; an error if `N`, `M` are not the
    /// program's dimensions or `params` break [`Params::validate`] (as the generated
    /// `Controller::new`).
    pub fn with_params(
        program: Arc<ControllerProgram>,
        params: Params<N>,
    ) -> Result<Self, ProgramError> {
        Self::build(program, Some(params))
    }

    fn build(
        program: Arc<ControllerProgram>,
        params: Option<Params<N>>,
    ) -> Result<Self, ProgramError> {
        let (n, m) = (program.n(), program.m());
        let params = match params {
            Some(p) if n == N && m == M => p,
            _ => return Err(ProgramError::Dimensions { n, m }),
        };
        params.validate().map_err(ProgramError::Params)?;
        let weights: [f64; N] = core::array::from_fn(|k| program.weights()[k]);
        let home: [f64; N] = core::array::from_fn(|k| program.defaults().home[k]);
        let t = program.tapes();
        let mut all = vec![
            &t.plausibility,
            &t.fk_step,
            &t.velocity,
            &t.jacobian,
            &t.gravity,
            &t.cable_rates,
            &t.drive,
            &t.law_integral,
            &t.law_terminal,
            &t.law_compliant,
        ];
        if let Some((c, f)) = &t.redundancy_one {
            all.extend([c, f]);
        }
        let scratch = Scratch {
            input: Vec::with_capacity(all.iter().map(|t| t.inputs()).max().unwrap_or(0)),
            values: vec![0.0; all.iter().map(|t| t.len()).max().unwrap_or(0)],
            out: Vec::with_capacity(all.iter().map(|t| t.outputs()).max().unwrap_or(0)),
        };
        let mut controller = Interpreted {
            program,
            params,
            weights,
            home,
            pose: home,
            rate: [0.0; N],
            lengths_last: [0.0; M],
            forces_last: [0.0; M],
            stale: 0.0,
            z1: [0.0; N],
            z2: [0.0; N],
            ubar: [0.0; N],
            delta: [0.0; N],
            delta_d: [0.0; N],
            tare: [0.0; N],
            since_reset: 0.0,
            forces: [0.0; M],
            pi: [0.0; M],
            first: true,
            active_set: ActiveSet::default(),
            scratch,
        };
        controller.reset(home);
        Ok(controller)
    }

    /// The program it runs.
    pub fn program(&self) -> &Arc<ControllerProgram> {
        &self.program
    }

    /// The home pose of the description.
    pub fn home(&self) -> [f64; N] {
        self.home
    }

    /// Restarts at `pose`, as the generated `Controller::reset`.
    pub fn reset(&mut self, pose: [f64; N]) {
        self.pose = pose;
        self.rate = [0.0; N];
        self.stale = 0.0;
        self.z1 = [0.0; N];
        self.z2 = [0.0; N];
        self.ubar = [0.0; N];
        self.delta = [0.0; N];
        self.delta_d = [0.0; N];
        self.tare = [0.0; N];
        self.since_reset = 0.0;
        self.pi = [0.0; M];
        self.first = true;
        self.active_set = ActiveSet::default();
        let program = Arc::clone(&self.program);
        let t = program.tapes();
        self.scratch.call(&t.jacobian, &[&pose]);
        let j: [[f64; N]; M] = results(&self.scratch.out).matrix();
        self.scratch.call(&t.gravity, &[&pose]);
        let g: [f64; N] = results(&self.scratch.out).vector();
        let (forces, _) = self.redistribute(&j, &g);
        self.forces = forces;
    }

    /// The estimated pose.
    pub fn pose(&self) -> [f64; N] {
        self.pose
    }

    /// Eq. (34–36): for redundancy 1 the closed form, the weighted fallback only when it
    /// says infeasible; otherwise the core's warm-started active-set solver.
    fn redistribute(&mut self, j: &[[f64; N]; M], w: &[f64; N]) -> ([f64; M], u8) {
        // As the generated `force_limits`: the redistribution plans with the slack floor.
        let p = &self.params;
        let (u_min, u_max) = (taut_core::scalar::max(p.u_min, p.slack_floor), p.u_max);
        let program = Arc::clone(&self.program);
        match &program.tapes().redundancy_one {
            Some((closed_form, fallback)) => {
                let args: [&[f64]; 4] = [j.as_flattened(), w, &[u_min], &[u_max]];
                self.scratch.call(closed_form, &args);
                let mut r = results(&self.scratch.out);
                let mut u: [f64; M] = r.vector();
                let status = r.next();
                if status > 0.5 && status < 1.5 {
                    self.scratch.call(fallback, &args);
                    u = results(&self.scratch.out).vector();
                }
                let code = if status < 0.5 {
                    0
                } else if status < 1.5 {
                    1
                } else {
                    2
                };
                (u, code)
            }
            None => {
                let r = redistribution::redistribute(
                    j,
                    w,
                    u_min,
                    u_max,
                    &self.weights,
                    &mut self.active_set,
                );
                (r.u, r.status.code())
            }
        }
    }

    /// One control cycle (the generated `Controller::step`).
    pub fn step(&mut self, measured: &Measurements<M>, reference: &Reference<N>) -> Output<N, M> {
        let hold = |status: Status, pose: [f64; N]| Output {
            cable_speed: [0.0; M],
            forces: measured.forces,
            wrench: [0.0; N],
            pose,
            rate: [0.0; N],
            disturbance: [0.0; N],
            status,
        };
        let p = self.params;
        if !p.is_valid() {
            self.stale += 1.0;
            return hold(Status::ParamsFault, self.pose);
        }
        if !(measured.is_finite() && reference.is_finite()) {
            self.stale += 1.0;
            return hold(Status::InputFault, self.pose);
        }
        let program = Arc::clone(&self.program);
        let t = program.tapes();
        let s = &mut self.scratch;
        let mut q_fk = self.pose;
        for _ in 0..program.fk_iterations() {
            s.call(&t.fk_step, &[&q_fk, &measured.lengths]);
            q_fk = results(&s.out).vector();
        }
        let init = if self.first { 1.0 } else { 0.0 };
        // Plausibility, as the generated step.
        s.call(
            &t.plausibility,
            &[
                &q_fk,
                &measured.lengths,
                &measured.forces,
                &self.lengths_last,
                &self.forces_last,
                &self.pose,
                &self.rate,
                &reference.x,
                &[init],
                &[self.stale + 1.0],
                &[p.period],
                &[p.u_max],
                &[p.max_cable_speed],
            ],
        );
        let mut r = results(&s.out);
        let q: [f64; N] = r.vector();
        let check = r.next();
        if check > 0.5 {
            self.stale += 1.0;
            return hold(Status::of_check(check), self.pose);
        }
        s.call(&t.velocity, &[&q, &measured.cable_rates]);
        let qd: [f64; N] = results(&s.out).vector();
        let observer = p.observer.flag();
        let (mut ubar, mut delta, mut delta_d) = (self.ubar, self.delta, self.delta_d);
        let mut tare = self.tare;
        let (w, j, z1, z2, disturbance) = match p.law {
            Law::Integral => {
                s.call(
                    &t.law_integral,
                    &[
                        &q,
                        &qd,
                        &reference.x,
                        &reference.xd,
                        &reference.xdd,
                        &reference.xddd,
                        &self.z1,
                        &self.z2,
                        &self.forces,
                        &measured.forces,
                        &[observer],
                        &p.beta1,
                        &p.beta2,
                        &p.alpha,
                        &p.beta,
                        &[p.gamma1],
                        &[p.gamma2],
                        &[p.unit],
                        &[p.period],
                        &p.alpha_bar,
                        &p.beta_bar,
                        &p.rho_bar,
                        &self.ubar,
                        &[init],
                    ],
                );
                let mut r = results(&s.out);
                let w: [f64; N] = r.vector();
                ubar = r.vector();
                let _s_bar: [f64; N] = r.vector();
                (w, r.matrix(), r.vector(), r.vector(), r.vector())
            }
            Law::Terminal => {
                s.call(
                    &t.law_terminal,
                    &[
                        &q,
                        &qd,
                        &reference.x,
                        &reference.xd,
                        &reference.xdd,
                        &reference.xddd,
                        &self.z1,
                        &self.z2,
                        &self.forces,
                        &measured.forces,
                        &[observer],
                        &p.beta1,
                        &p.beta2,
                        &p.alpha,
                        &p.beta,
                        &[p.gamma1],
                        &[p.gamma2],
                        &[p.unit],
                        &[p.period],
                        &p.k1,
                        &p.k2,
                        &[p.rho],
                    ],
                );
                let mut r = results(&s.out);
                let w: [f64; N] = r.vector();
                let _s: [f64; N] = r.vector();
                (w, r.matrix(), r.vector(), r.vector(), r.vector())
            }
            Law::Compliant => {
                let taring = if self.since_reset < TARE_TIME {
                    1.0
                } else {
                    0.0
                };
                s.call(
                    &t.law_compliant,
                    &[
                        &q,
                        &qd,
                        &reference.x,
                        &reference.xd,
                        &reference.xdd,
                        &self.z1,
                        &self.z2,
                        &self.forces,
                        &measured.forces,
                        &[observer],
                        &p.beta1,
                        &p.beta2,
                        &[p.period],
                        &p.stiffness,
                        &p.damping_ratio,
                        &p.bandwidth,
                        &self.delta,
                        &self.delta_d,
                        &self.tare,
                        &[taring],
                    ],
                );
                let mut r = results(&s.out);
                let w: [f64; N] = r.vector();
                delta = r.vector();
                delta_d = r.vector();
                let out = (w, r.matrix(), r.vector(), r.vector(), r.vector());
                tare = r.vector();
                out
            }
        };
        let (forces, code) = self.redistribute(&j, &w);
        let s = &mut self.scratch;
        // The desired cable rates of the reference the law tracks: law C's compliant
        // reference x_d + δ, else x_d.
        if p.law == Law::Compliant {
            let xc: [f64; N] = core::array::from_fn(|k| reference.x[k] + delta[k]);
            let xcd: [f64; N] = core::array::from_fn(|k| reference.xd[k] + delta_d[k]);
            s.call(&t.cable_rates, &[&xc, &xcd]);
        } else {
            s.call(&t.cable_rates, &[&reference.x, &reference.xd]);
        }
        let ld_d: [f64; M] = results(&s.out).vector();
        s.call(
            &t.drive,
            &[
                &forces,
                &measured.forces,
                &ld_d,
                &self.pi,
                &[p.force_kp],
                &[p.force_ki],
                &[p.max_cable_speed],
                &[p.period],
                &[p.slack_floor],
            ],
        );
        let mut r = results(&s.out);
        let cable_speed: [f64; M] = r.vector();
        let pi: [f64; M] = r.vector();
        let outputs_finite = all_finite(&q)
            && all_finite(&qd)
            && all_finite(&w)
            && all_finite(&ubar)
            && all_finite(&delta)
            && all_finite(&delta_d)
            && all_finite(&tare)
            && all_finite(&z1)
            && all_finite(&z2)
            && all_finite(&forces)
            && all_finite(&cable_speed)
            && all_finite(&pi);
        if !outputs_finite {
            self.stale += 1.0;
            return hold(Status::OutputFault, self.pose);
        }
        self.pose = q;
        self.rate = qd;
        self.lengths_last = measured.lengths;
        self.forces_last = measured.forces;
        self.stale = 0.0;
        self.z1 = z1;
        self.z2 = z2;
        self.ubar = ubar;
        self.delta = delta;
        self.delta_d = delta_d;
        self.tare = tare;
        self.since_reset += p.period;
        self.forces = forces;
        self.pi = pi;
        self.first = false;
        let status = match code {
            0 => Status::Ok,
            1 => Status::Infeasible,
            _ => Status::Degenerate,
        };
        Output {
            cable_speed,
            forces,
            wrench: w,
            pose: q,
            rate: qd,
            disturbance,
            status,
        }
    }
}

impl<const N: usize, const M: usize> CableController<N, M> for Interpreted<N, M> {
    fn params(&self) -> &Params<N> {
        &self.params
    }

    fn params_mut(&mut self) -> &mut Params<N> {
        &mut self.params
    }

    fn params_for(&self, mode: Mode) -> Params<N> {
        self.program.params::<N>(mode).unwrap_or(self.params)
    }

    fn period(&self) -> f64 {
        self.params.period
    }

    fn reset(&mut self, pose: [f64; N]) {
        Interpreted::reset(self, pose);
    }

    fn pose(&self) -> [f64; N] {
        Interpreted::pose(self)
    }

    fn step(&mut self, measured: &Measurements<M>, reference: &Reference<N>) -> Output<N, M> {
        Interpreted::step(self, measured, reference)
    }
}
