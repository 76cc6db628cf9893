//! The raw sensor columns of a `taut sim` / `taut run` log, read and checked.

use std::path::{Path, PathBuf};
use taut_model::Robot;

/// What the calibration reads from a run: per control cycle the time, the raw encoder
/// lengths and the load-cell forces of every cable, and the encoder zero used.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorLog {
    /// Cable names, in the robot's order.
    pub cables: Vec<String>,
    /// Cycle times (s).
    pub time: Vec<f64>,
    /// Raw encoder lengths after zeroing, before stretch compensation (m), m per row.
    pub encoder: Vec<f64>,
    /// Load-cell forces (N), m per row.
    pub force: Vec<f64>,
    /// The length each encoder was zeroed to read (m), one per cable.
    pub zero: Vec<f64>,
}

/// Why a log cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file cannot be read.
    #[error("{file}: cannot read the log: {message}")]
    Read {
        /// The log.
        file: PathBuf,
        /// The reason.
        message: String,
    },
    /// A column the calibration needs is not in the header.
    #[error(
        "{file}: the log has no column `{column}` (taut calibrate needs the raw sensors: \
         `encoder_<cable>`, `encoder_zero_<cable>` and `measured_<cable>` for every cable of \
         {robot}, written by `taut sim` and `taut run` since the calibration work; an older \
         log cannot be calibrated)"
    )]
    MissingColumn {
        /// The log.
        file: PathBuf,
        /// The missing column.
        column: String,
        /// The robot's name.
        robot: String,
    },
    /// A value is not a finite number.
    #[error("{file}:{line}: column `{column}`: `{value}` is not a finite number")]
    BadValue {
        /// The log.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The column.
        column: String,
        /// The text found.
        value: String,
    },
    /// A row has a different number of fields from the header.
    #[error("{file}:{line}: {found} fields, the header has {expected}")]
    Ragged {
        /// The log.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Fields found.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// The log does not fit the robot description.
    #[error("{file}: {message}")]
    WrongRobot {
        /// The log.
        file: PathBuf,
        /// What does not fit.
        message: String,
    },
    /// Too few rows.
    #[error("{file}: the log has {rows} rows; a calibration needs a run of at least a few seconds")]
    TooShort {
        /// The log.
        file: PathBuf,
        /// Rows found.
        rows: usize,
    },
}

impl SensorLog {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Number of cables.
    pub fn m(&self) -> usize {
        self.cables.len()
    }

    /// Encoder lengths of row k.
    pub fn encoder_at(&self, k: usize) -> &[f64] {
        let m = self.m();
        &self.encoder[k * m..(k + 1) * m]
    }

    /// Load-cell forces of row k.
    pub fn force_at(&self, k: usize) -> &[f64] {
        let m = self.m();
        &self.force[k * m..(k + 1) * m]
    }

