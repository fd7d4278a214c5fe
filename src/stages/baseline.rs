//! The baseline stage (`magnets baseline viper|pirl`, and each unit of `magnets table2`): fit
//! VIPER's tree or PIRL's program to a teacher, score it on the reported episodes, and write
//! `DIR/policy.json` and `DIR/summary.json` — both only once the fit is done, each atomically.

use super::{io, StageError};
use crate::baselines::{pirl::pirl, viper::viper, Baseline, Fitted, Round};
use crate::config::RunConfig;
use crate::nn::DecisionTree;
use crate::policy::{evaluate, PolicyFile, PolicyNet};
use crate::progress::Progress;
use crate::seeds::REPORT_SEED;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// What to fit, to which teacher, and where.
pub struct BaselineOptions<'a> {
    pub baseline: Baseline,
    /// The teacher's file: any policy of the env (original, modified, MAGNets, ONNX, ...).
    pub teacher: &'a Path,
    /// Env id or alias with options.
    pub env: &'a str,
    /// `[viper]` / `[pirl]` drive the fit.
    pub cfg: &'a RunConfig,
    pub seed: u64,
    /// VIPER's tree depth or PIRL's largest sketch depth, instead of the config's.
    pub depth: Option<usize>,
    /// Episodes of the reported return (from `seeds::REPORT_SEED`).
    pub episodes: usize,
    pub out_dir: &'a Path,
}

/// A return over episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReturnStats {
    pub mean: f64,
    pub std: f64,
    pub episodes: usize,
}

/// A tree's or program's size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Size {
    pub nodes: usize,
    pub constants: usize,
    pub leaves: usize,
    pub depth: usize,
}

impl Size {
    pub fn of(t: &DecisionTree) -> Self {
        Size { nodes: t.num_nodes(), constants: t.num_constants(), leaves: t.num_leaves(), depth: t.depth() }
    }
}

/// `DIR/summary.json` of a baseline run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BaselineSummary {
    pub env: String,
    pub baseline: Baseline,
    /// The teacher's file as given.
    pub teacher: String,
    pub seed: u64,
    #[serde(rename = "return")]
    pub ret: ReturnStats,
    pub size: Size,
    pub wall_s: f64,
    /// The teacher's return on the same episodes.
    pub teacher_return: ReturnStats,
    /// Discrete: share of the dataset's states where it acts as the teacher; box: mean
    /// |difference| of the clipped actions.
    pub fidelity: f64,
    /// The DAgger round kept, and every round.
    pub kept_round: usize,
    pub rounds: Vec<RoundJson>,
}

/// One round as `summary.json` lists it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RoundJson {
    pub states: usize,
    pub selection_return: f64,
    pub nodes: usize,
    pub constants: usize,
    pub loss: f64,
}

impl From<&Round> for RoundJson {
    fn from(r: &Round) -> Self {
        RoundJson {
            states: r.states,
            selection_return: r.selection_return,
            nodes: r.nodes,
            constants: r.constants,
            loss: r.loss,
        }
    }
}

impl BaselineSummary {
    /// Read a `summary.json` of a baseline run.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: not a baseline summary.json: {e}", path.display()))
    }
}

/// What the stage produced.
pub struct BaselineRun {
    pub fitted: Fitted,
    pub summary: BaselineSummary,
}

fn stats(r: &crate::policy::EvalResult) -> ReturnStats {
    ReturnStats { mean: r.mean, std: r.std, episodes: r.episodes }
}

/// Fit, score and write one baseline.
pub fn run(opts: &BaselineOptions, progress: &dyn Progress) -> Result<BaselineRun, StageError> {
    let t0 = Instant::now();
    if opts.depth == Some(0) {
        return Err(StageError::Invalid("--depth must be at least 1 (a tree of depth 0 is one action)".into()));
    }
    if opts.episodes == 0 {
        return Err(StageError::Invalid("--episodes must be at least 1".into()));
    }
    let (teacher, spec) = PolicyFile::load_for(opts.teacher, opts.env)?;
    let name = opts.baseline.name();
    let fitted = match opts.baseline {
        Baseline::Viper => {
            let mut cfg = opts.cfg.viper.clone();
            cfg.max_depth = opts.depth.unwrap_or(cfg.max_depth);
            progress.begin(&format!("{name}: DAgger rounds of CART trees"), Some(cfg.rounds as u64 + 1), "rounds");
            viper(&teacher, &spec.id, &cfg, opts.seed, |r, _| progress.set(r as u64))
        }
        Baseline::Pirl => {
            let mut cfg = opts.cfg.pirl.clone();
            cfg.max_depth = opts.depth.unwrap_or(cfg.max_depth);
            progress.begin(&format!("{name}: program search"), Some(cfg.rounds as u64 + 1), "rounds");
            pirl(&teacher, &spec.id, &cfg, opts.seed, |r, _| progress.set(r as u64))
        }
    };
    progress.end();
    let fitted = fitted.map_err(|e| StageError::Invalid(e.to_string()))?;
    let ret = evaluate(&fitted.policy, &spec.id, opts.episodes, REPORT_SEED)?;
    let teacher_ret = evaluate(&teacher, &spec.id, opts.episodes, REPORT_SEED)?;
    let PolicyNet::Tree(tree) = &fitted.policy.net else { unreachable!("baselines fit trees") };
    let summary = BaselineSummary {
        env: spec.id.clone(),
        baseline: opts.baseline,
        teacher: opts.teacher.display().to_string(),
        seed: opts.seed,
        ret: stats(&ret),
        size: Size::of(tree),
        wall_s: t0.elapsed().as_secs_f64(),
        teacher_return: stats(&teacher_ret),
        fidelity: fitted.fidelity,
        kept_round: fitted.kept,
        rounds: fitted.rounds.iter().map(RoundJson::from).collect(),
    };
    std::fs::create_dir_all(opts.out_dir).map_err(io(opts.out_dir))?;
    fitted.policy.save(&opts.out_dir.join("policy.json"))?;
    let path = opts.out_dir.join("summary.json");
    crate::atomic_file::write_atomic(&path, serde_json::to_string_pretty(&summary).expect("serializes").as_bytes())
        .map_err(io(&path))?;
    Ok(BaselineRun { fitted, summary })
}
