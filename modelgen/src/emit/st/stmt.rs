//! Statements and expressions: one straight-line IR program printed as ST, with the
//! proofs that every division, root and logarithm is safe.

use super::*;

/// For every slot of `program`, a floor `b > 0` that the slot's value is at least on
/// every input (NaN included), or `None` where no such floor is evident. The rules:
/// a positive constant is its own floor; `max(a, b)` has the larger floor of its operands
/// (`F_Max` and `f64::max` return the other operand for a NaN); `sqrt`, `abs`, `min`,
/// `+` and `select` of floored operands are floored (rounding is monotone).
pub fn divisor_floors(program: &Program) -> Vec<Option<f64>> {
    let mut floor: Vec<Option<f64>> = Vec::with_capacity(program.instrs.len());
    for instr in &program.instrs {
        let f = |s: Slot| floor.get(s.index()).copied().flatten();
        let value = match *instr {
            Instr::Const(c) if c > 0.0 && c.is_finite() => Some(c),
            Instr::Max(a, b) => match (f(a), f(b)) {
                (Some(x), Some(y)) => Some(x.max(y)),
                (x, y) => x.or(y),
            },
            Instr::Min(a, b) => match (f(a), f(b)) {
                (Some(x), Some(y)) => Some(x.min(y)),
                _ => None,
            },
            Instr::Add(a, b) => match (f(a), f(b)) {
                (Some(x), Some(y)) => Some(x + y),
                _ => None,
            },
            Instr::Sqrt(a) => f(a).map(taut_core::math::sqrt),
            Instr::Abs(a) => f(a),
            Instr::Select {
                then, otherwise, ..
            } => match (f(then), f(otherwise)) {
                (Some(x), Some(y)) => Some(x.min(y)),
                _ => None,
            },
            _ => None,
        };
        floor.push(value.filter(|v| *v > 0.0));
    }
    floor
}

/// For every slot, whether its value is never negative (it may be +0, −0 or NaN): the
/// arguments `SQRT` may take without an invalid-operation exception.
pub fn never_negative(program: &Program) -> Vec<bool> {
    let floors = divisor_floors(program);
    let mut ok: Vec<bool> = Vec::with_capacity(program.instrs.len());
    for (i, instr) in program.instrs.iter().enumerate() {
        let n = |s: Slot| ok.get(s.index()).copied().unwrap_or(false);
        let value = floors[i].is_some()
            || match *instr {
                Instr::Const(c) => c >= 0.0,
                Instr::Mul(a, b) => a == b || (n(a) && n(b)),
                Instr::Add(a, b) | Instr::Div(a, b) | Instr::Min(a, b) => n(a) && n(b),
                Instr::Max(a, b) => n(a) || n(b),
                Instr::Abs(_) | Instr::Exp(_) => true,
                Instr::Sqrt(a) => n(a),
                Instr::Select {
                    then, otherwise, ..
                } => n(then) && n(otherwise),
                _ => false,
            };
        ok.push(value);
    }
    ok
}

/// Prints one program's statements.
pub(super) struct Printer<'a> {
    pub(super) f: &'a Function,
    pub(super) inputs: Vec<String>,
    pub(super) floors: Vec<Option<f64>>,
    pub(super) never_negative: Vec<bool>,
}

