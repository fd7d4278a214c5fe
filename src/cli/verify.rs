//! `magnets verify`: `grid` (a policy over every hypercube of its env's grid, or one slice),
//! `box` (any network over one box) and `merge` (the slices into the whole report). Today's
//! spellings keep working: `verify <ENV> --policy FILE ...` is `verify grid`, and
//! `verify --net FILE --box ...` is `verify box`; `vnnlib` (or `verify --net FILE --vnnlib
//! PROP`) decides a VNN-LIB property the way VNN-COMP asks.

use super::progress::Bars;
use anyhow::{bail, Result};
use clap::Subcommand;
use magnets::config::RunConfig;
use magnets::envs::Space;
use magnets::policy::{read_net_file, PolicyFile};
use magnets::stages::property::PropertyOptions;
use magnets::stages::verify::{self, GridOptions, MethodChoice};
use magnets::verify::grid::{GridReport, Shard};
use magnets::verify::input_split::SplitRule;
use magnets::verify::parse_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Output ranges of a policy over every hypercube of the env's grid (`verify grid`, or
/// `verify <ENV> --policy FILE`), of any network over one box (`verify box`, or `verify --net
/// FILE --box "lo:hi,..."`), or the join of a grid's slices (`verify merge`).
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    short: ShortForm,
}

#[derive(Subcommand)]
enum Command {
    /// Ranges of every output of a policy over every hypercube of its env's grid (writes
    /// verify.json and its heatmap verify.png), or over one slice of it (--shard K/N).
    Grid(GridArgs),
    /// Ranges of every output of any network (NNet, ONNX, policy or network JSON) over one
    /// box: prints {"outputs": [{"min", "max", "argmin", "argmax", "exact"}]}.
    Box(BoxArgs),
    /// Join the slice reports of one grid (from --shard K/N) into the whole report and its
    /// heatmap; a missing or doubled hypercube is an error.
    Merge(MergeArgs),
    /// Decide a VNN-LIB property on a network: is there an input in the property's box whose
    /// outputs satisfy its output constraints? Writes VNN-COMP's result (sat and the
    /// counterexample, unsat, timeout or unknown).
    Vnnlib(VnnlibArgs),
}

#[derive(clap::Args)]
struct VnnlibArgs {
    /// Network file: ONNX (.onnx, .onnx.gz), NNet, a policy JSON, or a network JSON.
    #[arg(long)]
    net: PathBuf,
    /// The property (.vnnlib, .vnnlib.gz).
    #[arg(long)]
    vnnlib: PathBuf,
    /// Seconds for the whole run, reading the files included (answer `timeout` after them).
    #[arg(long, allow_hyphen_values = true)]
    timeout: Option<f64>,
    /// The result file (default: printed on standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Boxes the branch and bound may bound per objective before answering `unknown`.
    #[arg(long, default_value_t = magnets::stages::property::DEFAULT_MAX_BOXES)]
    max_boxes: usize,
    /// How input splitting (disjuncts of at most 8 inputs) splits a box: look-ahead (bound both
    /// halves on every input, keep the best), smear (the input the linear bound varies most
    /// along) or adaptive (look ahead while it picks other inputs than smear would).
    #[arg(long, default_value = "adaptive")]
    split_rule: SplitRule,
}

/// How ranges are computed.
#[derive(clap::Args, Clone)]
struct MethodArgs {
    /// random (uniform samples, a lower estimate), bayesopt (Gaussian-process Bayesian
    /// optimization, a lower estimate) or exact (sound bounds, closed by branch and bound).
    #[arg(long, default_value = "exact")]
    method: String,
    /// Samples of the random method.
    #[arg(long, default_value_t = verify::DEFAULT_SAMPLES)]
    samples: usize,
    /// Evaluations per extreme of the bayesopt method (default: the env's
    /// verify.bayesopt.budget, 50 for one box).
    #[arg(long)]
    budget: Option<usize>,
    /// Kernel of the bayesopt method: matern52 or rbf.
    #[arg(long)]
    kernel: Option<String>,
    /// Exact method: input splitting only (no ReLU branch and bound by linear programs).
    #[arg(long)]
    no_relu_split: bool,
    /// Boxes the exact method may bound per extreme, and ten linear programs per box
    /// besides (default: 200000 for one box; on a grid the env's verify.max_boxes per cube, or
    /// verify.magnets_max_boxes for a MAGNets policy where the env sets it).
    #[arg(long)]
    max_boxes: Option<usize>,
}

impl MethodArgs {
    fn choice(&self) -> MethodChoice {
        MethodChoice {
            name: self.method.clone(),
            samples: self.samples,
            budget: self.budget,
            kernel: self.kernel.clone(),
            relu_split: !self.no_relu_split,
        }
    }
}

