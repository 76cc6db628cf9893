//! Shared by the equivalence tests: calling the generated Rust functions with flat input
//! vectors, loading a robot's emitted ST, and generating the input vectors.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Reads a generated function's arguments, in order, from one flat vector.
pub struct Reader<'a> {
    x: &'a [f64],
    at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(x: &'a [f64]) -> Self {
        Reader { x, at: 0 }
    }

    pub fn s(&mut self) -> f64 {
        self.at += 1;
        self.x[self.at - 1]
    }

    pub fn v<const K: usize>(&mut self) -> [f64; K] {
        std::array::from_fn(|_| self.s())
    }

    pub fn m<const R: usize, const C: usize>(&mut self) -> [[f64; C]; R] {
        std::array::from_fn(|_| self.v())
    }

    /// Panics unless every input was consumed (the ST and Rust signatures agree).
    pub fn finish(&self) {
        assert_eq!(
            self.at,
            self.x.len(),
            "the Rust function takes {} scalars",
            self.at
        );
    }
}

/// A generated function's results, flattened in order.
pub trait Flat {
    fn flat(&self, out: &mut Vec<f64>);
}

impl Flat for f64 {
    fn flat(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
}

impl<T: Flat, const K: usize> Flat for [T; K] {
    fn flat(&self, out: &mut Vec<f64>) {
        for x in self {
            x.flat(out);
        }
    }
}

macro_rules! flat_tuple {
    ($($t:ident $i:tt),*) => {
        impl<$($t: Flat),*> Flat for ($($t,)*) {
            fn flat(&self, out: &mut Vec<f64>) {
                $(self.$i.flat(out);)*
            }
        }
    };
}
flat_tuple!(A 0, B 1);
flat_tuple!(A 0, B 1, C 2);
flat_tuple!(A 0, B 1, C 2, D 3);
flat_tuple!(A 0, B 1, C 2, D 3, E 4);
flat_tuple!(A 0, B 1, C 2, D 3, E 4, F 5);
flat_tuple!(A 0, B 1, C 2, D 3, E 4, F 5, G 6);
flat_tuple!(A 0, B 1, C 2, D 3, E 4, F 5, G 6, H 7);

pub fn flat<T: Flat>(t: &T) -> Vec<f64> {
    let mut out = Vec::new();
    t.flat(&mut out);
    out
}

/// A generated Rust function behind one flat signature.
pub type Caller = fn(&[f64]) -> Vec<f64>;

/// `(FB name, Rust function)` for every function of generated module `$m` that every
/// robot has.
#[macro_export]
macro_rules! common_functions {
    ($m:ident) => {{
        use taut_generated::$m as g;
        use $crate::support::{Caller, Reader, flat};
        let table: Vec<(&'static str, Caller)> = vec![
            ("FB_CableLengths", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::cable_lengths(&r.v()));
                r.finish();
                out
            }),
            ("FB_Jacobian", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::jacobian(&r.v()));
                r.finish();
                out
            }),
            ("FB_LengthsAndJacobian", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::lengths_and_jacobian(&r.v()));
                r.finish();
                out
            }),
            ("FB_Kinematics", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::kinematics(&r.v(), &r.v()));
                r.finish();
                out
            }),
            ("FB_MassMatrix", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::mass_matrix(&r.v()));
                r.finish();
                out
            }),
            ("FB_Coriolis", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::coriolis(&r.v(), &r.v()));
                r.finish();
                out
            }),
            ("FB_Gravity", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::gravity(&r.v()));
                r.finish();
                out
            }),
            ("FB_FkStep", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::fk_step(&r.v(), &r.v()));
                r.finish();
                out
            }),
            ("FB_ForwardKinematics", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::forward_kinematics(&r.v(), &r.v()));
                r.finish();
                out
            }),
            ("FB_Velocity", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::velocity(&r.v(), &r.v()));
                r.finish();
                out
            }),
            ("FB_LawIntegral", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::law_integral(
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    r.s(),
                    r.s(),
                    r.s(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                ));
                r.finish();
                out
            }),
            ("FB_LawTerminal", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::law_terminal(
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    r.s(),
                    r.s(),
                    r.s(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                ));
                r.finish();
                out
            }),
            ("FB_CableRates", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::cable_rates(&r.v(), &r.v()));
                r.finish();
                out
            }),
            ("FB_Drive", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::drive(
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    r.s(),
                    r.s(),
                    r.s(),
                    r.s(),
                ));
                r.finish();
                out
            }),
            ("FB_Plausibility", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::plausibility(
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    r.s(),
                    r.s(),
                    r.s(),
                    r.s(),
                ));
                r.finish();
                out
            }),
            ("FB_LawCompliant", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::law_compliant(
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    &r.v(),
                    r.s(),
                ));
                r.finish();
                out
            }),
        ];
        table
    }};
}

