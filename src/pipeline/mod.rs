//! The end-to-end run: an ordered list of stages over one run context. Train the original and
//! the modified policy, collect the dataset, distil MAGNets, evaluate all three, verify, export
//! and render; then write `summary.json` and `summary.md` into the run directory, and the run's
//! page, `report.html` (`stages::report`).
//!
//! Every step calls the stage functions the command line calls (`crate::stages`); what is here
//! is the run directory's layout and the order.

mod summary;
mod sweep;

pub use summary::{
    inference_ns, summary_markdown, ExportSummary, ImitationSummary, ReachSummary, RenderSummary, ReturnStats, Summary,
};
pub use sweep::{sweep, sweep_markdown, Sweep, SweepRow};

use crate::atomic_file::write_atomic;
use crate::config::RunConfig;
use crate::distill::{Dataset, Distilled};
use crate::export::avr::ProfileOutcome;
use crate::export::{ExportInput, Format};
use crate::policy::{Actor, EvalResult, PolicyFile, PolicyKind};
use crate::progress::Progress;
use crate::seeds::REPORT_SEED;
use crate::stages::train::{Start, TrainOptions, TrainedRun};
use crate::stages::verify::GridOptions;
use crate::stages::{self, io, StageError};
use crate::verify::grid::{GridReport, Method};
use crate::verify::ExactOptions;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most frames the pipeline renders of one episode.
pub const RENDER_MAX_FRAMES: usize = 1000;

/// The default run directory `runs/<alias>-s<seed>`.
pub fn default_dir(alias: &str, seed: u64) -> PathBuf {
    PathBuf::from(format!("runs/{alias}-s{seed}"))
}

/// What to run, and where.
pub struct PipelineOptions<'a> {
    /// Env id or alias with options; `cfg.env` options are added by the caller (`RunConfig::env_id`).
    pub env: &'a str,
    pub cfg: &'a RunConfig,
    pub seed: u64,
    pub dir: &'a Path,
    /// Start from a policy trained elsewhere instead of training the original one.
    pub teacher: Option<TeacherOptions<'a>>,
}

/// `pipeline --teacher FILE [--finetune-steps N]`: the teacher stands where the original policy
/// stands, and the modified policy imitates it (DAgger), then optionally trains on with PPO.
#[derive(Clone, Copy, Debug)]
pub struct TeacherOptions<'a> {
    /// Any policy file of the env: ONNX (PyTorch, SB3), NNet, network or policy JSON.
    pub path: &'a Path,
    /// PPO steps after imitation, from the imitating student (0: none).
    pub finetune_steps: u64,
}

/// One step of the pipeline: its name in `summary.json`'s `wall_s`, and what it does. A step
/// returns the line that reports it.
struct Step {
    name: &'static str,
    run: fn(&mut Run, &dyn Progress) -> Result<String, StageError>,
}

/// The pipeline, in order.
const STEPS: [Step; 9] = [
    Step { name: "train_original", run: train_original },
    Step { name: "train_modified", run: train_modified },
    Step { name: "dataset", run: dataset },
    Step { name: "distill", run: distill },
    Step { name: "evaluate", run: evaluate },
    Step { name: "verify", run: verify },
    Step { name: "reach", run: reach },
    Step { name: "export", run: export },
    Step { name: "render", run: render },
];

/// A run in progress: its settings and what the steps so far produced. A step reads only what
/// steps before it in `STEPS` filled in.
struct Run<'a> {
    /// The env's own id: Gymnasium's plus any options (`LunarLander-v3:enable_wind=true`).
    id: String,
    cfg: &'a RunConfig,
    seed: u64,
    dir: &'a Path,
    /// When the running step began.
    step_started: Instant,
    teacher: Option<TeacherOptions<'a>>,
    /// The original policy (trained, or the teacher) and the modified one.
    original: Option<PolicyFile>,
    modified: Option<PolicyFile>,
    /// Steps and attempt of each policy's PPO training (zeros for a teacher; the modified
    /// policy's fine-tuning steps after imitation).
    trained_original: Trained,
    trained_modified: Trained,
    /// The imitation of the teacher (`--teacher` runs only).
    imitation: Option<ImitationSummary>,
    dataset: Option<Dataset>,
    distilled: Option<(Distilled, PolicyFile)>,
    /// Reported returns of the original, modified and MAGNets policies.
    r_original: Option<EvalResult>,
    r_modified: Option<EvalResult>,
    r_magnets: Option<EvalResult>,
    /// The env's reward threshold, and the policies whose return falls short of it.
    threshold: Option<f64>,
    below_threshold: Vec<String>,
    /// Verified grids of the MAGNets and of the original policy.
    verified: Option<[GridReport; 2]>,
    /// The closed-loop property of the env's `[reach]` on the MAGNets policy (none for envs
    /// without dynamics over boxes).
    reached: Option<ReachSummary>,
    export: Option<ExportSummary>,
    render: Option<RenderSummary>,
    plots: Vec<String>,
}

