//! A realistic generator workload: cable kinematics of an 8-cable spatial robot (and a
//! 4-cable planar one) with the Jacobian J, its time derivative J̇, and the mass matrix M
//! with its Christoffel matrix C, scheduled into one program each. Prints op counts and
//! elapsed time (no assertion on time); checks the results numerically.

use std::time::Instant;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use taut_modelgen::expr::linalg::{
    Mat3, Vec3, cross, euler_rate, mat_mul, mat_vec, norm, rotation_zyx, transpose, vconst, vdiv,
    vec_mat, vsub,
};
use taut_modelgen::expr::{Expr, Graph};
use taut_modelgen::ir::Program;

/// Symbolic pose and rates of the full spatial model, with the coordinates that a planar
/// model fixes at zero replaced by the constant 0.
struct Pose {
    /// `(x, y, z, α, β, γ)`; fixed ones are the constant 0.
    q: [Expr; 6],
    /// The rates, the same shape.
    qd: [Expr; 6],
    /// Indices of the active coordinates.
    active: Vec<usize>,
}

impl Pose {
    fn new(g: &mut Graph, active: &[usize]) -> Self {
        const NAMES: [&str; 6] = ["x", "y", "z", "alpha", "beta", "gamma"];
        let zero = g.zero();
        let mut q = [zero; 6];
        let mut qd = [zero; 6];
        for &i in active {
            q[i] = g.var(NAMES[i]);
        }
        for &i in active {
            qd[i] = g.var(&format!("{}_dot", NAMES[i]));
        }
        Pose {
            q,
            qd,
            active: active.to_vec(),
        }
    }

    fn inputs(&self) -> Vec<Expr> {
        let mut v: Vec<Expr> = self.active.iter().map(|&i| self.q[i]).collect();
        v.extend(self.active.iter().map(|&i| self.qd[i]));
        v
    }

    fn pairs(&self) -> Vec<(Expr, Expr)> {
        self.active
            .iter()
            .map(|&i| (self.q[i], self.qd[i]))
            .collect()
    }
}

struct Kinematics {
    lengths: Vec<Expr>,
    units: Vec<Vec3>,
    /// Rows of J restricted to the active coordinates.
    j: Vec<Vec<Expr>>,
    jdot: Vec<Vec<Expr>>,
}

fn kinematics(g: &mut Graph, pose: &Pose, anchors: &[[f64; 3]], attach: &[[f64; 3]]) -> Kinematics {
    let p = [pose.q[0], pose.q[1], pose.q[2]];
    let r = rotation_zyx(g, pose.q[3], pose.q[4], pose.q[5]);
    let e = euler_rate(g, pose.q[4], pose.q[5]);
    let pairs = pose.pairs();
    let mut k = Kinematics {
        lengths: vec![],
        units: vec![],
        j: vec![],
        jdot: vec![],
    };
    for (a, b) in anchors.iter().zip(attach) {
        let a = vconst(g, *a);
        let b = vconst(g, *b);
        let rb = mat_vec(g, r, b);
        let ap = vsub(g, a, p);
        let l = vsub(g, ap, rb);
        let len = norm(g, l);
        let u = vdiv(g, l, len);
        let c = cross(g, rb, u);
        let ce = vec_mat(g, c, e);
        let full: Vec<Expr> = u.iter().chain(ce.iter()).map(|&x| g.neg(x)).collect();
        let row: Vec<Expr> = pose.active.iter().map(|&i| full[i]).collect();
        let drow: Vec<Expr> = row.iter().map(|&x| g.time_derivative(x, &pairs)).collect();
        k.lengths.push(len);
        k.units.push(u);
        k.j.push(row);
        k.jdot.push(drow);
    }
    k
}

