//! The estimator: anchor coordinates and encoder zero offsets by nonlinear least squares
//! over every sample of a run (docs/calibration.md has the model and its conventions).
//!
//! # Model
//!
//! The encoder of cable i counts the cable paid out; with `c_i` the constant between its
//! reading `e_i` and the unstretched length, the span between anchor and body is
//! `(e_i − c_i)·(1 + u_i/EA)` with `u_i` the load cell (the stretch correction of
//! `taut_runtime::sensing`). Every sample k with all cables taut gives, for each cable,
//!
//! ```text
//! r_ki = ((e_ki − c_i)(1 + u_ki/EA) − l_i(q_k; a)) / σ_l
//! ```
//!
//! and every dwell (the body at rest, found in the encoder lengths) adds the statics of
//! eq. (5) at rest on its mean readings, `(Jᵀ(q; a)·u + G) / σ_F`. The unknowns are the
//! free anchors `a`, the constants `c` and one pose `q_k` per sample. The poses are
//! eliminated by variable projection: for given `(a, c)` each sample's pose is its own
//! small Gauss–Newton problem, and the outer problem in `(a, c)` alone, with the Jacobian
//! projected onto the complement of the pose directions (Kaufman), is solved by
//! [`levenberg_marquardt`].
//!
//! # Uncertainty
//!
//! The residual errors are not white: the encoder's floor quantisation and the cables'
//! damping force in the load cells during motion are correlated over hundreds of
//! milliseconds. The covariance of `(a, c)` is therefore the sandwich of the projected
//! problem (the poses marginalised: the Schur complement of the full problem),
//!
//! ```text
//! C = κ² · H⁻¹ S H⁻¹,   H = ĴᵀĴ,   S = Σ_{|l| < L} (1 − |l|/L) Σ_k g_k g_{k+l}ᵀ,   g_k = Ĵ_kᵀ r_k
//! ```
//!
//! with `g_k` the score of sample k (its rows of the projected Jacobian times its
//! residuals), `S` the Bartlett (Newey–West) long-run covariance of the scores over a
//! bandwidth `L` of [`Options::correlation_time`] (2 s), and `κ` = [`SIGMA_FACTOR`] (1.5)
//! measured on the seeded accuracy cases (docs/calibration.md, "Uncertainty"). An error
//! constant over the whole log is absorbed by a parameter and invisible to `S`: the
//! encoder zero's quantisation phase is one, a bias of each encoder uniform within one
//! count, exactly absorbed by its `c_i`; its variance `cable_per_count²/12` is added to
//! every `c_i`.
//!
//! The reported encoder offset is `δ_i = z_i − l_i(home)`: the length the encoder was
//! zeroed to minus the true span at that instant (0 when the zero was right).
//!
//! # EA
//!
//! With [`Options::estimate_ea`] the cables' axial stiffness (one for all) is one more
//! parameter, the last: the stretch `θ = l_ref·u_ref/EA` (m) of the longest described
//! home span at `u_max`, so that it is a length like the others (LM scaling, singular
//! values in mm, [`Options::max_sigma`]). Off by default: the description's EA is used
//! and nothing else changes.

use crate::geometry::{CableKinematics, Geometry};
use crate::log::SensorLog;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, SymmetricEigen};
use nalgebra034 as na34;
use taut_model::Robot;

/// How the frame is fixed when every anchor is free.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// Fixed anchors fix the frame; when every anchor is free, the centroid of the
    /// anchors keeps its described position (and, spatial robots, their mean bearing about
    /// the vertical its described value). Gravity fixes the vertical in both cases.
    Auto,
    /// No convention: with every anchor free the frame is not determined and the
    /// calibration is refused.
    None,
}

/// Options of [`calibrate`].
#[derive(Clone, Debug)]
pub struct Options {
    /// Indices of the cables whose anchors are estimated.
    pub free: Vec<usize>,
    /// How the frame is fixed.
    pub frame: Frame,
    /// Standard deviation of an encoder span (m); default: the quantisation
    /// `cable_per_count / √12` of the description's encoders.
    pub length_sigma: Option<f64>,
    /// Standard deviation of the statics' force balance at a dwell (N). Default 0.05.
    pub force_sigma: f64,
    /// Largest acceptable 1σ of an anchor coordinate or an encoder offset (m); a
    /// parameter worse determined is refused as not identifiable. Default 1 mm.
    pub max_sigma: f64,
    /// Samples with a load cell below this (N) are left out (a slack cable's encoder
    /// length is not its span). Default 2 N.
    pub slack_threshold: f64,
    /// Use every `stride`-th moving sample (dwells always average all their rows).
    /// Default 1: every sample.
    pub stride: usize,
    /// Bandwidth of the long-run (Newey–West, Bartlett) covariance of the samples' scores
    /// (s): lags up to it are counted. Default 2 s (docs/calibration.md, "Uncertainty").
    pub correlation_time: f64,
    /// Also estimate the cables' axial stiffness EA (one for every cable, as the
    /// description has one). Default false: the description's EA is used. The parameter
    /// is the stretch `l_ref·u_ref/EA` of the longest described home span at `u_max` (m),
    /// so [`Options::max_sigma`] bounds its 1σ in metres of stretch (docs/calibration.md,
    /// "EA").
    pub estimate_ea: bool,
}

/// Factor on the sandwich covariance's 1σ: measured on the seeded accuracy cases, the
/// Bartlett estimate alone leaves the actual errors at 1.1–1.3 σ (rms; it cannot see the
/// part of a correlated error that the poses and parameters absorb).
pub const SIGMA_FACTOR: f64 = 1.5;

/// Largest acceptable 1σ of the estimated EA relative to the estimate (its stretch's 1σ
/// over the stretch), on top of [`Options::max_sigma`] in metres of stretch: 25 %, what
/// the default 1 mm is at the paper robot's 4.1 mm of stretch. Without it a log whose
/// tensions hardly vary (a dwell at home, 0.5 N of variation) was accepted with EA =
/// 13.6 MN ± 31 % against the plant's 20 kN: a stretch of 0.006 mm known to 0.002 mm.
pub const EA_MAX_RELATIVE_SIGMA: f64 = 0.25;

impl Options {
    /// Every anchor free, frame [`Frame::Auto`], default noise.
    pub fn all_free(robot: &Robot) -> Self {
        Options {
            free: (0..robot.m()).collect(),
            frame: Frame::Auto,
            length_sigma: None,
            force_sigma: 0.05,
            max_sigma: 1e-3,
            slack_threshold: 2.0,
            stride: 1,
            correlation_time: 2.0,
            estimate_ea: false,
        }
    }

