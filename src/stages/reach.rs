//! The reach stage: closed-loop reachability of a policy on its env from an initial box —
//! simulation first (a counterexample ends it), then an invariant for all time when asked,
//! then the tube refined best-first; writes `reach.json` and `reach.png`.

use super::{io, StageError};
use crate::config::ReachConfig;
use crate::policy::PolicyFile;
use crate::progress::Progress;
use crate::reach::invariant::{self, Invariant};
use crate::reach::policy_sets::PolicySets;
use crate::reach::report::{box_json, Counterexample, InvariantJson, ReachReport, StepBoxes};
use crate::reach::search::{refine, Refined};
use crate::reach::simulate::{initial_states, simulate_all, Simulated};
use crate::reach::{for_env, parse_region, BoxDynamics, Iv, IvBox, Property, ReachSettings};
use crate::verify::ExactOptions;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A reachability question.
pub struct ReachOptions<'a> {
    /// Env id (with options).
    pub env: &'a str,
    pub policy: &'a Path,
    /// The property and settings: the env's `[reach]` defaults with the user's flags applied.
    pub cfg: &'a ReachConfig,
    /// Seed of the simulated initial states.
    pub seed: u64,
    /// Directory of `reach.json` and `reach.png`.
    pub out_dir: &'a Path,
}

/// What a reach run wrote.
pub struct Reached {
    pub report: ReachReport,
    pub json: PathBuf,
    /// The plot.
    pub png: PathBuf,
}

/// The checked question: dynamics, policy, regions and settings.
struct Question {
    dynamics: Box<dyn BoxDynamics>,
    /// The env's id and time limit, from its spec.
    env_id: String,
    max_steps: usize,
    policy: PolicyFile,
    init: IvBox,
    prop: Property,
    settings: ReachSettings,
}

/// The most pieces `--split` may cut the initial box into.
const MAX_INITIAL_PIECES: usize = 1_000_000;

fn invalid(msg: String) -> StageError {
    StageError::Invalid(msg)
}

/// Read and check everything the run needs, failing on the first bad input with one line.
fn question(opts: &ReachOptions) -> Result<Question, StageError> {
    let (dynamics, spec) = for_env(opts.env).map_err(invalid)?;
    let max_steps = spec.max_episode_steps.ok_or_else(|| invalid(format!("{} has no time limit", spec.id)))? as usize;
    let (policy, _) = PolicyFile::load_for(opts.policy, opts.env)?;
    let cfg = opts.cfg;
    let (dims, names) = (dynamics.state_dim(), dynamics.state_names());
    let init = parse_region(&cfg.init, dims, names, "--init", false).map_err(invalid)?;
    let safe =
        cfg.safe.as_deref().map(|s| parse_region(s, dims, names, "--safe", true)).transpose().map_err(invalid)?;
    let goal =
        cfg.goal.as_deref().map(|s| parse_region(s, dims, names, "--goal", true)).transpose().map_err(invalid)?;
    if safe.is_none() && goal.is_none() {
        return Err(invalid("nothing to prove: give --safe \"lo:hi,...\" and/or --goal \"lo:hi,...\"".into()));
    }
    if cfg.invariant && cfg.safe_from > 0 {
        return Err(invalid(format!(
            "--invariant proves that states stay in --safe from the start; --safe-from {} needs the tube \
             (drop --invariant)",
            cfg.safe_from
        )));
    }
    if cfg.invariant && goal.is_some() {
        return Err(invalid(
            "--invariant proves that states stay in --safe; a --goal needs the tube (drop --invariant)".into(),
        ));
    }
    if cfg.steps == 0 || cfg.steps > max_steps {
        return Err(invalid(format!(
            "--steps {}: need 1 to {max_steps} ({}'s time limit ends every episode there)",
            cfg.steps, spec.id
        )));
    }
    if safe.is_some() && cfg.safe_from > cfg.steps {
        return Err(invalid(format!(
            "--safe-from {} is beyond the horizon of {} steps: no step would be checked",
            cfg.safe_from, cfg.steps
        )));
    }
    if cfg.resolution.len() != dims || cfg.resolution.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(invalid(format!(
            "reach.resolution needs {dims} positive numbers (one per state dimension: {}), got {:?}",
            names.join(", "),
            cfg.resolution
        )));
    }
    if cfg.split == 0 || cfg.simulations == 0 || cfg.report_boxes == 0 || cfg.max_boxes == 0 {
        return Err(invalid("--split, simulations, report_boxes and max_boxes must be at least 1".into()));
    }
    let pieces = cfg.split.checked_pow(dims as u32).filter(|p| *p <= MAX_INITIAL_PIECES).ok_or_else(|| {
        invalid(format!("--split {}: {}^{dims} initial pieces is more than {MAX_INITIAL_PIECES}", cfg.split, cfg.split))
    })?;
    let settings = ReachSettings {
        steps: cfg.steps,
        resolution: cfg.resolution.clone(),
        refine_depth: cfg.refine_depth,
        max_boxes: cfg.max_boxes,
        split: cfg.split,
        max_init_boxes: cfg.max_init_boxes.max(pieces),
        budget_s: cfg.budget_s,
        report_boxes: cfg.report_boxes,
        exact: ExactOptions { max_boxes: cfg.action_max_boxes, ..ExactOptions::default() },
        deadline: None,
    };
    let prop = Property { safe, safe_from: cfg.safe_from, goal };
    Ok(Question { dynamics, env_id: spec.id, max_steps, policy, init, prop, settings })
}