/// The functions only robots of redundancy 1 have.
#[macro_export]
macro_rules! redundancy_one_functions {
    ($m:ident) => {{
        use taut_generated::$m as g;
        use $crate::support::{Caller, Reader, flat};
        let table: Vec<(&'static str, Caller)> = vec![
            ("FB_NullSpace", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::null_space(&r.v()));
                r.finish();
                out
            }),
            ("FB_Redistribute", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::redistribute(&r.m(), &r.v(), r.s(), r.s()));
                r.finish();
                out
            }),
            ("FB_RedistributeClosedForm", |x| {
                let mut r = Reader::new(x);
                let out = flat(&g::redistribute_closed_form(&r.m(), &r.v(), r.s(), r.s()));
                r.finish();
                out
            }),
        ];
        table
    }};
}

/// The emitted ST of robot module `module`, loaded and checked.
pub fn load(module: &str) -> stinterp::Program {
    stinterp::load_dir(&st_dir(module)).unwrap_or_else(|e| panic!("{module}: {e}"))
}

pub fn st_dir(module: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../generated/st")
        .join(module)
}

/// How one input vector is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// Exactly home, every rate, state and reference offset zero.
    Home,
    /// Within 1 cm / 0.02 rad of home, at rest.
    NearHomeAtRest,
    /// Within 1 cm / 0.02 rad of home, moving.
    NearHomeMoving,
    /// Within 10 cm / 0.3 rad.
    Wide,
    /// Far out (0.6 m, 1.2 rad): cables nearly aligned, J near singular, bodies at
    /// anchors.
    NearSingular,
    /// Forces and limits exactly at the bounds (u_min, u_max; u_min = u_max).
    AtLimits,
    /// Wrenches no force in the box can realise (and huge ones).
    Infeasible,
}

pub const CASES: [Case; 7] = [
    Case::Home,
    Case::NearHomeAtRest,
    Case::NearHomeMoving,
    Case::Wide,
    Case::NearSingular,
    Case::AtLimits,
    Case::Infeasible,
];

/// Draws input vectors for one robot's function blocks from its GVL defaults, using the
/// robot's own Rust functions to make consistent inputs (lengths of a pose, J of a pose).
pub struct Inputs<'a> {
    pub program: &'a stinterp::Program,
    pub rust: &'a [(&'static str, Caller)],
    pub rng: SmallRng,
    pub n: usize,
    pub m: usize,
}