impl Printer<'_> {
    pub(super) fn value(&self, s: Slot, in_operator: bool) -> Result<String, StError> {
        Ok(match self.f.program.instrs.get(s.index()) {
            Some(Instr::Const(c)) => {
                let lit = literal(*c).ok_or_else(|| {
                    error(
                        &self.f.name,
                        format!("slot {} is the non-finite constant {c}", s.0),
                    )
                })?;
                if in_operator && lit.starts_with('-') {
                    format!("({lit})")
                } else {
                    lit
                }
            }
            Some(Instr::Input(i)) => self.inputs[*i].clone(),
            Some(_) => temp(s.index()),
            None => return Err(error(&self.f.name, format!("slot {} is missing", s.0))),
        })
    }

    pub(super) fn op(&self, s: Slot) -> Result<String, StError> {
        self.value(s, true)
    }

    pub(super) fn arg(&self, s: Slot) -> Result<String, StError> {
        self.value(s, false)
    }

    /// The statements defining slot `i` (none for constants and inputs, inlined).
    pub(super) fn statements(&self, i: usize, out: &mut Vec<String>) -> Result<(), StError> {
        let t = temp(i);
        let call = |name: &str, args: &[Slot]| -> Result<String, StError> {
            let args = args
                .iter()
                .map(|&a| self.arg(a))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(format!("{t} := {name}({});", args.join(", ")))
        };
        let line = match self.f.program.instrs[i] {
            Instr::Const(_) | Instr::Input(_) => return Ok(()),
            Instr::Add(a, b) => format!("{t} := {} + {};", self.op(a)?, self.op(b)?),
            Instr::Sub(a, b) => format!("{t} := {} - {};", self.op(a)?, self.op(b)?),
            Instr::Mul(a, b) => format!("{t} := {} * {};", self.op(a)?, self.op(b)?),
            Instr::Neg(a) => format!("{t} := -{};", self.op(a)?),
            Instr::Div(a, b) => {
                let quotient = format!("{t} := {} / {};", self.op(a)?, self.op(b)?);
                if let Some(Instr::Const(c)) = self.f.program.instrs.get(b.index())
                    && *c != 0.0
                    && c.is_finite()
                {
                    // A non-zero literal divisor cannot raise.
                    quotient
                } else {
                    let floor = self.floors[b.index()].ok_or_else(|| {
                        error(
                            &self.f.name,
                            format!(
                                "slot {i} divides by slot {}, which is not provably non-zero: \
                                 the guarded ST would differ from the Rust at 0",
                                b.0
                            ),
                        )
                    })?;
                    let d = self.arg(b)?;
                    let floor = literal(floor).unwrap_or_default();
                    out.push(format!("IF {d} <> 0.0 THEN"));
                    out.push(format!("    {quotient}"));
                    out.push("ELSE".into());
                    out.push(format!(
                        "    {t} := 0.0; (* never runs: {d} >= {floor} > 0 on every input *)"
                    ));
                    out.push("END_IF;".into());
                    return Ok(());
                }
            }
            Instr::Sqrt(a) => {
                if !self.never_negative[a.index()] {
                    return Err(error(
                        &self.f.name,
                        format!("slot {i} takes the root of a value that may be negative"),
                    ));
                }
                call("SQRT", &[a])?
            }
            Instr::Ln(a) => {
                if self.floors[a.index()].is_none() {
                    return Err(error(
                        &self.f.name,
                        format!("slot {i} takes the logarithm of a value not provably positive"),
                    ));
                }
                call("LN", &[a])?
            }
            Instr::Sin(a) => call("SIN", &[a])?,
            Instr::Cos(a) => call("COS", &[a])?,
            Instr::Exp(a) => call("EXP", &[a])?,
            Instr::Abs(a) => call("ABS", &[a])?,
            Instr::Sign(a) => call("F_Sign", &[a])?,
            Instr::Min(a, b) => call("F_Min", &[a, b])?,
            Instr::Max(a, b) => call("F_Max", &[a, b])?,
            Instr::Select {
                cond,
                then,
                otherwise,
            } => {
                // `c > 0.0` without an ordered comparison (false for NaN, as the Rust's).
                out.push(format!("IF F_IsPositive({}) THEN", self.arg(cond)?));
                out.push(format!("    {t} := {};", self.arg(then)?));
                out.push("ELSE".into());
                out.push(format!("    {t} := {};", self.arg(otherwise)?));
                out.push("END_IF;".into());
                return Ok(());
            }
        };
        out.push(line);
        Ok(())
    }
}

/// Checks that `f`'s program inputs and outputs are its parameters' elements, in order.
pub(super) fn check_signature(f: &Function) -> Result<(), StError> {
    let inputs: Vec<String> = f.args.iter().flat_map(Param::element_names).collect();
    let outputs: Vec<String> = f.results.iter().flat_map(Param::element_names).collect();
    let program_outputs: Vec<String> = f.program.outputs.iter().map(|(n, _)| n.clone()).collect();
    if inputs != f.program.inputs || outputs != program_outputs {
        return Err(error(
            &f.name,
            "the program's inputs/outputs are not the parameters' elements in order",
        ));
    }
    if f.results.is_empty() {
        return Err(error(&f.name, "has no result"));
    }
    f.program
        .validate()
        .map_err(|e| error(&f.name, format!("invalid program: {e}")))
}

