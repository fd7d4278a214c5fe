//! Gymnasium envs bridged from Python (the `gym` feature): `gym:<GymnasiumId>` for any env
//! Gymnasium can make, and the aliases `inverted-pendulum`, `hopper`, `halfcheetah`, `ant`.
//!
//! [`PyGymEnv`] drives `gymnasium.make(id)` in this process through pyo3; `envs::make` gives
//! one of these. A Python env holds the GIL for all of its step, so envs sharing one
//! interpreter step one at a time, on one core; on machines with cores to spare a `VecEnv` of
//! bridged envs therefore gets [`RemoteEnv`]s: the same `PyGymEnv`s in worker processes
//! (`magnets gym-worker`, this program started again), one per core, driven over pipes, so that
//! the Pythons step in parallel (`make_vec`).

mod python;
mod remote;
mod worker;

pub use python::PyGymEnv;
pub use remote::RemoteEnv;
pub use worker::{protocol_stdout, serve_worker};

use super::registry::{parse_options, split_id, GYM_PREFIX};
use super::{Env, EnvError};

/// What to install when the Python side is missing.
pub fn install_hint() -> &'static str {
    "pip install \"gymnasium[mujoco]\""
}

/// A parsed bridged-env id: the Gymnasium id, `make` keyword arguments, and the id our spec
/// reports (which `envs::make` turns back into the same env).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GymRequest {
    pub gym_id: String,
    pub kwargs: Vec<(String, String)>,
    pub spec_id: String,
}

impl GymRequest {
    /// `gym:<Id>` or `gym:<Id>:key=value,...` (Gymnasium's own `module:Id` form stays part of the
    /// id: options are the text after the last `:` only when it holds a `=`).
    pub fn from_prefixed(id: &str) -> Result<Self, String> {
        let (base, opts) = split_id(id);
        let gym_id = &base[GYM_PREFIX.len()..];
        if gym_id.trim().is_empty() {
            return Err(format!("'{id}' names no Gymnasium id; write gym:<Id>, e.g. gym:Hopper-v5"));
        }
        let kwargs = parse_options(opts)?;
        Ok(GymRequest {
            gym_id: gym_id.to_string(),
            kwargs,
            spec_id: format!("{GYM_PREFIX}{}", &id[GYM_PREFIX.len()..]),
        })
    }

    /// A registered alias's Gymnasium id with the options written after it (`Hopper-v5:key=value`).
    pub fn from_entry(gym_id: &str, options: &[(String, String)]) -> Self {
        let spec_id = if options.is_empty() {
            gym_id.to_string()
        } else {
            let opts: Vec<String> = options.iter().map(|(k, v)| format!("{k}={v}")).collect();
            format!("{gym_id}:{}", opts.join(","))
        };
        GymRequest { gym_id: gym_id.to_string(), kwargs: options.to_vec(), spec_id }
    }
}

/// `1`: a `VecEnv`'s bridged envs run in worker processes; `0`: in this process. Unset: workers
/// on machines with at least `WORKERS_FROM_CORES` cores.
pub const WORKERS_VAR: &str = "MAGNETS_GYM_WORKERS";

/// Cores from which a `VecEnv` of bridged envs uses worker processes by default. Measured on 2
/// cores, PPO trains faster with the envs in process (Hopper 40k steps: 8.4 s against 10.5 s
/// with workers; InvertedPendulum 60k: 7.9 s against 10.0 s): a round trip to a worker costs
/// more than a small MuJoCo step, and the parent's own work leaves no core spare. Workers are
/// what lets the envs use more than one core; from 4 cores on there are cores to spare.
pub const WORKERS_FROM_CORES: usize = 4;

/// A bridged env in this process: the quickest way to step one env.
pub fn make(request: &GymRequest) -> Result<Box<dyn Env>, EnvError> {
    make_in_process(request)
}

/// `n` bridged envs for a `VecEnv`: in worker processes (`make_workers`) or in this process, as
/// `MAGNETS_GYM_WORKERS` says, by default workers from `WORKERS_FROM_CORES` cores on.
pub fn make_vec(request: &GymRequest, n: usize) -> Result<Vec<Box<dyn Env>>, EnvError> {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let workers = match std::env::var(WORKERS_VAR).as_deref() {
        Ok("1") => true,
        Ok("0") => false,
        _ => cores >= WORKERS_FROM_CORES,
    };
    if workers {
        make_workers(request, n)
    } else {
        (0..n).map(|_| make_in_process(request)).collect()
    }
}

/// `n` bridged envs in worker processes, one per core (`RemoteEnv::group`).
pub fn make_workers(request: &GymRequest, n: usize) -> Result<Vec<Box<dyn Env>>, EnvError> {
    Ok(RemoteEnv::group(request, n)?.into_iter().map(|e| Box::new(e) as Box<dyn Env>).collect())
}

/// A bridged env in this process (what a worker runs; envs made this way share one GIL).
pub fn make_in_process(request: &GymRequest) -> Result<Box<dyn Env>, EnvError> {
    let env = PyGymEnv::new(request).map_err(|msg| EnvError::Bridge { env: request.spec_id.clone(), msg })?;
    Ok(Box::new(env))
}