impl<'a> Inputs<'a> {
    pub fn new(
        program: &'a stinterp::Program,
        rust: &'a [(&'static str, Caller)],
        seed: u64,
    ) -> Self {
        let n = program
            .global("GVL_Robot", "nCoordinates")
            .expect("nCoordinates")[0] as usize;
        let m = program.global("GVL_Robot", "nCables").expect("nCables")[0] as usize;
        Inputs {
            program,
            rust,
            rng: SmallRng::seed_from_u64(seed),
            n,
            m,
        }
    }

    pub fn rust(&self, fb: &str) -> Caller {
        self.rust
            .iter()
            .find(|(n, _)| *n == fb)
            .unwrap_or_else(|| panic!("no Rust function for {fb}"))
            .1
    }

    fn gvl(&self, name: &str) -> Vec<f64> {
        self.program
            .global("GVL_Robot", name)
            .unwrap_or_else(|| panic!("GVL_Robot.{name}"))
    }

    fn uniform(&mut self, k: usize, scale: f64) -> Vec<f64> {
        (0..k)
            .map(|_| self.rng.random_range(-scale..=scale))
            .collect()
    }

    /// A pose for `case`: home plus an offset (translations and rotations scaled apart:
    /// the coordinates named after angles are the last ones of each robot).
    fn pose(&mut self, case: Case) -> Vec<f64> {
        let home = self.gvl("aHome");
        let (t, r) = match case {
            Case::Home => (0.0, 0.0),
            Case::NearHomeAtRest | Case::NearHomeMoving | Case::AtLimits => (0.01, 0.02),
            Case::Wide | Case::Infeasible => (0.1, 0.3),
            Case::NearSingular => (0.6, 1.2),
        };
        let translations = if self.n == 3 { 2 } else { 3 };
        home.iter()
            .enumerate()
            .map(|(k, h)| {
                let s = if k < translations { t } else { r };
                h + self.rng.random_range(-1.0..=1.0) * s
            })
            .collect()
    }

    /// Per-sample scalars shared by the parameters of one vector: the description's
    /// default (`GVL_Robot.<input>Default`), scaled.
    fn gains(&mut self, name: &str, case: Case) -> Vec<f64> {
        let base = self.gvl(&format!("{name}Default"));
        if matches!(case, Case::Home | Case::NearHomeAtRest) {
            return base;
        }
        base.iter()
            .map(|g| g * self.rng.random_range(0.5..=2.0))
            .collect()
    }

    /// One input vector for `fb` (its VAR_INPUTs flattened, in order).
    pub fn draw(&mut self, fb: &str, case: Case) -> Vec<f64> {
        let (n, m) = (self.n, self.m);
        let q = self.pose(case);
        let at_rest = matches!(case, Case::Home | Case::NearHomeAtRest);
        let qd = if at_rest {
            vec![0.0; n]
        } else {
            self.uniform(n, 0.3)
        };
        let (u_min, u_max) = match case {
            Case::AtLimits => match self.rng.random_range(0..3) {
                0 => (self.gvl("fUMinDefault")[0], self.gvl("fUMaxDefault")[0]),
                1 => (50.0, 50.0),
                _ => (0.0, 300.0),
            },
            _ => (self.gvl("fUMinDefault")[0], self.gvl("fUMaxDefault")[0]),
        };
        let forces = |s: &mut Self, k: usize| -> Vec<f64> {
            (0..k)
                .map(|_| match case {
                    Case::AtLimits => {
                        if s.rng.random_bool(0.5) {
                            u_min
                        } else {
                            u_max
                        }
                    }
                    Case::Home => 0.5 * (u_min + u_max),
                    _ => s.rng.random_range(u_min..=u_max.max(u_min)),
                })
                .collect()
        };
        let small = |s: &mut Self, k: usize, scale: f64| -> Vec<f64> {
            if matches!(case, Case::Home) {
                vec![0.0; k]
            } else {
                s.uniform(k, scale)
            }
        };
        let mut out = Vec::new();
        let interface = self.program.interface(fb, false).expect("interface");
        for (name, len) in interface {
            let value: Vec<f64> = match name.as_str() {
                "aPose" | "aPoseStart" => q.clone(),
                "aVel" => qd.clone(),
                "aLengths" => {
                    // Measured lengths of a pose near the estimate.
                    let offset = if at_rest { 0.001 } else { 0.02 };
                    let truth: Vec<f64> = q
                        .iter()
                        .map(|x| x + self.rng.random_range(-offset..=offset))
                        .collect();
                    self.rust("FB_CableLengths")(&truth)
                }
                "aCableRates" => {
                    let mut x = q.clone();
                    x.extend(&qd);
                    let mut ld = self.rust("FB_CableRates")(&x);
                    for l in &mut ld {
                        *l += self.rng.random_range(-1e-3..=1e-3);
                    }
                    ld
                }
                "aJ" => self.rust("FB_Jacobian")(&q),
                "aWrench" => match case {
                    Case::Home => self.rust("FB_Gravity")(&q),
                    Case::Infeasible => {
                        let scale = if self.rng.random_bool(0.5) {
                            500.0
                        } else {
                            1e5
                        };
                        self.uniform(n, scale)
                    }
                    _ => {
                        // −Jᵀu for forces in the box: feasible by construction.
                        let j = self.rust("FB_Jacobian")(&q);
                        let u = forces(self, m);
                        (0..n)
                            .map(|k| -(0..m).map(|i| j[i * n + k] * u[i]).sum::<f64>())
                            .collect()
                    }
                },
                "fUMin" => vec![u_min],
                "fUMax" => vec![u_max],
                "aPoseRef" => {
                    let d = small(self, n, 0.01);
                    q.iter().zip(d).map(|(a, b)| a + b).collect()
                }
                "aVelRef" => small(self, n, 0.2),
                "aAccRef" => small(self, n, 2.0),
                "aJerkRef" => small(self, n, 20.0),
                "aZ1" => small(self, n, 0.3),
                "aZ2" => small(self, n, 30.0),
                "aForcesPrev" | "aForcesSet" | "aForcesMeas" => forces(self, m),
                "aBeta1" | "aBeta2" | "aAlpha" | "aBeta" | "aAlphaBar" | "aBetaBar" | "aRhoBar"
                | "aK1" | "aK2" => self.gains(&name, case),
                "fGamma1" | "fGamma2" | "fRho" | "fUnit" => self.gvl(&format!("{name}Default")),
                "fPeriod" => {
                    if at_rest {
                        self.gvl("fPeriodDefault")
                    } else {
                        vec![self.rng.random_range(2.5e-4..=4e-3)]
                    }
                }
                "fForceKp" | "fForceKi" | "fMaxCableSpeed" => self.gains(&name, case),
                "aUbar" => small(self, n, 50.0),
                "aDelta" => small(self, n, 0.05),
                "aDeltaRate" => small(self, n, 0.2),
                "aTare" => small(self, n, 10.0),
                "fTaring" => vec![if self.rng.random_bool(0.3) { 1.0 } else { 0.0 }],
                "aStiffness" | "aDampingRatio" | "aBandwidth" => self.gains(&name, case),
                "fSlackFloor" => vec![if self.rng.random_bool(0.5) {
                    0.0
                } else {
                    self.rng.random_range(0.5..10.0)
                }],
                "fObserverMeasured" => vec![if self.rng.random_bool(0.5) { 1.0 } else { 0.0 }],
                "fInit" => vec![if self.rng.random_bool(0.2) { 1.0 } else { 0.0 }],
                // The plausibility checks' last accepted sample: near this one, or (now and
                // then) far enough for each check to fail.
                "aLengthsLast" => {
                    let far = if self.rng.random_bool(0.2) {
                        0.01
                    } else {
                        0.001
                    };
                    let truth: Vec<f64> = q
                        .iter()
                        .map(|x| x + self.rng.random_range(-far..=far))
                        .collect();
                    self.rust("FB_CableLengths")(&truth)
                }
                "aForcesLast" => {
                    let jump = if self.rng.random_bool(0.2) {
                        300.0
                    } else {
                        5.0
                    };
                    forces(self, m)
                        .iter()
                        .map(|u| u + self.rng.random_range(-jump..=jump))
                        .collect()
                }
                "aPoseLast" => {
                    let far = if self.rng.random_bool(0.2) {
                        0.5
                    } else {
                        0.005
                    };
                    q.iter()
                        .map(|x| x + self.rng.random_range(-far..=far))
                        .collect()
                }
                "aVelLast" => small(self, n, 0.2),
                "fFirst" => vec![if self.rng.random_bool(0.2) { 1.0 } else { 0.0 }],
                "fCycles" => vec![if self.rng.random_bool(0.7) {
                    1.0
                } else {
                    f64::from(self.rng.random_range(2..20))
                }],
                "aCableRatesRef" => small(self, m, 0.2),
                "aPi" => small(self, m, 0.05),
                other => panic!("{fb}: no generator for the input `{other}`"),
            };
            assert_eq!(value.len(), len, "{fb}.{name}");
            out.extend(value);
        }
        out
    }
}

/// Bit equality, with NaN equal to NaN (the payload is the hardware's).
pub fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// The distance in units in the last place between two finite doubles.
pub fn ulps(a: f64, b: f64) -> u64 {
    let key = |x: f64| {
        let bits = x.to_bits() as i64;
        if bits < 0 { i64::MIN - bits } else { bits }
    };
    key(a).abs_diff(key(b))
}
