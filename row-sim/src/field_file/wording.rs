//! Error wording: values quoted short, numbers written plainly, and serde's
//! messages about a field file turned into the file's own words.

use super::QUOTE_LIMIT;
use row_core::text;

/// `text` cut to [`QUOTE_LIMIT`] characters, with an ellipsis if it was longer.
pub(super) fn excerpt(text: &str) -> String {
    text::excerpt(text, QUOTE_LIMIT).to_string()
}

/// A number for a message: plain when short, else in scientific notation
/// (`1e-30`, not thirty zeros).
pub(super) fn num(v: f32) -> String {
    let plain = format!("{v}");
    if plain.len() <= 12 {
        plain
    } else {
        format!("{v:e}")
    }
}

/// Millions, for the budget message.
pub(super) fn millions(n: f64) -> String {
    if n >= 10.0e6 {
        format!("{:.0} M", n / 1e6)
    } else {
        format!("{:.1} M", n / 1e6)
    }
}

/// Bytes, for the budget message: `820 MB`, `1.6 GB`.
pub(super) fn bytes(n: f64) -> String {
    if n >= 1e9 {
        format!("{:.1} GB", n / 1e9)
    } else {
        format!("{:.0} MB", (n / 1e6).max(1.0))
    }
}

/// The dotted key of a serde path (`gap[1].side`), each name cut short.
pub(super) fn dotted_key(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut key = String::new();
    for segment in path {
        match segment {
            Segment::Seq { index } => key.push_str(&format!("[{index}]")),
            Segment::Map { key: name } | Segment::Enum { variant: name } => {
                if !key.is_empty() {
                    key.push('.');
                }
                key.push_str(&excerpt(name));
            }
            Segment::Unknown => {}
        }
    }
    key
}

/// The names between backticks in `list` ("`a`, `b` or `c`"), joined by ", ".
pub(super) fn backticked(list: &str) -> String {
    list.split('`')
        .skip(1)
        .step_by(2)
        .map(excerpt)
        .collect::<Vec<_>>()
        .join(", ")
}

/// What serde calls a TOML value, in the file's words.
pub(super) fn plain_found(found: &str) -> String {
    let kind = found.split([' ', '`']).next().unwrap_or_default();
    match kind {
        "string" => "a string".into(),
        "integer" => "an integer".into(),
        "floating" => "a number".into(),
        "boolean" => "a boolean".into(),
        "sequence" => "an array".into(),
        "map" => "a table".into(),
        _ => text::shorten_quoted(found, QUOTE_LIMIT).to_string(),
    }
}

/// "must be EXPECTED, not FOUND", serde's `expected` in the file's words.
fn must_be(expected: &str, found: &str) -> String {
    format!("must be {}, not {found}", plain_expected(expected))
}

/// What serde expected, in the file's words.
pub(super) fn plain_expected(expected: &str) -> String {
    match expected {
        "f32" | "f64" => "a number".into(),
        "i64" | "u32" => "an integer".into(),
        "a string" => "a string".into(),
        "an array of length 2" => "a range of two numbers `[min, max]`".into(),
        "a sequence" => "an array of tables".into(),
        e if e.starts_with("struct ") => "a table".into(),
        e if e.starts_with("enum ") => "a string".into(),
        e => text::shorten_quoted(e, QUOTE_LIMIT).to_string(),
    }
}

/// serde's message for a value that does not fit, as the end of a sentence
/// that starts with the key: `unknown field …` lists the keys known there,
/// `invalid type …` says what to write instead.
pub(super) fn plain_problem(message: &str) -> String {
    let message = message.trim();
    if let Some(rest) = message.strip_prefix("unknown field ") {
        let known = rest
            .split_once(", expected ")
            .map(|(_, list)| backticked(list))
            .unwrap_or_default();
        return format!("is not a known key (known here: {known})");
    }
    if let Some(rest) = message.strip_prefix("unknown variant ") {
        if let Some((found, list)) = rest.split_once(", expected ") {
            let found = found.trim_matches('`');
            return format!(
                "must be one of {}, not \"{}\"",
                backticked(list),
                excerpt(found)
            );
        }
    }
    if let Some((found, expected)) = message
        .strip_prefix("invalid type: ")
        .and_then(|rest| rest.rsplit_once(", expected "))
    {
        return must_be(expected, &plain_found(found));
    }
    if message == "wanted string or table" {
        // The TOML deserialiser's own words for a non-string enum value.
        return "must be a string".into();
    }
    if let Some((n, expected)) = message
        .strip_prefix("invalid length ")
        .and_then(|rest| rest.split_once(", expected "))
    {
        return must_be(expected, &format!("an array of {}", excerpt(n)));
    }
    text::shorten_quoted(message, QUOTE_LIMIT).to_string()
}
