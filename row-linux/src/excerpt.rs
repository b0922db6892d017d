//! Short quotes of bad values, so an error message stays one readable line
//! whatever the user fed in.

/// Longest part of a value quoted in an error message, characters.
pub const QUOTE_LIMIT: usize = 40;

/// `text` cut to [`QUOTE_LIMIT`] characters, with an ellipsis if it was longer.
pub fn excerpt(text: &str) -> String {
    match text.char_indices().nth(QUOTE_LIMIT) {
        Some((end, _)) => format!("{}…", text.get(..end).unwrap_or_default()),
        None => text.to_string(),
    }
}

/// `message` with every span between backticks or double quotes cut to
/// [`QUOTE_LIMIT`] characters: for messages of parsers (TOML, serde) that
/// quote what they refuse.
pub fn shorten_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(8 * QUOTE_LIMIT));
    let mut rest = message;
    while let Some(open) = rest.find(['`', '"']) {
        let (before, tail) = rest.split_at(open);
        out.push_str(before);
        let quote = if tail.starts_with('`') { '`' } else { '"' };
        let inner = tail.get(1..).unwrap_or_default();
        out.push(quote);
        match inner.find(quote) {
            Some(close) => {
                out.push_str(&excerpt(inner.get(..close).unwrap_or_default()));
                out.push(quote);
                rest = inner.get(close + 1..).unwrap_or_default();
            }
            None => {
                out.push_str(&excerpt(inner));
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_quotes_are_cut() {
        assert_eq!(excerpt("short"), "short");
        assert_eq!(excerpt(&"ä".repeat(40)), "ä".repeat(40));
        assert_eq!(excerpt(&"ä".repeat(41)), format!("{}…", "ä".repeat(40)));
        let long = "q".repeat(100_000);
        assert_eq!(
            shorten_quoted(&format!(
                "unknown field `{long}`, expected `pid` or \"{long}\""
            )),
            format!(
                "unknown field `{0}…`, expected `pid` or \"{0}…\"",
                "q".repeat(40)
            )
        );
        assert_eq!(shorten_quoted("plain"), "plain");
        assert_eq!(
            shorten_quoted(&format!("open \"{long}")),
            format!("open \"{}…", "q".repeat(40))
        );
    }
}