#[derive(clap::Args)]
struct GridArgs {
    /// Env id or alias: its grid is `[verify.grid]` of assets/<env>.toml (or --grid).
    env: String,
    /// Policy JSON file.
    #[arg(long)]
    policy: PathBuf,
    /// A TOML file with [verify] keys (grid, max_boxes) overriding the env's defaults.
    #[arg(long)]
    grid: Option<PathBuf>,
    /// The report (the heatmap goes beside it, .png).
    #[arg(long, default_value = "verify.json")]
    out: PathBuf,
    /// Verify only slice K of N equal slices of the grid (0 <= K < N), e.g. one task of a
    /// Slurm array (--array=0-(N-1)); join the reports with `verify merge`.
    #[arg(long)]
    shard: Option<String>,
    #[command(flatten)]
    method: MethodArgs,
}

#[derive(clap::Args)]
struct BoxArgs {
    /// Network file: NNet (.nnet), ONNX (.onnx), a policy JSON, or a network JSON.
    #[arg(long)]
    net: PathBuf,
    /// The box, "lo:hi,lo:hi,..." (one pair per input).
    #[arg(long = "box", allow_hyphen_values = true)]
    bx: String,
    #[command(flatten)]
    method: MethodArgs,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// The slice reports to join.
    files: Vec<PathBuf>,
    /// The whole report (the heatmap goes beside it, .png).
    #[arg(long, default_value = "verify.json")]
    out: PathBuf,
}

/// The short form: `<ENV> --policy FILE` (a grid) or `--net FILE --box ...` (one box).
#[derive(clap::Args)]
struct ShortForm {
    /// Env id or alias (a grid, as `verify grid`).
    env: Option<String>,
    /// Policy JSON file (a grid).
    #[arg(long)]
    policy: Option<PathBuf>,
    /// A TOML file with [verify] keys overriding the env's defaults (a grid).
    #[arg(long)]
    grid: Option<PathBuf>,
    /// Output file: a grid's report (default verify.json), or a property's result (default:
    /// standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Verify only slice K of N of the grid (0 <= K < N).
    #[arg(long)]
    shard: Option<String>,
    /// Network file for one box (as `verify box`).
    #[arg(long)]
    net: Option<PathBuf>,
    /// The box, "lo:hi,lo:hi,...". Not with --vnnlib: a property states its own input box.
    #[arg(long = "box", allow_hyphen_values = true, conflicts_with = "vnnlib")]
    bx: Option<String>,
    /// A VNN-LIB property to decide on --net (as `verify vnnlib`).
    #[arg(long)]
    vnnlib: Option<PathBuf>,
    /// Seconds for the whole property run (with --vnnlib).
    #[arg(long, allow_hyphen_values = true)]
    timeout: Option<f64>,
    /// How input splitting splits a box (with --vnnlib): adaptive, look-ahead or smear (as
    /// `verify vnnlib`).
    #[arg(long, default_value = "adaptive")]
    split_rule: SplitRule,
    #[command(flatten)]
    method: MethodArgs,
}

/// Run the chosen form.
pub fn run(args: Args) -> Result<()> {
    let started = Instant::now();
    match args.command {
        Some(Command::Grid(g)) => grid(g),
        Some(Command::Box(b)) => one_box(b),
        Some(Command::Merge(m)) => merge(&m.files, &m.out),
        Some(Command::Vnnlib(v)) => property(v, started),
        None => {
            let s = args.short;
            match (s.env, s.net) {
                (Some(env), None) => {
                    let policy = s.policy.ok_or_else(|| anyhow::anyhow!("verify <ENV> needs --policy FILE"))?;
                    let out = s.out.unwrap_or_else(|| PathBuf::from("verify.json"));
                    grid(GridArgs { env, policy, grid: s.grid, out, shard: s.shard, method: s.method })
                }
                (None, Some(net)) if s.vnnlib.is_some() => {
                    let max_boxes = s.method.max_boxes.unwrap_or(magnets::stages::property::DEFAULT_MAX_BOXES);
                    let v = VnnlibArgs {
                        net,
                        vnnlib: s.vnnlib.expect("checked"),
                        timeout: s.timeout,
                        out: s.out,
                        max_boxes,
                        split_rule: s.split_rule,
                    };
                    property(v, started)
                }
                (None, Some(net)) => {
                    let bx = s.bx.ok_or_else(|| anyhow::anyhow!("verify --net needs --box \"lo:hi,...\""))?;
                    one_box(BoxArgs { net, bx, method: s.method })
                }
                _ => bail!(
                    "verify takes <ENV> --policy FILE (a grid), --net FILE --box \"lo:hi,...\" (one box) or --net FILE --vnnlib PROP (a property), or a subcommand: grid, box, merge, vnnlib"
                ),
            }
        }
    }
}

