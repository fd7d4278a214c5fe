//! Policies: the policy file (the actor of a trained model, original or modified, or a MAGNets
//! policy, in the `nn` IR, with the env and action space it belongs to), running it on a state,
//! the actors of an episode, and evaluation. Eval, predict, verification and export read
//! these; nothing here knows about training.

mod actor;
mod eval;
mod file;
mod read;
mod runner;
mod sample;
mod selection;

pub use actor::{Actor, EpisodeActor};
pub use eval::{evaluate, evaluate_actor, evaluate_heuristic, evaluate_random, EvalResult};
pub use file::{PolicyError, PolicyFile, PolicyKind, PolicyNet};
pub use read::{read_net_file, NetFile, NET_FORMATS};
pub use runner::{argmax, ActionOut, PolicyRunner};
pub use sample::{random_action, sample_categorical, sample_gaussian};
pub use selection::Score;
