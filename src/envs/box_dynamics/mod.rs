//! The envs' steps over boxes of states: what closed-loop reachability (the `reach` module)
//! composes with the policy. One file per env, next to the env it encloses and with its
//! constants; an env offers its box step through its registry entry
//! (`EnvEntry::with_box_dynamics`), and its id and time limit are its spec's.

pub mod acrobot;
pub mod arch_single_pendulum;
pub mod cartpole;
pub mod mountain_car;
pub mod pendulum;

use crate::interval::{Iv, IvBox};

/// An action the step is taken with: one discrete action, or every continuous action of a box
/// (already clipped to the action space, as the policy runner clips it).
#[derive(Clone, Debug, PartialEq)]
pub enum ActionSet {
    Discrete(usize),
    Continuous(Vec<Iv>),
}

/// Whether the env ends the episode at the states of a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    Never,
    Maybe,
    Always,
}

/// An env's step equations in interval arithmetic, in the env's own operation order, over the
/// env's internal state (`Env::state`'s layout).
pub trait BoxDynamics: Sync {
    /// Names of the state entries, in order.
    fn state_names(&self) -> &'static [&'static str];
    /// Number of state entries.
    fn state_dim(&self) -> usize {
        self.state_names().len()
    }
    /// The observations of the states of `s`, as the env writes them (f32).
    fn observe(&self, s: &[Iv]) -> IvBox;
    /// A box holding the env's next state from every state of `s` under every action of `action`.
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox;
    /// A box holding every state the continuous-time flow passes through during the step from
    /// the states of `s` (envs that sample an ODE); `None`: the env's states are its steps'.
    fn between(&self, _s: &[Iv], _action: &ActionSet) -> Option<IvBox> {
        None
    }
    /// Whether the env terminates at (some, all) states of `s`, judged after a step.
    fn termination(&self, s: &[Iv]) -> Termination;
    /// A box holding the states of `s` that do not terminate (`None`: all of them do).
    fn continuing(&self, s: &[Iv]) -> Option<IvBox>;
}
