//! From byte offsets in a description to what a user reads: line, column and field.
//!
//! The TOML parser reports byte spans; editors and CI logs want 1-based `line:column`
//! (columns counted in characters). A syntax error carries no field, so
//! [`field_near`] recovers the most likely one from the text around it: the last table
//! header above the error and the key on its line.

/// 1-based `(line, column)` of byte `offset` in `text`, the column counted in characters.
///
/// Offsets past the end (or inside a multi-byte character) are clamped, never a panic.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Best guess at the field a syntax error at `offset` belongs to, e.g. `body.mass`.
///
/// A light scan of the text before the error (strings, comments and bracket depth, not a
/// TOML parser): the path is the last `[table]` / `[[array]]` header (array entries
/// indexed from 0, as in `cable[2]`) joined with the key whose value is open at the error
/// (a multi-line array keeps its key), else the key of the error's own line. `""` when
/// the error lies before any header or key.
pub fn field_near(text: &str, offset: usize) -> String {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let mut header = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut key: Option<String> = None;
    let mut depth = 0usize;
    let mut depth_at_line_start = 0;
    let mut rest = before;
    while !rest.is_empty() {
        depth_at_line_start = depth;
        // At the start of a line outside any value: a header, a key, or neither.
        let line_end = rest.find('\n').map_or(rest.len(), |i| i + 1);
        let line = &rest[..line_end];
        let mut value = "";
        if depth == 0 {
            key = None;
            let t = line.trim_start();
            if t.starts_with('[') {
                let array = t.starts_with("[[");
                let name = header_name(t);
                header = if array {
                    let k = match counts.iter_mut().find(|(n, _)| *n == name) {
                        Some((_, c)) => {
                            *c += 1;
                            *c - 1
                        }
                        None => {
                            counts.push((name.clone(), 1));
                            0
                        }
                    };
                    format!("{name}[{k}]")
                } else {
                    name
                };
            } else if let Some((k, v)) = split_key(t) {
                key = Some(k);
                value = v;
            }
        } else {
            value = line;
        }
        depth = scan_value(value, depth);
        rest = &rest[line_end..];
    }
    // Depth where the error's line starts (the scan may have stopped right at its start).
    if before.is_empty() || before.ends_with('\n') {
        depth_at_line_start = depth;
    }
    if depth_at_line_start == 0 {
        // Not inside a multi-line value: the key of the error's whole line (the scan
        // stopped at the error, possibly in the middle of the key).
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let line = &text[line_start..];
        let line = &line[..line.find('\n').unwrap_or(line.len())];
        if !line.trim_start().starts_with('[') {
            key = split_key(line.trim_start()).map(|(k, _)| k);
        }
    }
    match key {
        Some(k) if header.is_empty() => k,
        Some(k) => format!("{header}.{k}"),
        None => header,
    }
}

/// The table name of a header line `[name]` / `[[name]]` (spaces around dots removed).
fn header_name(line: &str) -> String {
    let inner = line.trim_start_matches('[');
    let inner = &inner[..inner.find(']').unwrap_or(inner.len())];
    let inner = &inner[..inner.find('#').unwrap_or(inner.len())];
    inner
        .split('.')
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(".")
}

/// A line that starts with a bare (dotted) key: the key and the text after its `=`.
/// A letter-initial word without `=` (a forgotten `=`) counts as a key with no value.
fn split_key(line: &str) -> Option<(String, &str)> {
    let mut end = 0;
    for (i, c) in line.char_indices() {
        if is_key_char(c) || c == ' ' || c == '\t' {
            end = i + c.len_utf8();
        } else {
            break;
        }
    }
    let candidate = &line[..end];
    let after = &line[end..];
    let parts: Vec<&str> = candidate.split('.').map(str::trim).collect();
    let dotted = parts
        .iter()
        .all(|p| !p.is_empty() && !p.contains([' ', '\t']));
    if let Some(value) = after.strip_prefix('=')
        && dotted
    {
        return Some((parts.join("."), value));
    }
    let word: String = line.chars().take_while(|&c| is_key_char(c)).collect();
    if word.starts_with(|c: char| c.is_ascii_alphabetic()) {
        Some((word, ""))
    } else {
        None
    }
}

/// Bracket depth after scanning `value` from `depth`, skipping strings and comments.
fn scan_value(value: &str, mut depth: usize) -> usize {
    let mut chars = value.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            '#' => break,
            '[' | '{' => depth += 1,
            ']' | '}' => depth = depth.saturating_sub(1),
            '"' | '\'' => {
                let triple: String = std::iter::repeat_n(c, 3).collect();
                if value[i..].starts_with(&triple) {
                    // A multi-line string: skip to its end if it closes on this line.
                    let close = value[i + 3..].find(&triple).map(|j| i + 3 + j + 3);
                    let close = close.unwrap_or(value.len());
                    while chars.peek().is_some_and(|&(j, _)| j < close) {
                        chars.next();
                    }
                } else {
                    let mut escaped = false;
                    for (_, d) in chars.by_ref() {
                        if c == '"' && d == '\\' && !escaped {
                            escaped = true;
                            continue;
                        }
                        if d == c && !escaped {
                            break;
                        }
                        escaped = false;
                    }
                }
            }
            _ => {}
        }
    }
    depth
}

fn is_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.'
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based_and_count_characters() {
        let text = "a = 1\nβ = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 4), (1, 5));
        // "β" is two bytes: "=" after "β " is the third character of line 2.
        let eq = text.rfind('=').unwrap();
        assert_eq!(line_column(text, eq), (2, 3));
        assert_eq!(line_column(text, 10_000), (3, 1));
        // Inside the two-byte β: clamped back to its start.
        assert_eq!(line_column(text, 7), (2, 1));
    }

    #[test]
    fn field_near_joins_the_header_and_the_key_of_the_line() {
        let text = "name = \"x\"\n[body]\nmass = 7.8.1\n";
        assert_eq!(field_near(text, text.find("7.8.1").unwrap()), "body.mass");
        assert_eq!(field_near(text, 2), "name");
    }

    #[test]
    fn field_near_indexes_array_of_tables_from_zero() {
        let text = "[[cable]]\nname = \"1\"\n[[cable]]\nanchor = [1, 2,\n  3 4]\n";
        let at = text.find("3 4").unwrap() + 2;
        assert_eq!(field_near(text, at), "cable[1].anchor");
    }

    #[test]
    fn field_near_takes_a_word_without_equals_as_the_key() {
        let text = "[limits]\nu_min 15\n";
        assert_eq!(field_near(text, text.find("15").unwrap()), "limits.u_min");
    }

    #[test]
    fn field_near_keeps_the_key_of_an_unclosed_array() {
        let text = "[[cable]]\nanchor = [1, 2, 3  # \"]\"\nattachment = [0, 0, 0]\n";
        let at = text.find("attachment").unwrap();
        assert_eq!(field_near(text, at), "cable[0].anchor");
    }

    #[test]
    fn field_near_names_the_key_of_a_duplicate() {
        let text = "[drive]\ngear_ratio = 1\ngear_ratio = 2\n";
        let at = text.rfind("gear_ratio").unwrap();
        assert_eq!(field_near(text, at), "drive.gear_ratio");
    }

    #[test]
    fn field_near_skips_brackets_in_strings() {
        let text = "name = \"[x\"\n[units]\nlength = 'm]' \nangle = nope\n";
        let at = text.find("nope").unwrap();
        assert_eq!(field_near(text, at), "units.angle");
    }

    #[test]
    fn field_near_is_empty_before_any_key() {
        assert_eq!(field_near("= 1\n", 0), "");
    }
}
