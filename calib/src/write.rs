//! The corrected description: the original text with the estimated anchors (and, when
//! estimated, the axial stiffness EA) written in, every comment and the layout kept
//! (toml_edit), the length-drift check of a calibrated description appended, and a line
//! diff.

use crate::estimate::AnchorEstimate;

/// Why the description cannot be rewritten.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The text is not TOML (it was loaded before, so this means it changed since).
    #[error("the description does not parse as TOML: {0}")]
    Parse(String),
    /// The structure is not the one the loader accepted.
    #[error("the description has no {0}")]
    Structure(String),
}

/// `text` (a robot description) with the anchors of `anchors` replaced by their
/// estimates, in the file's `units.length`, rounded to 1 µm. Only the estimated
/// coordinates change; comments, spacing and the other keys are kept byte for byte.
pub fn corrected_description(text: &str, anchors: &[AnchorEstimate]) -> Result<String, WriteError> {
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| WriteError::Parse(e.to_string()))?;
    let unit = doc
        .get("units")
        .and_then(|u| u.get("length"))
        .and_then(|l| l.as_str())
        .unwrap_or("m")
        .to_string();
    let (scale, decimals) = if unit == "mm" { (1e3, 3) } else { (1.0, 6) };
    let mut cables: Vec<&mut dyn toml_edit::TableLike> = match doc.get_mut("cable") {
        Some(toml_edit::Item::ArrayOfTables(a)) => a
            .iter_mut()
            .map(|t| t as &mut dyn toml_edit::TableLike)
            .collect(),
        Some(toml_edit::Item::Value(toml_edit::Value::Array(a))) => a
            .iter_mut()
            .filter_map(|v| v.as_inline_table_mut())
            .map(|t| t as &mut dyn toml_edit::TableLike)
            .collect(),
        _ => return Err(WriteError::Structure("[[cable]] entries".into())),
    };
    for est in anchors {
        let table = cables
            .iter_mut()
            .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(est.cable.as_str()))
            .ok_or_else(|| WriteError::Structure(format!("cable named \"{}\"", est.cable)))?;
        let array = table
            .get_mut("anchor")
            .and_then(|a| a.as_array_mut())
            .ok_or_else(|| WriteError::Structure(format!("anchor of cable \"{}\"", est.cable)))?;
        for k in 0..3 {
            if (est.estimate[k] - est.described[k]).abs() < 1e-12 {
                continue; // a coordinate that was not estimated keeps its text
            }
            let v = round(est.estimate[k] * scale, decimals);
            let value = if v.fract() == 0.0 && v.abs() < 1e15 {
                toml_edit::Value::from(v as i64)
            } else {
                toml_edit::Value::from(v)
            };
            if k < array.len() {
                array.replace(k, value);
            }
        }
    }
    Ok(doc.to_string())
}

/// `text` (a robot description) with `[cable_properties] axial_stiffness` replaced by
/// `ea` (N), rounded to 1 N and written as a float (`16000.0`); comments, spacing and the
/// other keys are kept (the value's own trailing comment included).
pub fn corrected_axial_stiffness(text: &str, ea: f64) -> Result<String, WriteError> {
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| WriteError::Parse(e.to_string()))?;
    let value = doc
        .get_mut("cable_properties")
        .and_then(|t| t.as_table_like_mut())
        .and_then(|t| t.get_mut("axial_stiffness"))
        .and_then(|v| v.as_value_mut())
        .ok_or_else(|| WriteError::Structure("[cable_properties] axial_stiffness".into()))?;
    let decor = value.decor().clone();
    let mut new = toml_edit::Value::from(ea.round());
    *new.decor_mut() = decor;
    *value = new;
    Ok(doc.to_string())
}

/// The length-drift bound `taut calibrate --write` sets (m): 1.7× the largest residual
/// change measured over the 16 scenarios with a calibrated robot's model error
/// (docs/hardware-checklist.md, "Length drift").
pub const CALIBRATED_LENGTH_DRIFT: f64 = 0.3e-3;