/// How much PPO training a policy of the run had.
#[derive(Clone, Copy, Debug, Default)]
struct Trained {
    steps: u64,
    attempt: usize,
}

impl From<&TrainedRun> for Trained {
    fn from(t: &TrainedRun) -> Self {
        Trained { steps: t.steps, attempt: t.attempt }
    }
}

/// The product of an earlier step.
fn need<'r, T>(slot: &'r Option<T>, step: &str) -> &'r T {
    slot.as_ref().unwrap_or_else(|| panic!("the pipeline runs {step} before this step"))
}

impl Run<'_> {
    fn original(&self) -> &PolicyFile {
        need(&self.original, "train_original")
    }
    fn modified(&self) -> &PolicyFile {
        need(&self.modified, "train_modified")
    }
    fn magnets(&self) -> &PolicyFile {
        &need(&self.distilled, "distill").1
    }
    fn seconds(&self) -> f64 {
        self.step_started.elapsed().as_secs_f64()
    }

    /// Say loudly when `policy`'s return misses the env's threshold (and note it for the
    /// summary): the stages after it would work from a policy that does not solve the env.
    fn check_threshold(&mut self, policy: &str, r: &EvalResult, progress: &dyn Progress) {
        let Some(t) = self.threshold.filter(|t| r.mean < *t) else { return };
        progress.note(&format!(
            "warning: the {policy} policy returns {:.2} over {} episodes, below {}'s threshold {t}; \
             what follows builds on a policy that does not solve the env (train longer, try another \
             --seed, or change [ppo] in --config)",
            r.mean, r.episodes, self.id
        ));
        self.below_threshold.push(policy.to_string());
    }
}

/// Run every step for `opts.env` into `opts.dir`, reporting each finished step as a note
/// (`[k/n] ...`); write `config.toml`, `summary.json` and `summary.md`.
pub fn run(opts: &PipelineOptions, progress: &dyn Progress) -> Result<Summary, StageError> {
    crate::envs::resolve_id(opts.env)?;
    if opts.cfg.verify.grid.axes.is_empty() {
        return Err(StageError::Invalid(format!(
            "{} has no default verification grid; give one as [verify.grid] in --config FILE",
            opts.env
        )));
    }
    // DAgger rounds that would run on report seeds are refused before anything trains
    opts.cfg.magnets.dagger_schedule(opts.seed).round_episodes()?;
    if opts.teacher.is_some() {
        opts.cfg.imitation.dagger_schedule(opts.seed).round_episodes()?;
    }
    let spec = crate::envs::make(opts.env)?.spec().clone();
    let (id, threshold) = (spec.id, spec.reward_threshold);
    std::fs::create_dir_all(opts.dir).map_err(io(opts.dir))?;
    let cfg_path = opts.dir.join("config.toml");
    write_atomic(&cfg_path, opts.cfg.to_toml().as_bytes()).map_err(io(&cfg_path))?;
    let mut run = Run {
        id,
        cfg: opts.cfg,
        seed: opts.seed,
        dir: opts.dir,
        step_started: Instant::now(),
        teacher: opts.teacher,
        original: None,
        modified: None,
        trained_original: Trained::default(),
        trained_modified: Trained::default(),
        imitation: None,
        dataset: None,
        distilled: None,
        r_original: None,
        r_modified: None,
        r_magnets: None,
        threshold,
        below_threshold: Vec::new(),
        verified: None,
        reached: None,
        export: None,
        render: None,
        plots: Vec::new(),
    };
    let mut wall = BTreeMap::new();
    for (k, step) in STEPS.iter().enumerate() {
        run.step_started = Instant::now();
        let line = (step.run)(&mut run, progress)?;
        wall.insert(step.name.to_string(), run.seconds());
        progress.note(&format!("[{}/{}] {line}", k + 1, STEPS.len()));
    }
    let summary = summary(&run, wall);
    let json_path = opts.dir.join("summary.json");
    write_atomic(&json_path, serde_json::to_string_pretty(&summary).expect("summary serializes").as_bytes())
        .map_err(io(&json_path))?;
    let md_path = opts.dir.join("summary.md");
    write_atomic(&md_path, summary_markdown(&summary).as_bytes()).map_err(io(&md_path))?;
    // the page of the whole run, from what the steps and the summary wrote
    let report = stages::report::run(&stages::report::ReportOptions { dir: opts.dir }, progress)?;
    progress.note(&format!("report: {} ({} images inlined)", report.path.display(), report.images));
    Ok(summary)
}