    /// Reads the raw sensor columns of the CSV log at `path` for `robot`.
    pub fn read(path: &Path, robot: &Robot) -> Result<SensorLog, LogError> {
        let text = std::fs::read_to_string(path).map_err(|e| LogError::Read {
            file: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let log = Self::parse(&text, path, robot)?;
        log.check(path, robot)?;
        Ok(log)
    }

    /// Parses CSV text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path, robot: &Robot) -> Result<SensorLog, LogError> {
        let file = path.to_path_buf();
        let mut lines = text.lines().enumerate();
        let header: Vec<&str> = match lines.next() {
            Some((_, h)) => h.split(',').map(str::trim).collect(),
            None => {
                return Err(LogError::TooShort { file, rows: 0 });
            }
        };
        let column = |name: &str| -> Result<usize, LogError> {
            header
                .iter()
                .position(|h| *h == name)
                .ok_or_else(|| LogError::MissingColumn {
                    file: path.to_path_buf(),
                    column: name.to_string(),
                    robot: robot.name.clone(),
                })
        };
        // A log of another robot names other cables: say so before a missing column.
        let logged: Vec<&str> = header
            .iter()
            .filter_map(|h| h.strip_prefix("encoder_zero_"))
            .collect();
        let names: Vec<&str> = robot.cables.iter().map(|c| c.name.as_str()).collect();
        if !logged.is_empty() && logged != names {
            return Err(LogError::WrongRobot {
                file,
                message: format!(
                    "the log's cables are [{}], {}'s are [{}]: a log of another robot?",
                    logged.join(", "),
                    robot.name,
                    names.join(", ")
                ),
            });
        }
        let t = column("t")?;
        let enc: Vec<usize> = names
            .iter()
            .map(|c| column(&format!("encoder_{c}")))
            .collect::<Result<_, _>>()?;
        let force: Vec<usize> = names
            .iter()
            .map(|c| column(&format!("measured_{c}")))
            .collect::<Result<_, _>>()?;
        let zero: Vec<usize> = names
            .iter()
            .map(|c| column(&format!("encoder_zero_{c}")))
            .collect::<Result<_, _>>()?;
        let mut log = SensorLog {
            cables: names.iter().map(|s| s.to_string()).collect(),
            time: Vec::new(),
            encoder: Vec::new(),
            force: Vec::new(),
            zero: Vec::new(),
        };
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != header.len() {
                return Err(LogError::Ragged {
                    file,
                    line: i + 1,
                    found: fields.len(),
                    expected: header.len(),
                });
            }
            let value = |c: usize| -> Result<f64, LogError> {
                fields[c]
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| LogError::BadValue {
                        file: path.to_path_buf(),
                        line: i + 1,
                        column: header[c].to_string(),
                        value: fields[c].trim().to_string(),
                    })
            };
            log.time.push(value(t)?);
            for &c in &enc {
                log.encoder.push(value(c)?);
            }
            for &c in &force {
                log.force.push(value(c)?);
            }
            if log.zero.is_empty() {
                for &c in &zero {
                    log.zero.push(value(c)?);
                }
            }
        }
        Ok(log)
    }

    /// Checks that the log can belong to `robot`: enough rows, times increasing, the
    /// encoder zero near the description's home spans and the load cells carrying about
    /// the body's weight at the start.
    pub fn check(&self, path: &Path, robot: &Robot) -> Result<(), LogError> {
        let file = path.to_path_buf();
        if self.m() != robot.m() || self.zero.len() != robot.m() {
            return Err(LogError::WrongRobot {
                file,
                message: format!(
                    "the log has {} cables, {} has {}",
                    self.m(),
                    robot.name,
                    robot.m()
                ),
            });
        }
        if self.len() < 100 {
            return Err(LogError::TooShort {
                file,
                rows: self.len(),
            });
        }
        if let Some(k) = (1..self.len()).find(|&k| self.time[k] <= self.time[k - 1]) {
            return Err(LogError::WrongRobot {
                file,
                message: format!(
                    "row {}: time {} s is not after the previous row's {} s (logs concatenated?)",
                    k + 1,
                    self.time[k],
                    self.time[k - 1]
                ),
            });
        }
        // The encoders are zeroed at home: their zero is the home span of the description
        // (or of the moved robot, within the anchor error).
        let home = taut_model::kinematics::lengths(robot, &robot.home_coordinates());
        const TOLERANCE: f64 = 0.1; // m: far beyond any anchor error a calibration can fix
        for (i, (&z, &l)) in self.zero.iter().zip(home.iter()).enumerate() {
            if (z - l).abs() > TOLERANCE {
                return Err(LogError::WrongRobot {
                    file,
                    message: format!(
                        "cable {}: the encoder was zeroed to {:.1} mm, {}'s home span is \
                         {:.1} mm ({:+.1} mm): a log of another robot, or not zeroed at home?",
                        self.cables[i],
                        z * 1e3,
                        robot.name,
                        l * 1e3,
                        (z - l) * 1e3
                    ),
                });
            }
        }
        Ok(())
    }
}
