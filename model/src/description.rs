//! The TOML robot description: schema, unit conversion, and errors located by line and field.
//!
//! The format is documented key by key in `docs/description-format.md`;
//! `robots/paper-config1.toml` is its reference example. Reading happens in two steps:
//!
//! 1. **Structure** (this module): the text is parsed into a TOML tree that keeps the byte
//!    span of every key and value; it is then walked against the schema. Unknown keys,
//!    missing fields, wrong types, NaN/infinite numbers and unknown enum names are errors
//!    located at the offending key or value (a missing field at the table that lacks it).
//!    Lengths and angles are converted from the `[units]` of the file to SI (m, rad),
//!    motor speeds from rpm to rad/s. The span of every value read is kept by field path.
//! 2. **Meaning** ([`crate::validate::check`]): the rules a working robot obeys (positive
//!    mass, positive definite inertia, enough cables, full-rank J and a wrench-feasible
//!    home pose, …). A broken rule names a field; its span from step 1 gives the location.

use crate::error::DescriptionError;
use crate::locate::{field_near, line_column};
use crate::robot::{
    Cable, Compliance, Control, Drive, Gains, Law, LengthUnit, Limits, Mode, Robot, fnv1a64,
};
use crate::validate::{self, Problem};
use nalgebra::Matrix3;
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use taut_core::Dof;
use toml::Spanned;
use toml::de::{DeArray, DeTable, DeValue};

/// Gravitational acceleration used for every robot, m/s² (not part of the description).
pub const GRAVITY: f64 = 9.81;

/// Reads, converts and validates the description at `path`.
///
/// At most [`validate::MAX_FILE_BYTES`] are read: a larger file (or an endless one such
/// as `/dev/zero`) is refused before any parsing.
pub fn load(path: &Path) -> Result<Robot, DescriptionError> {
    let text = read_limited(path, validate::MAX_FILE_BYTES, "description").map_err(|message| {
        DescriptionError {
            file: path.to_path_buf(),
            line: 1,
            column: 1,
            field: String::new(),
            message,
        }
    })?;
    from_str(&text, path)
}

