//! Typed errors of the core; the binding maps each kind to a specific Python exception.

use std::fmt;

/// An error returned by a core function. Each variant names the offending argument.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CoreError {
    /// An argument has a wrong value or shape (Python `ValueError`).
    InvalidArgument { name: &'static str, message: String },
    /// An index lies outside the grid (Python `IndexError`).
    OutOfBounds { name: &'static str, message: String },
}

impl CoreError {
    pub(crate) fn invalid(name: &'static str, message: impl Into<String>) -> Self {
        CoreError::InvalidArgument {
            name,
            message: message.into(),
        }
    }

    pub(crate) fn out_of_bounds(name: &'static str, message: impl Into<String>) -> Self {
        CoreError::OutOfBounds {
            name,
            message: message.into(),
        }
    }
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::InvalidArgument { name, message }
            | CoreError::OutOfBounds { name, message } => {
                write!(f, "{name}: {message}")
            }
        }
    }
}

impl std::error::Error for CoreError {}