/// Train a PPO policy with the run's settings and Layer-M `layer_m` (0: none) into `dir`; a
/// training of this run already there is reused when finished and continued when interrupted.
/// Also returns how the line of the stage should say it was trained.
fn train_policy(
    id: &str,
    cfg: &RunConfig,
    layer_m: usize,
    seed: u64,
    dir: &Path,
    progress: &dyn Progress,
) -> Result<(TrainedRun, &'static str), StageError> {
    let mut cfg = cfg.clone();
    cfg.ppo.layer_m = layer_m;
    let (start, how) = match stages::train::matching_checkpoint(dir, id, &cfg.ppo, seed) {
        Some(c) if c.finished() => {
            progress.note(&format!("{}: this run's training, finished: reused", dir.display()));
            (Start::Resume, "reused from an earlier run: ")
        }
        Some(c) => {
            let line = format!("{}: this run's training, interrupted at {} steps: continued", dir.display(), c.steps);
            progress.note(&line);
            (Start::Resume, "continued: ")
        }
        None => (Start::Fresh, ""),
    };
    let opts = TrainOptions { env: id, cfg: &cfg, seed, dir, start, steps: None, periodic: None };
    Ok((stages::train::run(&opts, progress)?, how))
}

/// A policy's reported return: `cfg.report.episodes` episodes from `REPORT_SEED`.
fn report_return(
    policy: &PolicyFile,
    id: &str,
    cfg: &RunConfig,
    progress: &dyn Progress,
) -> Result<EvalResult, StageError> {
    let opts = stages::evaluate::EvaluateOptions {
        actor: Actor::Policy(policy),
        env: id,
        episodes: cfg.report.episodes,
        seed: REPORT_SEED,
    };
    stages::evaluate::run(&opts, progress)
}

fn train_original(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    if let Some(t) = run.teacher {
        return teacher(run, t, progress);
    }
    let (trained, how) = train_policy(&run.id, run.cfg, 0, run.seed, &run.dir.join("train-original"), progress)?;
    trained.policy.save(&run.dir.join("original.json"))?;
    let r = report_return(&trained.policy, &run.id, run.cfg, progress)?;
    let (steps, secs) = (trained.steps, trained.wall_s);
    let line = format!("train original: {how}{steps} steps in {secs:.1} s of training, return {}", r.describe());
    run.check_threshold("original", &r, progress);
    run.trained_original = (&trained).into();
    run.original = Some(trained.policy);
    run.r_original = Some(r);
    Ok(line)
}

/// `--teacher`: the teacher, read as a policy of the env and saved as `original.json`, stands
/// for the original policy; its return is reported as the original's.
fn teacher(run: &mut Run, t: TeacherOptions, progress: &dyn Progress) -> Result<String, StageError> {
    let (policy, _) = PolicyFile::load_for(t.path, &run.id)?;
    policy.save(&run.dir.join("original.json"))?;
    let r = report_return(&policy, &run.id, run.cfg, progress)?;
    let line = format!(
        "teacher {} ({:?}, {} parameters): return {:.2}",
        t.path.display(),
        policy.kind,
        policy.num_params(),
        r.mean
    );
    run.check_threshold("teacher", &r, progress);
    run.original = Some(policy);
    run.r_original = Some(r);
    Ok(line)
}