fn grid(a: GridArgs) -> Result<()> {
    let (policy, spec) = PolicyFile::load_for(&a.policy, &a.env)?;
    let cfg = RunConfig::load(&a.env, a.grid.as_deref())?;
    let budget = cfg.verify.max_boxes_for(policy.kind == magnets::policy::PolicyKind::Magnets);
    let method = a.method.choice().method(cfg.verify.bayesopt, a.method.max_boxes.unwrap_or(budget))?;
    let g = &cfg.verify.grid;
    let shard = a.shard.as_deref().map(|s| Shard::parse(s, g.len())).transpose().map_err(anyhow::Error::msg)?;
    let opts = GridOptions { policy: &policy, grid: g, method, shard, out: &a.out };
    let done = verify::grid(&opts, &Bars::new())?;
    if let Some(png) = &done.heatmap {
        eprintln!("heatmap: {}", png.display());
    }
    let what = match shard {
        Some(s) => format!("shard {}/{} (cubes {}..{} of {})", s.k, s.n, s.start, s.end, g.len()),
        None => format!("{} hypercubes", g.len()),
    };
    let r = &done.report;
    println!(
        "{}: {what} in {:.2} s, {} with every range exact; {}",
        spec.id,
        r.seconds,
        r.exact_cubes,
        a.out.display()
    );
    if let Space::Discrete(n) = policy.action_space {
        print_action_sets(r, n);
    }
    Ok(())
}

/// How many cubes allow how many actions.
fn print_action_sets(r: &GridReport, n: usize) {
    let count = |sizes: &mut dyn Iterator<Item = usize>| {
        let mut hist = vec![0usize; n + 1];
        sizes.for_each(|k| hist[k] += 1);
        hist[1..].to_vec()
    };
    let overlap = count(&mut r.cubes.iter().map(|c| c.actions.len()));
    println!("cubes by number of possible actions (the paper's overlap rule): {overlap:?}");
    if r.cubes.iter().any(|c| !c.argmax_actions.is_empty()) {
        let exact = count(&mut r.cubes.iter().map(|c| c.argmax_actions.len()));
        let shown = r.cubes.iter().filter(|c| c.argmax_exact).count();
        println!(
            "cubes by number of actions that are the argmax somewhere (exact): {exact:?}; {shown} cubes fully shown by witnesses"
        );
    }
}

fn one_box(a: BoxArgs) -> Result<()> {
    let net = read_net_file(&a.net)?.into_net("verify --net")?;
    let bx = parse_box(&a.bx).map_err(anyhow::Error::msg)?;
    let method =
        a.method.choice().method(Default::default(), a.method.max_boxes.unwrap_or(verify::ONE_BOX_MAX_BOXES))?;
    let ranges = verify::one_box(&net, &bx, method)?;
    println!("{}", serde_json::json!({ "outputs": ranges }));
    Ok(())
}

fn property(a: VnnlibArgs, started: Instant) -> Result<()> {
    let deadline = magnets::stages::property::deadline(started, a.timeout, "--timeout")?;
    let opts = PropertyOptions {
        net: &a.net,
        property: &a.vnnlib,
        deadline,
        max_boxes: a.max_boxes,
        split_rule: a.split_rule,
        out: a.out.as_deref(),
    };
    let done = magnets::stages::property::run(&opts)?;
    if a.out.is_none() {
        print!("{}", done.text);
    }
    let boxes = match done.decided.boxes {
        0 => String::new(),
        b => format!("; {b} boxes bounded"),
    };
    eprintln!(
        "{}: {} in {:.3} s ({}; {} disjunct{}{boxes})",
        a.vnnlib.display(),
        done.decided.answer.word(),
        started.elapsed().as_secs_f64(),
        done.decided.how,
        done.disjuncts,
        if done.disjuncts == 1 { "" } else { "s" }
    );
    Ok(())
}

fn merge(files: &[PathBuf], out: &Path) -> Result<()> {
    let done = verify::merge(files, out)?;
    if let Some(png) = &done.heatmap {
        eprintln!("heatmap: {}", png.display());
    }
    let r = &done.report;
    println!(
        "{}: {} reports merged into {} hypercubes ({:.2} s of verification in all, {} with every range exact); {}",
        r.env,
        files.len(),
        r.cubes.len(),
        r.seconds,
        r.exact_cubes,
        out.display()
    );
    Ok(())
}
