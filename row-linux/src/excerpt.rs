//! Short quotes of bad values, so an error message stays one readable line
//! whatever the user fed in.

/// Longest part of a value quoted in an error message, characters.
pub const QUOTE_LIMIT: usize = 40;

/// `text` cut to [`QUOTE_LIMIT`] characters, with an ellipsis if it was longer.
pub fn excerpt(text: &str) -> String {
    row_core::text::excerpt(text, QUOTE_LIMIT).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shortened(message: &str) -> String {
        row_core::text::shorten_quoted(message, QUOTE_LIMIT).to_string()
    }

    #[test]
    fn long_quotes_are_cut() {
        assert_eq!(excerpt("short"), "short");
        assert_eq!(excerpt(&"ä".repeat(40)), "ä".repeat(40));
        assert_eq!(excerpt(&"ä".repeat(41)), format!("{}…", "ä".repeat(40)));
        let long = "q".repeat(100_000);
        assert_eq!(
            shortened(&format!(
                "unknown field `{long}`, expected `pid` or \"{long}\""
            )),
            format!(
                "unknown field `{0}…`, expected `pid` or \"{0}…\"",
                "q".repeat(40)
            )
        );
        assert_eq!(shortened("plain"), "plain");
        assert_eq!(
            shortened(&format!("open \"{long}")),
            format!("open \"{}…", "q".repeat(40))
        );
    }
}