fn train_modified(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    if let Some(t) = run.teacher {
        return imitate_teacher(run, t, progress);
    }
    let m = run.cfg.magnets.layer_m;
    let (trained, how) = train_policy(&run.id, run.cfg, m, run.seed, &run.dir.join("train-modified"), progress)?;
    trained.policy.save(&run.dir.join("modified.json"))?;
    let r = report_return(&trained.policy, &run.id, run.cfg, progress)?;
    let (steps, secs) = (trained.steps, trained.wall_s);
    let line =
        format!("train modified (Layer-M {m}): {how}{steps} steps in {secs:.1} s of training, return {}", r.describe());
    run.check_threshold("modified", &r, progress);
    run.trained_modified = (&trained).into();
    run.modified = Some(trained.policy);
    run.r_modified = Some(r);
    let curve = run.dir.join("reward_curve.png");
    let read = |name: &str| {
        let p = run.dir.join(name).join("metrics.csv");
        stages::train::read_return_curve(&p).map_err(io(&p))
    };
    let runs = [("original", read("train-original")?), ("modified", read("train-modified")?)];
    if crate::envs::make(&run.id)?.has_costs() {
        let read_costs = |name: &str| {
            let p = run.dir.join(name).join("metrics.csv");
            stages::train::read_cost_curve(&p).map_err(io(&p))
        };
        let costs = [("original", read_costs("train-original")?), ("modified", read_costs("train-modified")?)];
        let limit = run.cfg.ppo.enforced_cost_limit();
        crate::render::plots::reward_cost_curve(&curve, &run.id, &runs, &costs, limit).map_err(io(&curve))?;
    } else {
        crate::render::plots::reward_curve(&curve, &run.id, &runs).map_err(io(&curve))?;
    }
    run.plots.push("reward_curve.png".into());
    Ok(line)
}

/// `--teacher`: the modified policy imitates the teacher (DAgger), then, with
/// `--finetune-steps`, trains on with PPO from there.
fn imitate_teacher(run: &mut Run, t: TeacherOptions, progress: &dyn Progress) -> Result<String, StageError> {
    let m = run.cfg.magnets.layer_m;
    let opts = stages::imitate::ImitateOptions { teacher: run.original(), env: &run.id, cfg: run.cfg, seed: run.seed };
    let done = stages::imitate::run(&opts, progress)?;
    let mut policy = done.policy;
    let mut line = format!(
        "imitate the teacher (Layer-M {m}, DAgger): kept round {} of {} ({} states, fidelity {:.4})",
        done.kept,
        done.rounds.len() - 1,
        done.rounds.last().map_or(0, |r| r.states),
        done.fidelity
    );
    if t.finetune_steps > 0 {
        let mut cfg = run.cfg.clone();
        cfg.ppo.layer_m = m;
        cfg.ppo.total_steps = t.finetune_steps;
        let net = policy.relu_net().expect("the imitating student is a network");
        let dir = run.dir.join("train-modified");
        let start = Start::Warm(net);
        let topts =
            TrainOptions { env: &run.id, cfg: &cfg, seed: run.seed, dir: &dir, start, steps: None, periodic: None };
        let trained = stages::train::run(&topts, progress)?;
        line += &format!(", then {} PPO steps", trained.steps);
        run.trained_modified = (&trained).into();
        policy = trained.policy;
        let curve = run.dir.join("reward_curve.png");
        let p = dir.join("metrics.csv");
        let finetune = stages::train::read_return_curve(&p).map_err(io(&p))?;
        crate::render::plots::reward_curve(&curve, &run.id, &[("modified (fine-tuned)", finetune)])
            .map_err(io(&curve))?;
        run.plots.push("reward_curve.png".into());
    }
    policy.save(&run.dir.join("modified.json"))?;
    let r = report_return(&policy, &run.id, run.cfg, progress)?;
    line += &format!(": return {:.2}", r.mean);
    run.check_threshold("modified", &r, progress);
    run.imitation = Some(ImitationSummary {
        teacher: t.path.display().to_string(),
        rounds: done.rounds,
        kept: done.kept,
        fidelity: done.fidelity,
        finetune_steps: t.finetune_steps,
    });
    run.modified = Some(policy);
    run.r_modified = Some(r);
    Ok(line)
}

