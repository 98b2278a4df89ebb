//! Text shown back to a client: input echoed in an error message is cut to
//! a short prefix, so that a 60 kB name cannot make the message itself
//! exceed what gRPC metadata may carry.

/// Characters of the input kept in a message.
pub const EXCERPT_CHARS: usize = 48;

/// `s` as it appears in a message: quoted, at most [`EXCERPT_CHARS`]
/// characters, and when cut, how long it was.
pub fn excerpt(s: &str) -> String {
    match s.char_indices().nth(EXCERPT_CHARS) {
        None => format!("{s:?}"),
        Some((end, _)) => format!("{:?}… ({} bytes)", &s[..end], s.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_input_is_quoted_whole_and_long_input_is_cut() {
        assert_eq!(excerpt("stick"), "\"stick\"");
        let long = "é".repeat(30_000);
        let e = excerpt(&long);
        assert!(e.len() < 200, "{}", e.len());
        assert!(e.ends_with("… (60000 bytes)"), "{e}");
        assert_eq!(e.matches('é').count(), EXCERPT_CHARS);
    }
}
