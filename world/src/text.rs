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

/// A number as a message prints it: as `Display` writes it when that is
/// short, else in scientific form (`1e308`, not 309 digits).
#[derive(Clone, Copy, Debug)]
pub struct Short(pub f64);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let plain = self.0.to_string();
        if plain.len() <= 16 {
            f.write_str(&plain)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

#[cfg(test)]
mod short_tests {
    use super::Short;

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(Short(20.0).to_string(), "20");
        assert_eq!(Short(-12.5).to_string(), "-12.5");
        assert_eq!(Short(1e308).to_string(), "1e308");
        assert_eq!(Short(-1e-300).to_string(), "-1e-300");
        assert_eq!(Short(f64::NAN).to_string(), "NaN");
        assert_eq!(Short(f64::INFINITY).to_string(), "inf");
        assert!(Short(0.1 + 0.2).to_string().len() <= 22);
    }
}
