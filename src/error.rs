//! The one library error type.
//!
//! Every message names the file (or other source), the field and what was expected, so a user can fix the
//! input without reading the code. [`Error::exit_code`] tells the binary how to exit: 2 for bad usage or bad
//! input, 1 for a job that ran and failed.

use std::path::{Path, PathBuf};

/// Result alias used throughout the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in hx.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },

    /// A JSON file is not well-formed or does not match its schema.
    #[error("{}: {message}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// serde_json's message (it names line and column).
        message: String,
    },

    /// An input value is wrong: names the source, the field and what was expected.
    #[error(
        "{source_name}: field `{field}`: expected {expected}{}",
        found_suffix(found)
    )]
    Invalid {
        /// The file, or another description of where the value came from (e.g. `contacts`).
        source_name: String,
        /// The field (a JSON path, a topic, an argument).
        field: String,
        /// What was expected.
        expected: String,
        /// What was found, if it helps.
        found: Option<String>,
    },

    /// An MCAP file is unreadable, truncated or lacks what the reader needs.
    #[error("{}: {message}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },

    /// An input file is larger than hx reads for its kind (docs/formats.md, "Input size caps").
    #[error("{}: file too large: {kind} is at most {cap_mib} MiB", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// What kind of input it is, with its article (`an MCAP file`).
        kind: &'static str,
        /// The cap, MiB.
        cap_mib: u64,
    },

    /// The job ran and did not succeed (an infeasible problem, a lost object, a failed solver...).
    #[error("{what}")]
    Failed {
        /// What failed and why.
        what: String,
    },
}

fn found_suffix(found: &Option<String>) -> String {
    match found {
        Some(f) => format!(", found {f}"),
        None => String::new(),
    }
}

impl Error {
    /// Exit code for the binary: 1 when the job ran and failed, 2 for bad usage or bad input.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Failed { .. } => 1,
            _ => 2,
        }
    }

    /// Builds an [`Error::Invalid`] without a "found" part.
    pub fn invalid(
        source_name: impl Into<String>,
        field: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            source_name: source_name.into(),
            field: field.into(),
            expected: expected.into(),
            found: None,
        }
    }

    /// Builds an [`Error::Invalid`] with what was found.
    pub fn invalid_found(
        source_name: impl Into<String>,
        field: impl Into<String>,
        expected: impl Into<String>,
        found: impl std::fmt::Display,
    ) -> Self {
        Error::Invalid {
            source_name: source_name.into(),
            field: field.into(),
            expected: expected.into(),
            found: Some(found.to_string()),
        }
    }

    /// Builds an [`Error::Io`].
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// Builds an [`Error::Mcap`].
    pub fn mcap(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error::Mcap {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }

    /// Builds an [`Error::Failed`].
    pub fn failed(what: impl Into<String>) -> Self {
        Error::Failed { what: what.into() }
    }
}

/// `s` with control characters escaped (`\n`, `\u{1b}`...), for echoing input into a one-line message.
pub fn escape(s: &str) -> String {
    if !s.chars().any(char::is_control) {
        return s.to_string();
    }
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Checks a data file's `kind` and `version` against the expected ones; otherwise an error naming the field,
/// the expected value and what was found.
pub fn check_kind_version(
    source_name: &str,
    (kind, expected_kind): (&str, &str),
    (version, expected_version): (u32, u32),
) -> Result<()> {
    if kind != expected_kind {
        return Err(Error::invalid_found(
            source_name,
            "kind",
            expected_kind,
            kind,
        ));
    }
    if version != expected_version {
        return Err(Error::invalid_found(
            source_name,
            "version",
            expected_version.to_string(),
            version,
        ));
    }
    Ok(())
}

/// Checks that a value is finite and positive; otherwise an error naming the field and what was `expected`.
pub fn check_positive(source_name: &str, field: &str, expected: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid_found(source_name, field, expected, v))
    }
}

/// Checks that every value is finite; the error names the field (and the index of the first bad value).
pub fn check_finite(source_name: &str, field: &str, values: &[f64]) -> Result<()> {
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::invalid_found(
            source_name,
            if values.len() > 1 {
                format!("{field}[{i}]")
            } else {
                field.to_string()
            },
            "a finite number",
            v,
        ));
    }
    Ok(())
}