/// `M = blockdiag(m·I, Eᵀ R I_b Rᵀ E)` restricted to the active coordinates, and the
/// Christoffel matrix `C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)·q̇_k`.
fn dynamics(
    g: &mut Graph,
    pose: &Pose,
    mass: f64,
    inertia: [f64; 3],
) -> (Vec<Vec<Expr>>, Vec<Vec<Expr>>) {
    let r = rotation_zyx(g, pose.q[3], pose.q[4], pose.q[5]);
    let e = euler_rate(g, pose.q[4], pose.q[5]);
    let ib: Mat3 = {
        let z = g.zero();
        let d = inertia.map(|x| g.constant(x));
        [[d[0], z, z], [z, d[1], z], [z, z, d[2]]]
    };
    let rt_e = mat_mul(g, transpose(r), e);
    let i_rte = mat_mul(g, ib, rt_e);
    let mr = mat_mul(g, transpose(rt_e), i_rte);
    let m = g.constant(mass);
    let zero = g.zero();
    let mut full = vec![vec![zero; 6]; 6];
    for i in 0..3 {
        full[i][i] = m;
        for j in 0..3 {
            full[3 + i][3 + j] = mr[i][j];
        }
    }
    let act = &pose.active;
    let mm: Vec<Vec<Expr>> = act
        .iter()
        .map(|&i| act.iter().map(|&j| full[i][j]).collect())
        .collect();
    let n = act.len();
    let q: Vec<Expr> = act.iter().map(|&i| pose.q[i]).collect();
    let qd: Vec<Expr> = act.iter().map(|&i| pose.qd[i]).collect();
    // dm[k][i][j] = ∂M_ij/∂q_k
    let dm: Vec<Vec<Vec<Expr>>> = q
        .iter()
        .map(|&qk| {
            mm.iter()
                .map(|row| row.iter().map(|&x| g.diff(x, qk)).collect())
                .collect()
        })
        .collect();
    let half = g.constant(0.5);
    let mut c = vec![vec![zero; n]; n];
    for i in 0..n {
        for j in 0..n {
            let mut acc = g.zero();
            for k in 0..n {
                let s = g.add(dm[k][i][j], dm[j][i][k]);
                let s = g.sub(s, dm[i][j][k]);
                let s = g.mul(half, s);
                let t = g.mul(s, qd[k]);
                acc = g.add(acc, t);
            }
            c[i][j] = acc;
        }
    }
    (mm, c)
}

fn spatial_geometry() -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let mut anchors = Vec::new();
    let mut attach = Vec::new();
    for &sx in &[-1.0, 1.0] {
        for &sy in &[-1.0, 1.0] {
            for &sz in &[-1.0, 1.0] {
                anchors.push([2.0 * sx, 1.5 * sy, 1.0 + sz]);
                attach.push([0.2 * sx * sz, 0.15 * sy, 0.1 * sz]);
            }
        }
    }
    (anchors, attach)
}

struct Built {
    graph: Graph,
    pose: Pose,
    kin: Kinematics,
    m: Vec<Vec<Expr>>,
    c: Vec<Vec<Expr>>,
    program: Program,
}

fn build(active: &[usize], anchors: &[[f64; 3]], attach: &[[f64; 3]]) -> Built {
    let mut g = Graph::new();
    let pose = Pose::new(&mut g, active);
    let kin = kinematics(&mut g, &pose, anchors, attach);
    let (m, c) = dynamics(&mut g, &pose, 5.0, [0.05, 0.08, 0.1]);
    let mut outs: Vec<(String, Expr)> = Vec::new();
    for (i, len) in kin.lengths.iter().enumerate() {
        outs.push((format!("l{i}"), *len));
        for k in 0..3 {
            outs.push((format!("r{i}_{k}"), kin.units[i][k]));
        }
        for (j, (&jj, &jd)) in kin.j[i].iter().zip(&kin.jdot[i]).enumerate() {
            outs.push((format!("J{i}_{j}"), jj));
            outs.push((format!("Jdot{i}_{j}"), jd));
        }
    }
    for (i, (mrow, crow)) in m.iter().zip(&c).enumerate() {
        for (j, (&mij, &cij)) in mrow.iter().zip(crow).enumerate() {
            outs.push((format!("M{i}_{j}"), mij));
            outs.push((format!("C{i}_{j}"), cij));
        }
    }
    let program = Program::schedule(&g, &pose.inputs(), &outs).expect("schedules");
    Built {
        graph: g,
        pose,
        kin,
        m,
        c,
        program,
    }
}

