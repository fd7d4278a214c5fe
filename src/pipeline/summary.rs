//! What a pipeline run reports: `summary.json` (the numbers) and `summary.md` (the tables a
//! person reads).

use crate::distill::Dataset;
use crate::export::avr::ProfileOutcome;
use crate::policy::{EvalResult, PolicyFile};
use serde::Serialize;
use std::time::Instant;

/// Mean and spread of a policy's return.
#[derive(Clone, Debug, Serialize)]
pub struct ReturnStats {
    pub mean: f64,
    pub std: f64,
    pub episodes: usize,
    pub mean_length: f64,
    /// The episodes' safety cost, mean and std (tasks with costs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_mean: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_std: Option<f64>,
}

impl From<&EvalResult> for ReturnStats {
    fn from(r: &EvalResult) -> Self {
        ReturnStats {
            mean: r.mean,
            std: r.std,
            episodes: r.episodes,
            mean_length: r.mean_length,
            cost_mean: r.cost_mean,
            cost_std: r.cost_std,
        }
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
    /// Discrete actions: the share of held-out states where MAGNets choose the modified
    /// policy's action (`null` for continuous actions).
    pub action_agreement: Option<f64>,
    /// Continuous actions: the mean |difference| of the MAGNets' and the modified policy's
    /// action means on held-out states (`null` for discrete actions).
    pub action_mean_abs_error: Option<f64>,
    pub magnet_fits: Vec<crate::distill::NeuronFit>,
    /// States of the modified policy's episodes (the dataset stage).
    pub dataset_rows: usize,
    /// States DAgger added to the dataset the kept MAGNets were fitted on (0 without DAgger).
    pub dagger_rows: usize,
    /// With DAgger (`magnets.dagger_rounds`): the MAGNets policy's return on the selection seeds
    /// after each fit (the first, then one per round); the kept fit is the best of them.
    pub dagger_selection_returns: Vec<f64>,
    /// On tasks with costs, their mean episode costs; under PPO-Lagrangian the kept fit is the
    /// best of those within `ppo.cost_limit` (`policy::Score::beats`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dagger_selection_costs: Vec<f64>,
    pub train_steps_original: u64,
    pub train_steps_modified: u64,
    /// Which attempt each trained policy comes from (0 unless `ppo.restart_at` restarted it).
    pub train_attempt_original: usize,
    pub train_attempt_modified: usize,
    /// `--teacher` runs: the teacher (reported as the original policy) and its imitation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationSummary>,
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
    /// The env's default closed-loop property on the MAGNets policy (`reach/reach.json`);
    /// absent for envs without dynamics over boxes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reach: Option<ReachSummary>,
    /// What the export stage wrote and measured.
    pub export: ExportSummary,
    /// The rendered evaluation episode of the MAGNets policy.
    pub render: RenderSummary,
    /// PNG plots of the run (run-directory-relative).
    pub plots: Vec<String>,
    /// The env's reward threshold (none for envs without one, e.g. Pendulum).
    pub reward_threshold: Option<f64>,
    /// The policies (`original`, `modified`, `magnets`) whose reported return is below the
    /// threshold; the run says so in a warning as soon as each is measured.
    pub below_threshold: Vec<String>,
}

/// The pipeline's reach stage: the answer on the MAGNets policy and where the report is.
#[derive(Clone, Debug, Serialize)]
pub struct ReachSummary {
    /// `proved`, `falsified` or `unknown`.
    pub answer: String,
    pub proved_steps: usize,
    /// The horizon asked for.
    pub steps: usize,
    pub goal_reached_by: Option<usize>,
    pub failed_step: Option<usize>,
    pub counterexample_step: Option<usize>,
    pub seconds: f64,
    pub report: String,
}

/// The render stage: the MAGNets policy's first evaluation episode as frames and a GIF.
#[derive(Clone, Debug, Serialize)]
pub struct RenderSummary {
    /// Why nothing was rendered (an env without native drawing), if so.
    pub skipped: Option<String>,
    /// What drew: the adapter wgpu used (e.g. llvmpipe), or the CPU rasterizer.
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
    pub avr_magnets: ProfileOutcome,
    pub avr_original: ProfileOutcome,
    pub avr_original_tables: ProfileOutcome,
}

/// How the modified policy learned from a teacher (`pipeline --teacher`).
#[derive(Clone, Debug, Serialize)]
pub struct ImitationSummary {
    /// The teacher's file; its return is `return_original`.
    pub teacher: String,
    /// Every DAgger round: dataset size, loss, selection return.
    pub rounds: Vec<crate::imitate::Round>,
    /// The kept round (0: fitted on the teacher's episodes alone).
    pub kept: usize,
    /// Discrete: share of dataset states where the kept student acts as the teacher; box:
    /// mean |difference| of their actions.
    pub fidelity: f64,
    /// PPO steps after imitation.
    pub finetune_steps: u64,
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

/// The summary as tables a person reads.
pub fn summary_markdown(s: &Summary) -> String {
    [
        returns_table(s),
        threshold_line(s),
        verification_lines(s),
        reach_line(s),
        export_lines(s),
        avr_table(&s.export),
        timing_lines(s),
    ]
    .concat()
}

/// A warning when a policy misses the env's threshold.
fn threshold_line(s: &Summary) -> String {
    match (s.reward_threshold, s.below_threshold.is_empty()) {
        (Some(t), false) => format!(
            "\n**Below the env's threshold {t}: {}.** A policy that does not solve the env makes the rest of this run a study of that policy.\n\n",
            s.below_threshold.join(", ")
        ),
        _ => String::new(),
    }
}

/// The three policies: return, length, size and speed.
fn returns_table(s: &Summary) -> String {
    let costs = s.return_original.cost_mean.is_some();
    let row = |name: &str, r: &ReturnStats, params: usize, ns: f64| {
        let cost = match (r.cost_mean, r.cost_std) {
            (Some(m), Some(sd)) => format!(" {m:.2} ± {sd:.2} |"),
            _ => String::new(),
        };
        format!(
            "| {name} | {:.2} ± {:.2} |{cost} {:.1} | {params} | {} | {ns:.0} |\n",
            r.mean,
            r.std,
            r.mean_length,
            4 * params
        )
    };
    let n = s.return_original.episodes;
    let (cost_head, cost_rule) = if costs { (format!(" cost ({n} episodes) |"), "---|") } else { (String::new(), "") };
    let mut md = format!(
        "# {} — seed {}, Layer-M {}, MAGNets {}x{}\n\n| policy | return ({n} episodes) |{cost_head} mean length | params | bytes (f32) | inference ns |\n|---|---|{cost_rule}---|---|---|---|\n",
        s.env, s.seed, s.layer_m, s.magnet_size, s.magnet_size
    );
    let (original, modified) = match &s.imitation {
        Some(i) => (format!("teacher ({})", i.teacher), format!("modified, imitating (Layer-M {})", s.layer_m)),
        None => ("original PPO".to_string(), format!("modified PPO (Layer-M {})", s.layer_m)),
    };
    md += &row(&original, &s.return_original, s.params_original, s.inference_ns_original);
    md += &row(&modified, &s.return_modified, s.params_modified, s.inference_ns_modified);
    let magnets = format!("MAGNets ({}x{})", s.magnet_size, s.magnet_size);
    md += &row(&magnets, &s.return_magnets, s.params_magnets, s.inference_ns_magnets);
    let fidelity = match (s.action_agreement, s.action_mean_abs_error) {
        (Some(a), _) => format!("Action agreement with the modified policy on held-out states: {a:.4}."),
        (None, Some(e)) => {
            format!("Mean |difference| of the action means from the modified policy's on held-out states: {e:.4}.")
        }
        (None, None) => String::new(),
    };
    md += &format!("\nDead Layer-M neurons: {:?}. {fidelity}\n", s.dead_neurons);
    md += &format!(
        "MAGNets inference is {:.1}x faster and {:.1}x smaller than the {}.\n",
        s.inference_ns_original / s.inference_ns_magnets,
        s.params_original as f64 / s.params_magnets as f64,
        original_name(s)
    );
    md
}

/// What the run calls the policy it started from: the original policy, or the teacher.
fn original_name(s: &Summary) -> &'static str {
    if s.imitation.is_some() {
        "teacher"
    } else {
        "original policy"
    }
}

/// Exact verification of the grid, MAGNets against the original policy.
fn verification_lines(s: &Summary) -> String {
    let speedup = s.verify_s_original / s.verify_s_magnets.max(1e-9);
    let ratio = if speedup >= 1.0 { format!("{speedup:.0}x faster") } else { format!("{:.1}x slower", 1.0 / speedup) };
    format!(
        "Exact verification of the {}-hypercube grid: MAGNets {:.2} s ({} cubes exact), {} {:.2} s ({} cubes exact): {ratio}.\n",
        s.verify_cubes,
        s.verify_s_magnets,
        s.verify_exact_cubes_magnets,
        if s.imitation.is_some() { "teacher" } else { "original" },
        s.verify_s_original,
        s.verify_exact_cubes_original,
    )
}

/// The closed-loop property's answer on the MAGNets policy.
fn reach_line(s: &Summary) -> String {
    let Some(r) = &s.reach else { return String::new() };
    let what = match (r.answer.as_str(), r.goal_reached_by, r.counterexample_step) {
        ("proved", Some(g), _) => format!("proved: every branch reaches the goal by step {g}"),
        ("proved", None, _) => format!("proved for {} of {} steps", r.proved_steps, r.steps),
        ("falsified", _, Some(t)) => format!("falsified: a simulated trajectory breaks it at step {t}"),
        _ => format!(
            "unknown: proved for {} of {} steps (the over-approximation failed at step {})",
            r.proved_steps,
            r.steps,
            r.failed_step.map_or("?".into(), |t| t.to_string())
        ),
    };
    format!(
        "Closed-loop property (the env's [reach]) on the MAGNets policy: {what}, {:.1} s ({}).\n",
        r.seconds, r.report
    )
}

/// Where the exported files are and what the rounded program returns.
fn export_lines(s: &Summary) -> String {
    let e = &s.export;
    format!(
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
    )
}

fn avr_row(name: &str, p: &ProfileOutcome) -> String {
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

/// The three ATmega328P profiles.
fn avr_table(e: &ExportSummary) -> String {
    let mut md = "\n| ATmega328P @ 16 MHz | cycles per decision | flash bytes | RAM bytes (static + stack) | fits an Uno |\n|---|---|---|---|---|\n".to_string();
    md += &avr_row("MAGNets (straight-line C)", &e.avr_magnets);
    md += &avr_row("original (straight-line C)", &e.avr_original);
    md += &avr_row("original (weight tables in flash)", &e.avr_original_tables);
    md
}

/// Seconds per stage, the rendered episode and the plots.
fn timing_lines(s: &Summary) -> String {
    let mut md = "\n| stage | seconds |\n|---|---|\n".to_string();
    for (k, v) in &s.wall_s {
        md += &format!("| {k} | {v:.1} |\n");
    }
    md += &match &s.render.skipped {
        Some(why) => format!("\nRender skipped: {why}.\n"),
        None => format!(
            "\nRendered the MAGNets policy's first evaluation episode ({} frames, return {:.2}) on {}: {}/frame_0000.png ..., {}.\n",
            s.render.frames,
            s.render.episode_return.unwrap_or(f64::NAN),
            s.render.adapter.as_deref().unwrap_or("?"),
            s.render.frames_dir,
            s.render.gif.as_deref().unwrap_or("-")
        ),
    };
    md + &format!("Plots: {}.\n", s.plots.join(", "))
}
