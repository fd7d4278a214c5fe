//! Reading whatever file holds a network: a policy file, a network JSON, NNet or ONNX. The one
//! place that decides a file's format, for every command that takes a network or a policy.

use super::{PolicyError, PolicyFile};
use crate::envs::BoxSpace;
use crate::nn::ReluNet;
use std::path::Path;

/// What a network file holds.
pub enum NetFile {
    /// A policy file: its env, action space and network.
    Policy(PolicyFile),
    /// A bare network, with the input domain its format declares (NNet's min/max; unbounded
    /// for ONNX and network JSON).
    Net { net: ReluNet, domain: BoxSpace },
}

/// The formats `read_net_file` reads, for error messages.
pub const NET_FORMATS: &str =
    "a policy JSON (from train, distill or pipeline), a network JSON, NNet (.nnet) or ONNX (.onnx), each possibly gzipped (.gz)";

fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn unbounded(n: usize) -> BoxSpace {
    BoxSpace::new(vec![f32::NEG_INFINITY; n], vec![f32::INFINITY; n])
}

/// Read an NNet (`.nnet`), ONNX (`.onnx`), policy JSON or network JSON file, each also
/// gzipped (`.onnx.gz`, ...).
pub fn read_net_file(path: &Path) -> Result<NetFile, PolicyError> {
    let name = path.display().to_string();
    let plain = crate::file_bytes::plain_name(path);
    let bytes = crate::file_bytes::read(path).map_err(|cause| PolicyError::Io { path: name.clone(), cause })?;
    if has_ext(&plain, "nnet") {
        let text = String::from_utf8(bytes)
            .map_err(|_| PolicyError::Format { path: name.clone(), msg: "an NNet file must be text".into() })?;
        let n = crate::nn::nnet::parse(&text, &name)?;
        return Ok(NetFile::Net { net: n.net, domain: BoxSpace::new(n.input_min, n.input_max) });
    }
    if has_ext(&plain, "onnx") || bytes.first() == Some(&0x08) {
        // an ONNX model starts with field 1 (ir_version) as a varint: byte 0x08
        let net = crate::nn::onnx::read(&bytes, &name)?;
        let n = net.in_dim();
        return Ok(NetFile::Net { net, domain: unbounded(n) });
    }
    let text = String::from_utf8(bytes).map_err(|_| PolicyError::Format {
        path: name.clone(),
        msg: format!("not a text file; expected {NET_FORMATS}"),
    })?;
    if let Ok(p) = serde_json::from_str::<PolicyFile>(&text) {
        p.validate(&name)?;
        return Ok(NetFile::Policy(p));
    }
    let net = serde_json::from_str::<ReluNet>(&text)
        .map_err(|e| PolicyError::Format { path: name, msg: format!("neither {NET_FORMATS}: {e}") })?;
    let n = net.in_dim();
    Ok(NetFile::Net { net, domain: unbounded(n) })
}

impl NetFile {
    /// The network: a policy's (MAGNets flattened), or the bare one; a decision-tree policy
    /// has none (`what` names what needed it).
    pub fn into_net(self, what: &str) -> Result<ReluNet, PolicyError> {
        match self {
            NetFile::Policy(p) => p.require_net(what),
            NetFile::Net { net, .. } => Ok(net),
        }
    }
}