/// Run the reachability analysis and write its files.
pub fn run(opts: &ReachOptions, progress: &dyn Progress) -> Result<Reached, StageError> {
    let t0 = Instant::now();
    let q = question(opts)?;
    let sets = PolicySets::new(q.policy.require_net("reach")?, q.policy.action_space.clone(), q.settings.exact);
    std::fs::create_dir_all(opts.out_dir).map_err(io(opts.out_dir))?;
    let cfg = opts.cfg;

    progress.begin("simulate", None, "trajectories");
    let starts = initial_states(&q.init, cfg.simulations, opts.seed);
    let sim = simulate_all(&q.policy, opts.env, &starts, &q.prop, cfg.steps, 100)?;
    progress.end();

    let mut report = blank_report(opts, &q);
    if let Some((step, traj)) = &sim.failing {
        report.answer = "falsified".into();
        report.counterexample = Some(Counterexample {
            initial_state: traj.states[0].clone(),
            states: traj.states.clone(),
            step: *step,
            actions: traj.actions.clone(),
        });
    } else {
        let invariant = cfg.invariant.then(|| find_invariant(&q, &sets, &sim, cfg, progress)).transpose()?;
        let holds = invariant.as_ref().is_some_and(|(inv, _)| inv.holds);
        report.invariant = invariant.map(|(inv, seconds)| invariant_json(&inv, seconds));
        if holds {
            report.answer = "proved".into();
            report.proved_steps = q.max_steps;
        } else {
            // no invariant (or none asked for): the tube for the horizon
            let refined = run_tube(&q, &sets, progress);
            fill_from_tube(&mut report, &refined, &q);
        }
    }
    report.seconds = t0.elapsed().as_secs_f64();
    let json = opts.out_dir.join("reach.json");
    report.save(&json).map_err(io(&json))?;
    let png = opts.out_dir.join("reach.png");
    let drawn = crate::render::reach_plot::draw(&png, &report, q.dynamics.state_names(), &sim.kept);
    drawn.map_err(io(&png))?;
    Ok(Reached { report, json, png })
}

/// The report with the question filled in and no answer yet.
fn blank_report(opts: &ReachOptions, q: &Question) -> ReachReport {
    let cfg = opts.cfg;
    ReachReport {
        env: q.env_id.clone(),
        policy: opts.policy.display().to_string(),
        init: box_json(&q.init),
        safe: q.prop.safe.as_deref().map(box_json),
        safe_from: q.prop.safe_from,
        goal: q.prop.goal.as_deref().map(box_json),
        answer: "unknown".into(),
        proved_steps: 0,
        goal_reached_by: None,
        failed_step: None,
        failure: None,
        steps: Vec::new(),
        counterexample: None,
        invariant: None,
        init_pieces: 0,
        box_steps: 0,
        peak_boxes: 0,
        seconds: 0.0,
        settings: ReachConfig { max_init_boxes: q.settings.max_init_boxes, ..cfg.clone() },
        seed: opts.seed,
    }
}

