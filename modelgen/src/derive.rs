//! The functions generated for a robot, assembled from its symbolic model
//! ([`crate::symbolic`]), the control laws ([`crate::control`]) and the redistribution
//! ([`crate::solver`]): lengths, J, J̇, M, C, G, the null space, one damped Gauss–Newton step
//! of forward kinematics, `q ← q − (JᵀJ + μI)⁻¹ Jᵀ (l(q) − l_meas)`, the velocity estimate
//! `q̇ = (JᵀJ)⁻¹ Jᵀ l̇`, and the controller's functions, each scheduled into a straight-line
//! [`Program`] ([`robot_code`]).

use crate::codegen::{Function, Param, RobotCode, Shape};
use crate::expr::Expr;
use crate::ir::{IrError, Program};
use taut_model::Robot;

pub use crate::symbolic::{FK_DAMPING, MIN_CABLE_LENGTH, MIN_PIVOT, SymbolicModel, derive};
use crate::symbolic::{normal_equations_solve, var_vector};

fn flat(rows: &[Vec<Expr>]) -> Vec<Expr> {
    rows.iter().flatten().copied().collect()
}

fn outputs(params: &[&Param], exprs: &[&[Expr]]) -> Vec<(String, Expr)> {
    params
        .iter()
        .zip(exprs)
        .flat_map(|(p, es)| p.element_names().into_iter().zip(es.iter().copied()))
        .collect()
}

