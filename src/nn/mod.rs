//! The plain-Rust network IR that eval, verification and export consume: `Dense` layers,
//! `ReluNet` stacks, `Magnets`, and the decision trees of the baselines (`DecisionTree`); f32 inference; JSON, NNet and ONNX I/O. No training framework here.

mod decision_tree;
mod dense;
mod magnets;
mod net_f64;
pub mod nnet;
pub mod onnx;
mod relu_net;

pub use decision_tree::{DecisionTree, Guard, Leaf, Node};
pub use dense::Dense;
pub use magnets::Magnets;
pub use net_f64::{dot, dot_centre_radius, LayerF64, NetF64};
pub use relu_net::{ReluNet, Workspace};

/// What can be wrong with a network or its file.
#[derive(Debug, thiserror::Error)]
pub enum NnError {
    #[error("network shape: {0}")]
    Shape(String),
    #[error("{path}: line {line}: {msg}")]
    Parse { path: String, line: usize, msg: String },
    #[error("{path}: {msg}")]
    Format { path: String, msg: String },
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{path}: not a valid network JSON file: {cause}")]
    Json { path: String, cause: serde_json::Error },
}