fn dataset(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    let opts = stages::dataset::DatasetOptions {
        modified: run.modified(),
        env: &run.id,
        cfg: &run.cfg.magnets,
        seed: run.seed,
    };
    let ds = stages::dataset::run(&opts, progress)?;
    let line = format!("dataset: {} states, dead Layer-M neurons {:?}", ds.len(), ds.dead_neurons());
    run.dataset = Some(ds);
    Ok(line)
}

fn distill(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    let (policy_path, plot_path) = (run.dir.join("magnets.json"), run.dir.join("distill_fit.png"));
    let opts = stages::distill::DistillOptions {
        modified: run.modified(),
        env: &run.id,
        dataset: need(&run.dataset, "dataset"),
        cfg: &run.cfg.magnets,
        seed: run.seed,
        cost_limit: run.cfg.ppo.enforced_cost_limit(),
        policy_path: Some(&policy_path),
        plot_path: Some(&plot_path),
    };
    let (d, magnets) = stages::distill::run(&opts, progress)?;
    let k = run.cfg.magnets.magnet_size;
    let r2: Vec<f64> = d.fits.iter().map(|f| (f.val_r2 * 1e4).round() / 1e4).collect();
    let fidelity = match (d.agreement, d.mean_abs_error) {
        (Some(a), _) => format!("agreement {a:.4}"),
        (None, Some(e)) => format!("mean |difference| of the action means {e:.4}"),
        (None, None) => String::new(),
    };
    let mut line = format!("distill: {} MAGNets of {k}x{k}, validation R² {r2:?}, {fidelity}", d.live.len());
    if let Some(kept) = d.dagger_kept {
        line += &format!(
            " (DAgger: kept round {kept} of {}, 0 = before DAgger; +{} states)",
            d.dagger_selection.len() - 1,
            d.dagger_rows
        );
    }
    run.distilled = Some((d, magnets));
    run.plots.push("distill_fit.png".into());
    Ok(line)
}

/// The MAGNets policy's return (the trained policies' were measured as they finished).
fn evaluate(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    let r_mag = report_return(run.magnets(), &run.id, run.cfg, progress)?;
    let (r_orig, r_mod) = (need(&run.r_original, "train_original"), need(&run.r_modified, "train_modified"));
    let line = format!(
        "evaluate: original {}, modified {}, MAGNets {}",
        r_orig.describe(),
        r_mod.describe(),
        r_mag.describe()
    );
    run.check_threshold("magnets", &r_mag, progress);
    run.r_magnets = Some(r_mag);
    Ok(line)
}

fn verify(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    let grid = &run.cfg.verify.grid;
    let grid_of = |policy: &PolicyFile, name: &str| -> Result<GridReport, StageError> {
        let max_boxes = run.cfg.verify.max_boxes_for(policy.kind == PolicyKind::Magnets);
        let method = Method::Exact(ExactOptions { max_boxes, ..ExactOptions::default() });
        let out = run.dir.join(format!("{name}.json"));
        let opts = GridOptions { policy, grid, method, shard: None, out: &out };
        Ok(stages::verify::grid(&opts, progress)?.report)
    };
    let v_mag = grid_of(run.magnets(), "verify_magnets")?;
    let v_orig = grid_of(run.original(), "verify_original")?;
    let line = format!(
        "verify ({} hypercubes, exact): MAGNets {:.2} s ({} exact), original {:.2} s ({} exact)",
        grid.len(),
        v_mag.seconds,
        v_mag.exact_cubes,
        v_orig.seconds,
        v_orig.exact_cubes
    );
    run.plots.extend(["verify_magnets.png".to_string(), "verify_original.png".to_string()]);
    run.verified = Some([v_mag, v_orig]);
    Ok(line)
}

/// The env's default closed-loop property on the MAGNets policy, within the pipeline's budget.
fn reach(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    let Some(cfg) = run.cfg.reach.clone() else {
        return Ok("reach: skipped (no dynamics over boxes for this env)".into());
    };
    let cfg = crate::config::ReachConfig { budget_s: cfg.pipeline_budget_s, ..cfg };
    let (policy, out_dir) = (run.dir.join("magnets.json"), run.dir.join("reach"));
    let opts =
        stages::reach::ReachOptions { env: &run.id, policy: &policy, cfg: &cfg, seed: run.seed, out_dir: &out_dir };
    let done = stages::reach::run(&opts, progress)?;
    let r = &done.report;
    run.reached = Some(ReachSummary {
        answer: r.answer.clone(),
        proved_steps: r.proved_steps,
        steps: cfg.steps,
        goal_reached_by: r.goal_reached_by,
        failed_step: r.failed_step,
        counterexample_step: r.counterexample.as_ref().map(|c| c.step),
        seconds: r.seconds,
        report: "reach/reach.json".into(),
    });
    run.plots.push("reach/reach.png".into());
    Ok(format!("reach (MAGNets): {}", r.summary()))
}

