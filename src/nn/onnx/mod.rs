//! ONNX in and out: our exporter's `Gemm`/`Relu` models (`write.rs`), and feed-forward ReLU
//! networks as PyTorch, Stable-Baselines3 and tf2onnx write them (`read.rs`), over one prost
//! declaration of the schema (`proto.rs`).

pub mod proto;
mod read;
mod write;

pub use proto::{IR_VERSION, OPSET};
pub use read::{import, read, OnnxNet};
pub use write::{model, to_bytes, INPUT, OUTPUT};