/// Largest encoder-span residual of the calibration (m) for which `taut calibrate
/// --write` turns the length-drift check on: the geometry spread (±0.1 mm) the bound was
/// measured with. A larger misfit means an anchor, EA or load cell the estimate does not
/// explain, whose error moves the residuals along a path.
pub const LENGTH_DRIFT_FIT: f64 = 0.1e-3;

/// `text` (a robot description) with `[supervision] length_drift = drift` (m, written in
/// the file's `units.length`) appended, with a comment saying where it came from
/// (`residual_max`, m, the calibration's largest encoder-span residual). `None` when the
/// description already sets `length_drift` (a value its owner chose is kept).
pub fn with_length_drift(
    text: &str,
    drift: f64,
    residual_max: f64,
) -> Result<Option<String>, WriteError> {
    let doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| WriteError::Parse(e.to_string()))?;
    if doc
        .get("supervision")
        .and_then(|t| t.as_table_like())
        .is_some_and(|t| t.contains_key("length_drift"))
    {
        return Ok(None);
    }
    let unit = doc
        .get("units")
        .and_then(|u| u.get("length"))
        .and_then(|l| l.as_str())
        .unwrap_or("m");
    let (scale, decimals, name) = if unit == "mm" {
        (1e3, 3, "mm")
    } else {
        (1.0, 6, "m")
    };
    let comment = format!(
        "# Written by `taut calibrate`: the supervisor stops when a cable's length residual moves\n\
         # more than this from its value at enable (a load cell drifting in;\n\
         # docs/hardware-checklist.md, \"Length drift\"). The calibration's encoder spans\n\
         # fitted within {:.4} mm; a calibration tour turns it off for its run.\n",
        residual_max * 1e3
    );
    let value = round(drift * scale, decimals);
    let line = format!("length_drift = {value}   # {name}\n");
    if doc.get("supervision").is_some() {
        // An existing table without the key: the key goes into it.
        let mut doc = doc;
        let table = doc
            .get_mut("supervision")
            .and_then(|t| t.as_table_mut())
            .ok_or_else(|| WriteError::Structure("[supervision] as a table".into()))?;
        table.insert("length_drift", toml_edit::value(value));
        return Ok(Some(doc.to_string()));
    }
    let mut out = text.to_string();
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out.push_str("\n[supervision]\n");
    out.push_str(&comment);
    out.push_str(&line);
    Ok(Some(out))
}

fn round(v: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (v * f).round() / f
}