/// Whether `p` is a status result (printed as the ENUM).
pub(super) fn is_status(p: &Param) -> bool {
    p.shape == Shape::Scalar && p.name == "status"
}

/// The function block of one generated function.
pub(super) fn function_block(
    code: &RobotCode,
    f: &Function,
    version: &str,
) -> Result<Pou, StError> {
    check_signature(f)?;
    let name = fb_name(&f.name);
    let var = |p: &Param| {
        if is_status(p) {
            return Var::new(
                param_name(p),
                Ty::Status,
                format!(
                    "{}: E_TautStatus.Ok, Infeasible or Degenerate for the IR's code {}",
                    p.name, p.doc
                ),
            );
        }
        Var::new(
            param_name(p),
            Ty::of(code, p.shape),
            format!("{}: {}", p.name, p.doc),
        )
    };
    let inputs: Vec<Var> = f.args.iter().map(var).collect();
    let outputs: Vec<Var> = f.results.iter().map(var).collect();
    let printer = Printer {
        f,
        inputs: f
            .args
            .iter()
            .flat_map(|p| (0..p.shape.len()).map(move |k| element(p, k)))
            .collect(),
        floors: divisor_floors(&f.program),
        never_negative: never_negative(&f.program),
    };
    let mut body = Vec::new();
    let mut temps = Vec::new();
    let mut guarded = 0;
    for (i, instr) in f.program.instrs.iter().enumerate() {
        if matches!(instr, Instr::Const(_) | Instr::Input(_)) {
            continue;
        }
        let before = body.len();
        printer.statements(i, &mut body)?;
        if body[before..].iter().any(|l| l.contains(" <> 0.0 THEN")) {
            guarded += 1;
        }
        temps.push(Var::new(temp(i), Ty::LReal, ""));
    }
    body.push(format!(
        "(* Results: {} *)",
        f.results
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let mut outputs_iter = f.program.outputs.iter();
    for p in &f.results {
        for k in 0..p.shape.len() {
            let (_, s) = outputs_iter
                .next()
                .ok_or_else(|| error(&f.name, "fewer outputs than result elements"))?;
            let value = printer.arg(*s)?;
            if is_status(p) {
                // The IR's status code (0.0, 1.0 or 2.0, never NaN) as the ENUM, by
                // equality tests only.
                let target = element(p, k);
                body.push(format!("IF {value} = 0.0 THEN"));
                body.push(format!("    {target} := {};", status_member(0)));
                body.push(format!("ELSIF {value} = 1.0 THEN"));
                body.push(format!("    {target} := {};", status_member(1)));
                body.push("ELSE".into());
                body.push(format!("    {target} := {};", status_member(2)));
                body.push("END_IF;".into());
            } else {
                body.push(format!("{} := {value};", element(p, k)));
            }
        }
    }
    let mut comment = vec![format!("{name}: the generated function `{}`.", f.name)];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.extend(f.doc.iter().cloned());
    comment.push(String::new());
    comment.push(format!("Operations: {}.", crate::emit::rust::ops(f)));
    if guarded > 0 {
        comment.push(format!(
            "Divisions by a variable: {guarded}, each guarded by IF <divisor> <> 0.0 (no \
             floating-point exception); every divisor is provably at least a positive floor \
             (a MAX with a positive constant), so no ELSE branch ever runs and the results \
             equal the Rust's bit for bit."
        ));
    }
    comment.push(
        "Stateless: the outputs depend on this call's inputs only (temporaries in VAR_TEMP)."
            .into(),
    );
    let pou = Pou {
        name,
        kind: Kind::FunctionBlock,
        extends: None,
        comment,
        inputs,
        outputs,
        locals: Vec::new(),
        temps,
        body,
        methods: Vec::new(),
    };
    pou.check()?;
    Ok(pou)
}
