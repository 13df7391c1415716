//! The crate's error type.

/// Everything that can go wrong building the hand world.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The hand model cannot be simulated (degenerate hull, wrong body count, bad joint).
    #[error("hand model: {0}")]
    Model(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
