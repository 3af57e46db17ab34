//! One error type for the whole crate. Messages are short and name the key or file, the value and
//! what is allowed.

use std::path::PathBuf;

/// Every failure `lanes` reports to a user.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value (or a command-line argument: `--strain-scale`, `CASE`) outside
    /// its allowed range.
    #[error("{} `{key}` = {value}: {allowed}", key_kind(.key))]
    Config {
        key: String,
        value: String,
        allowed: String,
    },
    /// A TOML file that does not parse or has unknown keys.
    #[error("{source_name}: {message}")]
    Toml {
        source_name: String,
        message: String,
    },
    /// A file that cannot be read or written.
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    /// A malformed input file (data file, dump), with the line number (1-based).
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// The simulation became unstable.
    #[error("simulation blew up at step {step}: {message}")]
    BlowUp { step: u64, message: String },
    /// LAMMPS could not be run or failed.
    #[error("{0}")]
    Lammps(String),
    /// A cross-check that exceeded its tolerance.
    #[error("{0}")]
    Verification(String),
    /// Stopped by SIGTERM or SIGINT (`signal`) after a checkpoint; the message says where and
    /// which command continues.
    #[error("{message}")]
    Stopped { signal: i32, message: String },
}

/// Shorthand for results in this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// What a key of [`Error::Config`] is: a command-line argument (`--set`, `CASE`) or a config
/// key (`fluid.viscosity`).
fn key_kind(key: &str) -> &'static str {
    let upper = !key.is_empty() && key.chars().all(|c| c.is_ascii_uppercase() || c == '_');
    if key.starts_with('-') || upper {
        "argument"
    } else {
        "config key"
    }
}

/// A number for a message: as Rust writes it, or in exponent form when that is long and the
/// exponent form shorter (1e300, 1.234e-12; 5.862103817605491 stays as it is).
pub fn num(x: f64) -> String {
    let s = x.to_string();
    if s.len() <= 16 {
        return s;
    }
    let e = format!("{x:e}");
    if e.len() < s.len() { e } else { s }
}

/// `x` with `places` decimals, or in e-notation with four where it is below the last
/// decimal's unit (or a million or more), so that a message never says 0.0000 for a number
/// that is not zero.
pub fn decimals(x: f64, places: usize) -> String {
    let tiny = x != 0.0 && x.abs() < 10f64.powi(-(places as i32));
    match tiny || x.abs() >= 1e6 {
        true => format!("{x:.4e}"),
        false => format!("{x:.places$}"),
    }
}

/// Text for a one-line message: control characters (a newline inside a value, a tab, a
/// carriage return) written as escapes, `\n`, `\t`, `\r`, `\u{1b}`.
pub fn one_line(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| match c {
            c if c.is_control() => c.escape_default().to_string(),
            c => c.to_string(),
        })
        .collect()
}

/// A message with every number written out longer than 24 characters (1e300 in full is 301
/// digits) shown in exponent form instead.
pub fn compact(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut token = String::new();
    let flush = |token: &mut String, out: &mut String| {
        match token.parse::<f64>() {
            Ok(x) if token.len() > 24 => out.push_str(&num(x)),
            _ => out.push_str(token),
        }
        token.clear();
    };
    for c in message.chars() {
        if c.is_ascii_digit() || c == '.' || (c == '-' && token.is_empty()) {
            token.push(c);
        } else {
            flush(&mut token, &mut out);
            out.push(c);
        }
    }
    flush(&mut token, &mut out);
    out
}

impl Error {
    /// A config error for `key` holding `value`, with the allowed range in words.
    pub fn config(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        let value = one_line(&value.to_string());
        // A number Display writes out in full (1e300 as 301 digits) is shown in exponent form.
        let value = match value.parse::<f64>() {
            Ok(x) if value.len() > 16 => num(x),
            _ => value,
        };
        Error::Config {
            key: one_line(key),
            value,
            allowed: one_line(&compact(&allowed.into())),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> Self {
        Error::Io {
            path: path.into(),
            message: one_line(&err.to_string()),
        }
    }

    /// A parse error in `path` at `line` (1-based).
    pub fn parse(path: impl Into<PathBuf>, line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            line,
            message: one_line(&compact(&message.into())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_in_messages_are_shown_in_exponent_form() {
        let huge = format!(
            "atom 1 at ({}, -{}) and {}",
            1e300, 1e40, 0.272_837_045_300_392
        );
        assert_eq!(
            compact(&huge),
            "atom 1 at (1e300, -1e40) and 0.272837045300392"
        );
        assert_eq!(compact("line 12: `58 1 1.75`"), "line 12: `58 1 1.75`");
        assert_eq!(num(5.862103817605491), "5.862103817605491");
        assert_eq!(num(1.234e-12), "1.234e-12");
        assert_eq!(num(-1e300), "-1e300");
        // A number in the allowed range's words too (a skin of 1e300 in the box's bound).
        let e = Error::config(
            "system.box[0]",
            100.0,
            format!("at least 2*(7 + {})", 1e300),
        );
        assert_eq!(
            e.to_string(),
            "config key `system.box[0]` = 100: at least 2*(7 + 1e300)"
        );
        let e = Error::config(
            "contact.law",
            "\"\near\"",
            "must be one of \"linear\", \"hertz\"",
        );
        assert_eq!(
            e.to_string(),
            "config key `contact.law` = \"\\near\": must be one of \"linear\", \"hertz\""
        );
    }
}
