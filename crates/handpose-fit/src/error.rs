//! The crate's error type.

/// Everything that can go wrong building the hand world.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The hand model cannot be simulated (degenerate hull, wrong body count, bad joint).
    #[error(transparent)]
    Model(#[from] handpose_model::Error),
    /// Invalid fit parameters: which one and what was expected.
    #[error("invalid parameter {name}: {message}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// What was expected and what was found.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
