//! Short quotes of values in messages: a value a user fed in is cut to a
//! number of characters, so that an error message stays one readable line.
//!
//! Both helpers only borrow their text and write through
//! [`core::fmt::Display`]: no allocation, and cuts fall on character
//! boundaries whatever the input.

use core::fmt::{self, Display, Write as _};

/// `text` cut to at most `limit` characters, on a character boundary, and
/// whether anything was cut off.
pub fn cut_chars(text: &str, limit: usize) -> (&str, bool) {
    match text.char_indices().nth(limit) {
        Some((end, _)) => (text.get(..end).unwrap_or(text), true),
        None => (text, false),
    }
}

/// A text shown cut to a number of characters, with an ellipsis (`…`) if it
/// was longer. Made by [`excerpt`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Excerpt<'a> {
    text: &'a str,
    limit: usize,
}

/// `text` shown cut to `limit` characters, with an ellipsis if it was longer.
pub fn excerpt(text: &str, limit: usize) -> Excerpt<'_> {
    Excerpt { text, limit }
}

impl Display for Excerpt<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (head, cut) = cut_chars(self.text, self.limit);
        f.write_str(head)?;
        if cut {
            f.write_char('…')?;
        }
        Ok(())
    }
}

/// A message shown with every span between backticks or double quotes cut
/// to a number of characters (an unclosed quote runs to the end). Made by
/// [`shorten_quoted`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QuotesShortened<'a> {
    message: &'a str,
    limit: usize,
}

/// `message` shown with every quoted span (between backticks or double
/// quotes) cut to `limit` characters: for messages of parsers (TOML, serde)
/// that quote what they refuse.
pub fn shorten_quoted(message: &str, limit: usize) -> QuotesShortened<'_> {
    QuotesShortened { message, limit }
}

impl Display for QuotesShortened<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut rest = self.message;
        while let Some(open) = rest.find(['`', '"']) {
            let tail = rest.get(open..).unwrap_or_default();
            let quote = if tail.starts_with('`') { '`' } else { '"' };
            f.write_str(rest.get(..open).unwrap_or_default())?;
            f.write_char(quote)?;
            // Both quote characters are one byte long.
            let inner = tail.get(1..).unwrap_or_default();
            match inner.find(quote) {
                Some(close) => {
                    excerpt(inner.get(..close).unwrap_or_default(), self.limit).fmt(f)?;
                    f.write_char(quote)?;
                    rest = inner.get(close + 1..).unwrap_or_default();
                }
                None => {
                    excerpt(inner, self.limit).fmt(f)?;
                    rest = "";
                }
            }
        }
        f.write_str(rest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::format;
    use std::string::ToString;

    #[test]
    fn long_values_are_cut_on_character_boundaries() {
        assert_eq!(excerpt("short", 40).to_string(), "short");
        assert_eq!(excerpt(&"ä".repeat(40), 40).to_string(), "ä".repeat(40));
        assert_eq!(
            excerpt(&"ä".repeat(41), 40).to_string(),
            format!("{}…", "ä".repeat(40))
        );
        assert_eq!(cut_chars("añb", 2), ("añ", true));
        assert_eq!(cut_chars("añ", 2), ("añ", false));
        assert_eq!(cut_chars("", 0), ("", false));
    }

    #[test]
    fn quoted_spans_are_cut_and_the_rest_kept() {
        let long = "q".repeat(100);
        let cut = "q".repeat(40);
        assert_eq!(
            shorten_quoted(
                &format!("unknown field `{long}`, expected `pid` or \"{long}\""),
                40
            )
            .to_string(),
            format!("unknown field `{cut}…`, expected `pid` or \"{cut}…\"")
        );
        assert_eq!(shorten_quoted("plain", 40).to_string(), "plain");
        assert_eq!(
            shorten_quoted(&format!("open \"{long}"), 40).to_string(),
            format!("open \"{cut}…")
        );
        assert_eq!(shorten_quoted("open `abc", 40).to_string(), "open `abc");
        assert_eq!(shorten_quoted("a `b` \"c\"", 0).to_string(), "a `…` \"…\"");
    }

    proptest! {
        #[test]
        fn never_longer_than_the_limit_and_unquoted_text_unchanged(
            text in "[a-zä`\"]{0,60}",
            limit in 0usize..8,
        ) {
            let (head, cut) = cut_chars(&text, limit);
            prop_assert!(head.chars().count() <= limit);
            prop_assert!(text.starts_with(head));
            prop_assert_eq!(cut, text.chars().count() > limit);
            let shown = shorten_quoted(&text, limit).to_string();
            if !text.contains(['`', '"']) {
                prop_assert_eq!(shown, text);
            }
        }
    }
}
