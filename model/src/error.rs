//! The crate's error type.

use std::fmt;

/// Everything that can go wrong when input reaches the model.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// `model_report` got a robot name it does not know.
    UnknownRobot {
        /// The name given.
        name: String,
        /// The names accepted.
        allowed: &'static [&'static str],
    },
    /// A configuration vector of the wrong length.
    WrongLength {
        /// Which robot.
        robot: &'static str,
        /// Required length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A non-finite number in the input.
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A matrix that had to be inverted or factorized was singular / not positive definite.
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// A pantograph configuration the five-bar cannot assemble (distal links cannot meet).
    NotAssemblable,
    /// A URDF could not be read or does not describe a supported chain.
    Urdf(String),
    /// A regressor output matrix has fewer columns than the parameters need.
    RegressorSize {
        /// Columns needed.
        needed: usize,
        /// Columns available.
        got: usize,
    },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::UnknownRobot { name, allowed } => {
                write!(f, "unknown robot '{name}'; allowed: {}", allowed.join(", "))
            }
            ModelError::WrongLength {
                robot,
                expected,
                got,
            } => write!(
                f,
                "robot '{robot}' needs q of length {expected}, got {got} values"
            ),
            ModelError::NonFinite { what } => write!(f, "{what} contains a non-finite value"),
            ModelError::Singular { what } => write!(f, "{what} is singular"),
            ModelError::NotAssemblable => {
                write!(f, "pantograph configuration cannot be assembled")
            }
            ModelError::Urdf(msg) => write!(f, "URDF: {msg}"),
            ModelError::RegressorSize { needed, got } => {
                write!(f, "regressor needs {needed} columns, output has {got}")
            }
        }
    }
}

impl std::error::Error for ModelError {}