/// The lines that differ between `old` and `new` (same layout: line for line), as a
/// unified-style diff naming `path`.
pub fn line_diff(path: &str, new_path: &str, old: &str, new: &str) -> String {
    let mut out = format!("--- {path}\n+++ {new_path}\n");
    for (k, (a, b)) in old.lines().zip(new.lines()).enumerate() {
        if a != b {
            out.push_str(&format!("@@ line {} @@\n-{a}\n+{b}\n", k + 1));
        }
    }
    // Lines appended at the end (the `[supervision]` table).
    let kept = old.lines().count();
    let added: Vec<&str> = new.lines().skip(kept).collect();
    if !added.is_empty() {
        out.push_str(&format!("@@ after line {kept} @@\n"));
        for line in added {
            out.push_str(&format!("+{line}\n"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(cable: &str, described: [f64; 3], estimate: [f64; 3]) -> AnchorEstimate {
        AnchorEstimate {
            cable: cable.to_string(),
            index: 0,
            estimate,
            sigma: [0.0; 3],
            described,
        }
    }

    #[test]
    fn only_the_estimated_numbers_change_in_a_millimetre_file() {
        let text = "[units]\nlength = \"mm\" # all lengths\n\n[[cable]]\nname = \"1\"\nanchor = [1, 0, 2]   # A1\n\n[[cable]]\nname = \"2\"\nanchor = [549.5, 0, 0]      # A2, moved\n";
        let new = corrected_description(
            text,
            &[estimate(
                "2",
                [0.5495, 0.0, 0.0],
                [0.5614921, 0.0, -0.0170104],
            )],
        )
        .expect("rewrites");
        assert_eq!(
            new,
            text.replace("[549.5, 0, 0]", "[561.492, 0, -17.01]"),
            "{new}"
        );
    }

    #[test]
    fn inline_cable_tables_in_metres_are_rewritten_too() {
        let text = "cable = [\n  { name = \"a\", anchor = [0.5, 0, 0] }, # first\n  { name = \"b\", anchor = [1, 0, 2] },\n]\n";
        let new = corrected_description(
            text,
            &[estimate("b", [1.0, 0.0, 2.0], [1.0012345, 0.0, 2.0])],
        )
        .expect("rewrites");
        assert!(new.contains("anchor = [1.001235, 0, 2]"), "{new}");
        assert!(new.contains("# first"), "{new}");
    }

    #[test]
    fn the_axial_stiffness_is_rewritten_keeping_its_comments() {
        let text = "[cable_properties]\n# EA, N\naxial_stiffness = 20000.0   # assumed\n\n[limits]\nu_max = 120.0\n";
        let new = corrected_axial_stiffness(text, 16_123.4).expect("rewrites");
        assert_eq!(new, text.replace("20000.0", "16123.0"), "{new}");
        let inline = "cable_properties = { axial_stiffness = 2e4 }\n";
        let new = corrected_axial_stiffness(inline, 15_000.0).expect("rewrites");
        assert!(new.contains("axial_stiffness = 15000.0"), "{new}");
        assert!(corrected_axial_stiffness("[limits]\nu_max = 1\n", 1.0).is_err());
    }

    #[test]
    fn the_length_drift_is_appended_in_the_file_units_and_a_set_one_is_kept() {
        let mm = "[units]\nlength = \"mm\"\n\n[limits]\nu_max = 120.0 # N";
        let new = with_length_drift(mm, 0.3e-3, 0.05e-3)
            .expect("writes")
            .expect("appended");
        assert!(new.starts_with(mm), "{new}");
        assert!(new.ends_with("\n[supervision]\n# Written by `taut calibrate`: the supervisor stops when a cable's length residual moves\n# more than this from its value at enable (a load cell drifting in;\n# docs/hardware-checklist.md, \"Length drift\"). The calibration's encoder spans\n# fitted within 0.0500 mm; a calibration tour turns it off for its run.\nlength_drift = 0.3   # mm\n"), "{new}");
        let diff = line_diff("a", "b", mm, &new);
        assert!(
            diff.contains("@@ after line 5 @@\n+\n+[supervision]\n"),
            "{diff}"
        );
        assert!(diff.ends_with("+length_drift = 0.3   # mm\n"), "{diff}");
        // Metres.
        let m = "[limits]\nu_max = 120.0\n";
        let new = with_length_drift(m, 0.3e-3, 0.0)
            .expect("writes")
            .expect("appended");
        assert!(new.contains("length_drift = 0.0003   # m\n"), "{new}");
        // A table without the key gets it; a value already set is kept.
        let table = "[supervision]\n\n[limits]\nu_max = 1.0\n";
        let new = with_length_drift(table, 0.3e-3, 0.0)
            .expect("writes")
            .expect("inserted");
        assert!(
            new.contains("[supervision]\nlength_drift = 0.0003\n"),
            "{new}"
        );
        let set = "[supervision]\nlength_drift = 0.5\n";
        assert_eq!(with_length_drift(set, 0.3e-3, 0.0).expect("reads"), None);
    }

    #[test]
    fn a_cable_the_description_lacks_is_an_error() {
        let e = corrected_description(
            "[[cable]]\nname = \"1\"\nanchor = [0, 0, 0]\n",
            &[estimate("9", [0.0; 3], [1.0; 3])],
        )
        .expect_err("no cable 9");
        assert!(e.to_string().contains("\"9\""), "{e}");
    }
}