    /// Only the anchors of `free` (cable indices) free.
    pub fn with_free(robot: &Robot, free: Vec<usize>) -> Self {
        Options {
            free,
            ..Options::all_free(robot)
        }
    }
}

/// The estimate of one anchor.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AnchorEstimate {
    /// Cable name.
    pub cable: String,
    /// Cable index.
    #[serde(skip)]
    pub index: usize,
    /// Estimated anchor (m, world frame).
    pub estimate: [f64; 3],
    /// 1σ per coordinate (m; 0 for a coordinate a planar robot does not move in).
    pub sigma: [f64; 3],
    /// The description's anchor (m).
    pub described: [f64; 3],
}

/// The estimate of one encoder zero offset.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OffsetEstimate {
    /// Cable name.
    pub cable: String,
    /// `δ = zero − true span at zeroing` (m).
    pub estimate: f64,
    /// 1σ (m).
    pub sigma: f64,
}

/// The estimate of the cables' axial stiffness ([`Options::estimate_ea`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EaEstimate {
    /// Estimated EA (N).
    pub estimate: f64,
    /// 1σ (N).
    pub sigma: f64,
    /// The description's EA (N).
    pub described: f64,
    /// The parameter's reference: the stretch of `reference_length` at `reference_force`
    /// is what the estimator solves for (its 1σ is checked against `max_sigma`).
    pub reference_length: f64,
    /// The reference force (N): the description's `u_max`.
    pub reference_force: f64,
    /// 1σ of that reference stretch (m).
    pub stretch_sigma: f64,
}

/// What [`calibrate`] found.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Calibration {
    /// The free anchors.
    pub anchors: Vec<AnchorEstimate>,
    /// Every cable's encoder zero offset.
    pub encoder_offsets: Vec<OffsetEstimate>,
    /// The axial stiffness, when [`Options::estimate_ea`] asked for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ea: Option<EaEstimate>,
    /// RMS of the encoder-span residuals (m).
    pub residual_rms: f64,
    /// Largest |encoder-span residual| (m).
    pub residual_max: f64,
    /// RMS of the dwells' force-balance residuals (N; N·m for moments), 0 without dwells.
    pub static_residual_rms: f64,
    /// Singular values of the weighted, pose-projected Jacobian with the parameters in mm,
    /// largest first.
    pub singular_values: Vec<f64>,
    /// Parameter names, in the order of the estimator (`A4.x`, …, `offset 1`, …).
    pub parameters: Vec<String>,
    /// Samples used (moving) and dwells found.
    pub samples: usize,
    /// Dwells (the body at rest) used for the statics.
    pub dwells: usize,
    /// Samples left out (a slack cable).
    pub skipped: usize,
    /// How much the reported variance exceeds the white-noise one `s²(ĴᵀĴ)⁻¹` (`s²` the
    /// residual sum of squares over the degrees of freedom) for the samples' correlation
    /// in time: the largest ratio over the parameters, without the encoder offsets'
    /// quantisation term, [`SIGMA_FACTOR`]² included.
    pub correlation_factor: f64,
    /// How the frame was fixed, in words.
    pub frame: String,
    /// Residual evaluations of the solver.
    pub evaluations: usize,
}

/// Why no estimate is given.
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    /// The data cannot determine some parameter.
    #[error("not identifiable: {reason}")]
    NotIdentifiable {
        /// Why, naming the parameters.
        reason: String,
        /// Singular values (parameters in mm).
        singular_values: Vec<f64>,
    },
    /// The log has no usable samples.
    #[error("no usable samples: {0}")]
    NoData(String),
    /// An option is wrong.
    #[error("{0}")]
    Option(String),
    /// The solver did not converge.
    #[error("the least-squares solver failed: {0}")]
    Solver(String),
}

/// One sample: the raw readings and its pose.
#[derive(Clone, Debug)]
struct Sample {
    /// Encoder readings (m).
    encoder: Vec<f64>,
    /// `1 + u_i/EA` with the description's EA.
    stretch: Vec<f64>,
    /// The load cells `max(u_i, 0)` (N; a dwell's mean), for an estimated EA.
    force: Vec<f64>,
    /// Mean load-cell forces of a dwell (N); `None` for a moving sample.
    statics: Option<Vec<f64>>,
    /// The pose (generalized coordinates), updated by every inner solve.
    q: Vec<f64>,
}

/// The outer least-squares problem in `(a, c)` for levenberg-marquardt.
struct Problem {
    geometry: Geometry,
    described: Vec<[f64; 3]>,
    /// Free cable indices and the anchor coordinates estimated per free cable.
    free: Vec<usize>,
    coords: Vec<usize>,
    samples: Vec<Sample>,
    sigma_l: f64,
    sigma_f: f64,
    /// Characteristic length for moment rows (m).
    arm: f64,
    /// Gauge rows (centroid convention): `None` or the yaw lever arms.
    gauge: Option<Vec<[f64; 3]>>,
    /// With EA estimated, `l_ref·u_ref` (N·m): the last parameter is the stretch
    /// `θ = l_ref·u_ref/EA` (m), so the compliance is `θ / l_ref·u_ref`.
    ea_scale: Option<f64>,
    params: na34::DVector<f64>,
    residuals: na34::DVector<f64>,
    jacobian: na34::DMatrix<f64>,
    rows: usize,
}

const GAUGE_WEIGHT: f64 = 1e6; // 1/m: the convention holds to 1 µm

impl Problem {
    fn p(&self) -> usize {
        self.free.len() * self.coords.len()
            + self.geometry.m()
            + usize::from(self.ea_scale.is_some())
    }

    fn anchors(&self, theta: &[f64]) -> Vec<[f64; 3]> {
        let mut a = self.described.clone();
        let d = self.coords.len();
        for (f, &i) in self.free.iter().enumerate() {
            for (j, &k) in self.coords.iter().enumerate() {
                a[i][k] = theta[f * d + j];
            }
        }
        a
    }

    fn sample_rows(&self, s: &Sample) -> usize {
        self.geometry.m()
            + if s.statics.is_some() {
                self.geometry.n()
            } else {
                0
            }
    }

    fn gauge_rows(&self) -> usize {
        match &self.gauge {
            None => 0,
            Some(_) => self.coords.len() + usize::from(self.coords.len() == 3),
        }
    }