/// Everything generated for `robot`; `source` is the description path as it should appear
/// in file headers (relative, `/`-separated).
pub fn robot_code(robot: &Robot, source: &str) -> Result<RobotCode, IrError> {
    let mut model = derive(robot);
    let (n, m) = (robot.n(), robot.m());
    let q_arg = Param::new("q", Shape::Vector(n), "generalized coordinates (m, rad)");
    let qd_arg = Param::new("qd", Shape::Vector(n), "their rates (m/s, rad/s)");
    let lengths = Param::new("lengths", Shape::Vector(m), "cable lengths l_i (m)");
    let j = Param::new("j", Shape::Matrix(m, n), "J, with l̇ = J q̇");
    let jd = Param::new("jd", Shape::Matrix(m, n), "J̇ = dJ/dt along q̇");

    // Extra symbols for FK and the velocity estimate.
    let measured = var_vector(&mut model.graph, "lengths", m);
    let ld = var_vector(&mut model.graph, "ld", m);
    let residual: Vec<Expr> = model
        .lengths
        .iter()
        .zip(&measured)
        .map(|(&l, &lm)| model.graph.sub(l, lm))
        .collect();
    let step = normal_equations_solve(&mut model.graph, &model.jacobian, &residual, FK_DAMPING);
    let q_next: Vec<Expr> = model
        .q
        .iter()
        .zip(&step)
        .map(|(&qk, &dk)| model.graph.sub(qk, dk))
        .collect();
    let velocity = normal_equations_solve(&mut model.graph, &model.jacobian, &ld, 0.0);

    let g = &model.graph;
    let mut functions = Vec::new();
    let mut function = |name: &str,
                        doc: &[&str],
                        args: Vec<Param>,
                        results: Vec<Param>,
                        exprs: Vec<&[Expr]>,
                        inputs: Vec<Expr>|
     -> Result<(), IrError> {
        let refs: Vec<&Param> = results.iter().collect();
        let program = Program::schedule(g, &inputs, &outputs(&refs, &exprs))?;
        functions.push(Function {
            name: name.into(),
            doc: doc.iter().map(|s| s.to_string()).collect(),
            args,
            results,
            program,
        });
        Ok(())
    };
    let jf = flat(&model.jacobian);
    let jdf = flat(&model.jacobian_rate);
    function(
        "cable_lengths",
        &["Cable lengths `l_i = |a_i − p − R(θ) b_i|` (eqs. 1, 4)."],
        vec![q_arg.clone()],
        vec![lengths.clone()],
        vec![&model.lengths],
        model.q.clone(),
    )?;
    function(
        "jacobian",
        &["The Jacobian J with `l̇ = J q̇`: row i is `−[r_iᵀ, (R b_i × r_i)ᵀ E(θ)]` (eqs. 3, 6)."],
        vec![q_arg.clone()],
        vec![j.clone()],
        vec![&jf],
        model.q.clone(),
    )?;
    function(
        "lengths_and_jacobian",
        &["Lengths and J together, sharing the square roots and the trigonometry."],
        vec![q_arg.clone()],
        vec![lengths.clone(), j.clone()],
        vec![&model.lengths, &jf],
        model.q.clone(),
    )?;
    let both: Vec<Expr> = model.q.iter().chain(&model.qd).copied().collect();
    function(
        "kinematics",
        &[
            "Lengths, J and J̇ together, sharing their subexpressions.",
            "J̇ by the chain rule: `d(R b)/dt = ω × R b`, `ṙ = (l̇ − r (r·l̇)) / l`, `Ė = Σ ∂E/∂θ_k θ̇_k`.",
        ],
        vec![q_arg.clone(), qd_arg.clone()],
        vec![lengths.clone(), j.clone(), jd],
        vec![&model.lengths, &jf, &jdf],
        both.clone(),
    )?;
    let mf = flat(&model.mass);
    function(
        "mass_matrix",
        &["Inertia matrix `M = blockdiag(m I₃, Eᵀ R I_b Rᵀ E)` from the kinetic energy (eq. 7)."],
        vec![q_arg.clone()],
        vec![Param::new("mass", Shape::Matrix(n, n), "M (kg, kg·m)")],
        vec![&mf],
        model.q.clone(),
    )?;
    let cf = flat(&model.coriolis);
    function(
        "coriolis",
        &[
            "Coriolis/centrifugal matrix from the Christoffel symbols of M (eq. 8); `Ṁ − 2C` is skew.",
        ],
        vec![q_arg.clone(), qd_arg.clone()],
        vec![Param::new(
            "c",
            Shape::Matrix(n, n),
            "C, with the force C q̇",
        )],
        vec![&cf],
        both,
    )?;
    function(
        "gravity",
        &[
            "Gravity load `G = (0, 0, m g, 0, 0, 0)` on the active coordinates (eq. 5, left-hand side).",
        ],
        vec![q_arg.clone()],
        vec![Param::new("g", Shape::Vector(n), "G (N, N·m)")],
        vec![&model.gravity],
        model.q.clone(),
    )?;
    if let Some(v) = &model.null_space {
        function(
            "null_space",
            &[
                "A vector spanning null(Jᵀ) for redundancy 1: `v_i = (−1)^i det J_{−i}`, so `Jᵀ v = 0`.",
                "Not normalised; zero only where J loses rank.",
            ],
            vec![q_arg.clone()],
            vec![Param::new("v", Shape::Vector(m), "the null-space vector")],
            vec![v],
            model.q.clone(),
        )?;
    }
    let fk_inputs: Vec<Expr> = model.q.iter().chain(&measured).copied().collect();
    function(
        "fk_step",
        &[
            "One Gauss–Newton step of forward kinematics with Levenberg damping μ:",
            "`q ← q − (JᵀJ + μI)⁻¹ Jᵀ (l(q) − l_meas)`, unrolled Cholesky.",
        ],
        vec![
            q_arg.clone(),
            Param::new("lengths", Shape::Vector(m), "measured cable lengths (m)"),
        ],
        vec![Param::new("q_next", Shape::Vector(n), "the improved pose")],
        vec![&q_next],
        fk_inputs,
    )?;
    let vel_inputs: Vec<Expr> = model.q.iter().chain(&ld).copied().collect();
    function(
        "velocity",
        &["Velocity estimate `q̇ = J⁺ l̇ = (JᵀJ)⁻¹ Jᵀ l̇` from measured cable rates."],
        vec![
            q_arg,
            Param::new("ld", Shape::Vector(m), "measured cable rates l̇ (m/s)"),
        ],
        vec![Param::new("qd", Shape::Vector(n), "estimated rates")],
        vec![&velocity],
        vel_inputs,
    )?;

    // Force redistribution, redundancy 1: the closed form of `crate::solver` (its own graph).
    if m == n + 1 {
        functions.push(crate::solver::redistribution_function(
            n,
            m,
            &robot.redistribution_weights(),
        )?);
        functions.push(crate::solver::closed_form_function(n, m)?);
    }

    // The controller's parts (crate::control): observer and laws, drive layer, cable rates.
    functions.extend(crate::control::law_functions(&mut model, robot)?);
    functions.extend(crate::control::drive_functions(&mut model, robot)?);
    functions.push(crate::control::plausibility_function(&mut model, robot)?);
    let controller = Some(controller_defaults(robot));

    Ok(RobotCode {
        robot: robot.name.clone(),
        module: robot.name.replace('-', "_"),
        source: source.to_string(),
        source_hash: robot.source_hash,
        n,
        m,
        coordinates: robot
            .dof
            .coordinate_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        constants: vec![
            ("mass".into(), robot.mass, "Body mass (kg).".into()),
            (
                "gravity".into(),
                robot.gravity,
                "Gravitational acceleration (m/s²), along −z.".into(),
            ),
            (
                "u_min".into(),
                robot.limits.u_min,
                "Default lower cable-force limit (N).".into(),
            ),
            (
                "u_max".into(),
                robot.limits.u_max,
                "Default upper cable-force limit (N).".into(),
            ),
            (
                "period".into(),
                robot.control.period,
                "Default control period (s).".into(),
            ),
            (
                "fk_damping".into(),
                FK_DAMPING,
                "Levenberg damping μ of `fk_step`.".into(),
            ),
        ],
        vector_constants: vec![(
            "redistribution_weights".into(),
            robot.redistribution_weights(),
            format!(
                "Weights W of the redistribution fallback's wrench error `‖W (Jᵀu + w)‖`: 1 for \
                 forces, the characteristic length L = {} m for moments \
                 (docs/redistribution.md, \"Weighting\").",
                robot.characteristic_length()
            ),
        )],
        functions,
        controller,
    })
}

