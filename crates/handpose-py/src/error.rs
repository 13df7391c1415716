//! The Python exception every handpose failure raises, carrying the Rust error's message.

use pyo3::PyErr;
use pyo3::exceptions::PyException;

pyo3::create_exception!(
    handpose,
    HandposeError,
    PyException,
    "A handpose operation failed: a file that cannot be read (the message names it and says \
     what was expected), a bad parameter, or a failure inside the tracker."
);

/// The error as a [`HandposeError`] whose message is the Rust error's, with each cause that
/// the message does not already contain appended (`outer: cause`): layers that wrap an error
/// without repeating it would otherwise lose the part that names the file.
pub fn to_py(error: impl std::error::Error) -> PyErr {
    HandposeError::new_err(chain(&error))
}

/// The message of `error` followed by its causes' messages that it does not repeat.
fn chain(error: &dyn std::error::Error) -> String {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
        source = cause.source();
    }
    message
}
