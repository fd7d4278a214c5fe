//! The end-to-end run: train the original and the modified policy, collect the dataset,
//! distil MAGNets, evaluate all three, and write the run directory with its summary.

use crate::atomic_file::write_atomic;
use crate::config::RunConfig;
use crate::envs::resolve_id;
use crate::magnets::{collect, distill, magnets_policy, Dataset, Distilled, MagnetsConfig};
use crate::policy::{evaluate, EvalResult, PolicyFile};
use crate::ppo::{train_to_dir, TrainedRun};
use crate::verify::grid::{verify_policy, Method};
use crate::verify::ExactOptions;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// First reset seed of the 100 evaluation episodes (disjoint from the dataset's seeds).
pub const EVAL_SEED: u64 = 1_000_000;
/// Evaluation episodes per policy.
pub const EVAL_EPISODES: usize = 100;

/// Mean and spread of a policy's return.
#[derive(Clone, Debug, Serialize)]
pub struct ReturnStats {
    pub mean: f64,
    pub std: f64,
    pub episodes: usize,
    pub mean_length: f64,
}

impl From<&EvalResult> for ReturnStats {
    fn from(r: &EvalResult) -> Self {
        ReturnStats { mean: r.mean, std: r.std, episodes: r.episodes, mean_length: r.mean_length }
    }
}

/// `summary.json` of a run.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub env: String,
    pub seed: u64,
    pub layer_m: usize,
    pub magnet_size: usize,
    pub dead_neurons: Vec<usize>,
    pub return_original: ReturnStats,
    pub return_modified: ReturnStats,
    pub return_magnets: ReturnStats,
    pub params_original: usize,
    pub params_modified: usize,
    pub params_magnets: usize,
    pub bytes_original: usize,
    pub bytes_magnets: usize,
    pub inference_ns_original: f64,
    pub inference_ns_modified: f64,
    pub inference_ns_magnets: f64,
    /// Share of held-out states where MAGNets choose the modified policy's action
    /// (discrete), or mean |difference| of the action means (continuous).
    pub action_agreement: f64,
    pub magnet_fits: Vec<crate::magnets::NeuronFit>,
    pub dataset_rows: usize,
    pub train_steps_original: u64,
    pub train_steps_modified: u64,
    /// Seconds per stage.
    pub wall_s: std::collections::BTreeMap<String, f64>,
    /// Hypercubes of the env's verification grid.
    pub verify_cubes: usize,
    /// Seconds to verify the grid exactly on the MAGNets and on the original policy.
    pub verify_s_magnets: f64,
    pub verify_s_original: f64,
    /// Cubes where every range closed within tolerance.
    pub verify_exact_cubes_magnets: usize,
    pub verify_exact_cubes_original: usize,
    /// What the export stage wrote and measured.
    pub export: ExportSummary,
    /// The rendered evaluation episode of the MAGNets policy.
    pub render: RenderSummary,
    /// PNG plots of the run (run-directory-relative).
    pub plots: Vec<String>,
    /// Stages of the method the pipeline does not run because they are not built (empty now;
    /// kept so that scripts reading it keep working). BayesOpt ranges are
    /// `magnets verify --method bayesopt`, compared with random in `magnets bench search`.
    pub stages_not_built: Vec<String>,
}

/// The render stage: the MAGNets policy's first evaluation episode as frames and a GIF.
#[derive(Clone, Debug, Serialize)]
pub struct RenderSummary {
    /// Why nothing was rendered (no graphics adapter), if so.
    pub skipped: Option<String>,
    /// The adapter wgpu used, e.g. llvmpipe.
    pub adapter: Option<String>,
    pub frames_dir: String,
    pub frames: usize,
    pub gif: Option<String>,
    pub episode_return: Option<f64>,
}

