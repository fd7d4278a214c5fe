//! The registry: Gymnasium ids and short aliases mapped to constructors.

use super::{
    Acrobot, CartPole, Env, EnvError, LunarLander, LunarLanderOptions, MountainCar, MountainCarContinuous, Pendulum,
    TimeLimited,
};

/// One registered env.
pub struct EnvEntry {
    /// Gymnasium id, e.g. `CartPole-v1`.
    pub id: &'static str,
    /// Short alias, e.g. `cartpole`.
    pub alias: &'static str,
    make: fn() -> Box<dyn Env>,
}

impl EnvEntry {
    /// A fresh env of this entry.
    pub fn make(&self) -> Box<dyn Env> {
        (self.make)()
    }
}

fn boxed<D: super::Dynamics>(d: D) -> Box<dyn Env> {
    Box::new(TimeLimited::new(d))
}

static ENTRIES: &[EnvEntry] = &[
    EnvEntry { id: "CartPole-v1", alias: "cartpole", make: || boxed(CartPole::new()) },
    EnvEntry { id: "MountainCar-v0", alias: "mountaincar", make: || boxed(MountainCar::new()) },
    EnvEntry {
        id: "MountainCarContinuous-v0",
        alias: "mountaincar-continuous",
        make: || boxed(MountainCarContinuous::new()),
    },
    EnvEntry { id: "Acrobot-v1", alias: "acrobot", make: || boxed(Acrobot::new()) },
    EnvEntry { id: "Pendulum-v1", alias: "pendulum", make: || boxed(Pendulum::new()) },
    EnvEntry {
        id: "LunarLander-v3",
        alias: "lunarlander",
        make: || boxed(LunarLander::new(LunarLanderOptions::default())),
    },
    EnvEntry {
        id: "LunarLanderContinuous-v3",
        alias: "lunarlander-continuous",
        make: || boxed(LunarLander::new(LunarLanderOptions { continuous: true, ..Default::default() })),
    },
];

/// Every registered env, in a stable order.
pub fn registered() -> &'static [EnvEntry] {
    ENTRIES
}

/// The entry for a Gymnasium id or alias (case-insensitive).
pub fn resolve_id(id: &str) -> Result<&'static EnvEntry, EnvError> {
    ENTRIES.iter().find(|e| e.id.eq_ignore_ascii_case(id) || e.alias.eq_ignore_ascii_case(id)).ok_or_else(|| {
        EnvError::UnknownEnv {
            id: id.to_string(),
            known: ENTRIES.iter().map(|e| format!("{} ({})", e.alias, e.id)).collect::<Vec<_>>().join(", "),
        }
    })
}

/// A fresh env for a Gymnasium id or alias.
pub fn make(id: &str) -> Result<Box<dyn Env>, EnvError> {
    Ok(resolve_id(id)?.make())
}
