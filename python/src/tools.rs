//! Verification and export from Python: the CLI's stages (`verify --net --box`, `verify --net
//! --vnnlib`, `export`), answers as Python dicts and lists.

use crate::errors::stage_err;
use magnets::export::{ExportInput, Format};
use magnets::progress::Silent;
use magnets::stages::export::{ExportOptions, Subject};
use magnets::stages::property::PropertyOptions;
use magnets::stages::verify::{one_box, MethodChoice};
use magnets::verify::Range;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::time::Instant;

/// One output's range as a dict: `min`, `max`, `argmin`, `argmax`, `exact`.
fn range_dict<'py>(py: Python<'py>, r: &Range) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("min", r.min)?;
    d.set_item("max", r.max)?;
    d.set_item("argmin", r.argmin.clone())?;
    d.set_item("argmax", r.argmax.clone())?;
    d.set_item("exact", r.exact)?;
    Ok(d)
}

/// The range of every output of the network in `net_path` (any network or policy file) over
/// the box `lo..hi`: `exact` (sound bounds, closed by branch and bound), `bayesopt` or `random`.
#[pyfunction]
#[pyo3(signature = (net_path, lo, hi, method="exact", samples=magnets::stages::verify::DEFAULT_SAMPLES, max_boxes=magnets::stages::verify::ONE_BOX_MAX_BOXES))]
pub fn verify_box<'py>(
    py: Python<'py>,
    net_path: PathBuf,
    lo: Vec<f64>,
    hi: Vec<f64>,
    method: &str,
    samples: usize,
    max_boxes: usize,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    if lo.len() != hi.len() {
        return Err(PyValueError::new_err(format!("lo has {} values, hi {}", lo.len(), hi.len())));
    }
    for (d, (l, h)) in lo.iter().zip(&hi).enumerate() {
        if !(l.is_finite() && h.is_finite()) || l > h {
            return Err(PyValueError::new_err(format!("box dimension {d}: need finite lo <= hi, got {l}:{h}")));
        }
    }
    let net = magnets::policy::read_net_file(&net_path)
        .map_err(|e| stage_err(e.into()))?
        .into_net("verify")
        .map_err(|e| stage_err(e.into()))?;
    let choice = MethodChoice { name: method.to_string(), samples, budget: None, kernel: None, relu_split: true };
    let m = choice.method(Default::default(), max_boxes).map_err(stage_err)?;
    let bx: Vec<(f64, f64)> = lo.into_iter().zip(hi).collect();
    let ranges = py.detach(|| one_box(&net, &bx, m)).map_err(stage_err)?;
    ranges.iter().map(|r| range_dict(py, r)).collect()
}

/// Decide a VNN-LIB property on an ONNX (or any) network within `timeout` seconds: a dict
/// with `answer` (`sat`, `unsat`, `timeout`, `unknown`), `how`, `seconds`, and for `sat` the
/// counterexample `x` and the network's outputs `y` there.
#[pyfunction]
#[pyo3(signature = (net_path, vnnlib_path, timeout=None, max_boxes=magnets::stages::property::DEFAULT_MAX_BOXES))]
pub fn verify_vnnlib<'py>(
    py: Python<'py>,
    net_path: PathBuf,
    vnnlib_path: PathBuf,
    timeout: Option<f64>,
    max_boxes: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let deadline = magnets::stages::property::deadline(Instant::now(), timeout, "timeout").map_err(stage_err)?;
    let opts = PropertyOptions {
        net: &net_path,
        property: &vnnlib_path,
        deadline,
        max_boxes,
        split_rule: Default::default(),
        out: None,
    };
    let done = py.detach(|| magnets::stages::property::run(&opts)).map_err(stage_err)?;
    let d = PyDict::new(py);
    d.set_item("answer", done.decided.answer.word())?;
    d.set_item("how", done.decided.how)?;
    d.set_item("seconds", done.seconds)?;
    d.set_item("disjuncts", done.disjuncts)?;
    d.set_item("boxes", done.decided.boxes)?;
    if let magnets::verify::property::Answer::Sat { x, y } = &done.decided.answer {
        d.set_item("x", x.clone())?;
        d.set_item("y", y.clone())?;
    }
    Ok(d)
}

/// Export a policy (any policy or network file) in `formats` (python, c, rust, onnx, nnet,
/// vnnlib; empty: the export stage's defaults, `Subject::default_formats`) into `out_dir`;
/// returns the paths written.
#[pyfunction]
#[pyo3(signature = (policy, formats, out_dir, decimals=None, env=None))]
pub fn export(
    policy: PathBuf,
    formats: Vec<String>,
    out_dir: PathBuf,
    decimals: Option<u32>,
    env: Option<String>,
) -> PyResult<Vec<PathBuf>> {
    let s = Subject::read(&policy, env.as_deref()).map_err(stage_err)?;
    let formats = if formats.is_empty() {
        s.default_formats(false).0
    } else {
        formats.iter().map(|f| f.parse::<Format>()).collect::<Result<Vec<_>, _>>().map_err(PyValueError::new_err)?
    };
    let grid = s.vnnlib_grid(&formats, None, None).map_err(stage_err)?;
    let input = ExportInput {
        policy: &s.policy,
        names: s.names.clone(),
        observation_space: s.observation_space.clone(),
        grid,
        report: None,
        decimals,
        c_tables: false,
    };
    let opts = ExportOptions { input, formats: &formats, out: &out_dir, rounded_episodes: None };
    let done = magnets::stages::export::run(&opts, &Silent).map_err(stage_err)?;
    Ok(done.exported.files)
}
