//! The composed blocks: `FB_ForwardKinematics`, `FB_Controller` and the helper functions.

use super::*;

/// `FB_ForwardKinematics`: `FB_FkStep` iterated, as the Rust `forward_kinematics`.
pub(super) fn forward_kinematics(code: &RobotCode, version: &str) -> Result<Pou, StError> {
    let step = code
        .functions
        .iter()
        .find(|f| f.name == "fk_step")
        .ok_or_else(|| {
            error(
                "fk_step",
                "is required for FB_ForwardKinematics but missing",
            )
        })?;
    let shapes: Vec<Shape> = step.args.iter().map(|p| p.shape).collect();
    let results: Vec<Shape> = step.results.iter().map(|p| p.shape).collect();
    if shapes != [Shape::Vector(code.n), Shape::Vector(code.m)]
        || results != [Shape::Vector(code.n)]
    {
        return Err(error(
            "fk_step",
            "must map (q: [n], lengths: [m]) to q_next: [n]",
        ));
    }
    let (q, lengths, next) = (
        param_name(&step.args[0]),
        param_name(&step.args[1]),
        param_name(&step.results[0]),
    );
    let fb = fb_name(&step.name);
    let mut comment =
        vec!["FB_ForwardKinematics: forward kinematics from measured cable lengths.".to_string()];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(format!(
        "The pose whose cable lengths are aLengths, by GVL_Robot.nFkIterations ({}) damped \
         Gauss-Newton steps ({fb}) warm-started from aPoseStart, normally the pose of the \
         previous cycle; the fixed count keeps the cost the same every cycle (the loop bound \
         is that constant's literal value).",
        crate::emit::rust::FK_ITERATIONS
    ));
    comment.push(format!(
        "Operations: {} x {fb} ({}).",
        crate::emit::rust::FK_ITERATIONS,
        crate::emit::rust::ops(step)
    ));
    let pou = Pou {
        name: "FB_ForwardKinematics".into(),
        kind: Kind::FunctionBlock,
        extends: None,
        comment,
        inputs: vec![
            Var::new(
                "aLengths",
                Ty::array(code, &[code.m]),
                "measured cable lengths (m)",
            ),
            Var::new(
                "aPoseStart",
                Ty::array(code, &[code.n]),
                "the pose to start from (m, rad)",
            ),
        ],
        outputs: vec![Var::new(
            "aPose",
            Ty::array(code, &[code.n]),
            "the pose after the last step (m, rad)",
        )],
        locals: vec![
            Var::new(
                "fbStep",
                Ty::Derived(fb.clone()),
                "one damped Gauss-Newton step",
            ),
            Var::new("nStep", Ty::Int, "loop counter"),
        ],
        temps: Vec::new(),
        body: vec![
            "aPose := aPoseStart;".into(),
            format!(
                "FOR nStep := 1 TO {} DO (* {GVL}.nFkIterations *)",
                crate::emit::rust::FK_ITERATIONS
            ),
            format!("    fbStep({q} := aPose, {lengths} := aLengths);"),
            format!("    aPose := fbStep.{next};"),
            "END_FOR;".into(),
        ],
        methods: Vec::new(),
    };
    pou.check()?;
    Ok(pou)
}

