//! The env's step over boxes, found through the env's registry entry (the equations live with
//! the envs, in `envs/box_dynamics/`).

pub use crate::envs::box_dynamics::{ActionSet, BoxDynamics, Termination};
use crate::envs::{registered, EnvSpec};

/// The ids of the envs that have dynamics over boxes, for messages ("CartPole-v1, ... and X").
pub fn envs_with_box_dynamics() -> String {
    let ids: Vec<&str> = registered().iter().filter(|e| e.box_dynamics().is_some()).map(|e| e.id).collect();
    match ids.split_last() {
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// The box dynamics of env `id` with its spec (its id and time limit), or the error naming the
/// envs that have them.
pub fn for_env(id: &str) -> Result<(Box<dyn BoxDynamics>, EnvSpec), String> {
    let env = crate::envs::make(id).map_err(|e| e.to_string())?;
    let spec = env.spec().clone();
    let entry = registered().iter().find(|e| e.id == spec.id);
    match entry.and_then(|e| e.box_dynamics()) {
        Some(make) => Ok((make(), spec)),
        None => Err(format!("{} has no dynamics over boxes yet: reach runs on {}", spec.id, envs_with_box_dynamics())),
    }
}
