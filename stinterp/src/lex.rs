//! Tokens of the ST subset. Keywords are recognised case-insensitively; comments
//! (`(* … *)`, nestable, and `// …`) and pragmas (`{ … }`) are skipped.

use crate::error::{Error, Rule};

/// One token.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// An identifier, as written.
    Ident(String),
    /// A structural keyword, upper case (`IF`, `VAR_INPUT`, `AND`, …).
    Kw(&'static str),
    /// An integer literal.
    Int(i64),
    /// A real literal (`digits.digits[E±digits]`).
    Real(f64),
    /// A bit-string literal `16#…` (hexadecimal, `_` allowed), for LWORD.
    Word(u64),
    /// A string literal `'…'` (TcUnit messages and test names only).
    Str(String),
    /// A punctuation or operator: `:=`, `=>`, `..`, `**`, `<>`, `<=`, `>=`, and single
    /// characters.
    Sym(&'static str),
}

/// Words the parser treats as syntax; every other word is an identifier (and checked
/// against the full keyword list where it is declared).
const STRUCTURAL: &[&str] = &[
    "AND",
    "ARRAY",
    "BY",
    "CONSTANT",
    "DO",
    "ELSE",
    "ELSIF",
    "END_FOR",
    "END_FUNCTION",
    "END_FUNCTION_BLOCK",
    "END_IF",
    "END_METHOD",
    "END_STRUCT",
    "END_TYPE",
    "END_UNION",
    "END_VAR",
    "EXIT",
    "FALSE",
    "FOR",
    "FUNCTION",
    "FUNCTION_BLOCK",
    "IF",
    "METHOD",
    "MOD",
    "NOT",
    "OF",
    "OR",
    "RETURN",
    "STRUCT",
    "THEN",
    "TO",
    "TRUE",
    "TYPE",
    "UNION",
    "VAR",
    "VAR_GLOBAL",
    "VAR_INPUT",
    "VAR_IN_OUT",
    "VAR_OUTPUT",
    "VAR_TEMP",
    "XOR",
];

const SYMBOLS: &[&str] = &[
    ":=", "=>", "..", "**", "<>", "<=", ">=", "+", "-", "*", "/", "(", ")", "[", "]", ",", ";",
    ":", ".", "=", "<", ">", "#", "^", "&",
];

/// A token and its line (1-based).
pub type Spanned = (Tok, usize);

/// Splits `text` into tokens; `place` names it in errors.
pub fn tokens(place: &str, text: &str) -> Result<Vec<Spanned>, Error> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut line = 1;
    let err = |line: usize, m: String| Error::new(Rule::Syntax, format!("{place}:{line}"), m);
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            line += 1;
            i += 1;
        } else if c.is_ascii_whitespace() {
            i += 1;
        } else if b[i..].starts_with(b"(*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"(*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*)") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == b'\n' {
                        line += 1;
                    }
                    i += 1;
                }
            }
            if depth != 0 {
                return Err(err(line, "unterminated comment".into()));
            }
        } else if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'\'' {
            let start = i + 1;
            match text[start..].find('\'') {
                Some(k) => {
                    out.push((Tok::Str(text[start..start + k].to_string()), line));
                    i = start + k + 1;
                }
                None => return Err(err(line, "unterminated string".into())),
            }
        } else if c == b'{' {
            match text[i..].find('}') {
                Some(k) => i += k + 1,
                None => return Err(err(line, "unterminated pragma".into())),
            }
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let word = &text[start..i];
            let upper = word.to_ascii_uppercase();
            match STRUCTURAL.iter().find(|k| **k == upper) {
                Some(k) => out.push((Tok::Kw(k), line)),
                None => out.push((Tok::Ident(word.to_string()), line)),
            }
        } else if c.is_ascii_digit() {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'_') {
                i += 1;
            }
            if &text[start..i] == "16" && i < b.len() && b[i] == b'#' {
                i += 1;
                let digits_start = i;
                while i < b.len() && (b[i].is_ascii_hexdigit() || b[i] == b'_') {
                    i += 1;
                }
                let digits = text[digits_start..i].replace('_', "");
                let v = u64::from_str_radix(&digits, 16)
                    .map_err(|_| err(line, format!("bad hexadecimal literal `16#{digits}`")))?;
                out.push((Tok::Word(v), line));
                continue;
            }
            let mut real = false;
            if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
                real = true;
                i += 1;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                if !real {
                    return Err(Error::new(
                        Rule::Literal,
                        format!("{place}:{line}"),
                        format!(
                            "`{}…`: a real literal needs digits on both sides of the point",
                            &text[start..i]
                        ),
                    ));
                }
                i += 1;
                if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                    i += 1;
                }
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
            let digits = text[start..i].replace('_', "");
            if real {
                let v: f64 = digits
                    .parse()
                    .map_err(|_| err(line, format!("bad real literal `{digits}`")))?;
                out.push((Tok::Real(v), line));
            } else {
                let v: i64 = digits
                    .parse()
                    .map_err(|_| err(line, format!("bad integer literal `{digits}`")))?;
                out.push((Tok::Int(v), line));
            }
        } else {
            match SYMBOLS.iter().find(|s| b[i..].starts_with(s.as_bytes())) {
                Some(s) => {
                    if *s == "**" {
                        return Err(Error::new(
                            Rule::Power,
                            format!("{place}:{line}"),
                            "`**` is not allowed (use products and SQRT, as the Rust)",
                        ));
                    }
                    out.push((Tok::Sym(s), line));
                    i += s.len();
                }
                None => {
                    return Err(err(line, format!("unexpected character `{}`", c as char)));
                }
            }
        }
    }
    Ok(out)
}