/// `FB_Controller`: the Rust `Controller` of the robot, step for step, with its robot's
/// `FB_Redistribute` (the closed form of redundancy 1, the active-set block of r ≥ 2:
/// [`redistribute_call`]) — `None` for robots without control laws.
pub(super) fn controller(code: &RobotCode, version: &str) -> Result<Option<Pou>, StError> {
    let Some(defaults) = &code.controller else {
        return Ok(None);
    };
    let find = |name: &str| code.functions.iter().find(|f| f.name == name);
    let (
        Some(integral),
        Some(terminal),
        Some(compliant),
        Some(redistribute),
        Some(rates),
        Some(drive),
        Some(velocity),
    ) = (
        find("law_integral"),
        find("law_terminal"),
        find("law_compliant"),
        redistribute_call(code)?,
        find("cable_rates"),
        find("drive"),
        find("velocity"),
    )
    else {
        return Ok(None);
    };
    let (n, m) = (code.n, code.m);
    let vec_n = || Ty::array(code, &[n]);
    let vec_m = || Ty::array(code, &[m]);
    let constant = |name: &str| {
        code.constants
            .iter()
            .find(|(c, _, _)| c == name)
            .map(|(_, v, _)| vec![*v])
    };
    // The description's default of a runtime parameter, as literals: a start value that
    // needs no qualified access to the GVL (whose `...Default` constant it equals).
    let default = |name: &str| -> Result<Vec<String>, StError> {
        let values = constant(name)
            .or_else(|| {
                defaults
                    .vectors
                    .iter()
                    .find(|(v, _, _)| v == name)
                    .map(|(_, v, _)| v.clone())
            })
            .or_else(|| {
                defaults
                    .scalars
                    .iter()
                    .find(|(v, _, _)| v == name)
                    .map(|(_, v, _)| vec![*v])
            })
            .ok_or_else(|| error(name, "FB_Controller has no default for it"))?;
        values
            .iter()
            .map(|&v| literal(v).ok_or_else(|| error(name, "a non-finite default")))
            .collect()
    };
    let mut inputs = vec![
        Var::new(
            "aLengths",
            vec_m(),
            "measured cable lengths (m), from the encoders",
        ),
        Var::new("aCableRates", vec_m(), "measured cable rates (m/s)"),
        Var::new(
            "aForcesMeas",
            vec_m(),
            "measured cable forces (N), from the load cells",
        ),
        Var::new("aPoseRef", vec_n(), "reference pose (m, rad)"),
        Var::new("aVelRef", vec_n(), "reference rate (m/s, rad/s)"),
        Var::new("aAccRef", vec_n(), "reference acceleration"),
        Var::new("aJerkRef", vec_n(), "reference jerk"),
        Var {
            name: "nLaw".into(),
            ty: Ty::Int,
            init: Some(vec![default_law(defaults).to_string()]),
            doc: format!(
                "0 law B (integral), 1 law A (terminal), 2 law C (compliant); default \
                 {GVL}.nLawDefault"
            ),
        },
    ];
    // The runtime parameters (the Rust `Params`), defaults from the GVL; inputs keep their
    // values between calls, so a PLC program tunes them online.
    let mut params: Vec<(String, String)> = Vec::new();
    for (name, doc) in [
        ("period", "control period T (s)"),
        ("u_min", "lower cable-force limit (N)"),
        ("u_max", "upper cable-force limit (N)"),
    ] {
        params.push((name.into(), doc.into()));
    }
    for (name, _, doc) in &defaults.vectors {
        params.push((name.clone(), doc.clone()));
    }
    for (name, _, doc) in &defaults.scalars {
        params.push((name.clone(), doc.clone()));
    }
    for (name, doc) in &params {
        let vector = defaults.vectors.iter().any(|(v, _, _)| v == name);
        let st = format!("{}{}", if vector { "a" } else { "f" }, camel(name));
        inputs.push(Var {
            init: Some(default(name)?),
            ty: if vector { vec_n() } else { Ty::LReal },
            doc: format!(
                "{}; default {GVL}.{}",
                doc.trim_end_matches('.'),
                gvl_name(&st, true)
            ),
            name: st,
        });
    }
    let outputs = vec![
        Var::new(
            "aCableSpeed",
            vec_m(),
            "cable speed commands (m/s, positive pays out); zero on a fault",
        ),
        Var::new(
            "aForces",
            vec_m(),
            "the force set-points (N); the measured forces on a fault",
        ),
        Var::new(
            "aWrench",
            vec_n(),
            "the law's wrench (N, N m); zero on a fault",
        ),
        Var::new("aPose", vec_n(), "the estimated pose (m, rad)"),
        Var::new("aVel", vec_n(), "the estimated rates; zero on a fault"),
        Var::new(
            "aDisturbance",
            vec_n(),
            "the observer's disturbance estimate; zero on a fault",
        ),
        Var::new(
            "eStatus",
            Ty::Status,
            "Ok, Infeasible, Degenerate, InputFault or OutputFault (taut_core::control::Status)",
        ),
    ];
    let fb = |name: &str| Ty::Derived(fb_name(name));
    let locals = vec![
        Var::new(
            "aEstimate",
            vec_n(),
            "the pose estimate: the forward-kinematics warm start",
        ),
        Var::new("aZ1", vec_n(), "observer state z1"),
        Var::new("aZ2", vec_n(), "observer state z2"),
        Var::new("aUbar", vec_n(), "law B's integral state"),
        Var::new("aDelta", vec_n(), "law C's compliance offset"),
        Var::new("aDeltaRate", vec_n(), "law C's compliance offset rate"),
        Var::new("aTare", vec_n(), "law C's tare of the observed force"),
        Var::new(
            "fSinceReset",
            Ty::LReal,
            "time since the last reset (s), for law C's tare window",
        ),
        Var::new("aForcesPrev", vec_m(), "the last cycle's force set-points"),
        Var::new("aPi", vec_m(), "the force PI's integrals"),
        Var::new("bFirst", Ty::Bool, "no step since the last reset"),
        Var::new(
            "bInitialised",
            Ty::Bool,
            "Reset has run (at the first call, at the home pose)",
        ),
        Var::new(
            "fbForwardKinematics",
            Ty::Derived("FB_ForwardKinematics".into()),
            "",
        ),
        Var::new("fbVelocity", fb("velocity"), ""),
        Var::new("fbLawIntegral", fb("law_integral"), ""),
        Var::new("fbLawTerminal", fb("law_terminal"), ""),
        Var::new("fbLawCompliant", fb("law_compliant"), ""),
        Var::new("fbRedistribute", Ty::Derived("FB_Redistribute".into()), ""),
        Var::new("fbCableRates", fb("cable_rates"), ""),
        Var::new("fbDrive", fb("drive"), ""),
        Var::new("fbJacobian", fb("jacobian"), ""),
        Var::new("fbGravity", fb("gravity"), ""),
    ];
    let temps = vec![
        Var::new("aPoseNew", vec_n(), ""),
        Var::new("aVelNew", vec_n(), ""),
        Var::new("aWrenchNew", vec_n(), ""),
        Var::new("aUbarNew", vec_n(), ""),
        Var::new("aDeltaNew", vec_n(), ""),
        Var::new("aDeltaRateNew", vec_n(), ""),
        Var::new("aTareNew", vec_n(), ""),
        Var::new("fTaring", Ty::LReal, ""),
        Var::new("aPoseTrack", vec_n(), ""),
        Var::new("aVelTrack", vec_n(), ""),
        Var::new("aZ1New", vec_n(), ""),
        Var::new("aZ2New", vec_n(), ""),
        Var::new("aDisturbanceNew", vec_n(), ""),
        Var::new("aJ", Ty::array(code, &[m, n]), ""),
        Var::new("aForcesNew", vec_m(), ""),
        Var::new("fInit", Ty::LReal, ""),
        Var::new("eCode", Ty::Status, ""),
        Var::new("nI", Ty::Int, ""),
        Var::new("bFinite", Ty::Bool, ""),
    ];

    // A law's arguments by their Rust names.
    let law_arg = |f: &Function, p: &Param| -> Result<String, StError> {
        Ok(match p.name.as_str() {
            "q" => "aPoseNew".into(),
            "qd" => "aVelNew".into(),
            "xd" => "aPoseRef".into(),
            "xd_d" => "aVelRef".into(),
            "xd_dd" => "aAccRef".into(),
            "xd_ddd" => "aJerkRef".into(),
            "z1" => "aZ1".into(),
            "z2" => "aZ2".into(),
            "u_prev" => "aForcesPrev".into(),
            "u_meas" => "aForcesMeas".into(),
            "ubar" => "aUbar".into(),
            "delta" => "aDelta".into(),
            "delta_d" => "aDeltaRate".into(),
            "tare" => "aTare".into(),
            "taring" => "fTaring".into(),
            "init" => "fInit".into(),
            other if params.iter().any(|(n, _)| n == other) => param_name(p),
            other => {
                return Err(error(
                    &f.name,
                    format!("FB_Controller has no value for `{other}`"),
                ));
            }
        })
    };
    let call = |f: &Function, instance: &str, value: &dyn Fn(&Param) -> Result<String, StError>| {
        let args = f
            .args
            .iter()
            .map(|p| Ok(format!("{} := {}", param_name(p), value(p)?)))
            .collect::<Result<Vec<_>, StError>>()?;
        Ok::<String, StError>(format!("{instance}({});", args.join(", ")))
    };
    let out = |f: &Function, k: usize, shape: Shape| -> Result<String, StError> {
        match f.results.get(k) {
            Some(p) if p.shape == shape => Ok(param_name(p)),
            _ => Err(error(
                &f.name,
                format!("result {k} is not what FB_Controller expects"),
            )),
        }
    };
    let finite = |arrays: &[&str], k: usize| -> Vec<String> {
        let mut lines = vec![format!("FOR nI := 1 TO {k} DO")];
        for a in arrays {
            lines.push(format!("    bFinite := bFinite AND F_IsFinite({a}[nI]);"));
        }
        lines.push("END_FOR;".into());
        lines
    };
    let sv = Shape::Vector(n);
    let mut body = vec![
        "IF NOT bInitialised THEN".to_string(),
        format!("    Reset(aStart := {GVL}.aHome);"),
        "END_IF;".into(),
        "(* Inputs: NaN or infinite gives an input fault and a hold, the state kept (tested on \
         the bits: no comparison of a NaN, no floating-point exception). *)"
            .into(),
        "bFinite := TRUE;".into(),
    ];
    body.extend(finite(&["aLengths", "aCableRates", "aForcesMeas"], m));
    body.extend(finite(&["aPoseRef", "aVelRef", "aAccRef", "aJerkRef"], n));
    body.extend([
        "IF NOT bFinite THEN".to_string(),
        "    Hold(eFault := E_TautStatus.InputFault);".into(),
        "    RETURN;".into(),
        "END_IF;".into(),
        "(* Forward kinematics from the measured lengths, warm-started; velocity estimate. *)"
            .into(),
        "fbForwardKinematics(aLengths := aLengths, aPoseStart := aEstimate);".into(),
        "aPoseNew := fbForwardKinematics.aPose;".into(),
        format!(
            "fbVelocity({} := aPoseNew, {} := aCableRates);",
            param_name(&velocity.args[0]),
            param_name(&velocity.args[1])
        ),
        format!("aVelNew := fbVelocity.{};", out(velocity, 0, sv)?),
        "IF bFirst THEN".into(),
        "    fInit := 1.0;".into(),
        "ELSE".into(),
        "    fInit := 0.0;".into(),
        "END_IF;".into(),
        "(* The observer (eq. 14) and the tracking law: C (the robust mode), A (eqs. 17-18) \
         or B (eqs. 23-33). *)"
            .into(),
        "IF nLaw = 2 THEN".into(),
        "    (* Law C's tare window: the first TARE_TIME after a reset (fSinceReset < TARE_TIME, \
         tested on the bits). *)"
            .into(),
        format!(
            "    IF F_IsPositive({} - fSinceReset) THEN",
            literal(taut_core::control::TARE_TIME).unwrap_or_else(|| "0.5".into())
        ),
        "        fTaring := 1.0;".into(),
        "    ELSE".into(),
        "        fTaring := 0.0;".into(),
        "    END_IF;".into(),
        format!(
            "    {}",
            call(compliant, "fbLawCompliant", &|p| law_arg(compliant, p))?
        ),
        format!(
            "    aWrenchNew := fbLawCompliant.{};",
            out(compliant, 0, sv)?
        ),
        "    aUbarNew := aUbar;".into(),
        format!(
            "    aDeltaNew := fbLawCompliant.{};",
            out(compliant, 1, sv)?
        ),
        format!(
            "    aDeltaRateNew := fbLawCompliant.{};",
            out(compliant, 2, sv)?
        ),
        format!(
            "    aJ := fbLawCompliant.{};",
            out(compliant, 3, Shape::Matrix(m, n))?
        ),
        format!("    aZ1New := fbLawCompliant.{};", out(compliant, 4, sv)?),
        format!("    aZ2New := fbLawCompliant.{};", out(compliant, 5, sv)?),
        format!(
            "    aDisturbanceNew := fbLawCompliant.{};",
            out(compliant, 6, sv)?
        ),
        format!("    aTareNew := fbLawCompliant.{};", out(compliant, 7, sv)?),
        "ELSIF nLaw = 1 THEN".into(),
        format!(
            "    {}",
            call(terminal, "fbLawTerminal", &|p| law_arg(terminal, p))?
        ),
        format!("    aWrenchNew := fbLawTerminal.{};", out(terminal, 0, sv)?),
        "    aUbarNew := aUbar;".into(),
        "    aDeltaNew := aDelta;".into(),
        "    aDeltaRateNew := aDeltaRate;".into(),
        "    aTareNew := aTare;".into(),
        format!(
            "    aJ := fbLawTerminal.{};",
            out(terminal, 2, Shape::Matrix(m, n))?
        ),
        format!("    aZ1New := fbLawTerminal.{};", out(terminal, 3, sv)?),
        format!("    aZ2New := fbLawTerminal.{};", out(terminal, 4, sv)?),
        format!(
            "    aDisturbanceNew := fbLawTerminal.{};",
            out(terminal, 5, sv)?
        ),
        "ELSE".into(),
        format!(
            "    {}",
            call(integral, "fbLawIntegral", &|p| law_arg(integral, p))?
        ),
        format!("    aWrenchNew := fbLawIntegral.{};", out(integral, 0, sv)?),
        format!("    aUbarNew := fbLawIntegral.{};", out(integral, 1, sv)?),
        format!(
            "    aJ := fbLawIntegral.{};",
            out(integral, 3, Shape::Matrix(m, n))?
        ),
        format!("    aZ1New := fbLawIntegral.{};", out(integral, 4, sv)?),
        format!("    aZ2New := fbLawIntegral.{};", out(integral, 5, sv)?),
        format!(
            "    aDisturbanceNew := fbLawIntegral.{};",
            out(integral, 6, sv)?
        ),
        "    aDeltaNew := aDelta;".into(),
        "    aDeltaRateNew := aDeltaRate;".into(),
        "    aTareNew := aTare;".into(),
        "END_IF;".into(),
        format!(
            "(* Force redistribution (eqs. 34-36), {}, with the limits [MAX(u_min, slack floor), u_max]: the drive layer raises a set-point below the floor anyway. *)",
            redistribute.what
        ),
        format!(
            "fbRedistribute({} := aJ, {} := aWrenchNew, {} := F_Max(fUMin, fSlackFloor), {} := fUMax);",
            redistribute.inputs[0],
            redistribute.inputs[1],
            redistribute.inputs[2],
            redistribute.inputs[3]
        ),
        format!("aForcesNew := fbRedistribute.{};", redistribute.forces),
    ]);
    let status = format!("fbRedistribute.{}", redistribute.status);
    body.extend([
        format!("eCode := {status};"),
        "(* The drive layer: cable speed from the reference's cable rates and the force PI. *)"
            .into(),
        "(* The reference the law tracks: law C's compliant reference aPoseRef + aDelta, else \
         aPoseRef. *)"
            .into(),
        format!("FOR nI := 1 TO {n} DO"),
        "    IF nLaw = 2 THEN".into(),
        "        aPoseTrack[nI] := aPoseRef[nI] + aDeltaNew[nI];".into(),
        "        aVelTrack[nI] := aVelRef[nI] + aDeltaRateNew[nI];".into(),
        "    ELSE".into(),
        "        aPoseTrack[nI] := aPoseRef[nI];".into(),
        "        aVelTrack[nI] := aVelRef[nI];".into(),
        "    END_IF;".into(),
        "END_FOR;".into(),
        format!(
            "fbCableRates({} := aPoseTrack, {} := aVelTrack);",
            param_name(&rates.args[0]),
            param_name(&rates.args[1])
        ),
    ]);
    let drive_value = |p: &Param| -> Result<String, StError> {
        Ok(match p.name.as_str() {
            "u_s" => "aForcesNew".into(),
            "u_meas" => "aForcesMeas".into(),
            "ld_d" => format!("fbCableRates.{}", out(rates, 0, Shape::Vector(m))?),
            "pi" => "aPi".into(),
            other if params.iter().any(|(n, _)| n == other) => param_name(p),
            other => {
                return Err(error(
                    &drive.name,
                    format!("FB_Controller has no value for `{other}`"),
                ));
            }
        })
    };
    body.push(call(drive, "fbDrive", &drive_value)?);
    let speed = format!("fbDrive.{}", out(drive, 0, Shape::Vector(m))?);
    let pi_next = format!("fbDrive.{}", out(drive, 1, Shape::Vector(m))?);
    body.push("(* Every computed value finite, or an output fault and a hold. *)".into());
    body.push("bFinite := TRUE;".into());
    body.extend(finite(
        &[
            "aPoseNew",
            "aVelNew",
            "aWrenchNew",
            "aUbarNew",
            "aDeltaNew",
            "aDeltaRateNew",
            "aTareNew",
            "aZ1New",
            "aZ2New",
        ],
        n,
    ));
    body.extend(finite(&["aForcesNew", &speed, &pi_next], m));
    body.extend([
        "IF NOT bFinite THEN".to_string(),
        "    Hold(eFault := E_TautStatus.OutputFault);".into(),
        "    RETURN;".into(),
        "END_IF;".into(),
        "aEstimate := aPoseNew;".into(),
        "aZ1 := aZ1New;".into(),
        "aZ2 := aZ2New;".into(),
        "aUbar := aUbarNew;".into(),
        "aDelta := aDeltaNew;".into(),
        "aDeltaRate := aDeltaRateNew;".into(),
        "aTare := aTareNew;".into(),
        "fSinceReset := fSinceReset + fPeriod;".into(),
        "aForcesPrev := aForcesNew;".into(),
        format!("aPi := {pi_next};"),
        "bFirst := FALSE;".into(),
        format!("aCableSpeed := {speed};"),
        "aForces := aForcesNew;".into(),
        "aWrench := aWrenchNew;".into(),
        "aPose := aPoseNew;".into(),
        "aVel := aVelNew;".into(),
        "aDisturbance := aDisturbanceNew;".into(),
        "eStatus := eCode;".into(),
    ]);
    let jac = find("jacobian").ok_or_else(|| error("jacobian", "needed by FB_Controller"))?;
    let grav = find("gravity").ok_or_else(|| error("gravity", "needed by FB_Controller"))?;
    let mut reset = Method {
        name: "Reset".into(),
        private: false,
        comment: vec![
            "Reset: restarts at aStart (the body at rest there): clears the observer, the law and \
             the PI, and sets the last cycle's forces to the static ones at aStart (the \
             redistribution of the gravity wrench), as the Rust Controller::reset."
                .into(),
        ],
        inputs: vec![Var::new(
            "aStart",
            vec_n(),
            "the pose to restart at (m, rad)",
        )],
        locals: Vec::new(),
        temps: vec![Var::new("nK", Ty::Int, "")],
        body: Vec::new(),
    };
    reset.body = vec![
        "aEstimate := aStart;".into(),
        format!("FOR nK := 1 TO {n} DO"),
        "    aZ1[nK] := 0.0;".into(),
        "    aZ2[nK] := 0.0;".into(),
        "    aUbar[nK] := 0.0;".into(),
        "    aDelta[nK] := 0.0;".into(),
        "    aDeltaRate[nK] := 0.0;".into(),
        "    aTare[nK] := 0.0;".into(),
        "END_FOR;".into(),
        "fSinceReset := 0.0;".into(),
        format!("FOR nK := 1 TO {m} DO"),
        "    aPi[nK] := 0.0;".into(),
        "END_FOR;".into(),
        "bFirst := TRUE;".into(),
        "bInitialised := TRUE;".into(),
        format!("fbJacobian({} := aStart);", param_name(&jac.args[0])),
        format!("fbGravity({} := aStart);", param_name(&grav.args[0])),
    ];
    if let Some(cold) = redistribute.cold_start {
        reset.body.push(format!(
            "fbRedistribute.{cold}(); (* the active set starts cold *)"
        ));
    }
    reset.body.extend([
        format!(
            "fbRedistribute({} := fbJacobian.{}, {} := fbGravity.{}, {} := F_Max(fUMin, fSlackFloor), {} := fUMax);",
            redistribute.inputs[0],
            out(jac, 0, Shape::Matrix(m, n))?,
            redistribute.inputs[1],
            out(grav, 0, Shape::Vector(n))?,
            redistribute.inputs[2],
            redistribute.inputs[3]
        ),
        format!("aForcesPrev := fbRedistribute.{};", redistribute.forces),
    ]);
    let hold = Method {
        name: "Hold".into(),
        private: true,
        comment: vec![
            "Hold: the output of a fault: zero cable speed, wrench, rates and disturbance, the \
             measured forces, the pose estimate of the last good cycle; the state is kept."
                .into(),
        ],
        inputs: vec![Var::new(
            "eFault",
            Ty::Status,
            "the fault: InputFault or OutputFault",
        )],
        locals: Vec::new(),
        temps: vec![Var::new("nK", Ty::Int, "")],
        body: vec![
            format!("FOR nK := 1 TO {m} DO"),
            "    aCableSpeed[nK] := 0.0;".into(),
            "    aForces[nK] := aForcesMeas[nK];".into(),
            "END_FOR;".into(),
            format!("FOR nK := 1 TO {n} DO"),
            "    aWrench[nK] := 0.0;".into(),
            "    aVel[nK] := 0.0;".into(),
            "    aDisturbance[nK] := 0.0;".into(),
            "END_FOR;".into(),
            "aPose := aEstimate;".into(),
            "eStatus := eFault;".into(),
        ],
    };
    let mut comment = vec!["FB_Controller: the robot's controller, once per fPeriod.".to_string()];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(
        format!("Forward kinematics, velocity estimate, observer, tracking law (B, A or C by \
         nLaw), force redistribution ({}) and the drive layer, step for step \
         as the Rust Controller::step of this robot: same blocks, same order, same state. \
         NaN or infinite inputs, or a non-finite computed value, give a fault status and a \
         hold (zero cable speed), the state kept. The gains, limits and period are inputs \
         whose start values are the description's defaults (the literals of the \
         GVL_Robot ...Default constants); change them between calls to tune online. Hold, \
         the output of a fault, is PRIVATE. The first call resets at GVL_Robot.aHome (with the limits then in force); \
         call Reset to restart elsewhere.", redistribute.what),
    );
    let pou = Pou {
        name: "FB_Controller".into(),
        kind: Kind::FunctionBlock,
        extends: None,
        comment,
        inputs,
        outputs,
        locals,
        temps,
        body,
        methods: vec![reset, hold],
    };
    pou.check()?;
    Ok(Some(pou))
}

