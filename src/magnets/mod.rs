//! MAGNets: the dataset of a modified policy's Layer-M activations, distillation into one
//! tiny ReLU network per live neuron, and the MAGNets policy file.

pub mod config;
pub mod dataset;
pub mod distill;

pub use config::MagnetsConfig;
pub use dataset::{collect, split_modified, Dataset};
pub use distill::{distill, Distilled, NeuronFit};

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