    /// Residuals and pose Jacobian of sample `s` at pose `q` into `r` and `b`
    /// (rows × n, row-major); with `a_jac`, also the Jacobian in `(a, c)` (rows × p).
    /// `c` holds the encoder constants and, with EA estimated, the stretch parameter θ
    /// after them.
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &self,
        s: &Sample,
        q: &[f64],
        anchors: &[[f64; 3]],
        c: &[f64],
        kin: &mut CableKinematics,
        r: &mut [f64],
        b: &mut [f64],
        a_jac: Option<&mut [f64]>,
    ) {
        let (n, m) = (self.geometry.n(), self.geometry.m());
        self.geometry.kinematics(q, anchors, kin);
        let compliance = self.ea_scale.map(|scale| c[m] / scale);
        let stretch = |i: usize| compliance.map_or(s.stretch[i], |k| 1.0 + s.force[i] * k);
        for i in 0..m {
            r[i] = ((s.encoder[i] - c[i]) * stretch(i) - kin.length[i]) / self.sigma_l;
            for k in 0..n {
                b[i * n + k] = -kin.jacobian[i * n + k] / self.sigma_l;
            }
        }
        let p = self.p();
        let d = self.coords.len();
        let mut a_jac = a_jac;
        if let Some(a) = a_jac.as_deref_mut() {
            a.iter_mut().for_each(|v| *v = 0.0);
            for (f, &i) in self.free.iter().enumerate() {
                for (j, &k) in self.coords.iter().enumerate() {
                    a[i * p + f * d + j] = -kin.unit[i][k] / self.sigma_l;
                }
            }
            for i in 0..m {
                a[i * p + self.free.len() * d + i] = -stretch(i) / self.sigma_l;
            }
            if let Some(scale) = self.ea_scale {
                // ∂/∂θ of (e − c)(1 + u θ/scale): (e − c) u / scale.
                for i in 0..m {
                    a[i * p + p - 1] = (s.encoder[i] - c[i]) * s.force[i] / scale / self.sigma_l;
                }
            }
        }
        if let Some(forces) = &s.statics {
            let scale: Vec<f64> = (0..n)
                .map(|k| {
                    if self.geometry.active[k] < 3 {
                        1.0 / self.sigma_f
                    } else {
                        1.0 / (self.sigma_f * self.arm)
                    }
                })
                .collect();
            let mut st = vec![0.0; n];
            self.geometry.statics(q, anchors, forces, &mut st);
            for k in 0..n {
                r[m + k] = st[k] * scale[k];
            }
            // Second derivatives by central differences (dwells are few).
            const H: f64 = 1e-6;
            let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
            let mut qq = q.to_vec();
            for c2 in 0..n {
                qq[c2] = q[c2] + H;
                self.geometry.statics(&qq, anchors, forces, &mut plus);
                qq[c2] = q[c2] - H;
                self.geometry.statics(&qq, anchors, forces, &mut minus);
                qq[c2] = q[c2];
                for k in 0..n {
                    b[(m + k) * n + c2] = (plus[k] - minus[k]) / (2.0 * H) * scale[k];
                }
            }
            if let Some(a) = a_jac {
                let mut aa = anchors.to_vec();
                for (f, &i) in self.free.iter().enumerate() {
                    for (j, &kk) in self.coords.iter().enumerate() {
                        aa[i][kk] = anchors[i][kk] + H;
                        self.geometry.statics(q, &aa, forces, &mut plus);
                        aa[i][kk] = anchors[i][kk] - H;
                        self.geometry.statics(q, &aa, forces, &mut minus);
                        aa[i][kk] = anchors[i][kk];
                        for k in 0..n {
                            a[(m + k) * p + f * d + j] =
                                (plus[k] - minus[k]) / (2.0 * H) * scale[k];
                        }
                    }
                }
            }
        }
    }

    /// Solves every sample's pose for `theta` (warm-started), then fills the residuals and
    /// the projected Jacobian.
    fn update(&mut self, theta: &[f64]) {
        let (n, m) = (self.geometry.n(), self.geometry.m());
        let p = self.p();
        let anchors = self.anchors(theta);
        let c = theta[self.free.len() * self.coords.len()..].to_vec();
        let mut kin = CableKinematics::default();
        let maxr = m + n;
        let (mut r, mut b, mut a) = (vec![0.0; maxr], vec![0.0; maxr * n], vec![0.0; maxr * p]);
        let mut row = 0;
        let mut samples = std::mem::take(&mut self.samples);
        for s in samples.iter_mut() {
            let rows = self.sample_rows(s);
            let mut q = [0.0; 6];
            q[..n].copy_from_slice(&s.q);
            let q = &mut q[..n];
            // Gauss–Newton on the pose; the residuals and Jacobians of the last iterate are
            // kept (its step was below 0.1 nm).
            let mut chol = None;
            for it in 0..20 {
                self.evaluate(s, q, &anchors, &c, &mut kin, &mut r, &mut b, Some(&mut a));
                let (h, g) = normal(&b[..rows * n], &r[..rows], n);
                chol = Chol::new(&h, n);
                let Some(ch) = chol else { break };
                let dq = ch.solve(&g);
                let step = dq[..n].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                if step < 1e-10 || it == 19 {
                    break;
                }
                for k in 0..n {
                    q[k] -= dq[k];
                }
                if !q.iter().all(|v| v.is_finite()) {
                    q.copy_from_slice(&s.q);
                    self.evaluate(s, q, &anchors, &c, &mut kin, &mut r, &mut b, Some(&mut a));
                    let (h, _) = normal(&b[..rows * n], &r[..rows], n);
                    chol = Chol::new(&h, n);
                    break;
                }
            }
            s.q.copy_from_slice(q);
            // Project the parameter Jacobian off the pose directions: A − B (BᵀB)⁻¹ BᵀA.
            for j in 0..p {
                let mut bta = [0.0; 6];
                for i in 0..rows {
                    for k in 0..n {
                        bta[k] += b[i * n + k] * a[i * p + j];
                    }
                }
                let x = chol.map_or([0.0; 6], |c| c.solve(&bta));
                for i in 0..rows {
                    let mut v = a[i * p + j];
                    for k in 0..n {
                        v -= b[i * n + k] * x[k];
                    }
                    self.jacobian[(row + i, j)] = v;
                }
            }
            for i in 0..rows {
                self.residuals[row + i] = r[i];
            }
            row += rows;
        }
        self.samples = samples;
        // The frame convention's rows.
        if let Some(levers) = &self.gauge {
            let d = self.coords.len();
            for j in 0..self.gauge_rows() {
                for col in 0..p {
                    self.jacobian[(row + j, col)] = 0.0;
                }
                self.residuals[row + j] = 0.0;
            }
            for (f, &i) in self.free.iter().enumerate() {
                for (j, &k) in self.coords.iter().enumerate() {
                    let delta = anchors[i][k] - self.described[i][k];
                    self.residuals[row + j] += GAUGE_WEIGHT * delta;
                    self.jacobian[(row + j, f * d + j)] = GAUGE_WEIGHT;
                }
                if d == 3 {
                    // Bearing about z: Σ (lever × δ)_z = Σ lx δy − ly δx.
                    let l = levers[f];
                    let dx = anchors[i][0] - self.described[i][0];
                    let dy = anchors[i][1] - self.described[i][1];
                    self.residuals[row + 3] += GAUGE_WEIGHT * (l[0] * dy - l[1] * dx);
                    self.jacobian[(row + 3, f * d)] = -GAUGE_WEIGHT * l[1];
                    self.jacobian[(row + 3, f * d + 1)] = GAUGE_WEIGHT * l[0];
                }
            }
        }
    }
}