/// The tube, refined best-first, with a progress bar over the initial pieces.
fn run_tube(q: &Question, sets: &PolicySets, progress: &dyn Progress) -> Refined {
    progress.begin("reach", Some(q.settings.steps as u64), "steps");
    let tick = |t: usize, pieces: usize| {
        progress.set(t as u64);
        progress.status(&format!("{pieces} initial pieces"));
    };
    let refined = refine(q.dynamics.as_ref(), sets, &q.init, &q.prop, &q.settings, &tick);
    progress.end();
    refined
}

/// The answer and the tube of a refinement, in the report.
fn fill_from_tube(report: &mut ReachReport, refined: &Refined, q: &Question) {
    let horizon = q.settings.steps;
    report.answer = if refined.proved() { "proved" } else { "unknown" }.into();
    report.goal_reached_by = refined.goal_reached_by();
    report.proved_steps = match (&q.prop.safe, report.goal_reached_by) {
        (Some(_), _) => refined.safe_steps(horizon),
        (None, Some(g)) if refined.proved() => g,
        (None, _) => 0,
    };
    if let Some((t, why)) = refined.first_failure() {
        report.failed_step = Some(t);
        let spent = if refined.budget_spent { " (the refinement's budget is spent)" } else { "" };
        report.failure = Some(format!("{}{spent}", why.describe()));
    }
    report.steps = refined
        .steps(horizon, q.settings.report_boxes)
        .into_iter()
        .enumerate()
        .map(|(t, boxes)| StepBoxes { t, boxes: boxes.iter().map(|b| box_json(b)).collect() })
        .collect();
    report.init_pieces = refined.leaves.len();
    report.box_steps = refined.box_steps();
    report.peak_boxes = refined.leaves.iter().map(|l| l.tube.peak_boxes).max().unwrap_or(0);
}

/// The invariant search over the simulated states' hull (padded, inside the safe set).
fn find_invariant(
    q: &Question,
    sets: &PolicySets,
    sim: &Simulated,
    cfg: &ReachConfig,
    progress: &dyn Progress,
) -> Result<(Invariant, f64), StageError> {
    let t = Instant::now();
    let dims = q.init.len();
    let n = cfg.invariant_cells;
    let total = n.checked_pow(dims as u32).filter(|c| *c <= invariant::MAX_CELLS && n >= 2).ok_or_else(|| {
        invalid(format!(
            "reach.invariant_cells {n}: need 2 or more, and at most {} cells in all ({n}^{dims} is more)",
            invariant::MAX_CELLS
        ))
    })?;
    let mut region: IvBox = sim
        .hull
        .iter()
        .zip(&q.init)
        .zip(&q.settings.resolution)
        .map(|((h, i), r)| {
            let h = h.hull(*i);
            let pad = cfg.invariant_pad * h.width() + r;
            Iv::new(h.lo - pad, h.hi + pad)
        })
        .collect();
    if let Some(safe) = &q.prop.safe {
        region = region.iter().zip(safe).map(|(r, s)| r.intersect(*s).unwrap_or(*r)).collect();
    }
    progress.begin("invariant", Some(total.div_ceil(1024) as u64), "x1024 cells");
    let inv =
        invariant::search(q.dynamics.as_ref(), sets, &q.init, q.prop.safe.as_ref(), region, n, &q.settings, &|| {
            progress.tick()
        });
    progress.end();
    Ok((inv, t.elapsed().as_secs_f64()))
}

fn invariant_json(inv: &Invariant, seconds: f64) -> InvariantJson {
    InvariantJson {
        region: box_json(&inv.region),
        cells_per_dim: inv.cells_per_dim,
        cells_total: inv.kept.len(),
        holds: inv.holds,
        boxes: inv.kept_boxes().iter().map(|b| box_json(b)).collect(),
        seconds,
    }
}
