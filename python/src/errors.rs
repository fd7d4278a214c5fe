//! Our errors as Python exceptions, with our messages: misuse of the episode order is a
//! `RuntimeError` (as Gymnasium's order checks raise), everything else a `ValueError` (bad
//! actions, states, options, files), and I/O an `OSError`.

use magnets::envs::EnvError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// An env error as the Python exception it raises.
pub fn env_err(e: EnvError) -> PyErr {
    match e {
        EnvError::NotReset { .. } | EnvError::EpisodeOver { .. } => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A stage's error (verification, export) as a Python exception.
pub fn stage_err(e: magnets::stages::StageError) -> PyErr {
    match e {
        magnets::stages::StageError::Env(e) => env_err(e),
        magnets::stages::StageError::Io { .. }
        | magnets::stages::StageError::Policy(magnets::policy::PolicyError::Io { .. }) => {
            PyOSError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}