#[test]
fn eight_cable_spatial_kinematics_and_dynamics_schedule_quickly() {
    let (anchors, attach) = spatial_geometry();
    let t0 = Instant::now();
    let b = build(&[0, 1, 2, 3, 4, 5], &anchors, &attach);
    let elapsed = t0.elapsed();
    let ops = b.program.op_count();
    println!(
        "8-cable spatial: {} outputs, {} graph nodes, {} instructions, {ops}, built in {:.1} ms",
        b.program.outputs.len(),
        b.graph.len(),
        b.program.instrs.len(),
        elapsed.as_secs_f64() * 1e3
    );
    assert_eq!(b.program.outputs.len(), 8 * (4 + 12) + 72);
    b.program.validate().expect("valid program");
}

#[test]
fn four_cable_planar_kinematics_and_dynamics_schedule_quickly() {
    let anchors = [
        [-1.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 0.0, -1.0],
        [-1.0, 0.0, -1.0],
    ];
    let attach = [
        [-0.1, 0.0, 0.05],
        [0.1, 0.0, 0.05],
        [0.1, 0.0, -0.05],
        [-0.1, 0.0, -0.05],
    ];
    let t0 = Instant::now();
    let b = build(&[0, 2, 4], &anchors, &attach);
    let elapsed = t0.elapsed();
    println!(
        "4-cable planar: {} graph nodes, {} instructions, {}, built in {:.1} ms",
        b.graph.len(),
        b.program.instrs.len(),
        b.program.op_count(),
        elapsed.as_secs_f64() * 1e3
    );
    // The planar model has C ≡ 0 and M = diag(m, m, I_yy).
    let zero = b.graph.as_const(b.c[0][0]);
    assert_eq!(zero, Some(0.0));
    for row in &b.c {
        for &cij in row {
            assert_eq!(b.graph.as_const(cij), Some(0.0), "C is identically zero");
        }
    }
    let diag: Vec<_> = (0..3).map(|i| b.graph.as_const(b.m[i][i])).collect();
    assert_eq!(diag, vec![Some(5.0), Some(5.0), Some(0.08)]);
}

#[test]
fn jacobian_times_pose_rate_is_the_time_derivative_of_the_cable_lengths() {
    let (anchors, attach) = spatial_geometry();
    let mut b = build(&[0, 1, 2, 3, 4, 5], &anchors, &attach);
    let pairs = b.pose.pairs();
    let ldot: Vec<Expr> = b
        .kin
        .lengths
        .iter()
        .map(|&l| b.graph.time_derivative(l, &pairs))
        .collect();
    let mut rng = SmallRng::seed_from_u64(3);
    for _ in 0..50 {
        let env: Vec<f64> = (0..12)
            .map(|k| {
                if k < 6 {
                    rng.random_range(-0.3..0.3)
                } else {
                    rng.random_range(-1.0..1.0)
                }
            })
            .collect();
        let out = b.program.eval(&env);
        let by_name = |name: &str| {
            let k = b
                .program
                .outputs
                .iter()
                .position(|(n, _)| n == name)
                .expect("output");
            out[k]
        };
        for (i, &ld) in ldot.iter().enumerate() {
            let want = b.graph.eval(ld, &env);
            let got: f64 = (0..6)
                .map(|j| by_name(&format!("J{i}_{j}")) * env[6 + j])
                .sum();
            assert!(
                (got - want).abs() < 1e-12 * (1.0 + want.abs()),
                "cable {i}: J·ẋ {got}, l̇ {want}"
            );
        }
        // Ṁ − 2C is skew-symmetric.
        let pairs = b.pose.pairs();
        for i in 0..6 {
            for j in 0..6 {
                let mdij = b.graph.time_derivative(b.m[i][j], &pairs);
                let mdji = b.graph.time_derivative(b.m[j][i], &pairs);
                let s = b.graph.eval(mdij, &env) - 2.0 * by_name(&format!("C{i}_{j}"))
                    + b.graph.eval(mdji, &env)
                    - 2.0 * by_name(&format!("C{j}_{i}"));
                assert!(s.abs() < 1e-12, "(Ṁ − 2C) not skew at ({i}, {j}): {s}");
            }
        }
    }
}
