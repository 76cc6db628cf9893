//! The hardware file `robots/hardware/<robot>.hardware.toml`: what the robot description does not
//! say about the bus — the network interface, the devices in bus order, each drive's
//! velocity unit (0x60A9), encoder counts and sense, each load cell's calibration.
//!
//! ```toml
//! robot = "paper-config1"          # the description's name (checked)
//! interface = "enp3s0"             # optional; `taut run --iface` overrides it
//! distributed_clocks = true        # optional, default true (SYNC0 on drives and terminals)
//!
//! [[device]]                       # one per SubDevice, in bus order
//! kind = "epos4"                   # epos4 | ek1100 | el3356 (devices::DEVICES)
//! cable = "1"                      # drives and load cells: the cable's name
//! velocity_unit = "0.001 rpm"      # epos4: rpm | 0.1 rpm | 0.01 rpm | 0.001 rpm
//! write_velocity_unit = true       # epos4: write 0x60A9 at bring-up (else only check it)
//! sign = 1                         # +1: positive motor velocity pays out; -1: reels in
//! counts_per_turn = 2048           # epos4, optional: the description's encoder_counts
//!
//! [[device]]
//! kind = "el3356"
//! cable = "1"
//! scale = 0.001                    # N per digit of the EL3356 value
//! offset = 0.0                     # N, added after scaling
//! sign = 1                         # +1: tension reads positive
//! ```
//!
//! Unknown keys are errors; every error names the file, line, column and field.

use super::devices::{self, DeviceSpec, Role};
use crate::io::units::{AxisUnits, LoadCellCalibration};
use serde::Deserialize;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use taut_model::robot::Robot;
use toml::Spanned;

/// A hardware file that is wrong: where, which field, what.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct HardwareError {
    /// The hardware file.
    pub file: PathBuf,
    /// 1-based line (0 when the file could not be read).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Field path such as `device[3].scale` (empty for a syntax error).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for HardwareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.file.display())?;
        if self.line > 0 {
            write!(f, "{}:{}:", self.line, self.column)?;
        }
        f.write_str(" ")?;
        if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        f.write_str(&self.message)
    }
}

/// The velocity unit of an EPOS4 (object 0x60A9, SI unit velocity).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocityUnit {
    /// 1 rpm per digit (the EPOS4's default, 0x00B44700).
    Rpm,
    /// 0.1 rpm (0xFFB44700).
    DeciRpm,
    /// 0.01 rpm (0xFEB44700).
    CentiRpm,
    /// 0.001 rpm (0xFDB44700).
    MilliRpm,
}

impl VelocityUnit {
    /// rpm per digit.
    pub fn rpm(self) -> f64 {
        match self {
            VelocityUnit::Rpm => 1.0,
            VelocityUnit::DeciRpm => 0.1,
            VelocityUnit::CentiRpm => 0.01,
            VelocityUnit::MilliRpm => 0.001,
        }
    }

    /// The 0x60A9 value: prefix (10^k as i8), numerator 0xB4 (revolutions), denominator
    /// 0x47 (minutes), 0.
    pub fn code(self) -> u32 {
        let prefix: i8 = match self {
            VelocityUnit::Rpm => 0,
            VelocityUnit::DeciRpm => -1,
            VelocityUnit::CentiRpm => -2,
            VelocityUnit::MilliRpm => -3,
        };
        (u32::from(prefix as u8) << 24) | 0x00B4_4700
    }

    /// From a 0x60A9 value.
    pub fn from_code(code: u32) -> Option<VelocityUnit> {
        [
            VelocityUnit::Rpm,
            VelocityUnit::DeciRpm,
            VelocityUnit::CentiRpm,
            VelocityUnit::MilliRpm,
        ]
        .into_iter()
        .find(|u| u.code() == code)
    }