/// Export both policies in every format and the rounded MAGNets programs; profile on the AVR.
fn export(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    let spec = crate::envs::make(&run.id)?.spec().clone();
    let [v_mag, v_orig] = need(&run.verified, "verify");
    let input = |policy, report| ExportInput {
        policy,
        names: spec.observation_names.clone(),
        observation_space: spec.observation_space.clone(),
        grid: Some(run.cfg.verify.grid.clone()),
        report: Some(report),
        decimals: None,
        c_tables: false,
    };
    let (mag_in, orig_in) = (input(run.magnets(), v_mag), input(run.original(), v_orig));
    let (d_mag, d_orig, d_round) = ("export", "export/original", "export/rounded");
    let export_to = |input: ExportInput, formats: &[Format], dir: &str, rounded: Option<usize>| {
        let out = run.dir.join(dir);
        let opts = stages::export::ExportOptions { input, formats, out: &out, rounded_episodes: rounded };
        stages::export::run(&opts, progress)
    };
    let mag_out = export_to(input(run.magnets(), v_mag), &Format::ALL, d_mag, None)?.exported;
    let orig_out = export_to(input(run.original(), v_orig), &Format::ALL, d_orig, None)?.exported;
    let decimals = run.cfg.export.decimals;
    let rounded = ExportInput { decimals: Some(decimals), ..input(run.magnets(), v_mag) };
    let programs = [Format::Python, Format::C, Format::Rust];
    let r_round =
        export_to(rounded, &programs, d_round, Some(run.cfg.report.episodes))?.rounded_return.expect("asked for");
    let [avr_magnets, avr_original, avr_original_tables] = if run.cfg.export.avr_profile {
        let avr = run.dir.join("export/avr");
        let tables = ExportInput { c_tables: true, ..input(run.original(), v_orig) };
        [(&mag_in, "magnets"), (&orig_in, "original"), (&tables, "original_tables")]
            .map(|(input, name)| stages::profile::run(input, &avr.join(name), progress))
    } else {
        let off = || Ok(ProfileOutcome::Skipped("AVR profile off ([export] avr_profile = false)".into()));
        [off(), off(), off()]
    };
    let vnn = mag_out.vnnlib.clone().expect("every format includes VNN-LIB");
    let summary = ExportSummary {
        dir: d_mag.into(),
        dir_original: d_orig.into(),
        dir_rounded: d_round.into(),
        decimals,
        return_magnets_rounded: (&r_round).into(),
        multiplies_magnets: mag_out.multiplies,
        multiplies_original: orig_out.multiplies,
        vnnlib_files: vnn.files,
        vnnlib_claimed_unsat: vnn.claimed_unsat,
        avr_magnets: avr_magnets?,
        avr_original: avr_original?,
        avr_original_tables: avr_original_tables?,
    };
    let line = format!(
        "export into {}: MAGNets rounded to {} decimals {:.2}; {}",
        summary.dir,
        summary.decimals,
        summary.return_magnets_rounded.mean,
        avr_line(&summary.avr_magnets)
    );
    run.export = Some(summary);
    Ok(line)
}

/// What the MAGNets' AVR profile says in one line.
fn avr_line(p: &ProfileOutcome) -> String {
    match p {
        ProfileOutcome::Profiled(p) => match p.cycles_mean {
            Some(cycles) => format!("MAGNets on ATmega328P {cycles:.0} cycles, {} B flash", p.policy_flash_bytes),
            None => {
                format!("MAGNets do not fit an ATmega328P as straight-line C ({} B of flash)", p.policy_flash_bytes)
            }
        },
        ProfileOutcome::Skipped(line) => line.clone(),
    }
}

