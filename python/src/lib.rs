//! `magnets._native`: the Rust side of the Python package. The envs (`Env`, `VecEnv`) write
//! straight into numpy arrays; verification and export call the same stages as the CLI. The
//! Python side (`python/magnets/`) wraps these in `gymnasium.Env` and `gymnasium.vector.VectorEnv`.

mod env;
mod errors;
mod tools;
mod vector;

use pyo3::prelude::*;

/// mimalloc instead of glibc's malloc, as in the `magnets` binary: rapier allocates ~25 times a
/// physics step (LunarLander, 64 envs on 2 threads: see the README's EnvPool table).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The registered native envs: `(id, alias)` pairs, in the registry's order.
#[pyfunction]
fn native_envs() -> Vec<(String, String)> {
    magnets::envs::registered()
        .iter()
        .filter(|e| !e.is_bridged())
        .map(|e| (e.id.to_string(), e.alias.to_string()))
        .collect()
}

#[pymodule]
#[pyo3(name = "_native")]
fn native_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::NativeEnv>()?;
    m.add_class::<vector::NativeVecEnv>()?;
    m.add_function(wrap_pyfunction!(native_envs, m)?)?;
    m.add_function(wrap_pyfunction!(tools::verify_box, m)?)?;
    m.add_function(wrap_pyfunction!(tools::verify_vnnlib, m)?)?;
    m.add_function(wrap_pyfunction!(tools::export, m)?)?;
    Ok(())
}