/// The generated controller's defaults, from the description.
fn controller_defaults(robot: &Robot) -> crate::codegen::ControllerDefaults {
    let g = &robot.gains;
    let rho_bar: Vec<f64> = g
        .epsilon_bar
        .iter()
        .zip(&g.gamma_bar)
        .map(|(e, c)| e + c)
        .collect();
    let d = &robot.drive;
    let max_cable_speed = d.max_motor_speed / d.gear_ratio * d.effective_radius();
    let v = |name: &str, values: &[f64], doc: &str| {
        (name.to_string(), values.to_vec(), doc.to_string())
    };
    let s = |name: &str, value: f64, doc: &str| (name.to_string(), value, doc.to_string());
    let c = &robot.compliance;
    let robust = robot.control.mode == taut_model::Mode::Robust;
    crate::codegen::ControllerDefaults {
        integral_law: robot.control.law == taut_model::Law::Integral,
        robust,
        robust_slack_floor: c.slack_floor,
        robust_observer_measured: c.observer_measured,
        home: robot.home_coordinates(),
        vectors: vec![
            v("alpha", &g.alpha, "α of S (eq. 18)."),
            v("beta", &g.beta, "β of S (eq. 18)."),
            v("alpha_bar", &g.alpha_bar, "ᾱ of S̄ (eq. 24)."),
            v("beta_bar", &g.beta_bar, "β̄ of S̄ (eq. 24)."),
            v("beta1", &g.beta1, "Observer gain β₁ (eq. 14)."),
            v("beta2", &g.beta2, "Observer gain β₂ (eq. 14)."),
            v("rho_bar", &rho_bar, "ρ̄ = ε̄ + γ̄ (eq. 31)."),
            v(
                "k1",
                &g.k1,
                "K₁ of law A (not in the paper: the description's choice).",
            ),
            v(
                "k2",
                &g.k2,
                "K₂ of law A (not in the paper: the description's choice).",
            ),
            v(
                "stiffness",
                &c.stiffness,
                "Law C: compliance stiffness K (N/m, N·m/rad).",
            ),
            v(
                "damping_ratio",
                &c.damping_ratio,
                "Law C: compliance damping ratio ζ.",
            ),
            v(
                "bandwidth",
                &c.bandwidth,
                "Law C: tracking bandwidth ω (rad/s).",
            ),
        ],
        scalars: vec![
            s("gamma1", g.gamma1, "Terminal exponent γ₁."),
            s("gamma2", g.gamma2, "Terminal exponent γ₂."),
            s("rho", g.rho, "Exponent ρ of law A."),
            s(
                "unit",
                robot.control.sliding_length_unit.metres(),
                "Metres per length unit of the sliding surfaces.",
            ),
            s(
                "force_kp",
                d.force_kp,
                "Force PI proportional gain ((m/s)/N).",
            ),
            s(
                "force_ki",
                d.force_ki,
                "Force PI integral gain ((m/s)/(N·s)).",
            ),
            s(
                "max_cable_speed",
                max_cable_speed,
                "Cable speed limit (m/s): the motor speed limit through the drum.",
            ),
            s(
                "slack_floor",
                if robust { c.slack_floor } else { 0.0 },
                "Slack floor of the drive layer (N), 0: off (the paper mode).",
            ),
            s(
                "observer_measured",
                if robust && c.observer_measured {
                    1.0
                } else {
                    0.0
                },
                "1: the observer sees the load cells, 0: the commanded forces (the paper mode).",
            ),
        ],
    }
}
