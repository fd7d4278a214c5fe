//! The property stage: decide a VNN-LIB property on a network (`verify --net --vnnlib`), with
//! the answer in VNN-COMP's result format. Any network file reads; ONNX keeps its exact f64
//! folding for the bounds.

use super::{io, StageError};
use crate::atomic_file::write_atomic;
use crate::nn::{NetF64, ReluNet};
use crate::policy::read_net_file;
use crate::verify::exact::ExactOptions;
use crate::verify::input_split::SplitRule;
use crate::verify::property::{decide, Answer, Decided, Network};
use crate::verify::vnnlib;
use std::path::Path;
use std::time::Instant;

/// Boxes the branch and bound may bound per objective of a property unless a user gives them
/// (`--max-boxes`, `verify_vnnlib(max_boxes=)`).
pub const DEFAULT_MAX_BOXES: usize = 10_000_000;

/// The deadline of a run that started at `started` and may take `timeout` seconds (none: no
/// limit, a deadline far beyond any run); a timeout that is not a positive number is refused,
/// naming it as the caller calls it (`name`: `--timeout`, `timeout`).
pub fn deadline(started: Instant, timeout: Option<f64>, name: &str) -> Result<Instant, StageError> {
    match timeout {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            Err(StageError::Invalid(format!("{name} must be a positive number of seconds, got {t}")))
        }
        Some(t) => Ok(started + std::time::Duration::from_secs_f64(t)),
        None => Ok(started + std::time::Duration::from_secs(100 * 365 * 24 * 3600)),
    }
}

/// A property to decide.
pub struct PropertyOptions<'a> {
    pub net: &'a Path,
    pub property: &'a Path,
    /// The whole run's deadline (reading the files included).
    pub deadline: Instant,
    /// Boxes the branch and bound may bound per objective.
    pub max_boxes: usize,
    /// How input splitting splits a box (disjuncts of few inputs).
    pub split_rule: SplitRule,
    /// The result file (written atomically); `None`: the caller prints the text.
    pub out: Option<&'a Path>,
}

/// The decision and the result file's text.
pub struct PropertyOutput {
    pub decided: Decided,
    pub text: String,
    pub disjuncts: usize,
    pub seconds: f64,
}

/// The network's exact f64 layers and its f32 IR.
fn read_network(path: &Path) -> Result<(NetF64, ReluNet), StageError> {
    let plain = crate::file_bytes::plain_name(path);
    if plain.extension().is_some_and(|e| e.eq_ignore_ascii_case("onnx")) {
        let bytes = crate::file_bytes::read(path).map_err(io(path))?;
        let n = crate::nn::onnx::import(&bytes, &path.display().to_string())
            .map_err(|e| StageError::Invalid(e.to_string()))?;
        return Ok((n.exact, n.net));
    }
    let net = read_net_file(path)?.into_net("a VNN-LIB property")?;
    Ok((NetF64::from_net(&net), net))
}

/// Read the property, decide it, write the answer.
pub fn run(opts: &PropertyOptions) -> Result<PropertyOutput, StageError> {
    let t = Instant::now();
    let (exact, net) = read_network(opts.net)?;
    let p = opts.property;
    let bytes = crate::file_bytes::read(p).map_err(io(p))?;
    let text =
        String::from_utf8(bytes).map_err(|_| StageError::Invalid(format!("{}: not a text file", p.display())))?;
    let prop = vnnlib::parse(&text).map_err(|e| StageError::Invalid(format!("{}: {e}", p.display())))?;
    if prop.n_inputs != net.in_dim() || prop.n_outputs != net.out_dim() {
        return Err(StageError::Invalid(format!(
            "{} declares {} inputs and {} outputs, but {} has {} inputs and {} outputs",
            p.display(),
            prop.n_inputs,
            prop.n_outputs,
            opts.net.display(),
            net.in_dim(),
            net.out_dim()
        )));
    }
    let eopts = ExactOptions { max_boxes: opts.max_boxes, split_rule: opts.split_rule, ..Default::default() };
    let decided = if Instant::now() >= opts.deadline {
        Decided { answer: Answer::Timeout, how: "deadline while reading the files", boxes: 0 }
    } else {
        decide(&Network { exact: &exact, f32: &net }, &prop, &eopts, Some(opts.deadline), 0)
    };
    let result = decided.answer.result_text();
    if let Some(out) = opts.out {
        write_atomic(out, result.as_bytes()).map_err(io(out))?;
    }
    Ok(PropertyOutput { decided, text: result, disjuncts: prop.disjuncts.len(), seconds: t.elapsed().as_secs_f64() })
}
