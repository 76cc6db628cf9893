//! From byte offsets in a description to what a user reads: line, column and field.
//!
//! The TOML parser reports byte spans; editors and CI logs want 1-based `line:column`
//! (columns counted in characters). A syntax error carries no field, so
//! [`field_near`] recovers the most likely one from the text around it: the last table
//! header above the error and the key on its line.

/// 1-based `(line, column)` of byte `offset` in `text`, the column counted in characters.
///
/// Offsets past the end (or inside a multi-byte character) are clamped, never a panic.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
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
/// The path is the last `[table]` / `[[array]]` header above the error (array entries
/// indexed from 0, as in `cable[2]`) joined with the key of the error's line; when that
/// line holds no key (a continuation of a multi-line array), the nearest key above it.
/// `""` when the error lies before any header or key.
pub(crate) fn field_near(text: &str, offset: usize) -> String {
    let (line_no, _) = line_column(text, offset);
    let lines: Vec<&str> = text.lines().collect();
    let error_line = line_no.saturating_sub(1).min(lines.len());

    // The header in force at the error, counting array-of-tables entries.
    let mut header = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    for line in lines.iter().take(error_line + 1) {
        if let Some(h) = header_of(line) {
            header = h;
            if line.trim_start().starts_with("[[") {
                let base = header.clone();
                let k = match counts.iter_mut().find(|(name, _)| *name == base) {
                    Some((_, c)) => {
                        *c += 1;
                        *c - 1
                    }
                    None => {
                        counts.push((base.clone(), 1));
                        0
                    }
                };
                header = format!("{base}[{k}]");
            }
        }
    }

    // The key: on the error's line, or on the nearest key line above (multi-line values).
    let mut key = None;
    for (i, line) in lines.iter().enumerate().take(error_line + 1).rev() {
        if header_of(line).is_some() {
            break;
        }
        if let Some(k) = key_of(line, i == error_line) {
            key = Some(k);
            break;
        }
    }
    match (header.is_empty(), key) {
        (_, Some(k)) if header.is_empty() => k,
        (false, Some(k)) => format!("{header}.{k}"),
        _ => header,
    }
}

/// The table name of a `[name]` or `[[name]]` header line (spaces around dots removed).
fn header_of(line: &str) -> Option<String> {
    let t = line.trim_start();
    if !t.starts_with('[') {
        return None;
    }
    let inner = t.trim_start_matches('[');
    let end = inner.find(']')?;
    let name: String = inner[..end]
        .split('.')
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(".");
    if name.is_empty() || !name.chars().all(is_key_char) {
        return None;
    }
    Some(name)
}

/// The (dotted, bare) key that starts a `key = value` line. On the error's own line a
/// letter-initial word without `=` (a missing `=`) also counts as the key.
fn key_of(line: &str, is_error_line: bool) -> Option<String> {
    let t = line.trim_start();
    let end = t.find(|c: char| !is_key_char(c) && c != ' ' && c != '\t');
    let (candidate, rest) = match end {
        Some(e) => (&t[..e], &t[e..]),
        None => (t, ""),
    };
    let key: String = candidate
        .split('.')
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(".");
    if key.is_empty() || key.contains(' ') || key.contains('\t') || key.starts_with('.') {
        // `a b = 1` or similar: take the first word on the error line only.
        if is_error_line {
            let word: String = t.chars().take_while(|&c| is_key_char(c)).collect();
            if word.starts_with(|c: char| c.is_ascii_alphabetic()) {
                return Some(word);
            }
        }
        return None;
    }
    if rest.starts_with('=') {
        return Some(key);
    }
    if is_error_line && key.starts_with(|c: char| c.is_ascii_alphabetic()) {
        return Some(key);
    }
    None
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
    fn field_near_is_empty_before_any_key() {
        assert_eq!(field_near("= 1\n", 0), "");
    }
}
