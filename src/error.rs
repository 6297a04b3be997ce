//! Typed errors of the library's input layer. Every message names the file, the key (or line),
//! the value and what is allowed.

use std::path::Path;

/// An input file (scene, path, material) that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// A value out of range or of the wrong kind.
    #[error("{file}: key `{key}` = {value}: {allowed}")]
    Value {
        file: String,
        key: String,
        value: String,
        allowed: String,
    },
    /// Any other problem with the file's content.
    #[error("{file}: {message}")]
    Invalid { file: String, message: String },
    /// Malformed TOML, an unknown key or a wrong type (toml's message carries line and column).
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    /// An error that a `--set KEY=VALUE` override brings into a file that is fine without it.
    #[error("{file}: key `--set` = {set} (an override): {message}")]
    Override {
        set: String,
        file: String,
        message: String,
    },
    /// The file cannot be read.
    #[error("cannot read {file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
}

/// A number printed in full (`1e308` as 309 digits) in exponent form; anything else as it is.
fn short_number(v: String) -> String {
    match v.parse::<f64>() {
        Ok(x) if v.len() > 17 => format!("{x:e}"),
        _ => v,
    }
}

impl SpecError {
    pub fn value(
        file: &str,
        key: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        SpecError::Value {
            file: file.to_string(),
            key: key.to_string(),
            value: short_number(value.to_string()),
            allowed: allowed.into(),
        }
    }
    pub fn invalid(file: &str, message: impl Into<String>) -> Self {
        SpecError::Invalid {
            file: file.to_string(),
            message: message.into(),
        }
    }
    pub fn parse(file: &str, err: impl std::fmt::Display) -> Self {
        // toml's messages span several lines (a caret under the offending text): keep them but
        // start on the file name.
        SpecError::Parse {
            file: file.to_string(),
            message: one_line(&err.to_string()),
        }
    }
}

/// serde's "expected struct GridSpec" names an internal type: "expected a table".
fn no_type_names(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(i) = rest.find("expected struct ") {
        out.push_str(&rest[..i]);
        let after = &rest[i + "expected struct ".len()..];
        let end = after
            .find(|c: char| !c.is_ascii_alphanumeric() && c != '_')
            .unwrap_or(after.len());
        out.push_str("expected a table");
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// toml's multi-line message as one line: `line L, column C: MESSAGE (at `TEXT`)` for a syntax
/// error (the source snippet and caret dropped, the offending line's text kept), `key `K`: MESSAGE`
/// for a type or unknown-key error (toml appends "in `K`" on a line of its own).
pub fn one_line(msg: &str) -> String {
    let mut head = String::new();
    let mut key = None;
    let mut text = None;
    let mut parts: Vec<String> = Vec::new();
    for l in msg.lines() {
        let t = l.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(rest) = t.strip_prefix("TOML parse error at ") {
            head = rest.to_string();
        } else if let Some((num, src)) = t.split_once('|') {
            // snippet lines: "  |", "2 | [grid", "  |      ^"
            let num = num.trim();
            if !num.is_empty() && num.chars().all(|c| c.is_ascii_digit()) && !src.trim().is_empty()
            {
                text = Some(src.trim().to_string());
            }
        } else if let Some(k) = t.strip_prefix("in `").and_then(|k| k.strip_suffix('`')) {
            key = Some(k.to_string());
        } else {
            parts.push(t.to_string());
        }
    }
    let mut out = String::new();
    if !head.is_empty() {
        out.push_str(&head);
        out.push_str(": ");
    }
    if let Some(k) = key {
        out.push_str(&format!("key `{k}`: "));
    }
    out.push_str(&parts.join("; "));
    let mut out = no_type_names(out.trim_end_matches([':', ';', ' ']));
    if let Some(t) = text {
        out.push_str(&format!(" (at `{t}`)"));
    }
    out
}

impl SpecError {
    /// The message without the leading file name.
    pub fn message(&self) -> String {
        match self {
            SpecError::Value {
                key,
                value,
                allowed,
                ..
            } => format!("key `{key}` = {value}: {allowed}"),
            SpecError::Invalid { message, .. } | SpecError::Parse { message, .. } => {
                message.clone()
            }
            SpecError::Override { message, .. } => message.clone(),
            SpecError::Io { file, source } => format!("cannot read {file}: {source}"),
        }
    }
}

/// Names the override that brings `e` into a file: if loading with none of `overrides` (`load`
/// with a prefix of them) does not fail the same way, the first override whose prefix fails is
/// blamed ([`SpecError::Override`]); otherwise (the file itself is at fault) `e` is returned.
pub fn blame_override<T>(
    e: SpecError,
    overrides: &[String],
    load: impl Fn(&[String]) -> Result<T, SpecError>,
) -> SpecError {
    let file = match &e {
        SpecError::Value { key, .. } if key == "--set" => return e,
        SpecError::Value { file, .. }
        | SpecError::Invalid { file, .. }
        | SpecError::Parse { file, .. } => file.clone(),
        _ => return e,
    };
    if overrides.is_empty() {
        return e;
    }
    if let Err(base) = load(&[])
        && base.to_string() == e.to_string()
    {
        return e;
    }
    for k in 0..overrides.len() {
        if load(&overrides[..=k]).is_err() {
            return SpecError::Override {
                set: overrides[k].clone(),
                file,
                message: e.message(),
            };
        }
    }
    e
}

/// Reads a whole text file, mapping the error to [`SpecError::Io`].
pub fn read_text(path: &Path) -> Result<String, SpecError> {
    std::fs::read_to_string(path).map_err(|source| SpecError::Io {
        file: path.display().to_string(),
        source,
    })
}

/// Checks that `v` is finite and > 0, naming `file` and `key` if not.
pub fn positive(file: &str, key: &str, v: f64) -> Result<f64, SpecError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SpecError::value(file, key, v, "must be finite and > 0"))
    }
}

/// Checks that `|v| <= max`; `allowed` says what is allowed (and why).
pub fn at_most(
    file: &str,
    key: &str,
    v: f64,
    max: f64,
    allowed: impl Into<String>,
) -> Result<f64, SpecError> {
    if v.abs() <= max {
        Ok(v)
    } else {
        Err(SpecError::value(file, key, v, allowed))
    }
}

/// Checks that `v` is finite and >= 0.
pub fn non_negative(file: &str, key: &str, v: f64) -> Result<f64, SpecError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SpecError::value(file, key, v, "must be finite and >= 0"))
    }
}

/// Checks that `v` is finite.
pub fn finite(file: &str, key: &str, v: f64) -> Result<f64, SpecError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SpecError::value(file, key, v, "must be finite"))
    }
}

/// The one-line message of an error and its causes, as `seaice` prints it after `error: `: each
/// cause appended once (`: CAUSE`), unless the text so far already contains it (typed errors that
/// embed their source).
pub fn chain_message(err: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = err.to_string();
    let mut cause = err.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg = format!("{msg}: {text}");
        }
        cause = c.source();
    }
    msg
}
