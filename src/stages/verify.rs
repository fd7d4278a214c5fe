//! The verify stage: the ranges of a policy's outputs over every hypercube of a grid (or one
//! slice of it), written as `verify.json` with its heatmap; one box of any network; the join of
//! a grid's slices; and the methods by name.

use super::{io, StageError};
use crate::nn::ReluNet;
use crate::policy::PolicyFile;
use crate::progress::Progress;
use crate::verify::bayesopt::BayesOptOptions;
use crate::verify::grid::{merge as merge_reports, verify_policy_shard, Grid, GridReport, Method, Shard};
use crate::verify::{ExactOptions, InputBox, Range};
use std::path::{Path, PathBuf};

/// Samples of the random method unless a user gives them (`--samples`, `verify_box(samples=)`).
pub const DEFAULT_SAMPLES: usize = 10_000;
/// Boxes the exact method may bound per extreme of one box (`verify --net --box`,
/// `verify_box`) unless a user gives them; a grid's come from its env's `[verify]`.
pub const ONE_BOX_MAX_BOXES: usize = 200_000;

/// The method settings a user gives by name and flags (`--method`, `--samples`, ...).
#[derive(Clone, Debug)]
pub struct MethodChoice {
    /// `random`, `bayesopt` or `exact`.
    pub name: String,
    /// Samples of `random`.
    pub samples: usize,
    /// Evaluations per extreme of `bayesopt` (default: its settings').
    pub budget: Option<usize>,
    /// Kernel of `bayesopt`: `matern52` or `rbf` (default: its settings').
    pub kernel: Option<String>,
    /// `exact`: close boxes by ReLU branch and bound too (not input splitting alone).
    pub relu_split: bool,
}

impl MethodChoice {
    /// The method, over `bayesopt`'s configured settings and with `max_boxes` for `exact`.
    pub fn method(&self, bayesopt: BayesOptOptions, max_boxes: usize) -> Result<Method, StageError> {
        Ok(match self.name.as_str() {
            "random" => Method::Random { samples: self.samples },
            "bayesopt" => {
                let mut o = bayesopt;
                if let Some(b) = self.budget {
                    o.budget = b;
                    o.initial = o.initial.min(b);
                }
                if let Some(k) = &self.kernel {
                    o.kernel = k.parse().map_err(|e: String| StageError::Invalid(format!("--kernel: {e}")))?;
                }
                o.validate().map_err(StageError::Invalid)?;
                Method::BayesOpt(o)
            }
            "exact" => Method::Exact(ExactOptions { max_boxes, relu_split: self.relu_split, ..Default::default() }),
            other => {
                return Err(StageError::Invalid(format!("unknown --method '{other}': use random, bayesopt or exact")))
            }
        })
    }
}

/// A grid (or a slice of it) to verify a policy on.
pub struct GridOptions<'a> {
    pub policy: &'a PolicyFile,
    pub grid: &'a Grid,
    pub method: Method,
    /// One slice of the grid; `None` for all of it.
    pub shard: Option<Shard>,
    /// The report's path; the heatmap of a whole grid goes beside it (`.png`).
    pub out: &'a Path,
}

/// What a verified grid wrote.
pub struct Verified {
    pub report: GridReport,
    /// The heatmap (whole grids only).
    pub heatmap: Option<PathBuf>,
}

/// Verify the policy on the grid; write the report and, for a whole grid, its heatmap.
pub fn grid(opts: &GridOptions, progress: &dyn Progress) -> Result<Verified, StageError> {
    let todo = opts.shard.map_or(opts.grid.len(), |s| s.end - s.start);
    progress.begin(&format!("verify {:?} policy", opts.policy.kind), Some(todo as u64), "hypercubes");
    let report = verify_policy_shard(opts.policy, opts.grid, opts.shard, opts.method, &|| progress.tick());
    progress.end();
    report.save(opts.out).map_err(io(opts.out))?;
    let heatmap = match opts.shard {
        Some(_) => None,
        None => Some(draw_heatmap(&report, opts.out)?),
    };
    Ok(Verified { report, heatmap })
}

/// The heatmap of `report` beside `out` (same name, `.png`), labelled with the env's names.
fn draw_heatmap(report: &GridReport, out: &Path) -> Result<PathBuf, StageError> {
    let png = out.with_extension("png");
    let spec = crate::envs::make(&report.env)?.spec().clone();
    crate::render::heatmap::verify_heatmap(&png, report, &spec.action_space, &spec.observation_names)
        .map_err(io(&png))?;
    Ok(png)
}

/// The ranges of every output of `net` over `bx`.
pub fn one_box(net: &ReluNet, bx: &InputBox, method: Method) -> Result<Vec<Range>, StageError> {
    if bx.len() != net.in_dim() {
        return Err(StageError::Invalid(format!(
            "--box has {} dimensions, the network reads {} inputs",
            bx.len(),
            net.in_dim()
        )));
    }
    Ok(method.ranges(net, bx, 0))
}

/// Join the slice reports `files` of one grid into the whole report at `out`, with its heatmap
/// when the env is known here; a missing or doubled cube is an error.
pub fn merge(files: &[PathBuf], out: &Path) -> Result<Verified, StageError> {
    if files.is_empty() {
        return Err(StageError::Invalid(
            "verify merge needs the shard reports: magnets verify merge verify-0.json verify-1.json ... --out verify.json"
                .into(),
        ));
    }
    let parts = files.iter().map(|f| GridReport::load(f)).collect::<Result<Vec<_>, String>>();
    let report = merge_reports(parts.map_err(StageError::Invalid)?).map_err(StageError::Invalid)?;
    report.save(out).map_err(io(out))?;
    let heatmap = match crate::envs::make(&report.env) {
        Ok(_) => Some(draw_heatmap(&report, out)?),
        Err(_) => None,
    };
    Ok(Verified { report, heatmap })
}
