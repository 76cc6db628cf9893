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
        Some(plausibility),
    ) = (
        find("law_integral"),
        find("law_terminal"),
        find("law_compliant"),
        redistribute_call(code)?,
        find("cable_rates"),
        find("drive"),
        find("velocity"),
        find("plausibility"),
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
            "Ok, Infeasible, Degenerate, or a fault with the hold: InputFault, OutputFault, \
             ParamsFault, LengthSpike, ForceSpike, LengthResidual, PoseJump \
             (taut_core::control::Status)",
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
        Var::new(
            "aVelLast",
            vec_n(),
            "the rate estimate of the last accepted sample",
        ),
        Var::new(
            "aLengthsLast",
            vec_m(),
            "the cable lengths of the last accepted sample",
        ),
        Var::new(
            "aForcesLast",
            vec_m(),
            "the load-cell readings of the last accepted sample",
        ),
        Var::new(
            "fStale",
            Ty::LReal,
            "control periods since the last accepted sample, minus one (0 in normal running)",
        ),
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
        Var::new("fbPlausibility", fb("plausibility"), ""),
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
        Var::new("bParams", Ty::Bool, ""),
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
    let mut body = params_check(n)?;
    body.extend([
        "IF NOT bInitialised THEN".to_string(),
        format!("    Reset(aStart := {GVL}.aHome);"),
        "END_IF;".into(),
        "(* Inputs: NaN or infinite gives an input fault and a hold, the state kept (tested on \
         the bits: no comparison of a NaN, no floating-point exception). *)"
            .into(),
        "bFinite := TRUE;".into(),
    ]);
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
        "IF bFirst THEN".into(),
        "    fInit := 1.0;".into(),
        "ELSE".into(),
        "    fInit := 0.0;".into(),
        "END_IF;".into(),
        "(* Plausibility (taut_core::control, Plausibility): a force or length spike, lengths \
         no pose fits, a pose jump: a hold with its status, the sample rejected; the angles \
         brought to the reference's branch. *)"
            .into(),
    ]);
    let plausibility_value = |p: &Param| -> Result<String, StError> {
        Ok(match p.name.as_str() {
            "q" => "fbForwardKinematics.aPose".into(),
            "lengths" => "aLengths".into(),
            "u_meas" => "aForcesMeas".into(),
            "lengths_last" => "aLengthsLast".into(),
            "forces_last" => "aForcesLast".into(),
            "q_last" => "aEstimate".into(),
            "qd_last" => "aVelLast".into(),
            "xd" => "aPoseRef".into(),
            "first" => "fInit".into(),
            "cycles" => "fStale + 1.0".into(),
            other if params.iter().any(|(n, _)| n == other) => param_name(p),
            other => {
                return Err(error(
                    &plausibility.name,
                    format!("FB_Controller has no value for `{other}`"),
                ));
            }
        })
    };
    body.push(call(plausibility, "fbPlausibility", &plausibility_value)?);
    let check = format!("fbPlausibility.{}", out(plausibility, 1, Shape::Scalar)?);
    for (k, status) in [
        (1, "ForceSpike"),
        (2, "LengthSpike"),
        (3, "LengthResidual"),
        (4, "PoseJump"),
    ] {
        body.extend([
            format!("IF {check} = {k}.0 THEN"),
            format!("    Hold(eFault := E_TautStatus.{status});"),
            "    RETURN;".into(),
            "END_IF;".into(),
        ]);
    }
    body.extend([
        format!(
            "aPoseNew := fbPlausibility.{};",
            out(plausibility, 0, sv)?
        ),
        format!(
            "fbVelocity({} := aPoseNew, {} := aCableRates);",
            param_name(&velocity.args[0]),
            param_name(&velocity.args[1])
        ),
        format!("aVelNew := fbVelocity.{};", out(velocity, 0, sv)?),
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
        "aVelLast := aVelNew;".into(),
        "aLengthsLast := aLengths;".into(),
        "aForcesLast := aForcesMeas;".into(),
        "fStale := 0.0;".into(),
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
             the PI, forgets the last accepted sample (the next call's plausibility checks do \
             not compare with it), and sets the last cycle's forces to the static ones at \
             aStart (the redistribution of the gravity wrench), as the Rust Controller::reset."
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
        "    aVelLast[nK] := 0.0;".into(),
        "END_FOR;".into(),
        "fSinceReset := 0.0;".into(),
        "fStale := 0.0;".into(),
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
             measured forces, the pose estimate of the last accepted cycle; the state is kept, \
             the sample not accepted (one more period since the last accepted one)."
                .into(),
        ],
        inputs: vec![Var::new(
            "eFault",
            Ty::Status,
            "the fault (InputFault, OutputFault, ParamsFault, LengthSpike, ForceSpike, \
             LengthResidual or PoseJump)",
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
            "fStale := fStale + 1.0;".into(),
            "eStatus := eFault;".into(),
        ],
    };
    let mut comment = vec!["FB_Controller: the robot's controller, once per fPeriod.".to_string()];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(
        format!("Forward kinematics, plausibility checks, velocity estimate, observer, tracking \
         law (B, A or C by nLaw), force redistribution ({}) and the drive layer, step for \
         step as the Rust Controller::step of this robot: same blocks, same order, same \
         state. Parameters outside their ranges (as taut_core::control::Params::validate), \
         NaN or infinite inputs, measurements no motion explains (FB_Plausibility), or a \
         non-finite computed value give a fault status and a hold (zero cable speed), the \
         state kept. The gains, limits and period are inputs \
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

/// The statements of `FB_Controller` that test its parameter inputs against
/// `taut_core::control::Params::validate` (the same rules, the same bounds: a zero period,
/// pushing cables or a NaN gain give `ParamsFault` and a hold, as the Rust step), trap-free:
/// every value is tested finite on its bits before any arithmetic, and the ordered tests
/// are signs of differences of finite values (`F_IsPositive`, `F_IsNegative`).
fn params_check(n: usize) -> Result<Vec<String>, StError> {
    use taut_core::control as c;
    let lit = |v: f64| literal(v).ok_or_else(|| error("FB_Controller", "a non-finite bound"));
    let (gain_max, exponent_max) = (lit(c::GAIN_MAX)?, lit(c::EXPONENT_MAX)?);
    let mut lines = vec![
        "(* Parameters: each in its range (taut_core::control::Params::validate), or a \
         ParamsFault and a hold. Tested finite on the bits first, then by the sign of a \
         difference of finite values: no comparison of a NaN. *)"
            .to_string(),
        "bParams := TRUE;".into(),
    ];
    // `fail` is evaluated only when `x` (and every name in `also`) is finite.
    let rule = |lines: &mut Vec<String>, x: &str, also: &[&str], fail: String| {
        let mut finite = format!("F_IsFinite({x})");
        for a in also {
            finite.push_str(&format!(" AND F_IsFinite({a})"));
        }
        lines.extend([
            format!("IF NOT ({finite}) THEN"),
            "    bParams := FALSE;".into(),
            format!("ELSIF {fail} THEN"),
            "    bParams := FALSE;".into(),
            "END_IF;".into(),
        ]);
    };
    rule(
        &mut lines,
        "fPeriod",
        &[],
        format!(
            "F_IsNegative(fPeriod - {}) OR F_IsPositive(fPeriod - {})",
            lit(c::PERIOD_MIN)?,
            lit(c::PERIOD_MAX)?
        ),
    );
    rule(&mut lines, "fUMin", &[], "F_IsNegative(fUMin)".into());
    rule(
        &mut lines,
        "fUMax",
        &[],
        format!("F_IsPositive(fUMax - {})", lit(c::FORCE_MAX)?),
    );
    rule(
        &mut lines,
        "fUMin",
        &["fUMax"],
        "NOT F_IsPositive(fUMax - fUMin)".into(),
    );
    // Positive, or (`zero_ok`) at least 0; at most GAIN_MAX.
    let gain = |x: &str, zero_ok: bool| {
        if zero_ok {
            format!("F_IsNegative({x}) OR F_IsPositive({x} - {gain_max})")
        } else {
            format!("NOT F_IsPositive({x}) OR F_IsPositive({x} - {gain_max})")
        }
    };
    let mut vectors = vec![format!("FOR nI := 1 TO {n} DO")];
    for (name, zero_ok) in [
        ("aAlpha", false),
        ("aBeta", false),
        ("aAlphaBar", false),
        ("aBetaBar", false),
        ("aBeta1", false),
        ("aBeta2", false),
        ("aRhoBar", true),
        ("aK1", false),
        ("aK2", false),
        ("aStiffness", false),
        ("aDampingRatio", true),
        ("aBandwidth", false),
    ] {
        let x = format!("{name}[nI]");
        let mut inner = Vec::new();
        rule(&mut inner, &x, &[], gain(&x, zero_ok));
        vectors.extend(inner.into_iter().map(|l| format!("    {l}")));
    }
    vectors.push("END_FOR;".into());
    lines.extend(vectors);
    rule(
        &mut lines,
        "fGamma2",
        &[],
        "NOT F_IsPositive(fGamma2 - 1.0) OR NOT F_IsNegative(fGamma2 - 2.0)".into(),
    );
    rule(
        &mut lines,
        "fGamma1",
        &["fGamma2"],
        format!("NOT F_IsPositive(fGamma1 - fGamma2) OR F_IsPositive(fGamma1 - {exponent_max})"),
    );
    rule(
        &mut lines,
        "fRho",
        &[],
        format!("NOT F_IsPositive(fRho) OR F_IsPositive(fRho - {exponent_max})"),
    );
    rule(&mut lines, "fUnit", &[], gain("fUnit", false));
    rule(&mut lines, "fForceKp", &[], gain("fForceKp", true));
    rule(&mut lines, "fForceKi", &[], gain("fForceKi", true));
    rule(
        &mut lines,
        "fMaxCableSpeed",
        &[],
        gain("fMaxCableSpeed", false),
    );
    rule(
        &mut lines,
        "fSlackFloor",
        &["fUMax"],
        "F_IsNegative(fSlackFloor) OR NOT F_IsPositive(fUMax - fSlackFloor)".into(),
    );
    lines.extend([
        "IF NOT bParams THEN".into(),
        "    Hold(eFault := E_TautStatus.ParamsFault);".into(),
        "    RETURN;".into(),
        "END_IF;".into(),
    ]);
    Ok(lines)
}