/// A Cholesky factor of an n × n (n ≤ 6) symmetric positive definite matrix.
#[derive(Clone, Copy)]
struct Chol {
    l: [[f64; 6]; 6],
    n: usize,
}

impl Chol {
    fn new(h: &[[f64; 6]; 6], n: usize) -> Option<Chol> {
        let mut l = [[0.0; 6]; 6];
        for i in 0..n {
            for j in 0..=i {
                let mut s = h[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                if i == j {
                    if s.is_nan() || s <= 0.0 {
                        return None;
                    }
                    l[i][i] = s.sqrt();
                } else {
                    l[i][j] = s / l[j][j];
                }
            }
        }
        Some(Chol { l, n })
    }

    fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        let (l, n) = (&self.l, self.n);
        let mut y = [0.0; 6];
        for i in 0..n {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s / l[i][i];
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for k in i + 1..n {
                s -= l[k][i] * y[k];
            }
            y[i] = s / l[i][i];
        }
        y
    }
}

/// `(BᵀB, Bᵀr)` for B of `r.len()` rows × n.
fn normal(b: &[f64], r: &[f64], n: usize) -> ([[f64; 6]; 6], [f64; 6]) {
    let mut h = [[0.0; 6]; 6];
    let mut g = [0.0; 6];
    for (i, &ri) in r.iter().enumerate() {
        let row = &b[i * n..(i + 1) * n];
        for k in 0..n {
            g[k] += row[k] * ri;
            for l in 0..=k {
                h[k][l] += row[k] * row[l];
            }
        }
    }
    for k in 0..n {
        for l in 0..k {
            h[l][k] = h[k][l];
        }
    }
    (h, g)
}

impl LeastSquaresProblem<f64, na34::Dyn, na34::Dyn> for Problem {
    type ResidualStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;
    type JacobianStorage = na34::VecStorage<f64, na34::Dyn, na34::Dyn>;
    type ParameterStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;

    fn set_params(&mut self, x: &na34::DVector<f64>) {
        self.params.copy_from(x);
        let theta: Vec<f64> = x.iter().copied().collect();
        self.update(&theta);
    }

    fn params(&self) -> na34::DVector<f64> {
        self.params.clone()
    }

    fn residuals(&self) -> Option<na34::DVector<f64>> {
        self.residuals
            .iter()
            .all(|v| v.is_finite())
            .then(|| self.residuals.clone())
    }

    fn jacobian(&self) -> Option<na34::DMatrix<f64>> {
        self.jacobian
            .iter()
            .all(|v| v.is_finite())
            .then(|| self.jacobian.clone())
    }
}

/// Rows at rest: the encoders moved less than `counts` counts within ±`half` seconds.
fn dwells(log: &SensorLog, cpc: f64) -> Vec<(usize, usize)> {
    let rows = log.len();
    if rows < 3 {
        return Vec::new();
    }
    let dt = (log.time[rows - 1] - log.time[0]) / (rows - 1) as f64;
    let half = ((0.05 / dt).round() as usize).max(1);
    let limit = 2.5 * cpc;
    let still = |k: usize| {
        let (lo, hi) = (k.saturating_sub(half), (k + half).min(rows - 1));
        (0..log.m()).all(|i| {
            let mut mn = f64::INFINITY;
            let mut mx = f64::NEG_INFINITY;
            for r in lo..=hi {
                let v = log.encoder[r * log.m() + i];
                mn = mn.min(v);
                mx = mx.max(v);
            }
            mx - mn <= limit
        })
    };
    let min_rows = (0.6 / dt).round() as usize;
    let mut out = Vec::new();
    let mut k = 0;
    while k < rows {
        if still(k) {
            let start = k;
            while k < rows && still(k) {
                k += 1;
            }
            if k - start >= min_rows {
                // The settled part: the last 60 %.
                out.push((start + (k - start) * 2 / 5, k));
            }
        } else {
            k += 1;
        }
    }
    out
}

/// Estimates the free anchors of `robot` and every encoder's zero offset from `log`.
///
/// Refuses ([`CalibError::NotIdentifiable`]) before solving when the data cannot
/// determine a parameter (a singular value of the projected Jacobian near zero, or a 1σ
/// above [`Options::max_sigma`]), and again after solving with the a-posteriori noise.
///
/// Two stages: on a long log the solver first travels from the description to the
/// solution on every k-th sample (about 3000 samples), then polishes it on every sample;
/// the answer and its uncertainty are those of the second stage.
pub fn calibrate(
    robot: &Robot,
    log: &SensorLog,
    options: &Options,
) -> Result<Calibration, CalibError> {
    let stride = options.stride.max(1);
    let coarse = log.len() / (3000 * stride);
    let start = if coarse >= 4 {
        let o = Options {
            stride: stride * coarse,
            max_sigma: f64::INFINITY,
            ..options.clone()
        };
        solve(robot, log, &o, None).ok().map(|(_, theta)| theta)
    } else {
        None
    };
    solve(robot, log, options, start).map(|(c, _)| c)
}