    fn parse(s: &str) -> Option<VelocityUnit> {
        match s.replace(' ', "").as_str() {
            "rpm" | "1rpm" => Some(VelocityUnit::Rpm),
            "0.1rpm" => Some(VelocityUnit::DeciRpm),
            "0.01rpm" => Some(VelocityUnit::CentiRpm),
            "0.001rpm" => Some(VelocityUnit::MilliRpm),
            _ => None,
        }
    }
}

/// Settings of one EPOS4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveSettings {
    /// The velocity unit assumed for 0x60FF and 0x606C.
    pub velocity_unit: VelocityUnit,
    /// Write 0x60A9 at bring-up (otherwise read it and refuse a different unit).
    pub write_velocity_unit: bool,
    /// +1 when positive motor velocity pays cable out.
    pub sign: f64,
    /// Encoder counts per motor turn as 0x6064 counts them.
    pub counts_per_turn: u32,
}

/// One SubDevice of the hardware file.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceEntry {
    /// The expected identity.
    pub spec: &'static DeviceSpec,
    /// Index of the cable it serves (drives and load cells).
    pub cable: Option<usize>,
    /// Drive settings (EPOS4).
    pub drive: Option<DriveSettings>,
    /// Load-cell calibration (EL3356).
    pub load_cell: Option<LoadCellCalibration>,
}

