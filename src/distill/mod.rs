//! Distillation, the method's second half: the dataset of a modified policy's Layer-M
//! activations, one tiny ReLU network (a MAGNet) fitted per live neuron, and the MAGNets policy
//! file that puts them in front of the modified policy's head.

pub mod config;
pub mod dataset;
pub mod fit;

pub use config::MagnetsConfig;
pub use dataset::{aggregate, collect, split_modified, Dataset, DatasetError, Episodes};
pub use fit::{fit_magnets, DistillError, Distilled, NeuronFit};

use crate::policy::{PolicyFile, PolicyKind, PolicyNet};

/// The MAGNets policy file of a distillation of `modified`.
pub fn magnets_policy(modified: &PolicyFile, d: &Distilled) -> PolicyFile {
    PolicyFile {
        env: modified.env.clone(),
        kind: PolicyKind::Magnets,
        action_space: modified.action_space.clone(),
        layer_m: modified.layer_m,
        net: PolicyNet::Magnets(d.magnets.clone()),
        log_std: modified.log_std.clone(),
        live_neurons: Some(d.live.clone()),
    }
}