/// One least-squares solve from `start` (default: the description, right encoder zeros);
/// also returns the parameter vector.
fn solve(
    robot: &Robot,
    log: &SensorLog,
    options: &Options,
    start: Option<Vec<f64>>,
) -> Result<(Calibration, Vec<f64>), CalibError> {
    let m = robot.m();
    let n = robot.n();
    if options.free.iter().any(|&i| i >= m) {
        return Err(CalibError::Option(format!(
            "a free cable index is out of range (the robot has {m} cables)"
        )));
    }
    let mut free = options.free.clone();
    free.sort_unstable();
    free.dedup();
    let planar = robot.dof.active().len() == 3 && !robot.dof.active().contains(&1);
    let coords: Vec<usize> = if planar { vec![0, 2] } else { vec![0, 1, 2] };
    let ea = robot.cable_stiffness;
    let cpc = robot.drive.cable_per_count();
    let sigma_l = options.length_sigma.unwrap_or(cpc / 12f64.sqrt());
    if !(sigma_l > 0.0
        && options.force_sigma > 0.0
        && options.max_sigma > 0.0
        && options.correlation_time >= 0.0)
    {
        return Err(CalibError::Option(
            "noise levels and max_sigma must be positive, the correlation time not negative".into(),
        ));
    }
    let all_free = free.len() == m;
    let gauge = (all_free && options.frame == Frame::Auto).then(|| {
        let mut centroid = [0.0; 3];
        for c in &robot.cables {
            for k in 0..3 {
                centroid[k] += c.anchor[k] / m as f64;
            }
        }
        free.iter()
            .map(|&i| {
                let a = robot.cables[i].anchor;
                [a[0] - centroid[0], a[1] - centroid[1], a[2] - centroid[2]]
            })
            .collect::<Vec<_>>()
    });
    let frame = if !all_free {
        format!(
            "fixed by the anchors of cables {} (as described) and gravity",
            robot
                .cables
                .iter()
                .enumerate()
                .filter(|(i, _)| !free.contains(i))
                .map(|(_, c)| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    } else if gauge.is_some() {
        if planar {
            "every anchor free: the anchors' centroid keeps its described position; gravity fixes the vertical".to_string()
        } else {
            "every anchor free: the anchors' centroid keeps its described position and their mean bearing about z its described value; gravity fixes the vertical".to_string()
        }
    } else {
        "every anchor free and no convention: only gravity fixes the frame".to_string()
    };

    // Samples: dwells (averaged, with statics) and every moving row with all cables taut.
    let rests = dwells(log, cpc);
    let in_rest = |k: usize| rests.iter().any(|&(a, b)| k >= a && k < b);
    let mut skipped = 0usize;
    let mut samples: Vec<Sample> = Vec::new();
    let mut rest_iter = rests.iter().peekable();
    let home = robot.home_coordinates();
    let stretch = |u: f64| 1.0 + u.max(0.0) / ea;
    let mut k = 0;
    while k < log.len() {
        if let Some(&&(a, b)) = rest_iter.peek() {
            if k == a {
                let rows = (b - a) as f64;
                let mut e = vec![0.0; m];
                let mut u = vec![0.0; m];
                for r in a..b {
                    for i in 0..m {
                        e[i] += log.encoder[r * m + i] / rows;
                        u[i] += log.force[r * m + i] / rows;
                    }
                }
                if u.iter().all(|&f| f >= options.slack_threshold) {
                    samples.push(Sample {
                        stretch: u.iter().map(|&f| stretch(f)).collect(),
                        force: u.iter().map(|&f| f.max(0.0)).collect(),
                        encoder: e,
                        statics: Some(u),
                        q: home.clone(),
                    });
                } else {
                    skipped += b - a;
                }
                rest_iter.next();
                k = b;
                continue;
            }
        }
        if !in_rest(k) && k % options.stride.max(1) == 0 {
            let u = log.force_at(k);
            if u.iter().all(|&f| f >= options.slack_threshold) {
                samples.push(Sample {
                    encoder: log.encoder_at(k).to_vec(),
                    stretch: u.iter().map(|&f| stretch(f)).collect(),
                    force: u.iter().map(|&f| f.max(0.0)).collect(),
                    statics: None,
                    q: home.clone(),
                });
            } else {
                skipped += 1;
            }
        }
        k += 1;
    }
    if samples.is_empty() {
        return Err(CalibError::NoData(
            "every sample has a slack cable (a load cell below the threshold)".into(),
        ));
    }

    // Initial guess: the description's anchors, the encoders zeroed right (δ = 0).
    let u_h: Vec<f64> = log.force_at(0).iter().map(|u| u.max(0.0)).collect();
    let nominal_c: Vec<f64> = (0..m)
        .map(|i| log.zero[i] * u_h[i] / (ea + u_h[i]))
        .collect();
    let described: Vec<[f64; 3]> = robot.cables.iter().map(|c| c.anchor).collect();
    let mut theta0 = Vec::new();
    for &i in &free {
        for &k in &coords {
            theta0.push(described[i][k]);
        }
    }
    theta0.extend_from_slice(&nominal_c);
    // EA: the stretch of the longest described home span at u_max (m).
    let ea_scale = options.estimate_ea.then(|| {
        let spans = taut_model::kinematics::lengths(robot, &home);
        spans.iter().copied().fold(0.0_f64, f64::max) * robot.limits.u_max
    });
    if let Some(scale) = ea_scale {
        theta0.push(scale / ea);
    }
    if let Some(s) = start.filter(|s| s.len() == theta0.len() && s.iter().all(|v| v.is_finite())) {
        theta0 = s;
    }
    let mut problem = Problem {
        geometry: Geometry::of(robot),
        described: described.clone(),
        free: free.clone(),
        coords: coords.clone(),
        samples,
        sigma_l,
        sigma_f: options.force_sigma,
        arm: robot.characteristic_length().max(1e-3),
        gauge,
        ea_scale,
        params: na34::DVector::from_column_slice(&theta0),
        residuals: na34::DVector::zeros(0),
        jacobian: na34::DMatrix::zeros(0, 0),
        rows: 0,
    };
    let rows: usize = problem
        .samples
        .iter()
        .map(|s| problem.sample_rows(s))
        .sum::<usize>()
        + problem.gauge_rows();
    let p = problem.p();
    problem.rows = rows;
    problem.residuals = na34::DVector::zeros(rows);
    problem.jacobian = na34::DMatrix::zeros(rows, p);
    // Poses at the initial guess, warm-started sample to sample in time order.
    {
        let mut prev = home.clone();
        for s in problem.samples.iter_mut() {
            s.q.clone_from(&prev);
            let _ = &mut prev;
        }
        // One pass of sequential solves: each sample starts from the previous one's pose.
        let theta = theta0.clone();
        let anchors = problem.anchors(&theta);
        let c = theta[free.len() * coords.len()..].to_vec();
        let mut kin = CableKinematics::default();
        let maxr = m + n;
        let (mut r, mut b) = (vec![0.0; maxr], vec![0.0; maxr * n]);
        let mut q = home.clone();
        let samples = std::mem::take(&mut problem.samples);
        let mut solved = Vec::with_capacity(samples.len());
        for mut s in samples {
            let rows = problem.sample_rows(&s);
            for _ in 0..30 {
                problem.evaluate(&s, &q, &anchors, &c, &mut kin, &mut r, &mut b, None);
                let (h, g) = normal(&b[..rows * n], &r[..rows], n);
                let Some(chol) = Chol::new(&h, n) else { break };
                let dq = chol.solve(&g);
                let mut step = 0.0_f64;
                for k in 0..n {
                    q[k] -= dq[k];
                    step = step.max(dq[k].abs());
                }
                if step < 1e-11 || !q.iter().all(|v| v.is_finite()) {
                    break;
                }
            }
            if !q.iter().all(|v| v.is_finite()) {
                q.clone_from(&home);
            }
            s.q.clone_from(&q);
            solved.push(s);
        }
        problem.samples = solved;
    }
    let n_samples = problem
        .samples
        .iter()
        .filter(|s| s.statics.is_none())
        .count();
    let n_dwells = problem.samples.len() - n_samples;
    let mut names = parameter_names(robot, &free, &coords);
    if ea_scale.is_some() {
        names.push("EA".to_string());
    }

    // Observability at the initial guess: refuse before giving a wrong answer.
    problem.update(&theta0);
    let dof = rows as f64 - (problem.samples.len() * n) as f64 - p as f64;
    if dof <= 0.0 {
        let (sv, _, _) = information(&problem.jacobian, p);
        return Err(CalibError::NotIdentifiable {
            reason: format!(
                "{} residuals for {} poses × {n} coordinates and {p} parameters: the run has \
                 too little data (it needs motion between several poses, and dwells at rest)",
                rows,
                problem.samples.len()
            ),
            singular_values: sv,
        });
    }
    let ea_at = |theta: &[f64]| ea_scale.map(|_| theta[p - 1]);
    observability(
        &problem.jacobian,
        p,
        &names,
        options.max_sigma,
        ea_at(&theta0),
        |inv| inv,
    )?;

    // A small first trust region (1 % of the scaled parameters, a few mm of anchor): the
    // valley between an anchor moving along its cable and its encoder offset is long and
    // narrow, and MINPACK's default (100 ×) jumps out of it into another basin.
    let (solved, report) = LevenbergMarquardt::new()
        .with_stepbound(0.01)
        .with_ftol(1e-10)
        .with_xtol(1e-10)
        .with_gtol(1e-10)
        .with_patience(100)
        .minimize(problem);
    let mut problem = solved;
    if !report.termination.was_successful() {
        return Err(CalibError::Solver(format!("{:?}", report.termination)));
    }
    let theta: Vec<f64> = problem.params.iter().copied().collect();
    problem.update(&theta);

    // Residuals.
    let mut sq = 0.0;
    let mut count = 0usize;
    let mut max = 0.0_f64;
    let mut st_sq = 0.0;
    let mut st_count = 0usize;
    let mut row = 0;
    for s in &problem.samples {
        let rows_s = problem.sample_rows(s);
        for i in 0..m {
            let v = problem.residuals[row + i] * sigma_l;
            sq += v * v;
            count += 1;
            max = max.max(v.abs());
        }
        for k in m..rows_s {
            let v = problem.residuals[row + k] * options.force_sigma;
            st_sq += v * v;
            st_count += 1;
        }
        row += rows_s;
    }
    let rss: f64 = problem.residuals.iter().map(|v| v * v).sum();
    let s2 = rss / dof;
    // The sandwich covariance with the scores' long-run covariance over the correlation
    // time (the module's "Uncertainty"), the encoder zeros' quantisation on every c_i.
    let dt = if log.len() > 1 {
        (log.time[log.len() - 1] - log.time[0]) / (log.len() - 1) as f64
    } else {
        0.0
    };
    let lags = if dt > 0.0 {
        ((options.correlation_time / (dt * stride_of(options) as f64)).round() as usize).max(1)
    } else {
        1
    };
    let long_run = bartlett(&scores(&problem), p, lags);
    let base = free.len() * coords.len();
    let quantisation = cpc * cpc / 12.0;
    let mut factor = 0.0_f64;
    let cov = observability(
        &problem.jacobian,
        p,
        &names,
        options.max_sigma,
        ea_at(&theta),
        |inv| {
            let mut cov = &inv * &long_run * &inv * (SIGMA_FACTOR * SIGMA_FACTOR);
            for k in 0..p {
                if inv[(k, k)] > 0.0 {
                    factor = factor.max(cov[(k, k)] / (s2 * inv[(k, k)]));
                }
            }
            for k in base..base + m {
                cov[(k, k)] += quantisation;
            }
            cov
        },
    )?;
    let (sv, _, _) = information(&problem.jacobian, p);

    let d = coords.len();
    let anchors_est = problem.anchors(&theta);
    let anchors = free
        .iter()
        .enumerate()
        .map(|(f, &i)| {
            let mut sigma = [0.0; 3];
            for (j, &k) in coords.iter().enumerate() {
                sigma[k] = cov[(f * d + j, f * d + j)].max(0.0).sqrt();
            }
            AnchorEstimate {
                cable: robot.cables[i].name.clone(),
                index: i,
                estimate: anchors_est[i],
                sigma,
                described: described[i],
            }
        })
        .collect();
    let encoder_offsets = match ea_scale {
        None => (0..m)
            .map(|i| {
                let c = theta[base + i];
                let scale = (ea + u_h[i]) / ea;
                OffsetEstimate {
                    cable: robot.cables[i].name.clone(),
                    estimate: c * scale - log.zero[i] * u_h[i] / ea,
                    sigma: cov[(base + i, base + i)].max(0.0).sqrt() * scale,
                }
            })
            .collect(),
        Some(ea_ref) => {
            // δ = c + (c − z) u_h κ with κ = θ/ea_ref; its variance from the gradient
            // (1 + u_h κ on c, (c − z) u_h / ea_ref on θ) and the covariance of (c, θ).
            let kappa = theta[p - 1] / ea_ref;
            (0..m)
                .map(|i| {
                    let (c, k) = (theta[base + i], base + i);
                    let gc = 1.0 + u_h[i] * kappa;
                    let gt = (c - log.zero[i]) * u_h[i] / ea_ref;
                    let var = gc * gc * cov[(k, k)]
                        + 2.0 * gc * gt * cov[(k, p - 1)]
                        + gt * gt * cov[(p - 1, p - 1)];
                    OffsetEstimate {
                        cable: robot.cables[i].name.clone(),
                        estimate: c + (c - log.zero[i]) * u_h[i] * kappa,
                        sigma: var.max(0.0).sqrt(),
                    }
                })
                .collect()
        }
    };
    let ea_estimate = match ea_scale {
        None => None,
        Some(ea_ref) => {
            let t = theta[p - 1];
            if t.is_nan() || t <= 0.0 {
                return Err(CalibError::NotIdentifiable {
                    reason: format!(
                        "the estimated EA is not positive (stretch parameter {:.3} mm): the \
                         data do not determine EA",
                        t * 1e3
                    ),
                    singular_values: sv,
                });
            }
            let st = cov[(p - 1, p - 1)].max(0.0).sqrt();
            Some(EaEstimate {
                estimate: ea_ref / t,
                sigma: ea_ref * st / (t * t),
                described: ea,
                reference_length: ea_ref / robot.limits.u_max,
                reference_force: robot.limits.u_max,
                stretch_sigma: st,
            })
        }
    };
    Ok((
        Calibration {
            anchors,
            encoder_offsets,
            ea: ea_estimate,
            residual_rms: if count > 0 {
                (sq / count as f64).sqrt()
            } else {
                0.0
            },
            residual_max: max,
            static_residual_rms: if st_count > 0 {
                (st_sq / st_count as f64).sqrt()
            } else {
                0.0
            },
            singular_values: sv,
            parameters: names,
            samples: n_samples,
            dwells: n_dwells,
            skipped,
            correlation_factor: factor,
            frame,
            evaluations: report.number_of_evaluations,
        },
        theta,
    ))
}

fn stride_of(options: &Options) -> usize {
    options.stride.max(1)
}

/// Per sample (in time order) its score `Ĵ_kᵀ r_k`, p values a sample.
fn scores(problem: &Problem) -> Vec<f64> {
    let p = problem.p();
    let mut g = vec![0.0; problem.samples.len() * p];
    let mut row = 0;
    for (k, s) in problem.samples.iter().enumerate() {
        let rows = problem.sample_rows(s);
        for i in row..row + rows {
            let r = problem.residuals[i];
            for j in 0..p {
                g[k * p + j] += problem.jacobian[(i, j)] * r;
            }
        }
        row += rows;
    }
    g
}

/// The Bartlett (Newey–West) long-run covariance of the sum of the scores `g` (p values a
/// sample), bandwidth `lags` samples: `Σ_k Σ_j (1 − |k − j|/L)₊ g_k g_jᵀ`, computed as
/// `(1/L) Σ_t W_t W_tᵀ` over every window `W_t` of L consecutive scores (zero-padded at
/// both ends), in O(N p²) from prefix sums.
fn bartlett(g: &[f64], p: usize, lags: usize) -> DMatrix<f64> {
    let n = g.len().checked_div(p).unwrap_or(0);
    let l = lags.max(1);
    let mut prefix = vec![0.0; (n + 1) * p];
    for k in 0..n {
        for j in 0..p {
            prefix[(k + 1) * p + j] = prefix[k * p + j] + g[k * p + j];
        }
    }
    let mut s = DMatrix::<f64>::zeros(p, p);
    let mut w = vec![0.0; p];
    for t in 0..n + l - 1 {
        // Window [t + 1 − L, t] clipped to the samples.
        let hi = (t + 1).min(n);
        let lo = (t + 1).saturating_sub(l);
        for j in 0..p {
            w[j] = prefix[hi * p + j] - prefix[lo * p + j];
        }
        for a in 0..p {
            for b in a..p {
                s[(a, b)] += w[a] * w[b];
            }
        }
    }
    for a in 0..p {
        for b in 0..a {
            s[(a, b)] = s[(b, a)];
        }
    }
    s / l as f64
}

fn parameter_names(robot: &Robot, free: &[usize], coords: &[usize]) -> Vec<String> {
    let axis = ["x", "y", "z"];
    let mut names = Vec::new();
    for &i in free {
        for &k in coords {
            names.push(format!("A{}.{}", robot.cables[i].name, axis[k]));
        }
    }
    for c in &robot.cables {
        names.push(format!("offset {}", c.name));
    }
    names
}

/// `(singular values in mm units, eigenvalues, eigenvectors)` of JᵀJ.
fn information(j: &na34::DMatrix<f64>, p: usize) -> (Vec<f64>, Vec<f64>, DMatrix<f64>) {
    let info = normal_matrix(j, p);
    let eig = SymmetricEigen::new(info.clone() * 1e-6);
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let sv = order
        .iter()
        .map(|&k| eig.eigenvalues[k].max(0.0).sqrt())
        .collect();
    let ev = order.iter().map(|&k| eig.eigenvalues[k]).collect();
    let vecs = DMatrix::from_fn(p, p, |r, c| eig.eigenvectors[(r, order[c])]);
    (sv, ev, vecs)
}

fn normal_matrix(j: &na34::DMatrix<f64>, p: usize) -> DMatrix<f64> {
    let mut info = DMatrix::<f64>::zeros(p, p);
    let rows = j.nrows();
    for a in 0..p {
        let ca = j.column(a);
        for b in a..p {
            let cb = j.column(b);
            let mut s = 0.0;
            for r in 0..rows {
                s += ca[r] * cb[r];
            }
            info[(a, b)] = s;
            info[(b, a)] = s;
        }
    }
    info
}

/// The covariance `covariance((JᵀJ)⁻¹)`, or the refusal naming the undetermined
/// parameters (a singular information, or a 1σ above `max_sigma`).
fn observability(
    j: &na34::DMatrix<f64>,
    p: usize,
    names: &[String],
    max_sigma: f64,
    ea_stretch: Option<f64>,
    covariance: impl FnOnce(DMatrix<f64>) -> DMatrix<f64>,
) -> Result<DMatrix<f64>, CalibError> {
    let (sv, _, vecs) = information(j, p);
    let largest = sv.first().copied().unwrap_or(0.0);
    let smallest = sv.last().copied().unwrap_or(0.0);
    let direction = |col: usize| {
        let v = vecs.column(col);
        let mut parts: Vec<(f64, &String)> = v.iter().copied().zip(names).collect();
        parts.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
        parts
            .iter()
            .filter(|(w, _)| w.abs() >= 0.2)
            .map(|(w, name)| format!("{w:+.2}·{name}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    if smallest.is_nan() || smallest <= 1e-9 * largest {
        return Err(CalibError::NotIdentifiable {
            reason: format!(
                "the data do not determine the combination {} (singular value {:.3e} against \
                 the largest {:.3e}): a change of it leaves every residual unchanged",
                direction(p - 1),
                smallest,
                largest
            ),
            singular_values: sv,
        });
    }
    let info = normal_matrix(j, p);
    let Some(inv) = info.try_inverse() else {
        return Err(CalibError::NotIdentifiable {
            reason: format!(
                "the information matrix is singular along {}",
                direction(p - 1)
            ),
            singular_values: sv,
        });
    };
    let cov = covariance(inv);
    // EA (the last parameter) first: a stretch the data cannot tell from the encoder
    // offsets makes the offsets undetermined too, and EA is the reason to name.
    let order = ea_stretch
        .map(|_| p - 1)
        .into_iter()
        .chain(0..p - usize::from(ea_stretch.is_some()));
    // EA's limit is also relative: a stretch near zero (EA near infinity) with a small
    // absolute 1σ is not a determined EA.
    let limit = |k: usize| match ea_stretch {
        Some(t) if k == p - 1 => max_sigma.min(EA_MAX_RELATIVE_SIGMA * t.abs()),
        _ => max_sigma,
    };
    if let Some(k) = order
        .into_iter()
        .find(|&k| cov[(k, k)].is_nan() || cov[(k, k)].sqrt() > limit(k))
    {
        if let (Some(t), true) = (ea_stretch, k == p - 1) {
            let others: Vec<&str> = (0..p - 1)
                .filter(|&j| cov[(j, j)].is_nan() || cov[(j, j)].sqrt() > max_sigma)
                .map(|j| names[j].as_str())
                .collect();
            return Err(CalibError::NotIdentifiable {
                reason: format!(
                    "EA is determined only to 1σ = {:.3} mm of stretch of the longest home \
                     span at u_max (±{:.0} % of EA; limit {:.3} mm, at most {:.0} % of EA): the \
                     cable tensions vary \
                     too little over the run to tell the cables' stretch from their encoder \
                     offsets and the anchors{}; the weakest combination is {}",
                    cov[(k, k)].sqrt() * 1e3,
                    100.0 * cov[(k, k)].sqrt() / t.abs(),
                    limit(k) * 1e3,
                    100.0 * EA_MAX_RELATIVE_SIGMA,
                    if others.is_empty() {
                        String::new()
                    } else {
                        format!(" (also over the limit: {})", others.join(", "))
                    },
                    direction(p - 1)
                ),
                singular_values: sv,
            });
        }
        return Err(CalibError::NotIdentifiable {
            reason: format!(
                "{} is determined only to 1σ = {:.3} mm (limit {:.3} mm); the weakest \
                 combination is {}: the run needs poses that tell these apart",
                names[k],
                cov[(k, k)].sqrt() * 1e3,
                max_sigma * 1e3,
                direction(p - 1)
            ),
            singular_values: sv,
        });
    }
    Ok(cov)
}

/// The information `AᵀP⊥A` one dwell at coordinates `q` (with cable forces `forces`)
/// gives about the parameters of `free` (their anchors' coordinates, then every encoder
/// constant), the pose projected out: what the planner maximises.
pub(crate) fn pose_information(
    robot: &Robot,
    free: &[usize],
    q: &[f64],
    forces: &[f64],
    options: &Options,
) -> DMatrix<f64> {
    let m = robot.m();
    let n = robot.n();
    let planar = !robot.dof.active().contains(&1);
    let coords: Vec<usize> = if planar { vec![0, 2] } else { vec![0, 1, 2] };
    let ea = robot.cable_stiffness;
    let sigma_l = options
        .length_sigma
        .unwrap_or(robot.drive.cable_per_count() / 12f64.sqrt());
    let described: Vec<[f64; 3]> = robot.cables.iter().map(|c| c.anchor).collect();
    let problem = Problem {
        geometry: Geometry::of(robot),
        described: described.clone(),
        free: free.to_vec(),
        coords,
        samples: Vec::new(),
        sigma_l,
        sigma_f: options.force_sigma,
        arm: robot.characteristic_length().max(1e-3),
        gauge: None,
        ea_scale: None,
        params: na34::DVector::zeros(0),
        residuals: na34::DVector::zeros(0),
        jacobian: na34::DMatrix::zeros(0, 0),
        rows: 0,
    };
    let p = problem.p();
    let sample = Sample {
        encoder: vec![0.0; m],
        stretch: forces.iter().map(|u| 1.0 + u.max(0.0) / ea).collect(),
        force: forces.iter().map(|u| u.max(0.0)).collect(),
        statics: Some(forces.to_vec()),
        q: q.to_vec(),
    };
    let rows = m + n;
    let mut kin = CableKinematics::default();
    let (mut r, mut b, mut a) = (vec![0.0; rows], vec![0.0; rows * n], vec![0.0; rows * p]);
    let c = vec![0.0; m];
    problem.evaluate(
        &sample,
        q,
        &described,
        &c,
        &mut kin,
        &mut r,
        &mut b,
        Some(&mut a),
    );
    let (h, _) = normal(&b, &r, n);
    let chol = Chol::new(&h, n);
    let mut proj = DMatrix::<f64>::zeros(rows, p);
    for j in 0..p {
        let mut bta = [0.0; 6];
        for i in 0..rows {
            for k in 0..n {
                bta[k] += b[i * n + k] * a[i * p + j];
            }
        }
        let x = chol.map_or([0.0; 6], |c| c.solve(&bta));
        for i in 0..rows {
            let mut v = a[i * p + j];
            for k in 0..n {
                v -= b[i * n + k] * x[k];
            }
            proj[(i, j)] = v;
        }
    }
    proj.transpose() * proj
}