/// A hardware file, checked against its robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Hardware {
    /// The file it came from.
    pub file: PathBuf,
    /// The robot's name.
    pub robot: String,
    /// Network interface, if the file names one.
    pub interface: Option<String>,
    /// Whether distributed clocks (SYNC0) run.
    pub distributed_clocks: bool,
    /// Devices in bus order.
    pub devices: Vec<DeviceEntry>,
    /// Per cable: index of its drive in `devices`.
    pub drive_of: Vec<usize>,
    /// Per cable: index of its load cell in `devices`.
    pub load_cell_of: Vec<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HardwareFile {
    robot: Spanned<String>,
    interface: Option<String>,
    distributed_clocks: Option<bool>,
    #[serde(default)]
    device: Vec<Spanned<DeviceFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DeviceFile {
    kind: Spanned<String>,
    cable: Option<Spanned<String>>,
    velocity_unit: Option<Spanned<String>>,
    write_velocity_unit: Option<bool>,
    sign: Option<Spanned<i64>>,
    counts_per_turn: Option<Spanned<i64>>,
    scale: Option<Spanned<f64>>,
    offset: Option<Spanned<f64>>,
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

impl Hardware {
    /// Reads the hardware file at `path` and checks it against `robot`.
    pub fn load(path: &Path, robot: &Robot) -> Result<Hardware, HardwareError> {
        let text = std::fs::read_to_string(path).map_err(|e| HardwareError {
            file: path.to_path_buf(),
            line: 0,
            column: 0,
            field: String::new(),
            message: format!("cannot read the hardware file: {e}"),
        })?;
        Hardware::from_str(&text, path, robot)
    }

    /// The default hardware file of a robot description:
    /// `<dir>/hardware/<stem>.hardware.toml` (a folder of its own: every `robots/*.toml`
    /// is read as a description by `taut-gen` and the tests).
    pub fn default_path(description: &Path) -> PathBuf {
        let stem = description
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        description
            .parent()
            .unwrap_or(Path::new("."))
            .join("hardware")
            .join(format!("{stem}.hardware.toml"))
    }

    /// Parses and checks hardware-file text; `path` names it in errors.
    pub fn from_str(text: &str, path: &Path, robot: &Robot) -> Result<Hardware, HardwareError> {
        let at = |span: Range<usize>, field: &str, message: String| {
            let (line, column) = line_column(text, span.start);
            HardwareError {
                file: path.to_path_buf(),
                line,
                column,
                field: field.to_string(),
                message,
            }
        };
        let file: HardwareFile = toml::from_str(text).map_err(|e| {
            at(
                e.span().unwrap_or(0..0),
                "",
                format!("invalid hardware file: {}", e.message().trim_end()),
            )
        })?;
        if file.robot.get_ref() != &robot.name {
            return Err(at(
                file.robot.span(),
                "robot",
                format!(
                    "the file is for robot `{}`, the description is `{}`",
                    file.robot.get_ref(),
                    robot.name
                ),
            ));
        }
        let m = robot.m();
        let mut drive_of = vec![usize::MAX; m];
        let mut load_cell_of = vec![usize::MAX; m];
        let mut devices = Vec::new();
        for (k, d) in file.device.iter().enumerate() {
            let span = d.span();
            let d = d.get_ref();
            let name = |f: &str| format!("device[{k}].{f}");
            let spec = devices::by_key(d.kind.get_ref()).ok_or_else(|| {
                at(
                    d.kind.span(),
                    &name("kind"),
                    format!(
                        "unknown device `{}` (known: {})",
                        d.kind.get_ref(),
                        devices::DEVICES.map(|s| s.key).join(", ")
                    ),
                )
            })?;
            let forbid = |present: bool, f: &str| -> Result<(), HardwareError> {
                if present {
                    Err(at(
                        span.clone(),
                        &name(f),
                        format!("`{f}` does not apply to a {}", spec.key),
                    ))
                } else {
                    Ok(())
                }
            };
            let sign = match &d.sign {
                None => 1.0,
                Some(s) if *s.get_ref() == 1 => 1.0,
                Some(s) if *s.get_ref() == -1 => -1.0,
                Some(s) => {
                    return Err(at(
                        s.span(),
                        &name("sign"),
                        format!("must be 1 or -1, got {}", s.get_ref()),
                    ));
                }
            };
            let cable = match (&d.cable, spec.role) {
                (None, Role::Coupler) => None,
                (Some(_), Role::Coupler) => {
                    forbid(true, "cable")?;
                    None
                }
                (None, _) => {
                    return Err(at(
                        span.clone(),
                        &name("cable"),
                        format!("a {} needs the name of its cable", spec.key),
                    ));
                }
                (Some(c), _) => {
                    let i = robot
                        .cables
                        .iter()
                        .position(|x| &x.name == c.get_ref())
                        .ok_or_else(|| {
                            at(
                                c.span(),
                                &name("cable"),
                                format!(
                                    "no cable `{}` in {} (cables: {})",
                                    c.get_ref(),
                                    robot.name,
                                    robot
                                        .cables
                                        .iter()
                                        .map(|x| x.name.as_str())
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                ),
                            )
                        })?;
                    let slot = if spec.role == Role::Drive {
                        &mut drive_of[i]
                    } else {
                        &mut load_cell_of[i]
                    };
                    if *slot != usize::MAX {
                        return Err(at(
                            c.span(),
                            &name("cable"),
                            format!(
                                "cable `{}` already has a {} (device[{}])",
                                c.get_ref(),
                                spec.key,
                                *slot
                            ),
                        ));
                    }
                    *slot = k;
                    Some(i)
                }
            };
            let mut entry = DeviceEntry {
                spec,
                cable,
                drive: None,
                load_cell: None,
            };
            match spec.role {
                Role::Drive => {
                    forbid(d.scale.is_some(), "scale")?;
                    forbid(d.offset.is_some(), "offset")?;
                    let velocity_unit = match &d.velocity_unit {
                        None => VelocityUnit::Rpm,
                        Some(u) => VelocityUnit::parse(u.get_ref()).ok_or_else(|| {
                            at(
                                u.span(),
                                &name("velocity_unit"),
                                format!(
                                    "unknown velocity unit `{}` (rpm, 0.1 rpm, 0.01 rpm, \
                                     0.001 rpm)",
                                    u.get_ref()
                                ),
                            )
                        })?,
                    };
                    let counts_per_turn = match &d.counts_per_turn {
                        None => robot.drive.encoder_counts,
                        Some(c) => u32::try_from(*c.get_ref())
                            .ok()
                            .filter(|&c| c > 0)
                            .ok_or_else(|| {
                                at(
                                    c.span(),
                                    &name("counts_per_turn"),
                                    format!("must be a positive count, got {}", c.get_ref()),
                                )
                            })?,
                    };
                    entry.drive = Some(DriveSettings {
                        velocity_unit,
                        write_velocity_unit: d.write_velocity_unit.unwrap_or(false),
                        sign,
                        counts_per_turn,
                    });
                }
                Role::LoadCell => {
                    forbid(d.velocity_unit.is_some(), "velocity_unit")?;
                    forbid(d.write_velocity_unit.is_some(), "write_velocity_unit")?;
                    forbid(d.counts_per_turn.is_some(), "counts_per_turn")?;
                    let scale = d.scale.as_ref().ok_or_else(|| {
                        at(
                            span.clone(),
                            &name("scale"),
                            "an el3356 needs its calibration `scale` (N per digit)".into(),
                        )
                    })?;
                    if !(scale.get_ref().is_finite() && *scale.get_ref() != 0.0) {
                        return Err(at(
                            scale.span(),
                            &name("scale"),
                            format!("must be finite and non-zero, got {}", scale.get_ref()),
                        ));
                    }
                    let offset = d.offset.as_ref().map_or(0.0, |o| *o.get_ref());
                    if !offset.is_finite() {
                        let o = d.offset.as_ref().map_or(span.clone(), |o| o.span());
                        return Err(at(o, &name("offset"), "must be finite".into()));
                    }
                    entry.load_cell = Some(LoadCellCalibration {
                        scale: *scale.get_ref(),
                        offset,
                        sign,
                    });
                }
                Role::Coupler => {
                    for (present, f) in [
                        (d.velocity_unit.is_some(), "velocity_unit"),
                        (d.write_velocity_unit.is_some(), "write_velocity_unit"),
                        (d.counts_per_turn.is_some(), "counts_per_turn"),
                        (d.scale.is_some(), "scale"),
                        (d.offset.is_some(), "offset"),
                        (d.sign.is_some(), "sign"),
                    ] {
                        forbid(present, f)?;
                    }
                }
            }
            devices.push(entry);
        }
        let end = text.len()..text.len();
        for (i, cable) in robot.cables.iter().enumerate() {
            for (slot, what) in [(drive_of[i], "an epos4"), (load_cell_of[i], "an el3356")] {
                if slot == usize::MAX {
                    return Err(at(
                        end.clone(),
                        "device",
                        format!("cable `{}` has no {what} device", cable.name),
                    ));
                }
            }
        }
        if devices.len() > crate::io::MAX_DEVICES {
            return Err(at(
                end,
                "device",
                format!(
                    "{} devices, at most {} supported",
                    devices.len(),
                    crate::io::MAX_DEVICES
                ),
            ));
        }
        Ok(Hardware {
            file: path.to_path_buf(),
            robot: robot.name.clone(),
            interface: file.interface,
            distributed_clocks: file.distributed_clocks.unwrap_or(true),
            devices,
            drive_of,
            load_cell_of,
        })
    }

    /// The unit conversions of cable i's axis (`drive` is the description's).
    pub fn axis_units(&self, i: usize, drive: &taut_model::robot::Drive) -> Option<AxisUnits> {
        let d = self.devices.get(*self.drive_of.get(i)?)?.drive?;
        Some(AxisUnits::new(
            drive,
            d.counts_per_turn,
            d.velocity_unit.rpm(),
            d.sign,
        ))
    }

    /// The calibration of cable i's load cell.
    pub fn calibration(&self, i: usize) -> Option<LoadCellCalibration> {
        self.devices.get(*self.load_cell_of.get(i)?)?.load_cell
    }

    /// The working counter the process data of this segment returns.
    pub fn expected_wkc(&self) -> u16 {
        self.devices.iter().map(|d| d.spec.wkc()).sum()
    }
}