/// Render the MAGNets policy's first evaluation episode into `frames/` and `episode.gif`;
/// where frames cannot be drawn, say why and go on.
fn render(run: &mut Run, progress: &dyn Progress) -> Result<String, StageError> {
    let frames_dir = run.dir.join("frames");
    if frames_dir.exists() {
        std::fs::remove_dir_all(&frames_dir).map_err(io(&frames_dir))?;
    }
    let gif = run.dir.join("episode.gif");
    let opts = stages::render::RenderOptions {
        env: &run.id,
        actor: Actor::Policy(run.magnets()),
        episodes: 1,
        seed: REPORT_SEED,
        max_frames: RENDER_MAX_FRAMES,
        frames_dir: &frames_dir,
        gif: Some(&gif),
        size: (600, 400),
        rasterizer: crate::render::frame::Choice::Auto,
    };
    let mut summary = RenderSummary {
        skipped: None,
        adapter: None,
        frames_dir: "frames".into(),
        frames: 0,
        gif: None,
        episode_return: None,
    };
    let plots = run.plots.join(", ");
    let line = match stages::render::run(&opts, progress) {
        Err(StageError::CannotRender(why)) => {
            let line = format!("render skipped: {why}; plots {plots}");
            summary.skipped = Some(why);
            line
        }
        Err(e) => return Err(e),
        Ok(r) => {
            summary.adapter = Some(r.adapter);
            summary.frames = r.frames.len();
            summary.gif = r.gif.map(|_| "episode.gif".to_string());
            summary.episode_return = r.episodes.first().map(|e| e.episode_return);
            format!(
                "render: {} frames of the MAGNets policy's first evaluation episode into frames/ and {}; plots {plots}",
                summary.frames,
                summary.gif.as_deref().unwrap_or("-")
            )
        }
    };
    run.render = Some(summary);
    Ok(line)
}

/// `summary.json` from a finished run.
fn summary(run: &Run, wall: BTreeMap<String, f64>) -> Summary {
    let m = &run.cfg.magnets;
    let (original, modified) = (run.original(), run.modified());
    let (d, magnets) = need(&run.distilled, "distill");
    let ds = need(&run.dataset, "dataset");
    let r_orig = need(&run.r_original, "train_original");
    let r_mod = need(&run.r_modified, "train_modified");
    let r_mag = need(&run.r_magnets, "evaluate");
    let [v_mag, v_orig] = need(&run.verified, "verify");
    Summary {
        env: run.id.clone(),
        seed: run.seed,
        layer_m: m.layer_m,
        magnet_size: m.magnet_size,
        dead_neurons: d.dead.clone(),
        return_original: r_orig.into(),
        return_modified: r_mod.into(),
        return_magnets: r_mag.into(),
        params_original: original.num_params(),
        params_modified: modified.num_params(),
        params_magnets: magnets.num_params(),
        bytes_original: 4 * original.num_params(),
        bytes_magnets: 4 * magnets.num_params(),
        inference_ns_original: inference_ns(original, ds),
        inference_ns_modified: inference_ns(modified, ds),
        inference_ns_magnets: inference_ns(magnets, ds),
        action_agreement: d.agreement,
        action_mean_abs_error: d.mean_abs_error,
        magnet_fits: d.fits.clone(),
        dataset_rows: ds.len(),
        dagger_rows: d.dagger_rows,
        dagger_selection_returns: d.dagger_selection.iter().map(|s| s.mean).collect(),
        dagger_selection_costs: d.dagger_selection.iter().filter_map(|s| s.cost).collect(),
        train_steps_original: run.trained_original.steps,
        train_steps_modified: run.trained_modified.steps,
        train_attempt_original: run.trained_original.attempt,
        train_attempt_modified: run.trained_modified.attempt,
        imitation: run.imitation.clone(),
        wall_s: wall,
        verify_cubes: run.cfg.verify.grid.len(),
        verify_s_magnets: v_mag.seconds,
        verify_s_original: v_orig.seconds,
        verify_exact_cubes_magnets: v_mag.exact_cubes,
        verify_exact_cubes_original: v_orig.exact_cubes,
        reach: run.reached.clone(),
        export: need(&run.export, "export").clone(),
        render: need(&run.render, "render").clone(),
        plots: run.plots.clone(),
        reward_threshold: run.threshold,
        below_threshold: run.below_threshold.clone(),
    }
}