/// Reads the UTF-8 text file `path` of at most `limit` bytes (`what` names it in the
/// message): never more than `limit + 1` bytes are read, whatever the file is.
pub fn read_limited(path: &Path, limit: usize, what: &str) -> Result<String, String> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read the {what}: {e}"))?;
    let mut bytes = Vec::new();
    file.take(limit as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read the {what}: {e}"))?;
    if bytes.len() > limit {
        return Err(format!(
            "the {what} is larger than the size limit of {limit} bytes (nothing was parsed)"
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "the {what} is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Parses, converts and validates description text; `path` is used in error messages.
///
/// Text longer than [`validate::MAX_FILE_BYTES`] is refused before parsing.
pub fn from_str(text: &str, path: &Path) -> Result<Robot, DescriptionError> {
    let mut reader = Reader {
        text,
        file: path,
        spans: HashMap::new(),
    };
    if text.len() > validate::MAX_FILE_BYTES {
        return Err(reader.error_at(
            0,
            String::new(),
            format!(
                "the description is {} bytes, more than the limit of {} bytes",
                text.len(),
                validate::MAX_FILE_BYTES
            ),
        ));
    }
    let root = DeTable::parse(text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        reader.error_at(
            offset,
            field_near(text, offset),
            format!("TOML syntax error: {}", e.message().trim_end()),
        )
    })?;
    let span = root.span();
    let root = Table {
        path: String::new(),
        span,
        table: root.get_ref(),
    };
    let robot = reader.robot(&root)?;
    validate::check(&robot).map_err(|p| reader.locate(p))?;
    Ok(robot)
}

type Span = Range<usize>;
type Value<'i> = Spanned<DeValue<'i>>;

/// Walks the TOML tree, remembering where each field was found.
struct Reader<'t> {
    text: &'t str,
    file: &'t Path,
    /// Span of every value (and array element, as `field[i]`) read so far, by field path.
    spans: HashMap<String, Span>,
}

/// A TOML table together with its field path and span.
struct Table<'a, 'i> {
    path: String,
    span: Span,
    table: &'a DeTable<'i>,
}

/// Length and angle scale factors to SI.
#[derive(Clone, Copy)]
struct Units {
    length: f64,
    angle: f64,
}

impl<'a, 'i> Table<'a, 'i> {
    /// Field path of `key` inside this table.
    fn child(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// The value of `key`, or a missing-field error located at this table.
    fn get(&self, r: &Reader<'_>, key: &str) -> Result<&'a Value<'i>, DescriptionError> {
        self.table.get(key).ok_or_else(|| {
            let what = if self.path.is_empty() {
                "the description".to_string()
            } else {
                format!("table `{}`", self.path)
            };
            r.error(
                &self.span,
                self.child(key),
                format!("missing field: {what} needs `{key}`"),
            )
        })
    }

    /// Rejects keys outside `allowed`, the first in file order, located at the key.
    fn deny_unknown(&self, r: &Reader<'_>, allowed: &[&str]) -> Result<(), DescriptionError> {
        let unknown = self
            .table
            .iter()
            .map(|(k, _)| k)
            .filter(|k| !allowed.contains(&k.get_ref().as_ref()))
            .min_by_key(|k| k.span().start);
        match unknown {
            None => Ok(()),
            Some(k) => Err(r.error(
                &k.span(),
                self.child(k.get_ref()),
                format!(
                    "unknown key `{}`; {} accepts {}",
                    k.get_ref(),
                    if self.path.is_empty() {
                        "the top level".to_string()
                    } else {
                        format!("`{}`", self.path)
                    },
                    allowed
                        .iter()
                        .map(|a| format!("`{a}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    }
}

impl<'t> Reader<'t> {
    fn error_at(&self, offset: usize, field: String, message: String) -> DescriptionError {
        let (line, column) = line_column(self.text, offset);
        DescriptionError {
            file: self.file.to_path_buf(),
            line,
            column,
            field,
            message,
        }
    }

    fn error(&self, span: &Span, field: String, message: String) -> DescriptionError {
        self.error_at(span.start, field, message)
    }

    /// Locates a validation problem at the span recorded for its field (or element).
    fn locate(&self, problem: Problem) -> DescriptionError {
        let element = problem
            .element
            .and_then(|i| self.spans.get(&format!("{}[{i}]", problem.field)));
        let span = element
            .or_else(|| self.spans.get(&problem.field))
            .cloned()
            .unwrap_or(0..0);
        self.error(&span, problem.field, problem.message)
    }

    fn record(&mut self, field: &str, span: Span) {
        self.spans.insert(field.to_string(), span);
    }

    fn table<'a, 'i>(
        &mut self,
        v: &'a Value<'i>,
        field: String,
    ) -> Result<Table<'a, 'i>, DescriptionError> {
        match v.get_ref() {
            DeValue::Table(t) => {
                self.record(&field, v.span());
                Ok(Table {
                    path: field,
                    span: v.span(),
                    table: t,
                })
            }
            other => Err(self.wrong_type(v, field, "a table", other)),
        }
    }

    fn sub_table<'a, 'i>(
        &mut self,
        parent: &Table<'a, 'i>,
        key: &str,
        allowed: &[&str],
    ) -> Result<Table<'a, 'i>, DescriptionError> {
        let v = parent.get(self, key)?;
        let t = self.table(v, parent.child(key))?;
        t.deny_unknown(self, allowed)?;
        Ok(t)
    }

    fn wrong_type(
        &self,
        v: &Value<'_>,
        field: String,
        expected: &str,
        found: &DeValue<'_>,
    ) -> DescriptionError {
        self.error(
            &v.span(),
            field,
            format!(
                "wrong type: expected {expected}, found {}",
                type_name(found)
            ),
        )
    }

    /// A finite number (integer or float), unconverted.
    fn number(&mut self, v: &Value<'_>, field: &str) -> Result<f64, DescriptionError> {
        let x = match v.get_ref() {
            DeValue::Integer(i) => {
                let parsed = i64::from_str_radix(i.as_str(), i.radix()).ok();
                match parsed {
                    // i64 → f64 rounds beyond 2^53, which is far beyond any physical value.
                    Some(n) => n as f64,
                    None => {
                        return Err(self.error(
                            &v.span(),
                            field.to_string(),
                            format!("integer `{i}` is out of range"),
                        ));
                    }
                }
            }
            DeValue::Float(f) => f.as_str().parse::<f64>().unwrap_or(f64::NAN),
            other => return Err(self.wrong_type(v, field.to_string(), "a number", other)),
        };
        if !x.is_finite() {
            return Err(self.error(
                &v.span(),
                field.to_string(),
                format!(
                    "`{}` is not a finite number (NaN and infinities are not allowed)",
                    self.text.get(v.span()).unwrap_or("?").trim()
                ),
            ));
        }
        if x != 0.0 && !x.is_normal() {
            return Err(self.error(
                &v.span(),
                field.to_string(),
                format!(
                    "`{}` is a subnormal number (below 2.2e-308 in magnitude): no physical \
                     quantity of a robot is that small; write 0 or a real value",
                    self.text.get(v.span()).unwrap_or("?").trim()
                ),
            ));
        }
        self.record(field, v.span());
        Ok(x)
    }

    fn integer(&mut self, v: &Value<'_>, field: &str) -> Result<i64, DescriptionError> {
        match v.get_ref() {
            DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(n) => {
                    self.record(field, v.span());
                    Ok(n)
                }
                Err(_) => Err(self.error(
                    &v.span(),
                    field.to_string(),
                    format!("integer `{i}` is out of range"),
                )),
            },
            other => Err(self.wrong_type(v, field.to_string(), "an integer", other)),
        }
    }

    fn string<'a>(&mut self, v: &'a Value<'_>, field: &str) -> Result<&'a str, DescriptionError> {
        match v.get_ref() {
            DeValue::String(s) => {
                self.record(field, v.span());
                Ok(s.as_ref())
            }
            other => Err(self.wrong_type(v, field.to_string(), "a string", other)),
        }
    }

    /// One of a fixed set of names.
    fn choice<T: Copy>(
        &mut self,
        v: &Value<'_>,
        field: &str,
        options: &[(&str, T)],
    ) -> Result<T, DescriptionError> {
        let s = self.string(v, field)?;
        options
            .iter()
            .find(|(name, _)| *name == s)
            .map(|&(_, t)| t)
            .ok_or_else(|| {
                self.error(
                    &v.span(),
                    field.to_string(),
                    format!(
                        "unknown value \"{s}\"; expected {}",
                        options
                            .iter()
                            .map(|(n, _)| format!("\"{n}\""))
                            .collect::<Vec<_>>()
                            .join(" or ")
                    ),
                )
            })
    }

    fn array<'a, 'i>(
        &mut self,
        v: &'a Value<'i>,
        field: &str,
        expected: &str,
    ) -> Result<&'a DeArray<'i>, DescriptionError> {
        match v.get_ref() {
            DeValue::Array(a) => {
                self.record(field, v.span());
                Ok(a)
            }
            other => Err(self.wrong_type(v, field.to_string(), expected, other)),
        }
    }

    /// An array of finite numbers of any length, each scaled by `scale`.
    fn numbers(
        &mut self,
        v: &Value<'_>,
        field: &str,
        scale: f64,
    ) -> Result<Vec<f64>, DescriptionError> {
        let a = self.array(v, field, "an array of numbers")?;
        let mut out = Vec::with_capacity(a.len());
        for (i, item) in a.iter().enumerate() {
            let x = self.number(item, &format!("{field}[{i}]"))?;
            out.push(x * scale);
        }
        // `number` recorded the elements; keep the array's own span for the field.
        self.record(field, v.span());
        Ok(out)
    }

    /// Exactly three numbers, each scaled by `scale`.
    fn vec3(
        &mut self,
        v: &Value<'_>,
        field: &str,
        scale: f64,
    ) -> Result<[f64; 3], DescriptionError> {
        let xs = self.numbers(v, field, scale)?;
        match <[f64; 3]>::try_from(xs.as_slice()) {
            Ok(a) => Ok(a),
            Err(_) => Err(self.error(
                &v.span(),
                field.to_string(),
                format!("expected 3 numbers (x, y, z), found {}", xs.len()),
            )),
        }
    }

    fn field_number(
        &mut self,
        t: &Table<'_, '_>,
        key: &str,
        scale: f64,
    ) -> Result<f64, DescriptionError> {
        let v = t.get(self, key)?;
        Ok(self.number(v, &t.child(key))? * scale)
    }

    fn field_numbers(
        &mut self,
        t: &Table<'_, '_>,
        key: &str,
    ) -> Result<Vec<f64>, DescriptionError> {
        let v = t.get(self, key)?;
        self.numbers(v, &t.child(key), 1.0)
    }

    fn field_vec3(
        &mut self,
        t: &Table<'_, '_>,
        key: &str,
        scale: f64,
    ) -> Result<[f64; 3], DescriptionError> {
        let v = t.get(self, key)?;
        self.vec3(v, &t.child(key), scale)
    }

    fn robot(&mut self, root: &Table<'_, '_>) -> Result<Robot, DescriptionError> {
        root.deny_unknown(
            self,
            &[
                "name",
                "dof",
                "units",
                "body",
                "home",
                "cable",
                "cable_properties",
                "limits",
                "drive",
                "control",
                "gains",
                "compliance",
                "workspace",
                "supervision",
            ],
        )?;
        self.record("", root.span.clone());

        let v = root.get(self, "name")?;
        let name = self.string(v, "name")?.to_string();

        let v = root.get(self, "dof")?;
        let dof = self.choice(
            v,
            "dof",
            &[
                (Dof::PlanarXz.name(), Dof::PlanarXz),
                (Dof::Spatial.name(), Dof::Spatial),
            ],
        )?;

        let t = self.sub_table(root, "units", &["length", "angle"])?;
        let v = t.get(self, "length")?;
        let length = self.choice(v, "units.length", &[("mm", 1e-3), ("m", 1.0)])?;
        let v = t.get(self, "angle")?;
        let angle = self.choice(
            v,
            "units.angle",
            &[("deg", std::f64::consts::PI / 180.0), ("rad", 1.0)],
        )?;
        let units = Units { length, angle };

        let t = self.sub_table(root, "body", &["mass", "size", "inertia"])?;
        let mass = self.field_number(&t, "mass", 1.0)?;
        let body_size = self.field_vec3(&t, "size", units.length)?;
        let it = self.sub_table(&t, "inertia", &["xx", "yy", "zz", "xy", "xz", "yz"])?;
        let mut entry = |key: &str, optional: bool| -> Result<f64, DescriptionError> {
            if optional && it.table.get(key).is_none() {
                return Ok(0.0);
            }
            self.field_number(&it, key, 1.0)
        };
        let (xx, yy, zz) = (
            entry("xx", false)?,
            entry("yy", false)?,
            entry("zz", false)?,
        );
        let (xy, xz, yz) = (entry("xy", true)?, entry("xz", true)?, entry("yz", true)?);
        let inertia = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);

        let t = self.sub_table(root, "home", &["position", "orientation"])?;
        let p = self.field_vec3(&t, "position", units.length)?;
        let o = self.field_vec3(&t, "orientation", units.angle)?;
        let home = [p[0], p[1], p[2], o[0], o[1], o[2]];

        let cables = self.cables(root, units)?;

        let t = self.sub_table(root, "cable_properties", &["axial_stiffness"])?;
        let cable_stiffness = self.field_number(&t, "axial_stiffness", 1.0)?;

        let t = self.sub_table(root, "limits", &["u_min", "u_max"])?;
        let limits = Limits {
            u_min: self.field_number(&t, "u_min", 1.0)?,
            u_max: self.field_number(&t, "u_max", 1.0)?,
        };

        let drive = self.drive(root, units)?;

        let t = self.sub_table(
            root,
            "control",
            &["period", "mode", "law", "sliding_length_unit"],
        )?;
        let period = self.field_number(&t, "period", 1.0)?;
        let mode = match t.table.get("mode") {
            None => Mode::Robust,
            Some(v) => self.choice(
                v,
                "control.mode",
                &[("robust", Mode::Robust), ("paper", Mode::Paper)],
            )?,
        };
        let v = t.get(self, "law")?;
        let law = self.choice(
            v,
            "control.law",
            &[("integral", Law::Integral), ("terminal", Law::Terminal)],
        )?;
        let v = t.get(self, "sliding_length_unit")?;
        let sliding_length_unit = self.choice(
            v,
            "control.sliding_length_unit",
            &[("mm", LengthUnit::Millimetre), ("m", LengthUnit::Metre)],
        )?;
        let control = Control {
            period,
            mode,
            law,
            sliding_length_unit,
        };

        let gains = self.gains(root)?;
        let compliance = self.compliance(root, &dof, mass, &inertia)?;
        let floor = match root.table.get("workspace") {
            None => 0.0,
            Some(_) => {
                let t = self.sub_table(root, "workspace", &["floor"])?;
                match t.table.get("floor") {
                    None => 0.0,
                    Some(_) => self.field_number(&t, "floor", units.length)?,
                }
            }
        };
        let length_drift = match root.table.get("supervision") {
            None => None,
            Some(_) => {
                let t = self.sub_table(root, "supervision", &["length_drift"])?;
                match t.table.get("length_drift") {
                    None => None,
                    Some(_) => Some(self.field_number(&t, "length_drift", units.length)?),
                }
            }
        };

        Ok(Robot {
            name,
            source: self.file.to_path_buf(),
            source_hash: fnv1a64(self.text.as_bytes()),
            floor,
            length_drift,
            dof,
            cables,
            mass,
            inertia,
            body_size,
            home,
            limits,
            cable_stiffness,
            drive,
            control,
            gains,
            compliance,
            gravity: GRAVITY,
        })
    }

    fn cables(
        &mut self,
        root: &Table<'_, '_>,
        units: Units,
    ) -> Result<Vec<Cable>, DescriptionError> {
        let v = root.get(self, "cable")?;
        let list = self.array(v, "cable", "an array of tables (`[[cable]]` entries)")?;
        if list.len() > validate::MAX_CABLES {
            return Err(self.error(
                &v.span(),
                "cable".to_string(),
                format!(
                    "{} cables, more than the limit of {} (the generated controller is \
                     unrolled; its size and the workspace map grow with the cable count)",
                    list.len(),
                    validate::MAX_CABLES
                ),
            ));
        }
        let mut cables = Vec::with_capacity(list.len());
        for (i, entry) in list.iter().enumerate() {
            let t = self.table(entry, format!("cable[{i}]"))?;
            t.deny_unknown(self, &["name", "anchor", "attachment"])?;
            let v = t.get(self, "name")?;
            let name = self.string(v, &t.child("name"))?.to_string();
            let anchor = self.field_vec3(&t, "anchor", units.length)?;
            let attachment = self.field_vec3(&t, "attachment", units.length)?;
            cables.push(Cable {
                name,
                anchor,
                attachment,
            });
        }
        Ok(cables)
    }

    fn drive(&mut self, root: &Table<'_, '_>, units: Units) -> Result<Drive, DescriptionError> {
        let t = self.sub_table(
            root,
            "drive",
            &[
                "drum_diameter",
                "helix_pitch",
                "encoder_counts",
                "gear_ratio",
                "max_motor_speed_rpm",
                "max_motor_acceleration_rpm_per_s",
                "speed_loop_time_constant",
                "force_kp",
                "force_ki",
            ],
        )?;
        let rpm = 2.0 * std::f64::consts::PI / 60.0;
        let drum_diameter = self.field_number(&t, "drum_diameter", units.length)?;
        let helix_pitch = self.field_number(&t, "helix_pitch", units.length)?;
        let v = t.get(self, "encoder_counts")?;
        let field = t.child("encoder_counts");
        let counts = self.integer(v, &field)?;
        let encoder_counts = u32::try_from(counts)
            .ok()
            .filter(|&c| c > 0)
            .ok_or_else(|| {
                self.error(
                    &v.span(),
                    field.clone(),
                    format!("encoder_counts = {counts} must be a positive integer below 2^32"),
                )
            })?;
        Ok(Drive {
            drum_diameter,
            helix_pitch,
            encoder_counts,
            gear_ratio: self.field_number(&t, "gear_ratio", 1.0)?,
            max_motor_speed: self.field_number(&t, "max_motor_speed_rpm", rpm)?,
            max_motor_acceleration: self.field_number(
                &t,
                "max_motor_acceleration_rpm_per_s",
                rpm,
            )?,
            speed_loop_time_constant: self.field_number(&t, "speed_loop_time_constant", 1.0)?,
            force_kp: self.field_number(&t, "force_kp", 1.0)?,
            force_ki: self.field_number(&t, "force_ki", 1.0)?,
        })
    }

    fn gains(&mut self, root: &Table<'_, '_>) -> Result<Gains, DescriptionError> {
        let t = self.sub_table(
            root,
            "gains",
            &[
                "alpha",
                "beta",
                "alpha_bar",
                "beta_bar",
                "beta1",
                "beta2",
                "epsilon_bar",
                "gamma_bar",
                "gamma1",
                "gamma2",
                "k1",
                "k2",
                "rho",
            ],
        )?;
        Ok(Gains {
            alpha: self.field_numbers(&t, "alpha")?,
            beta: self.field_numbers(&t, "beta")?,
            alpha_bar: self.field_numbers(&t, "alpha_bar")?,
            beta_bar: self.field_numbers(&t, "beta_bar")?,
            beta1: self.field_numbers(&t, "beta1")?,
            beta2: self.field_numbers(&t, "beta2")?,
            epsilon_bar: self.field_numbers(&t, "epsilon_bar")?,
            gamma_bar: self.field_numbers(&t, "gamma_bar")?,
            gamma1: self.field_number(&t, "gamma1", 1.0)?,
            gamma2: self.field_number(&t, "gamma2", 1.0)?,
            k1: self.field_numbers(&t, "k1")?,
            k2: self.field_numbers(&t, "k2")?,
            rho: self.field_number(&t, "rho", 1.0)?,
        })
    }
}

impl Reader<'_> {
    /// The optional `[compliance]` table (law C, the robust mode); without it (or without
    /// a key) the defaults of [`crate::robot::Compliance`]'s documentation: the stiffness
    /// that gives each coordinate a natural frequency of [`DEFAULT_COMPLIANCE_FREQUENCY`]
    /// with the body's own mass or inertia, critical damping, the tracking bandwidth of
    /// [`tracking_bandwidth`] for the stiffness that runs, a slack floor of
    /// [`DEFAULT_SLACK_FLOOR`] and the observer on the load cells.
    fn compliance(
        &mut self,
        root: &Table<'_, '_>,
        dof: &Dof,
        mass: f64,
        inertia: &Matrix3<f64>,
    ) -> Result<Compliance, DescriptionError> {
        let n = dof.n();
        let w0 = DEFAULT_COMPLIANCE_FREQUENCY;
        let stiffness: Vec<f64> = (0..n)
            .map(|k| coordinate_inertia(dof, mass, inertia, k) * w0 * w0)
            .collect();
        let mut c = Compliance {
            bandwidth: tracking_bandwidths(dof, mass, inertia, &stiffness),
            stiffness,
            damping_ratio: vec![1.0; n],
            bandwidth_given: false,
            slack_floor: DEFAULT_SLACK_FLOOR,
            observer_measured: true,
        };
        let Some(v) = root.table.get("compliance") else {
            return Ok(c);
        };
        let t = self.table(v, "compliance".to_string())?;
        t.deny_unknown(
            self,
            &[
                "stiffness",
                "damping_ratio",
                "bandwidth",
                "slack_floor",
                "observer",
                "contact_stiffness",
            ],
        )?;
        if t.table.get("stiffness").is_some() {
            // N/mm for lengths, N·m/rad for angles.
            let values = self.field_numbers(&t, "stiffness")?;
            c.stiffness = values
                .iter()
                .enumerate()
                .map(|(k, &v)| if dof.is_angle(k) { v } else { v * 1e3 })
                .collect();
        }
        if t.table.get("damping_ratio").is_some() {
            if let Some(v) = t.table.get("contact_stiffness") {
                return Err(self.error(
                    &v.span(),
                    "compliance.contact_stiffness".to_string(),
                    DAMPING_OR_CONTACT.to_string(),
                ));
            }
            c.damping_ratio = self.field_numbers(&t, "damping_ratio")?;
        }
        if let Some(item) = t.table.get("contact_stiffness") {
            // N/mm for lengths, N·m/rad for angles, like the stiffness.
            let values = self.field_numbers(&t, "contact_stiffness")?;
            let at = |message: String| {
                self.error(
                    &item.span(),
                    "compliance.contact_stiffness".to_string(),
                    message,
                )
            };
            if values.len() != n {
                return Err(at(format!(
                    "has {} entries; the robot has {n} coordinates ({})",
                    values.len(),
                    dof.name()
                )));
            }
            if let Some((k, v)) = values
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && (0.0..=CONTACT_STIFFNESS_MAX).contains(*v)))
            {
                return Err(at(format!(
                    "entry {k} = {v} must be finite and in [0, {CONTACT_STIFFNESS_MAX}] \
                     (N/mm for lengths, N·m/rad for angles)"
                )));
            }
            let environment: Vec<f64> = values
                .iter()
                .enumerate()
                .map(|(k, &v)| if dof.is_angle(k) { v } else { v * 1e3 })
                .collect();
            // (A stiffness of the wrong length is validation's to report.)
            c.damping_ratio = contact_damping_ratios(&c.stiffness, &environment);
        }
        if t.table.get("bandwidth").is_some() {
            c.bandwidth = self.field_numbers(&t, "bandwidth")?;
            c.bandwidth_given = true;
        } else {
            // The default follows the stiffness that runs (a stiffness of the wrong
            // length is validation's to report).
            c.bandwidth = tracking_bandwidths(dof, mass, inertia, &c.stiffness);
        }
        if t.table.get("slack_floor").is_some() {
            c.slack_floor = self.field_number(&t, "slack_floor", 1.0)?;
        }
        if let Some(v) = t.table.get("observer") {
            c.observer_measured = self.choice(
                v,
                "compliance.observer",
                &[("measured", true), ("commanded", false)],
            )?;
        }
        Ok(c)
    }
}

/// Largest `[compliance] contact_stiffness` entry (N/mm or N·m/rad): a rigid fixture
/// through a load path of a few centimetres of steel.
pub const CONTACT_STIFFNESS_MAX: f64 = 1e6;

/// The damping ratio law C needs to hold contact with an environment of stiffness
/// `environment` at compliance `stiffness` (same units, SI): in contact the body sees
/// K + K_e with damping designed for K, an effective ratio ζ·√(K/(K + K_e)), which must
/// stay at 0.7 or more (measured on the paper's robot: below about 0.5 it loses contact
/// and bounces; scenarios/README.md, "Contact"): `max(1, 0.7·√((K + K_e)/K))`. A
/// non-positive stiffness (refused by validation) gives 1.
pub fn contact_damping_ratio(stiffness: f64, environment: f64) -> f64 {
    if stiffness > 0.0 {
        (0.7 * ((stiffness + environment) / stiffness).sqrt()).max(1.0)
    } else {
        1.0
    }
}

/// [`contact_damping_ratio`] per coordinate: one ratio for each environment stiffness
/// (SI), with the compliance `stiffness` of that coordinate (a missing one counts as 0,
/// which gives 1). What `[compliance] contact_stiffness` (description) and `[controller]
/// contact_stiffness` (scenario) set.
pub fn contact_damping_ratios(stiffness: &[f64], environment: &[f64]) -> Vec<f64> {
    environment
        .iter()
        .enumerate()
        .map(|(k, &e)| contact_damping_ratio(stiffness.get(k).copied().unwrap_or(0.0), e))
        .collect()
}

/// Why `damping_ratio` and `contact_stiffness` cannot be given together.
pub const DAMPING_OR_CONTACT: &str = "give either damping_ratio or contact_stiffness (which \
     sets the damping ratio that holds contact with it), not both";

/// The stiffest environment a compliance `stiffness` with damping ratio `zeta` holds
/// contact with by the rule of [`contact_damping_ratio`] (same units, SI):
/// `((ζ / 0.7)² − 1) · K`, 0 when ζ ≤ 0.7. A lower bound: measured on the paper's robot,
/// ζ = 1 at K = 2 N/mm held a 5 N/mm hand where the rule promises 2.1 N/mm.
pub fn contact_held(stiffness: f64, zeta: f64) -> f64 {
    (((zeta / 0.7).powi(2) - 1.0) * stiffness).max(0.0)
}

/// Natural frequency (rad/s) of the default compliance: stiffness `m ω₀²` per coordinate
/// (≈ 2 N/mm for the paper's 7.8 kg body).
pub const DEFAULT_COMPLIANCE_FREQUENCY: f64 = 16.0;
/// Least default tracking bandwidth of law C for lengths (rad/s); the default is
/// [`tracking_bandwidth`]'s `max(10, √(K/m))`, at most [`MAX_FOLLOWING_BANDWIDTH`].
pub const DEFAULT_TRACKING_BANDWIDTH: f64 = 10.0;
/// Largest tracking bandwidth the default rule gives a length (rad/s). The drives' force
/// loop closes in ≈ 20 ms, a lag the tracking loop cannot see: measured on the paper's
/// robot (K = 10 N/mm, a 10 N/mm hand), 36, 50 and 70 rad/s track without a slack or
/// infeasible cycle, 100 rad/s oscillates (cables slack for 832 cycles). A stiffness
/// above `m · 40²` is realised statically but yields more than F/K while a push rises.
pub const MAX_FOLLOWING_BANDWIDTH: f64 = 40.0;

/// Default tracking bandwidth of law C for angles (rad/s): lower than for lengths, because a
/// body whose cables pass close to its centre of mass has little moment authority. Measured
/// on the paper's robot (scenarios/README.md): 10 rad/s asks for infeasible pitch moments
/// every cycle, 5 rad/s in a few hundred cycles of scenario 1, 1 rad/s lets the pitch
/// oscillate when the plant's EA is 20–30 % below the description's; 3 rad/s is the best of
/// those.
pub const DEFAULT_ANGLE_BANDWIDTH: f64 = 3.0;
/// Default slack floor of the drive layer in the robust mode (N).
pub const DEFAULT_SLACK_FLOOR: f64 = 2.0;

/// The coordinate's own inertia at zero orientation: the mass for a length, the
/// body-frame moment about the rotation's axis for an angle.
pub fn coordinate_inertia(dof: &Dof, mass: f64, inertia: &Matrix3<f64>, k: usize) -> f64 {
    let axis = dof.active()[k];
    if axis < 3 {
        mass
    } else {
        inertia[(axis - 3, axis - 3)]
    }
}

/// Law C's default tracking bandwidth of one coordinate (rad/s), for compliance
/// `stiffness` (SI) and the coordinate's own inertia `inertia` (kg or kg·m²).
///
/// Lengths: `max(DEFAULT_TRACKING_BANDWIDTH, √(K/m))`, at most
/// [`MAX_FOLLOWING_BANDWIDTH`] — the tracking loop at least as stiff as the compliance it
/// realises (`m ω² ≥ K`). Below that the loop, not K, sets how far a rising push moves
/// the body: measured on the paper's robot at K = 10 N/mm (√(K/m) = 36 rad/s) a 2 N/mm
/// hand pressing 20 mm moved it 6.5 mm at 10 rad/s against 3.4 mm static, and 3.4 mm at
/// 36 rad/s (scenarios/README.md, "compliance"). The default stiffness (natural frequency
/// [`DEFAULT_COMPLIANCE_FREQUENCY`]) gets 16 rad/s.
///
/// Angles: [`DEFAULT_ANGLE_BANDWIDTH`], whatever the stiffness (moment authority is
/// small on robots whose cables pass near the centre of mass).
pub fn tracking_bandwidth(is_angle: bool, stiffness: f64, inertia: f64) -> f64 {
    if is_angle {
        return DEFAULT_ANGLE_BANDWIDTH;
    }
    compliance_frequency(stiffness, inertia)
        .clamp(DEFAULT_TRACKING_BANDWIDTH, MAX_FOLLOWING_BANDWIDTH)
}

/// The compliance's own natural frequency `√(K/m)` (rad/s) for stiffness `stiffness` (SI)
/// and the coordinate's own inertia `inertia`; 0 when either is not positive.
pub fn compliance_frequency(stiffness: f64, inertia: f64) -> f64 {
    if stiffness > 0.0 && inertia > 0.0 {
        (stiffness / inertia).sqrt()
    } else {
        0.0
    }
}

/// [`tracking_bandwidth`] per coordinate of `dof`, for the compliance `stiffness` (SI; a
/// missing entry counts as 0).
pub fn tracking_bandwidths(
    dof: &Dof,
    mass: f64,
    inertia: &Matrix3<f64>,
    stiffness: &[f64],
) -> Vec<f64> {
    (0..dof.n())
        .map(|k| {
            tracking_bandwidth(
                dof.is_angle(k),
                stiffness.get(k).copied().unwrap_or(0.0),
                coordinate_inertia(dof, mass, inertia, k),
            )
        })
        .collect()
}

/// A TOML type in words, with its article.
fn type_name(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a datetime",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    const CONFIG1: &str = include_str!("../../robots/paper-config1.toml");
    const CONFIG2: &str = include_str!("../../robots/paper-config2.toml");

    fn parse(text: &str) -> Result<Robot, DescriptionError> {
        from_str(text, Path::new("robot.toml"))
    }

    /// The paper robot with `from` (which must occur exactly once) replaced by `to`.
    fn edited(from: &str, to: &str) -> String {
        assert_eq!(CONFIG1.matches(from).count(), 1, "`{from}` must occur once");
        CONFIG1.replace(from, to)
    }

    /// 1-based line and column of the first occurrence of `needle` in `text`.
    fn position_of(text: &str, needle: &str) -> (usize, usize) {
        line_column(text, text.find(needle).expect("needle in text"))
    }

    fn error(text: &str) -> DescriptionError {
        parse(text).expect_err("the description must be rejected")
    }

    #[test]
    fn paper_robots_load_in_si_units() {
        let r = parse(CONFIG1).unwrap();
        assert_eq!(r.name, "paper-config1");
        assert_eq!(r.dof, Dof::PlanarXz);
        assert_eq!((r.n(), r.m()), (3, 4));
        assert_eq!(r.mass, 7.8);
        assert_eq!(r.cables[0].anchor, [-0.5495, 0.0, 1.22]);
        assert_eq!(r.cables[3].attachment, [0.1, 0.0, -0.1]);
        assert_eq!(r.home, [0.0, 0.0, 0.61, 0.0, 0.0, 0.0]);
        assert_eq!(r.body_size, [0.327, 0.171, 0.2]);
        assert_eq!(r.inertia[(1, 1)], 0.0955039);
        assert_eq!(r.inertia[(0, 1)], 0.0);
        assert_eq!(r.drive.drum_diameter, 0.025);
        assert_eq!(r.drive.helix_pitch, 0.001);
        assert_eq!(r.drive.encoder_counts, 2048);
        assert!((r.drive.max_motor_speed - 1670.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
        assert_eq!(r.control.law, Law::Integral);
        assert_eq!(r.control.sliding_length_unit, LengthUnit::Millimetre);
        assert_eq!(r.gains.alpha_bar, vec![15000.0, 17000.0, 12.0]);
        assert_eq!(r.gravity, 9.81);
        assert_eq!(r.source_hash, fnv1a64(CONFIG1.as_bytes()));
        let r2 = parse(CONFIG2).unwrap();
        assert_eq!(r2.cables[1].anchor, [1.1595, 0.0, 1.747]);
        assert_ne!(r2.source_hash, r.source_hash);
    }

    #[test]
    fn metres_and_radians_are_taken_as_they_are() {
        let text = edited("length = \"mm\"", "length = \"m\"")
            .replace("angle = \"deg\"", "angle = \"rad\"")
            .replace("[-549.5, 0, 1220]", "[-0.5495, 0, 1.22]")
            .replace("[549.5, 0, 1220]", "[0.5495, 0, 1.22]")
            .replace("[-549.5, 0, 0]", "[-0.5495, 0, 0]")
            .replace("[549.5, 0, 0]", "[0.5495, 0, 0]")
            .replace("[-100, 0, 100]", "[-0.1, 0, 0.1]")
            .replace("[100, 0, 100]", "[0.1, 0, 0.1]")
            .replace("[-100, 0, -100]", "[-0.1, 0, -0.1]")
            .replace("[100, 0, -100]", "[0.1, 0, -0.1]")
            .replace("[0, 0, 610]", "[0, 0, 0.61]")
            .replace("[0, 0, 0]     # roll", "[0, 0.01, 0]     # roll")
            .replace("[327, 171, 200]", "[0.327, 0.171, 0.2]")
            .replace("drum_diameter = 25", "drum_diameter = 0.025")
            .replace("helix_pitch = 1 ", "helix_pitch = 0.001 ");
        let r = parse(&text).unwrap();
        assert_eq!(r.cables[0].anchor, [-0.5495, 0.0, 1.22]);
        assert_eq!(r.home[4], 0.01);
        assert_eq!(r.drive.drum_diameter, 0.025);
    }

    #[test]
    fn degrees_are_converted_to_radians() {
        let text = edited("orientation = [0, 0, 0]", "orientation = [0, 0.5, 0]");
        let r = parse(&text).unwrap();
        assert!((r.home[4] - 0.5_f64.to_radians()).abs() < 1e-15);
    }

    #[test]
    fn off_diagonal_inertia_is_read_when_given() {
        let text = edited("zz = 0.0885105 }", "zz = 0.0885105, xz = 0.001 }");
        let r = parse(&text).unwrap();
        assert_eq!(r.inertia[(0, 2)], 0.001);
        assert_eq!(r.inertia[(2, 0)], 0.001);
    }

    #[test]
    fn the_length_drift_bound_is_read_in_the_description_units_and_range_checked() {
        assert_eq!(parse(CONFIG1).unwrap().length_drift, None);
        let text = format!("{CONFIG1}\n[supervision]\nlength_drift = 0.3\n");
        let r = parse(&text).unwrap();
        assert!((r.length_drift.unwrap() - 0.3e-3).abs() < 1e-15);
        // An empty table is no bound.
        let text = format!("{CONFIG1}\n[supervision]\n");
        assert_eq!(parse(&text).unwrap().length_drift, None);
        // 20 mm is past the 10 mm range; 0 and negative below it; an unknown key named.
        for (value, needle) in [
            ("20", "length_drift = 20"),
            ("0", "length_drift = 0"),
            ("-1", "length_drift = -1"),
        ] {
            let text = format!("{CONFIG1}\n[supervision]\nlength_drift = {value}\n");
            let e = error(&text);
            assert_eq!(e.field, "supervision.length_drift", "{e}");
            assert!(e.message.contains("physical range"), "{e}");
            // At the value.
            let (line, column) = position_of(&text, needle);
            assert_eq!(
                (e.line, e.column),
                (line, column + "length_drift = ".len()),
                "{e}"
            );
        }
        let text = format!("{CONFIG1}\n[supervision]\nlength_drfit = 0.3\n");
        let e = error(&text);
        assert!(e.field.contains("supervision"), "{e}");
    }

    #[test]
    fn the_contact_stiffness_sets_the_damping_ratio_that_holds_contact() {
        let with = |keys: &str| format!("{CONFIG1}\n[compliance]\n{keys}\n");
        let r = parse(&with(
            "stiffness = [0.5, 2, 25]\ncontact_stiffness = [10, 0, 0]",
        ))
        .unwrap();
        let expected = 0.7 * ((500.0f64 + 10_000.0) / 500.0).sqrt();
        assert!((r.compliance.damping_ratio[0] - expected).abs() < 1e-12);
        assert_eq!(&r.compliance.damping_ratio[1..], &[1.0, 1.0]);
        // The default stiffness (≈ 2 N/mm) against 5 N/mm.
        let r = parse(&with("contact_stiffness = [5, 5, 0]")).unwrap();
        let k = r.compliance.stiffness[0];
        let expected = 0.7 * ((k + 5000.0) / k).sqrt();
        assert!((r.compliance.damping_ratio[0] - expected).abs() < 1e-12);
        assert_eq!(contact_damping_ratio(1000.0, 0.0), 1.0);
        for (keys, needle) in [
            (
                "damping_ratio = [1, 1, 1]\ncontact_stiffness = [5, 5, 0]",
                "[5, 5, 0]",
            ),
            ("contact_stiffness = [5, 5]", "[5, 5]"),
            ("contact_stiffness = [5, -1, 0]", "[5, -1, 0]"),
        ] {
            let text = with(keys);
            let e = error(&text);
            assert_eq!(e.field, "compliance.contact_stiffness", "{e}");
            assert_eq!((e.line, e.column), position_of(&text, needle), "{e}");
        }
        // A stiffness of the wrong length is reported, not a panic.
        let e = error(&with("stiffness = [1]\ncontact_stiffness = [5, 5, 0]"));
        assert!(e.field.starts_with("compliance.stiffness"), "{e}");
    }

    #[test]
    fn missing_field_points_at_its_table() {
        let text = edited("mass = 7.8 ", "# no mass ");
        let e = error(&text);
        assert_eq!(e.field, "body.mass");
        assert_eq!((e.line, e.column), position_of(&text, "[body]"));
        let text = edited("yy = 0.0955039, ", "");
        let e = error(&text);
        assert_eq!(e.field, "body.inertia.yy");
        assert_eq!((e.line, e.column), position_of(&text, "{ xx"));
    }

    #[test]
    fn missing_cable_field_names_the_entry() {
        let text = edited("attachment = [100, 0, 100]  # B2", "");
        let e = error(&text);
        assert_eq!(e.field, "cable[1].attachment");
        let header = text.match_indices("[[cable]]").nth(1).unwrap().0;
        assert_eq!((e.line, e.column), line_column(&text, header));
    }

    #[test]
    fn unknown_key_points_at_the_key() {
        let text = edited("force_ki = 0.02 ", "force_ki = 0.02\nforce_kd = 0.1 ");
        let e = error(&text);
        assert_eq!(e.field, "drive.force_kd");
        assert_eq!((e.line, e.column), position_of(&text, "force_kd"));
        let e = error(&format!("colour = \"red\"\n{CONFIG1}"));
        assert_eq!((e.field.as_str(), e.line, e.column), ("colour", 1, 1));
    }

    #[test]
    fn wrong_type_and_nan_point_at_the_value() {
        let text = edited("u_max = 120.0", "u_max = \"120\"");
        let e = error(&text);
        assert_eq!(e.field, "limits.u_max");
        assert_eq!((e.line, e.column), position_of(&text, "\"120\""));
        assert!(e.message.contains("found a string"), "{e}");

        let text = edited("[-549.5, 0, 0]", "[-549.5, nan, 0]");
        let e = error(&text);
        assert_eq!(e.field, "cable[2].anchor[1]");
        assert_eq!((e.line, e.column), position_of(&text, "nan"));

        let text = edited("encoder_counts = 2048", "encoder_counts = 2048.0");
        assert_eq!(error(&text).field, "drive.encoder_counts");
        let text = edited("encoder_counts = 2048", "encoder_counts = -1");
        assert_eq!(error(&text).field, "drive.encoder_counts");
        let text = edited("law = \"integral\"", "law = \"pid\"");
        let e = error(&text);
        assert_eq!(e.field, "control.law");
        assert!(e.message.contains("\"integral\" or \"terminal\""), "{e}");
    }

    #[test]
    fn syntax_error_names_the_field_of_its_line() {
        let text = edited("mass = 7.8 ", "mass = 7.8.1 ");
        let e = error(&text);
        assert_eq!(e.field, "body.mass");
        assert_eq!(e.line, position_of(&text, "mass = 7.8.1").0);
        assert!(e.message.starts_with("TOML syntax error"), "{e}");
    }

    #[test]
    fn planar_robot_must_stay_in_its_plane() {
        let text = edited("[549.5, 0, 0]", "[549.5, 3, 0]");
        let e = error(&text);
        assert_eq!(e.field, "cable[3].anchor");
        assert_eq!((e.line, e.column), position_of(&text, "3, 0]"));
        let text = edited("orientation = [0, 0, 0]", "orientation = [0, 0, 10]");
        let e = error(&text);
        assert_eq!(e.field, "home.orientation");
        assert_eq!((e.line, e.column), position_of(&text, "10]     # roll"));
        let text = edited("[100, 0, -100]", "[100, -1, -100]");
        assert_eq!(error(&text).field, "cable[3].attachment");
    }

    #[test]
    fn gains_need_one_positive_entry_per_coordinate() {
        let e = error(&edited("beta1 = [10, 10, 10]", "beta1 = [10, 10]"));
        assert_eq!(e.field, "gains.beta1");
        let text = edited("beta2 = [150, 150, 150]", "beta2 = [150, 0, 150]");
        let e = error(&text);
        assert_eq!(e.field, "gains.beta2");
        assert_eq!(e.column, position_of(&text, "0, 150]").1);
        let e = error(&edited("gamma2 = 1.6666666666666667", "gamma2 = 2.5"));
        assert_eq!(e.field, "gains.gamma2");
        let e = error(&edited("gamma1 = 2.3333333333333335", "gamma1 = 1.5"));
        assert_eq!(e.field, "gains.gamma1");
        assert!(
            parse(&edited(
                "epsilon_bar = [0.1, 0.001, 0.001]",
                "epsilon_bar = [0, 0, 0]"
            ))
            .is_ok()
        );
    }

    #[test]
    fn drive_and_control_values_must_be_positive() {
        for (from, to, field) in [
            (
                "drum_diameter = 25",
                "drum_diameter = 0",
                "drive.drum_diameter",
            ),
            ("period = 0.001", "period = -0.001", "control.period"),
            (
                "axial_stiffness = 20000.0",
                "axial_stiffness = 0",
                "cable_properties.axial_stiffness",
            ),
            (
                "encoder_counts = 2048",
                "encoder_counts = 0",
                "drive.encoder_counts",
            ),
            ("gear_ratio = 1.0", "gear_ratio = 0.0", "drive.gear_ratio"),
        ] {
            assert_eq!(error(&edited(from, to)).field, field, "{from} → {to}");
        }
    }

    #[test]
    fn absurd_magnitudes_are_rejected_without_hanging() {
        let text = edited(
            "inertia = { xx = 0.04500665, yy = 0.0955039, zz = 0.0885105 }",
            "inertia = { xx = 1e308, yy = 1e308, zz = 1e308, xy = 1e308, xz = -1e308 }",
        );
        assert_eq!(error(&text).field, "body.inertia");
        let text = edited("[-549.5, 0, 1220]", "[-1e308, 0, 1e308]");
        assert!(parse(&text).is_err());
    }

    #[test]
    fn duplicate_cable_names_are_rejected() {
        let e = error(&edited("name = \"4\"", "name = \"1\""));
        assert_eq!(e.field, "cable[3].name");
    }

    /// An 8-cable spatial robot in a 1 m cube frame, metres and radians. With `twist`,
    /// each attachment sits turned about z from its anchor's corner (−10° in the top layer,
    /// 45° in the bottom one). By symmetry the tensions are fixed by the weight (≈ 9 N top,
    /// ≈ 2.3 N bottom), hence u_min = 1 N., so the cables can
    /// resist yaw; without, every cable is radial in plan view and cannot.
    fn spatial_text_with(twist: bool) -> String {
        let mut text = String::from(
            "name = \"cube8\"\ndof = \"spatial\"\n[units]\nlength = \"m\"\nangle = \"rad\"\n\
             [body]\nmass = 2.0\nsize = [0.2, 0.2, 0.2]\n\
             inertia = { xx = 0.01, yy = 0.01, zz = 0.01 }\n\
             [home]\nposition = [0, 0, 0.5]\norientation = [0, 0, 0]\n",
        );
        let mut k = 0;
        for z in [0.0, 1.0] {
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                k += 1;
                // Attachments crossed in z: bottom anchors pull the top of the body.
                let bz = if z > 0.5 { -0.1 } else { 0.1 };
                // Top and bottom layers twisted opposite ways so their yaw moments can
                // balance, by different angles: with equal and opposite twists the two
                // layers constrain z and yaw along the same line (a z–yaw screw singularity).
                let turn: f64 = match (twist, z > 0.5) {
                    (false, _) => 0.0,
                    (true, true) => -10f64.to_radians(),
                    (true, false) => 45f64.to_radians(),
                };
                let (bx, by) = (
                    sx * turn.cos() - sy * turn.sin(),
                    sx * turn.sin() + sy * turn.cos(),
                );
                text += &format!(
                    "[[cable]]\nname = \"{k}\"\nanchor = [{}, {}, {z}]\nattachment = [{}, {}, {bz}]\n",
                    0.5 * sx,
                    0.5 * sy,
                    0.1 * bx,
                    0.1 * by
                );
            }
        }
        let tail = CONFIG1
            .split_once("[cable_properties]")
            .map(|(_, t)| format!("[cable_properties]{t}"))
            .unwrap();
        let six = |v: &str| format!("[{v}, {v}, {v}, {v}, {v}, {v}]");
        let mut tail = tail;
        for (key, old, value) in [
            ("alpha", "[5, 5, 5]", "5"),
            ("beta", "[1.5, 1.5, 1.5]", "1.5"),
            ("alpha_bar", "[15000, 17000, 12]", "100"),
            ("beta_bar", "[12000, 15000, 10]", "80"),
            ("beta1", "[10, 10, 10]", "10"),
            ("beta2", "[150, 150, 150]", "150"),
            ("epsilon_bar", "[0.1, 0.001, 0.001]", "0.01"),
            ("gamma_bar", "[0.1, 0.001, 0.01]", "0.01"),
            ("k1", "[0.5, 0.5, 0.05]", "0.5"),
            ("k2", "[5, 5, 0.5]", "5"),
        ] {
            let from = format!("{key} = {old}");
            assert_eq!(tail.matches(&from).count(), 1, "{from}");
            tail = tail.replace(&from, &format!("{key} = {}", six(value)));
        }
        text + &tail
            .replace("u_min = 15.0", "u_min = 1.0")
            .replace("drum_diameter = 25", "drum_diameter = 0.025")
            .replace("helix_pitch = 1 ", "helix_pitch = 0.001 ")
    }

    fn spatial_text() -> String {
        spatial_text_with(true)
    }

    #[test]
    fn spatial_robot_with_radial_cables_cannot_resist_yaw() {
        let e = error(&spatial_text_with(false));
        assert_eq!(e.field, "cable");
        assert!(e.message.contains("rank 5 < n = 6"), "{e}");
        assert!(e.message.contains("(gamma: "), "{e}");
    }

    #[test]
    fn spatial_robot_loads_with_six_coordinates() {
        let r = parse(&spatial_text()).unwrap();
        assert_eq!(r.dof, Dof::Spatial);
        assert_eq!((r.n(), r.m()), (6, 8));
        assert_eq!(r.cables[4].anchor, [-0.5, -0.5, 1.0]);
        assert_eq!(r.gains.alpha.len(), 6);
    }

    #[test]
    fn spatial_robot_may_leave_the_plane_but_needs_seven_cables() {
        let text = spatial_text().replace("position = [0, 0, 0.5]", "position = [0, 0.01, 0.5]");
        assert_eq!(parse(&text).unwrap().home[1], 0.01);
        // Drop the last two cables: 6 < n + 1 = 7.
        let mut six = spatial_text();
        let seventh = six.match_indices("[[cable]]").nth(6).unwrap().0;
        let end = six.find("[cable_properties]").unwrap();
        six.replace_range(seventh..end, "");
        let e = error(&six);
        assert_eq!(e.field, "cable");
        assert_eq!((e.line, e.column), position_of(&six, "[[cable]]"));
        assert!(e.message.contains("n + 1 = 7 cables"), "{e}");
        assert!(e.message.contains("found 6"), "{e}");
    }

    #[test]
    fn unreadable_file_is_an_error_not_a_panic() {
        let e = load(Path::new("/nonexistent/robot.toml")).unwrap_err();
        assert_eq!((e.line, e.column), (1, 1));
        assert!(e.message.contains("cannot read"), "{e}");
    }

    /// Random byte edits and token swaps of the paper robot: every result is Ok or a
    /// located error, never a panic.
    #[test]
    fn mutated_descriptions_never_panic() {
        let mut rng = SmallRng::seed_from_u64(0x7a07);
        let tokens = [
            "nan",
            "-inf",
            "inf",
            "0",
            "-1",
            "1e308",
            "-1e308",
            "1e-300",
            "\"x\"",
            "[]",
            "[1, 2]",
            "{}",
            "true",
            "[",
            "]",
            "=",
            "\n",
            "[[cable]]",
            "#",
            "0x10",
            "1979-05-27",
            "[0, 0, 0]",
            "\"\"",
            "9223372036854775807",
            "99999999999999999999",
        ];
        let lines: Vec<&str> = CONFIG1.lines().collect();
        // TAUT_FUZZ_ROUNDS=100000 for a longer run.
        let rounds: usize = std::env::var("TAUT_FUZZ_ROUNDS")
            .ok()
            .and_then(|r| r.parse().ok())
            .unwrap_or(3000);
        let mut ok = 0;
        for round in 0..rounds {
            let text = match round % 3 {
                0 => {
                    let mut bytes = CONFIG1.as_bytes().to_vec();
                    for _ in 0..rng.random_range(1..4) {
                        let i = rng.random_range(0..bytes.len());
                        match rng.random_range(0..3) {
                            0 => bytes[i] = rng.random(),
                            1 => {
                                bytes.remove(i);
                            }
                            _ => bytes.insert(i, rng.random()),
                        }
                    }
                    String::from_utf8_lossy(&bytes).into_owned()
                }
                1 => {
                    // Replace one number-like token with something hostile.
                    let mut text = CONFIG1.to_string();
                    let starts: Vec<usize> = text
                        .match_indices(|c: char| c.is_ascii_digit())
                        .map(|(i, _)| i)
                        .collect();
                    let at = starts[rng.random_range(0..starts.len())];
                    let end = text[at..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                        .map_or(text.len(), |e| at + e);
                    text.replace_range(at..end, tokens[rng.random_range(0..tokens.len())]);
                    text
                }
                _ => {
                    // Drop, duplicate or swap whole lines.
                    let mut ls = lines.clone();
                    let i = rng.random_range(0..ls.len());
                    let j = rng.random_range(0..ls.len());
                    match rng.random_range(0..3) {
                        0 => {
                            ls.remove(i);
                        }
                        1 => ls.insert(j, lines[i]),
                        _ => ls.swap(i, j),
                    }
                    ls.join("\n")
                }
            };
            match parse(&text) {
                Ok(_) => ok += 1,
                Err(e) => {
                    assert!(e.line >= 1 && e.column >= 1, "{e}");
                    assert!(e.line <= text.lines().count() + 1, "{e}");
                }
            }
        }
        // Comment and whitespace edits keep some descriptions valid; most are rejected.
        assert!(ok > 0 && ok < rounds, "{ok} of {rounds} mutations loaded");
    }
}
