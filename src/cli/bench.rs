//! `magnets bench envs` and `magnets bench search`: quick throughput and search-quality checks.

use super::progress::Bars;
use anyhow::{bail, Context, Result};
use clap::Subcommand;
use magnets::envs::{self, throughput};
use magnets::progress::Progress;
use magnets::verify::bayesopt::BayesOptOptions;
use magnets::verify::search_compare::{compare, ReferenceFile, SearchComparison};
use std::path::PathBuf;

/// Quick throughput checks.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Steps per second with random actions and autoreset: one env on one thread, then a
    /// VecEnv on all threads (set RAYON_NUM_THREADS to change their number).
    Envs {
        /// Env id or alias; all envs when left out.
        #[arg(long)]
        env: Option<String>,
        /// Number of envs in the VecEnv.
        #[arg(long, default_value_t = 1024)]
        num_envs: usize,
        /// Seconds per measurement.
        #[arg(long, default_value_t = 1.0)]
        seconds: f64,
        /// Print one JSON line per measurement instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// How often random sampling and BayesOpt find the true max (and min) of a network over a
    /// box on the same budget, against exact extremes (default: the big-M MILP cases of
    /// tests/fixtures/verify_milp.json, built into the binary).
    Search {
        /// Reference cases: {"cases": [{"net", "box", "outputs": [{"min", "max"}]}]}; without it
        /// the built-in copy of tests/fixtures/verify_milp.json, wherever the command runs.
        #[arg(long)]
        cases: Option<PathBuf>,
        /// Evaluations per extreme, one comparison per budget.
        #[arg(long, value_delimiter = ',', default_value = "25,50,100")]
        budget: Vec<usize>,
        /// BayesOpt kernel: matern52 or rbf.
        #[arg(long, default_value = "matern52")]
        kernel: String,
        /// A found value counts when within tol * max(1, |true|) of the true extreme.
        #[arg(long, default_value_t = 1e-3)]
        tol: f64,
        /// Print one JSON line per budget instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Time VIPER's CART fit on a dataset ({"dim", "n_classes", "states": [...], "labels":
    /// [...]}, as benches/python/cart_vs_sklearn.py writes it): the median of `repeats` fits,
    /// as one JSON line.
    Cart {
        #[arg(long)]
        data: PathBuf,
        /// Largest tree depth.
        #[arg(long, default_value_t = 8)]
        depth: usize,
        /// Fits timed (the median is printed).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
}

/// Run the chosen check.
pub fn run(args: Args) -> Result<()> {
    match args.command {
        Command::Envs { env, num_envs, seconds, json } => bench_envs(env, num_envs, seconds, json),
        Command::Search { cases, budget, kernel, tol, json } => bench_search(&cases, &budget, &kernel, tol, json),
        Command::Cart { data, depth, repeats } => bench_cart(&data, depth, repeats),
    }
}

fn bench_envs(env: Option<String>, num_envs: usize, seconds: f64, json: bool) -> Result<()> {
    if num_envs == 0 {
        bail!("--num-envs must be at least 1");
    }
    if !(seconds > 0.0 && seconds.is_finite()) {
        bail!("--seconds must be a positive number, got {seconds}");
    }
    let ids: Vec<String> = match env {
        Some(e) => vec![envs::make(&e)?.spec().id.clone()],
        None => envs::registered().iter().filter(|e| !e.is_bridged()).map(|e| e.id.to_string()).collect(),
    };
    let bars = Bars::new();
    bars.begin("bench", Some(2 * ids.len() as u64), "measurements");
    let mut results = Vec::new();
    for id in &ids {
        bars.status(&format!("{id}, 1 env"));
        results.push(throughput::single_env(id, seconds)?);
        bars.tick();
        bars.status(&format!("{id}, {num_envs} envs"));
        results.push(throughput::vec_env(id, num_envs, seconds)?);
        bars.tick();
    }
    bars.end();
    if json {
        for r in &results {
            println!("{}", serde_json::to_string(r)?);
        }
    } else {
        println!("{:<26} {:>8} {:>8} {:>14}", "env", "num_envs", "threads", "steps/s");
        for r in &results {
            println!("{:<26} {:>8} {:>8} {:>14.3e}", r.env, r.num_envs, r.threads, r.steps_per_s);
        }
    }
    Ok(())
}

/// The big-M MILP reference cases (`tests/fixtures/make_verify_milp.py`), so that
/// `bench search` runs from any directory.
const BUILT_IN_CASES: &str = include_str!("../../tests/fixtures/verify_milp.json");

fn bench_search(cases: &Option<PathBuf>, budgets: &[usize], kernel: &str, tol: f64, json: bool) -> Result<()> {
    let (text, name) = match cases {
        Some(path) => (
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?,
            path.display().to_string(),
        ),
        None => (BUILT_IN_CASES.to_string(), "the built-in tests/fixtures/verify_milp.json".to_string()),
    };
    let file: ReferenceFile =
        serde_json::from_str(&text).with_context(|| format!("{name}: not a reference-case file"))?;
    if file.cases.is_empty() || budgets.is_empty() || budgets.contains(&0) {
        bail!("bench search needs at least one case and budgets of at least 1");
    }
    let kernel = kernel.parse().map_err(|e: String| anyhow::anyhow!("--kernel: {e}"))?;
    let opts = BayesOptOptions { kernel, ..Default::default() };
    let bars = Bars::new();
    bars.begin(&format!("{} cases, budgets {budgets:?}", file.cases.len()), None, "");
    let rows = compare(&file.cases, budgets, &opts, tol);
    bars.end();
    if json {
        for r in &rows {
            println!("{}", serde_json::to_string(r)?);
        }
        return Ok(());
    }
    println!("{} cases from {}; a hit is within {tol:e} x max(1, |true|) of the exact extreme", file.cases.len(), name);
    println!("| budget | extremes | random hits | BayesOpt hits | random mean gap | BayesOpt mean gap | random s | BayesOpt s |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!("{}", search_row(r));
    }
    Ok(())
}

fn search_row(r: &SearchComparison) -> String {
    let pct = |h: usize| 100.0 * h as f64 / r.extremes as f64;
    format!(
        "| {} | {} | {} ({:.1} %) | {} ({:.1} %) | {:.2e} | {:.2e} | {:.2} | {:.2} |",
        r.budget,
        r.extremes,
        r.random_hits,
        pct(r.random_hits),
        r.bayesopt_hits,
        pct(r.bayesopt_hits),
        r.random_mean_gap,
        r.bayesopt_mean_gap,
        r.random_s,
        r.bayesopt_s
    )
}

#[derive(serde::Deserialize)]
struct CartData {
    dim: usize,
    n_classes: usize,
    states: Vec<f32>,
    labels: Vec<usize>,
}

/// `bench cart`: fit CART `repeats` times, print the median time, nodes and training accuracy.
fn bench_cart(data: &std::path::Path, depth: usize, repeats: usize) -> Result<()> {
    use magnets::baselines::cart::{fit, CartOptions, Targets};
    let text = std::fs::read_to_string(data).with_context(|| format!("reading {}", data.display()))?;
    let d: CartData = serde_json::from_str(&text).with_context(|| format!("{}: not a CART dataset", data.display()))?;
    if d.dim == 0 || d.states.len() != d.labels.len() * d.dim || d.labels.iter().any(|l| *l >= d.n_classes) {
        bail!("{}: states must be labels x dim values and labels below n_classes", data.display());
    }
    let targets = Targets::Classes { labels: &d.labels, n: d.n_classes };
    let opts = CartOptions { max_depth: depth, min_samples_leaf: 1 };
    let mut times = Vec::new();
    let mut tree = None;
    for _ in 0..repeats.max(1) {
        let t = std::time::Instant::now();
        tree = Some(fit(&d.states, d.dim, &targets, &opts));
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let tree = tree.expect("one fit");
    let mut out = vec![0.0f32; d.n_classes];
    let right = (0..d.labels.len())
        .filter(|k| {
            tree.forward(&d.states[k * d.dim..(k + 1) * d.dim], &mut out);
            magnets::policy::argmax(&out) == d.labels[*k]
        })
        .count();
    let line = serde_json::json!({
        "tool": "magnets", "states": d.labels.len(), "dim": d.dim, "depth": depth,
        "fit_s": times[times.len() / 2], "nodes": tree.num_nodes(), "leaves": tree.num_leaves(),
        "train_accuracy": right as f64 / d.labels.len() as f64,
    });
    println!("{line}");
    Ok(())
}