/// The description's default law code: 0 law B (integral), 1 law A (terminal), 2 law C
/// (compliant, the robust mode).
pub(super) fn default_law(d: &crate::codegen::ControllerDefaults) -> i32 {
    if d.robust {
        2
    } else if d.integral_law {
        0
    } else {
        1
    }
}

/// The masks of an IEEE binary64 as LWORD literals: exponent, mantissa, sign.
const EXPONENT: &str = "16#7FF0000000000000";
const MANTISSA: &str = "16#000FFFFFFFFFFFFF";
const SIGN: &str = "16#8000000000000000";
const ZERO: &str = "16#0000000000000000";

/// The helper functions: `F_IsNaN`, `F_IsFinite`, `F_IsPositive`, `F_IsNegative` (on the
/// bits of the value, through [`BITS_UNION`]: no floating-point comparison, so no
/// invalid-operation exception on a NaN), and `F_Sign`, `F_Min`, `F_Max` built on them
/// (the only ordered comparison, in `F_Min`/`F_Max`, sees two non-NaN operands).
pub(super) fn helpers(code: &RobotCode, version: &str) -> Vec<Pou> {
    let input = |name: &str| Var::new(name, Ty::LReal, "");
    let helper = |name: &str, kind: Kind, what: &str, inputs: Vec<Var>, body: &[String]| {
        let mut comment = vec![format!("{name}: {what}")];
        comment.extend(provenance(code, version));
        let locals = if kind == Kind::Predicate {
            vec![Var::new(
                "uBits",
                Ty::Derived(BITS_UNION.into()),
                "the argument's bits",
            )]
        } else {
            Vec::new()
        };
        Pou {
            name: name.into(),
            kind,
            extends: None,
            comment,
            inputs,
            outputs: Vec::new(),
            locals,
            temps: Vec::new(),
            body: body.to_vec(),
            methods: Vec::new(),
        }
    };
    let bits = "uBits.fValue := fX;".to_string();
    let lines = |l: &[&str]| l.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        helper(
            "F_IsNaN",
            Kind::Predicate,
            "whether fX is a NaN (all exponent bits set, a non-zero mantissa), as f64::is_nan, \
             tested on the bits: no comparison of a floating-point value, so no IEEE \
             invalid-operation exception whatever fX is.",
            vec![input("fX")],
            &[
                bits.clone(),
                format!(
                    "F_IsNaN := (uBits.nBits AND {EXPONENT}) = {EXPONENT} AND \
                     (uBits.nBits AND {MANTISSA}) <> {ZERO};"
                ),
            ],
        ),
        helper(
            "F_IsFinite",
            Kind::Predicate,
            "whether fX is neither NaN nor infinite (not all exponent bits set), as \
             f64::is_finite, tested on the bits (no floating-point comparison).",
            vec![input("fX")],
            &[
                bits.clone(),
                format!("F_IsFinite := (uBits.nBits AND {EXPONENT}) <> {EXPONENT};"),
            ],
        ),
        helper(
            "F_IsPositive",
            Kind::Predicate,
            "fX > 0.0 (false for NaN and for both zeros), tested on the bits: the sign bit \
             clear, not +0.0, not a NaN.",
            vec![input("fX")],
            &[
                bits.clone(),
                format!(
                    "F_IsPositive := (uBits.nBits AND {SIGN}) = {ZERO} AND uBits.nBits <> {ZERO} \
                     AND NOT F_IsNaN(fX);"
                ),
            ],
        ),
        helper(
            "F_IsNegative",
            Kind::Predicate,
            "fX < 0.0 (false for NaN and for both zeros), tested on the bits: the sign bit \
             set, not -0.0, not a NaN.",
            vec![input("fX")],
            &[
                bits,
                format!(
                    "F_IsNegative := (uBits.nBits AND {SIGN}) <> {ZERO} AND uBits.nBits <> {SIGN} \
                     AND NOT F_IsNaN(fX);"
                ),
            ],
        ),
        helper(
            "F_Max",
            Kind::Function,
            "the larger of fA and fB as Rust's f64::max on x86-64: fB when fA is NaN, fA when \
             fB is NaN, else fB if fB > fA, else fA (ties give fA). The ordered comparison \
             only ever sees two non-NaN operands.",
            vec![input("fA"), input("fB")],
            &lines(&[
                "IF F_IsNaN(fA) THEN",
                "    F_Max := fB;",
                "ELSIF F_IsNaN(fB) THEN",
                "    F_Max := fA;",
                "ELSIF fB > fA THEN",
                "    F_Max := fB;",
                "ELSE",
                "    F_Max := fA;",
                "END_IF;",
            ]),
        ),
        helper(
            "F_Min",
            Kind::Function,
            "the smaller of fA and fB as Rust's f64::min on x86-64: fB when fA is NaN, fA when \
             fB is NaN, else fB if fB < fA, else fA (ties give fA). The ordered comparison \
             only ever sees two non-NaN operands.",
            vec![input("fA"), input("fB")],
            &lines(&[
                "IF F_IsNaN(fA) THEN",
                "    F_Min := fB;",
                "ELSIF F_IsNaN(fB) THEN",
                "    F_Min := fA;",
                "ELSIF fB < fA THEN",
                "    F_Min := fB;",
                "ELSE",
                "    F_Min := fA;",
                "END_IF;",
            ]),
        ),
        helper(
            "F_Sign",
            Kind::Function,
            "sign(fX): 1.0 if fX > 0, -1.0 if fX < 0, else 0.0 (also for NaN), as \
             taut_core::scalar::sign, without a floating-point comparison.",
            vec![input("fX")],
            &lines(&[
                "IF F_IsPositive(fX) THEN",
                "    F_Sign := 1.0;",
                "ELSIF F_IsNegative(fX) THEN",
                "    F_Sign := -1.0;",
                "ELSE",
                "    F_Sign := 0.0;",
                "END_IF;",
            ]),
        ),
    ]
}