/// The export stage: where the files are, the rounded program's return, the edge profile.
#[derive(Clone, Debug, Serialize)]
pub struct ExportSummary {
    /// Run-directory-relative folder of the MAGNets policy's files (all formats).
    pub dir: String,
    /// Folder of the original policy's files.
    pub dir_original: String,
    /// Folder of the MAGNets programs with rounded constants.
    pub dir_rounded: String,
    pub decimals: u32,
    /// Return of the MAGNets policy with its constants rounded to `decimals`.
    pub return_magnets_rounded: ReturnStats,
    /// Multiplications per decision of the straight-line programs.
    pub multiplies_magnets: usize,
    pub multiplies_original: usize,
    /// VNN-LIB properties written for the MAGNets policy and those we claim unsat.
    pub vnnlib_files: usize,
    pub vnnlib_claimed_unsat: usize,
    /// ATmega328P profiles: MAGNets straight-line, original straight-line (as exported), and
    /// the original as weight tables in flash (the way it can fit).
    pub avr_magnets: crate::export::avr::ProfileOutcome,
    pub avr_original: crate::export::avr::ProfileOutcome,
    pub avr_original_tables: crate::export::avr::ProfileOutcome,
}

/// What can go wrong in the pipeline.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error(transparent)]
    Env(#[from] crate::envs::EnvError),
    #[error(transparent)]
    Ppo(#[from] crate::ppo::PpoError),
    #[error(transparent)]
    Dataset(#[from] crate::magnets::dataset::DatasetError),
    #[error(transparent)]
    Distill(#[from] crate::magnets::distill::DistillError),
    #[error(transparent)]
    Policy(#[from] crate::policy::PolicyError),
    #[error(transparent)]
    Export(#[from] crate::export::ExportError),
    #[error("render: {0}")]
    Render(String),
    #[error("{0}")]
    Config(String),
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
}

/// Median single-state inference time in ns over states of `ds`.
pub fn inference_ns(policy: &PolicyFile, ds: &Dataset) -> f64 {
    let mut runner = policy.runner();
    let n = ds.len().max(1);
    let sd = ds.state_dim;
    let mut per_call: Vec<f64> = (0..101)
        .map(|rep| {
            let start = Instant::now();
            let mut acc = 0.0f32;
            for j in 0..1000 {
                let r = (rep * 1000 + j) % n;
                acc += runner.outputs(&ds.states[r * sd..(r + 1) * sd])[0];
            }
            std::hint::black_box(acc);
            start.elapsed().as_nanos() as f64 / 1000.0
        })
        .collect();
    per_call.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    per_call[per_call.len() / 2]
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> PipelineError + '_ {
    move |cause| PipelineError::Io { path: path.display().to_string(), cause }
}

/// Train a PPO policy (Layer-M `layer_m`, 0 for none) with the run's settings into `dir`.
fn train_stage(id: &str, cfg: &RunConfig, layer_m: usize, seed: u64, dir: &Path) -> Result<TrainedRun, PipelineError> {
    let mut c = cfg.clone();
    c.ppo.layer_m = layer_m;
    Ok(train_to_dir(id, &c, seed, dir, true, false, None)?)
}

/// Distil `modified` on `ds` with a progress bar; returns the distillation and its policy file.
fn distill_stage(
    modified: &PolicyFile,
    ds: &Dataset,
    m: &MagnetsConfig,
    seed: u64,
) -> Result<(Distilled, PolicyFile), PipelineError> {
    let bar = indicatif::ProgressBar::new(m.epochs as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("distill {bar:30} {pos}/{len} epochs  {msg}").expect("template"),
    );
    let d = distill(modified, ds, m, seed, |_, loss| {
        bar.inc(1);
        bar.set_message(format!("mse {loss:.3e}"));
    })?;
    bar.finish_and_clear();
    let p = magnets_policy(modified, &d);
    Ok((d, p))
}

/// One cell of a sweep: a Layer-M size and a MAGNet size.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    pub layer_m: usize,
    pub magnet_size: usize,
    pub dead_neurons: Vec<usize>,
    pub return_modified: ReturnStats,
    pub return_magnets: ReturnStats,
    pub params_magnets: usize,
}

/// The sweep's result: the original policy's return and one row per (Layer-M, MAGNet size).
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    pub env: String,
    pub seed: u64,
    pub return_original: ReturnStats,
    pub rows: Vec<SweepRow>,
}

/// Train the original policy once, a modified policy per Layer-M size, distil each into every
/// MAGNet size, evaluate all; write `sweep.json` and `sweep.md` (the paper's Tables 7-8 shape).
pub fn sweep(
    env: &str,
    cfg: &RunConfig,
    seed: u64,
    dir: &Path,
    layer_ms: &[usize],
    sizes: &[usize],
    mut log: impl FnMut(&str),
) -> Result<Sweep, PipelineError> {
    let full_id = crate::envs::make(env)?.spec().id.clone();
    let id = full_id.as_str();
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let original = train_stage(id, cfg, 0, seed, &dir.join("train-original"))?;
    let r_orig = evaluate(&original.policy, id, EVAL_EPISODES, EVAL_SEED)?;
    log(&format!("original: {:.2}", r_orig.mean));
    let mut rows = Vec::new();
    for &lm in layer_ms {
        let modified = train_stage(id, cfg, lm, seed, &dir.join(format!("train-modified-m{lm}")))?;
        let r_mod = evaluate(&modified.policy, id, EVAL_EPISODES, EVAL_SEED)?;
        let mut m = cfg.magnets.clone();
        m.layer_m = lm;
        let ds = collect(&modified.policy, id, m.episodes_deterministic, m.episodes_stochastic, seed)?;
        for &k in sizes {
            m.magnet_size = k;
            let (d, policy) = distill_stage(&modified.policy, &ds, &m, seed)?;
            policy.save(&dir.join(format!("magnets-m{lm}-k{k}.json")))?;
            let r_mag = evaluate(&policy, id, EVAL_EPISODES, EVAL_SEED)?;
            log(&format!("Layer-M {lm}, MAGNets {k}x{k}: modified {:.2}, MAGNets {:.2}", r_mod.mean, r_mag.mean));
            rows.push(SweepRow {
                layer_m: lm,
                magnet_size: k,
                dead_neurons: d.dead.clone(),
                return_modified: (&r_mod).into(),
                return_magnets: (&r_mag).into(),
                params_magnets: policy.num_params(),
            });
        }
    }
    let sweep = Sweep { env: id.to_string(), seed, return_original: (&r_orig).into(), rows };
    let json_path = dir.join("sweep.json");
    write_atomic(&json_path, serde_json::to_string_pretty(&sweep).expect("sweep serializes").as_bytes())
        .map_err(io(&json_path))?;
    let md_path = dir.join("sweep.md");
    write_atomic(&md_path, sweep_markdown(&sweep).as_bytes()).map_err(io(&md_path))?;
    Ok(sweep)
}

/// The sweep as a table: Layer-M size, MAGNets size, return of PPO (modified), return of MAGNets.
pub fn sweep_markdown(s: &Sweep) -> String {
    let mut md = format!(
        "# {} — seed {}; original PPO {:.2} ± {:.2}\n\n| Layer-M size | MAGNets size | return PPO (modified) | return MAGNets | MAGNets params | dead neurons |\n|---|---|---|---|---|---|\n",
        s.env, s.seed, s.return_original.mean, s.return_original.std
    );
    for r in &s.rows {
        md += &format!(
            "| {} | {}x{} | {:.2} ± {:.2} | {:.2} ± {:.2} | {} | {:?} |\n",
            r.layer_m,
            r.magnet_size,
            r.magnet_size,
            r.return_modified.mean,
            r.return_modified.std,
            r.return_magnets.mean,
            r.return_magnets.std,
            r.params_magnets,
            r.dead_neurons
        );
    }
    md
}

/// Run everything for `env` into `dir`, reporting each finished stage through `log`.
pub fn run(
    env: &str,
    cfg: &RunConfig,
    seed: u64,
    dir: &Path,
    mut log: impl FnMut(&str),
) -> Result<Summary, PipelineError> {
    resolve_id(env)?;
    if cfg.verify.grid.axes.is_empty() {
        return Err(PipelineError::Config(format!(
            "{env} has no default verification grid; give one as [verify.grid] in --config FILE"
        )));
    }
    // the env's own id: Gymnasium's plus any options (`LunarLander-v3:enable_wind=true`)
    let full_id = crate::envs::make(env)?.spec().id.clone();
    let id = full_id.as_str();
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let cfg_path = dir.join("config.toml");
    write_atomic(&cfg_path, cfg.to_toml().as_bytes()).map_err(io(&cfg_path))?;
    let mut wall = std::collections::BTreeMap::new();

    let t = Instant::now();
    let original = train_stage(id, cfg, 0, seed, &dir.join("train-original"))?;
    original.policy.save(&dir.join("original.json"))?;
    wall.insert("train_original".to_string(), t.elapsed().as_secs_f64());
    log(&format!("train original: {} steps in {:.1} s", original.steps, t.elapsed().as_secs_f64()));

    let t = Instant::now();
    let modified = train_stage(id, cfg, cfg.magnets.layer_m, seed, &dir.join("train-modified"))?;
    modified.policy.save(&dir.join("modified.json"))?;
    wall.insert("train_modified".to_string(), t.elapsed().as_secs_f64());
    log(&format!(
        "train modified (Layer-M {}): {} steps in {:.1} s",
        cfg.magnets.layer_m,
        modified.steps,
        t.elapsed().as_secs_f64()
    ));

    let curve = dir.join("reward_curve.png");
    let runs = [
        ("original", crate::ppo::run::read_return_curve(&dir.join("train-original/metrics.csv"))?),
        ("modified", crate::ppo::run::read_return_curve(&dir.join("train-modified/metrics.csv"))?),
    ];
    crate::render::plots::reward_curve(&curve, id, &runs).map_err(io(&curve))?;

    let t = Instant::now();
    let m = &cfg.magnets;
    let ds = collect(&modified.policy, id, m.episodes_deterministic, m.episodes_stochastic, seed)?;
    wall.insert("dataset".to_string(), t.elapsed().as_secs_f64());
    log(&format!("dataset: {} states, dead Layer-M neurons {:?}", ds.len(), ds.dead_neurons()));

    let t = Instant::now();
    let (d, magnets) = distill_stage(&modified.policy, &ds, m, seed)?;
    magnets.save(&dir.join("magnets.json"))?;
    wall.insert("distill".to_string(), t.elapsed().as_secs_f64());
    log(&format!(
        "distill: {} MAGNets of {}x{}, validation R² {:?}, agreement {:.4}",
        d.live.len(),
        m.magnet_size,
        m.magnet_size,
        d.fits.iter().map(|f| (f.val_r2 * 1e4).round() / 1e4).collect::<Vec<_>>(),
        d.agreement
    ));

    let t = Instant::now();
    let r_orig = evaluate(&original.policy, id, EVAL_EPISODES, EVAL_SEED)?;
    let r_mod = evaluate(&modified.policy, id, EVAL_EPISODES, EVAL_SEED)?;
    let r_mag = evaluate(&magnets, id, EVAL_EPISODES, EVAL_SEED)?;
    wall.insert("evaluate".to_string(), t.elapsed().as_secs_f64());
    log(&format!("evaluate: original {:.2}, modified {:.2}, MAGNets {:.2}", r_orig.mean, r_mod.mean, r_mag.mean));

    let t = Instant::now();
    let grid = &cfg.verify.grid;
    let method = Method::Exact(ExactOptions { max_boxes: cfg.verify.max_boxes, ..ExactOptions::default() });
    let bar = |what: &str| {
        let b = indicatif::ProgressBar::new(grid.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "verify {what} {{bar:30}} {{pos}}/{{len}} hypercubes {{elapsed}}"
            ))
            .expect("template"),
        );
        b
    };
    let b = bar("MAGNets");
    let v_mag = verify_policy(&magnets, grid, method, &|| b.inc(1));
    b.finish_and_clear();
    v_mag.save(&dir.join("verify_magnets.json")).map_err(io(&dir.join("verify_magnets.json")))?;
    let b = bar("original");
    let v_orig = verify_policy(&original.policy, grid, method, &|| b.inc(1));
    b.finish_and_clear();
    v_orig.save(&dir.join("verify_original.json")).map_err(io(&dir.join("verify_original.json")))?;
    wall.insert("verify".to_string(), t.elapsed().as_secs_f64());
    log(&format!(
        "verify ({} hypercubes, exact): MAGNets {:.2} s ({} exact), original {:.2} s ({} exact)",
        grid.len(),
        v_mag.seconds,
        v_mag.exact_cubes,
        v_orig.seconds,
        v_orig.exact_cubes
    ));

    let t = Instant::now();
    let export = export_stage(id, cfg, dir, &original.policy, &magnets, &v_mag, &v_orig)?;
    wall.insert("export".to_string(), t.elapsed().as_secs_f64());
    let avr_line = match &export.avr_magnets {
        crate::export::avr::ProfileOutcome::Profiled(p) => match p.cycles_mean {
            Some(cycles) => format!("MAGNets on ATmega328P {cycles:.0} cycles, {} B flash", p.policy_flash_bytes),
            None => {
                format!("MAGNets do not fit an ATmega328P as straight-line C ({} B of flash)", p.policy_flash_bytes)
            }
        },
        crate::export::avr::ProfileOutcome::Skipped(line) => line.clone(),
    };
    log(&format!(
        "export into {}: MAGNets rounded to {} decimals {:.2}; {avr_line}",
        export.dir, export.decimals, export.return_magnets_rounded.mean
    ));

    let t = Instant::now();
    let spec = crate::envs::make(id)?.spec().clone();
    let mut plots = vec!["reward_curve.png".to_string()];
    for (name, report, policy) in
        [("verify_magnets.png", &v_mag, &magnets), ("verify_original.png", &v_orig, &original.policy)]
    {
        let p = dir.join(name);
        crate::render::heatmap::verify_heatmap(&p, report, &policy.action_space, &spec.observation_names)
            .map_err(io(&p))?;
        plots.push(name.to_string());
    }
    let fit = dir.join("distill_fit.png");
    crate::render::heatmap::distill_fit(&fit, id, &d.fits).map_err(io(&fit))?;
    plots.push("distill_fit.png".to_string());
    let render = render_stage(id, dir, &magnets)?;
    wall.insert("render".to_string(), t.elapsed().as_secs_f64());
    match &render.skipped {
        Some(why) => log(&format!("render skipped: {why}; plots {}", plots.join(", "))),
        None => log(&format!(
            "render: {} frames of the MAGNets policy's first evaluation episode into {}/ and {}; plots {}",
            render.frames,
            render.frames_dir,
            render.gif.as_deref().unwrap_or("-"),
            plots.join(", ")
        )),
    }

    let summary = Summary {
        env: id.to_string(),
        seed,
        layer_m: m.layer_m,
        magnet_size: m.magnet_size,
        dead_neurons: d.dead.clone(),
        return_original: (&r_orig).into(),
        return_modified: (&r_mod).into(),
        return_magnets: (&r_mag).into(),
        params_original: original.policy.num_params(),
        params_modified: modified.policy.num_params(),
        params_magnets: magnets.num_params(),
        bytes_original: 4 * original.policy.num_params(),
        bytes_magnets: 4 * magnets.num_params(),
        inference_ns_original: inference_ns(&original.policy, &ds),
        inference_ns_modified: inference_ns(&modified.policy, &ds),
        inference_ns_magnets: inference_ns(&magnets, &ds),
        action_agreement: d.agreement,
        magnet_fits: d.fits.clone(),
        dataset_rows: ds.len(),
        train_steps_original: original.steps,
        train_steps_modified: modified.steps,
        wall_s: wall,
        verify_cubes: grid.len(),
        verify_s_magnets: v_mag.seconds,
        verify_s_original: v_orig.seconds,
        verify_exact_cubes_magnets: v_mag.exact_cubes,
        verify_exact_cubes_original: v_orig.exact_cubes,
        export,
        render,
        plots,
        stages_not_built: Vec::new(),
    };
    let json_path = dir.join("summary.json");
    write_atomic(&json_path, serde_json::to_string_pretty(&summary).expect("summary serializes").as_bytes())
        .map_err(io(&json_path))?;
    let md_path = dir.join("summary.md");
    write_atomic(&md_path, summary_markdown(&summary).as_bytes()).map_err(io(&md_path))?;
    Ok(summary)
}

/// Most frames the pipeline renders of one episode.
pub const RENDER_MAX_FRAMES: usize = 1000;

/// Render the MAGNets policy's first evaluation episode into `frames/` and `episode.gif`;
/// without a graphics adapter, say why and go on.
fn render_stage(id: &str, dir: &Path, magnets: &PolicyFile) -> Result<RenderSummary, PipelineError> {
    use crate::policy::Actor;
    use crate::render::episode::{render_episode, Recorder};
    let frames_dir = dir.join("frames");
    let none = |why: String| RenderSummary {
        skipped: Some(why),
        adapter: None,
        frames_dir: "frames".into(),
        frames: 0,
        gif: None,
        episode_return: None,
    };
    if !crate::envs::make(id)?.has_scene() {
        return Ok(none(format!("{id} is bridged from Gymnasium and has no native drawing")));
    }
    let mut renderer = match crate::render::gpu::Renderer::new(600, 400) {
        Ok(r) => r,
        Err(e) => return Ok(none(e.to_string())),
    };
    if frames_dir.exists() {
        std::fs::remove_dir_all(&frames_dir).map_err(io(&frames_dir))?;
    }
    let mut env = crate::envs::make(id)?;
    let gif_path = dir.join("episode.gif");
    let mut rec = Recorder::new(&frames_dir, 600, 400, env.render_fps(), Some(&gif_path)).map_err(render_err)?;
    let bar = indicatif::ProgressBar::new(env.spec().max_episode_steps.unwrap_or(1000) as u64 + 1);
    bar.set_style(indicatif::ProgressStyle::with_template("render {bar:30} {pos}/{len} frames").expect("template"));
    let r = render_episode(
        &mut renderer,
        env.as_mut(),
        Actor::Policy(magnets),
        EVAL_SEED,
        RENDER_MAX_FRAMES,
        &mut rec,
        |n| bar.set_position(n as u64),
    )
    .map_err(render_err)?;
    bar.finish_and_clear();
    let frames = rec.files.len();
    let gif = rec.finish().map_err(render_err)?.map(|_| "episode.gif".to_string());
    Ok(RenderSummary {
        skipped: None,
        adapter: Some(renderer.adapter.clone()),
        frames_dir: "frames".into(),
        frames,
        gif,
        episode_return: Some(r.episode_return),
    })
}

fn render_err(e: crate::render::episode::EpisodeError) -> PipelineError {
    PipelineError::Render(e.to_string())
}

/// Export both policies in every format, the rounded MAGNets programs, and the AVR profiles.
fn export_stage(
    id: &str,
    cfg: &RunConfig,
    dir: &Path,
    original: &PolicyFile,
    magnets: &PolicyFile,
    v_mag: &crate::verify::grid::GridReport,
    v_orig: &crate::verify::grid::GridReport,
) -> Result<ExportSummary, PipelineError> {
    use crate::export::{export, profile_avr, ExportInput, Format};
    let spec = crate::envs::make(id)?.spec().clone();
    let input = |policy, report| ExportInput {
        policy,
        names: spec.observation_names.clone(),
        observation_space: spec.observation_space.clone(),
        grid: Some(cfg.verify.grid.clone()),
        report: Some(report),
        decimals: None,
        c_tables: false,
    };
    let (mag_in, orig_in) = (input(magnets, v_mag), input(original, v_orig));
    let (d_mag, d_orig, d_round) = ("export", "export/original", "export/rounded");
    let mag_out = export(&mag_in, &Format::ALL, &dir.join(d_mag))?;
    let orig_out = export(&orig_in, &Format::ALL, &dir.join(d_orig))?;
    let d = cfg.export.decimals;
    let rounded_in = ExportInput { decimals: Some(d), ..input(magnets, v_mag) };
    export(&rounded_in, &[Format::Python, Format::C, Format::Rust], &dir.join(d_round))?;
    let rounded = crate::export::program::round_policy(magnets, d);
    let r_round = evaluate(&rounded, id, EVAL_EPISODES, EVAL_SEED)?;
    let vnn = mag_out.vnnlib.clone().expect("every format includes VNN-LIB");
    let skipped =
        || crate::export::avr::ProfileOutcome::Skipped("AVR profile off ([export] avr_profile = false)".into());
    let (avr_m, avr_o, avr_t) = if cfg.export.avr_profile {
        let avr = dir.join("export/avr");
        (
            profile_avr(&mag_in, &avr.join("magnets"), 0)?,
            profile_avr(&orig_in, &avr.join("original"), 0)?,
            profile_avr(&ExportInput { c_tables: true, ..input(original, v_orig) }, &avr.join("original_tables"), 0)?,
        )
    } else {
        (skipped(), skipped(), skipped())
    };
    Ok(ExportSummary {
        dir: d_mag.into(),
        dir_original: d_orig.into(),
        dir_rounded: d_round.into(),
        decimals: d,
        return_magnets_rounded: (&r_round).into(),
        multiplies_magnets: mag_out.program.num_multiplies(),
        multiplies_original: orig_out.program.num_multiplies(),
        vnnlib_files: vnn.files,
        vnnlib_claimed_unsat: vnn.claimed_unsat,
        avr_magnets: avr_m,
        avr_original: avr_o,
        avr_original_tables: avr_t,
    })
}

fn avr_row(name: &str, p: &crate::export::avr::ProfileOutcome) -> String {
    use crate::export::avr::ProfileOutcome;
    match p {
        ProfileOutcome::Skipped(line) => format!("| {name} | {line} | | | |\n"),
        ProfileOutcome::Profiled(p) => {
            let cyc = match (p.cycles_mean, p.microseconds_mean) {
                (Some(c), Some(us)) => format!("{c:.0} ({us:.0} µs)"),
                _ => p.note.clone().unwrap_or_else(|| "-".into()),
            };
            format!(
                "| {name} | {cyc} | {} | {} | {} |\n",
                p.policy_flash_bytes,
                p.policy_static_ram_bytes + p.policy_stack_bytes,
                if p.fits_uno { "yes" } else { "no" }
            )
        }
    }
}

/// The summary as a table a person reads.
pub fn summary_markdown(s: &Summary) -> String {
    let row = |name: &str, r: &ReturnStats, params: usize, ns: f64| {
        format!(
            "| {name} | {:.2} ± {:.2} | {:.1} | {params} | {} | {ns:.0} |\n",
            r.mean,
            r.std,
            r.mean_length,
            4 * params
        )
    };
    let mut md = format!(
        "# {} — seed {}, Layer-M {}, MAGNets {}x{}\n\n| policy | return (100 episodes) | mean length | params | bytes (f32) | inference ns |\n|---|---|---|---|---|---|\n",
        s.env, s.seed, s.layer_m, s.magnet_size, s.magnet_size
    );
    md += &row("original PPO", &s.return_original, s.params_original, s.inference_ns_original);
    md += &row(
        &format!("modified PPO (Layer-M {})", s.layer_m),
        &s.return_modified,
        s.params_modified,
        s.inference_ns_modified,
    );
    md += &row(
        &format!("MAGNets ({}x{})", s.magnet_size, s.magnet_size),
        &s.return_magnets,
        s.params_magnets,
        s.inference_ns_magnets,
    );
    md += &format!(
        "\nDead Layer-M neurons: {:?}. Action agreement with the modified policy on held-out states: {:.4}.\n",
        s.dead_neurons, s.action_agreement
    );
    md += &format!(
        "MAGNets inference is {:.1}x faster and {:.1}x smaller than the original policy.\n",
        s.inference_ns_original / s.inference_ns_magnets,
        s.params_original as f64 / s.params_magnets as f64
    );
    let speedup = s.verify_s_original / s.verify_s_magnets.max(1e-9);
    let ratio = if speedup >= 1.0 { format!("{speedup:.0}x faster") } else { format!("{:.1}x slower", 1.0 / speedup) };
    md += &format!(
        "Exact verification of the {}-hypercube grid: MAGNets {:.2} s ({} cubes exact), original {:.2} s ({} cubes exact): {ratio}.\n",
        s.verify_cubes,
        s.verify_s_magnets,
        s.verify_exact_cubes_magnets,
        s.verify_s_original,
        s.verify_exact_cubes_original,
    );
    let e = &s.export;
    md += &format!(
        "\nExport: {}/ (policy.py, policy.h/.c, policy.rs, policy.onnx, policy.nnet, vnnlib/: {} properties, {} claimed unsat), {}/, {}/. MAGNets rounded to {} decimals: {:.2} ± {:.2} ({} multiplications per decision; the original {}).\n",
        e.dir,
        e.vnnlib_files,
        e.vnnlib_claimed_unsat,
        e.dir_original,
        e.dir_rounded,
        e.decimals,
        e.return_magnets_rounded.mean,
        e.return_magnets_rounded.std,
        e.multiplies_magnets,
        e.multiplies_original
    );
    md += "\n| ATmega328P @ 16 MHz | cycles per decision | flash bytes | RAM bytes (static + stack) | fits an Uno |\n|---|---|---|---|---|\n";
    md += &avr_row("MAGNets (straight-line C)", &e.avr_magnets);
    md += &avr_row("original (straight-line C)", &e.avr_original);
    md += &avr_row("original (weight tables in flash)", &e.avr_original_tables);
    md += "\n| stage | seconds |\n|---|---|\n";
    for (k, v) in &s.wall_s {
        md += &format!("| {k} | {v:.1} |\n");
    }
    match &s.render.skipped {
        Some(why) => md += &format!("\nRender skipped: {why}.\n"),
        None => {
            md += &format!(
                "\nRendered the MAGNets policy's first evaluation episode ({} frames, return {:.2}) on {}: {}/frame_0000.png ..., {}.\n",
                s.render.frames,
                s.render.episode_return.unwrap_or(f64::NAN),
                s.render.adapter.as_deref().unwrap_or("?"),
                s.render.frames_dir,
                s.render.gif.as_deref().unwrap_or("-")
            )
        }
    }
    md += &format!("Plots: {}.\n", s.plots.join(", "));
    if !s.stages_not_built.is_empty() {
        md += &format!("\nNot built yet (skipped): {}.\n", s.stages_not_built.join(", "));
    }
    md
}

/// The default run directory `runs/<alias>-s<seed>`.
pub fn default_dir(alias: &str, seed: u64) -> PathBuf {
    PathBuf::from(format!("runs/{alias}-s{seed}"))
}
