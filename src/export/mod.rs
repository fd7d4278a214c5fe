//! Export: a policy as a short program (Python, C, Rust) and in the formats verification tools
//! read (ONNX, NNet, VNN-LIB); and the edge profile of the C program on an ATmega328P.
//!
//! Reads the `nn` IR only (through `PolicyFile`); nothing here trains or verifies.

pub mod avr;
pub mod c;
pub mod program;
pub mod python;
pub mod rust_src;
pub mod tools;
pub mod tree_src;
pub mod vnnlib;

use crate::atomic_file::write_atomic;
use crate::envs::{BoxSpace, Space};
use crate::policy::{PolicyFile, PolicyNet};
use crate::verify::grid::{Grid, GridReport};
use program::Program;
use std::path::{Path, PathBuf};

/// An export format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// `policy.py`: `outputs(state)` and `get_action(state)`, no dependencies.
    Python,
    /// `policy.h` + `policy.c`: C99, float32, no heap, no libm.
    C,
    /// `policy.rs`: a `no_std`-compatible module.
    Rust,
    /// `policy.onnx`: Gemm + Relu, opset 17.
    Onnx,
    /// `policy.nnet`: the Reluplex/Marabou text format.
    Nnet,
    /// `vnnlib/`: one property per hypercube and action (or output), with instances.csv.
    Vnnlib,
}

impl Format {
    /// Every format, in the order the pipeline writes them.
    pub const ALL: [Format; 6] = [Format::Python, Format::C, Format::Rust, Format::Onnx, Format::Nnet, Format::Vnnlib];

    /// The format's name on the command line (`--format python,c`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Python => "python",
            Format::C => "c",
            Format::Rust => "rust",
            Format::Onnx => "onnx",
            Format::Nnet => "nnet",
            Format::Vnnlib => "vnnlib",
        }
    }
}

impl std::str::FromStr for Format {
    type Err = String;

    /// A format by its name (case-insensitive).
    fn from_str(s: &str) -> Result<Self, String> {
        Format::ALL.into_iter().find(|f| f.name().eq_ignore_ascii_case(s.trim())).ok_or_else(|| {
            let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
            format!("unknown format '{s}'; use {}", names.join(", "))
        })
    }
}

/// What can go wrong in an export.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{0}")]
    Invalid(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ExportError + '_ {
    move |cause| ExportError::Io { path: path.display().to_string(), cause }
}

/// What an export reads besides the policy.
pub struct ExportInput<'a> {
    pub policy: &'a PolicyFile,
    /// One name per state component (the env's observation names).
    pub names: Vec<String>,
    /// The env's observation space: the NNet input domain.
    pub observation_space: BoxSpace,
    /// The hypercubes of VNN-LIB properties, and the report whose claims they state.
    pub grid: Option<Grid>,
    pub report: Option<&'a GridReport>,
    /// Round the constants of the programs (python, c, rust) to this many decimals; ONNX,
    /// NNet and VNN-LIB always carry the exact network, so that re-checks match our results.
    pub decimals: Option<u32>,
    /// Write the C program as weight tables and loops (`c::write_tables`) instead of
    /// straight-line code: for networks too big to write out on a microcontroller.
    pub c_tables: bool,
}

/// The policy the programs (python, c, rust) are written from: rounded if asked.
pub fn program_policy<'a>(input: &ExportInput<'a>) -> std::borrow::Cow<'a, PolicyFile> {
    match input.decimals {
        Some(d) => std::borrow::Cow::Owned(program::round_policy(input.policy, d)),
        None => std::borrow::Cow::Borrowed(input.policy),
    }
}

/// The straight-line program of `policy` (the input's `program_policy`).
fn program_from(input: &ExportInput, policy: &PolicyFile) -> Program {
    let mut p = program::from_policy(policy, &input.names);
    if let Some(d) = input.decimals {
        p.notes.push(format!("constants rounded to {d} decimals (the outputs differ from the trained policy's)"));
    }
    p
}

/// The straight-line program of the input (rounded if asked).
pub fn program_of(input: &ExportInput) -> Program {
    program_from(input, &program_policy(input))
}

/// What an export wrote.
#[derive(Clone, Debug)]
pub struct Exported {
    /// Files and folders written.
    pub files: Vec<PathBuf>,
    /// What the programs are (their header's first line).
    pub title: String,
    /// Multiplications in one decision (a tree's guards and leaf terms on its longest path).
    pub multiplies: usize,
    /// The straight-line program the python, c and rust files print (`None` for a tree).
    pub program: Option<Program>,
    /// Counts of the VNN-LIB properties, when written.
    pub vnnlib: Option<vnnlib::VnnlibSummary>,
}

/// The grid of the VNN-LIB properties, checked against the report whose claims they state.
fn vnnlib_grid<'a>(input: &'a ExportInput) -> Result<&'a Grid, ExportError> {
    let grid =
        input.grid.as_ref().or(input.report.map(|r| &r.grid)).ok_or_else(|| {
            ExportError::Invalid("VNN-LIB properties need a grid (the env's, or a verify.json)".into())
        })?;
    if let Some(r) = input.report {
        if r.grid != *grid {
            return Err(ExportError::Invalid("the verify.json was made on another grid".into()));
        }
        if r.env != input.policy.env || r.policy_kind != input.policy.kind {
            return Err(ExportError::Invalid(format!(
                "the verify.json is of the {} {:?} policy, not this {} {:?} one",
                r.env, r.policy_kind, input.policy.env, input.policy.kind
            )));
        }
    } else if matches!(input.policy.action_space, Space::Box(_)) {
        return Err(ExportError::Invalid("continuous properties state the reported ranges: give a verify.json".into()));
    }
    Ok(grid)
}

/// Write `formats` into `dir`. Bad inputs are found before anything is written.
pub fn export(input: &ExportInput, formats: &[Format], dir: &Path) -> Result<Exported, ExportError> {
    if let PolicyNet::Tree(_) = &input.policy.net {
        return export_tree(input, formats, dir);
    }
    let vnn_grid = if formats.contains(&Format::Vnnlib) { Some(vnnlib_grid(input)?) } else { None };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let policy = program_policy(input);
    let program = program_from(input, &policy);
    let mut written = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> Result<(), ExportError> {
        let path = dir.join(name);
        write_atomic(&path, bytes).map_err(io(&path))?;
        written.push(path);
        Ok(())
    };
    let net = input.policy.relu_net().expect("trees are exported by export_tree");
    let mut put_dir = None;
    let mut vnn_summary = None;
    for f in formats {
        match f {
            Format::Python => put("policy.py", python::write(&program).as_bytes())?,
            Format::C => {
                let (h, c) = if input.c_tables {
                    c::write_tables(&program, &policy.relu_net().expect("a network policy"))
                } else {
                    c::write(&program)
                };
                put("policy.h", h.as_bytes())?;
                put("policy.c", c.as_bytes())?;
            }
            Format::Rust => put("policy.rs", rust_src::write(&program).as_bytes())?,
            Format::Onnx => {
                let doc =
                    format!("{} (exact network; outputs: {})", program.title, outputs_doc(&input.policy.action_space));
                put(
                    "policy.onnx",
                    &crate::nn::onnx::to_bytes(&net, &doc, &format!("state: [{}]", input.names.join(", "))),
                )?;
            }
            Format::Nnet => {
                let (lo, hi) = finite_domain(&input.observation_space);
                put("policy.nnet", crate::nn::nnet::to_string(&net, &lo, &hi).as_bytes())?;
            }
            Format::Vnnlib => {
                let grid = vnn_grid.expect("checked above");
                let title = format!("{} (policy.onnx)", program.title);
                let props = vnnlib::Properties {
                    title: &title,
                    space: &input.policy.action_space,
                    n_outputs: net.out_dim(),
                    grid,
                    report: input.report,
                };
                let vdir = dir.join("vnnlib");
                vnn_summary = Some(vnnlib::write(&props, &vdir).map_err(ExportError::Invalid)?);
                put_dir = Some(vdir);
            }
        }
    }
    written.extend(put_dir);
    Ok(Exported {
        files: written,
        title: program.title.clone(),
        multiplies: program.num_multiplies(),
        program: Some(program),
        vnnlib: vnn_summary,
    })
}

/// The formats a decision tree exports to: programs (it is no network for ONNX, NNet or VNN-LIB).
pub const TREE_FORMATS: [Format; 3] = [Format::Python, Format::C, Format::Rust];

/// Export a decision-tree policy (VIPER, PIRL) as programs.
fn export_tree(input: &ExportInput, formats: &[Format], dir: &Path) -> Result<Exported, ExportError> {
    if let Some(f) = formats.iter().find(|f| !TREE_FORMATS.contains(f)) {
        return Err(ExportError::Invalid(format!(
            "{} carries a network; a decision-tree policy ({}) exports as python, c or rust",
            f.name(),
            input.policy.kind.name()
        )));
    }
    let policy = program_policy(input);
    let PolicyNet::Tree(tree) = &policy.net else { unreachable!("checked by the caller") };
    let title = format!(
        "{} {} policy: a decision tree of depth {}, {} nodes ({} leaves), {} constants",
        policy.env,
        policy.kind.name(),
        tree.depth(),
        tree.num_nodes(),
        tree.num_leaves(),
        tree.num_constants()
    );
    let notes: Vec<String> = input
        .decimals
        .map(|d| format!("constants rounded to {d} decimals (the actions can differ from the tree's)"))
        .into_iter()
        .collect();
    let src =
        tree_src::TreeSource { title: &title, notes: &notes, names: &input.names, tree, space: &policy.action_space };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut files = Vec::new();
    for f in formats {
        let texts: Vec<(&str, String)> = match f {
            Format::Python => vec![("policy.py", tree_src::python(&src))],
            Format::C => {
                let (h, c) = tree_src::c(&src);
                vec![("policy.h", h), ("policy.c", c)]
            }
            Format::Rust => vec![("policy.rs", tree_src::rust(&src))],
            _ => unreachable!("checked above"),
        };
        for (name, text) in texts {
            let path = dir.join(name);
            write_atomic(&path, text.as_bytes()).map_err(io(&path))?;
            files.push(path);
        }
    }
    Ok(Exported { files, title, multiplies: tree_multiplies(tree), program: None, vnnlib: None })
}

/// Multiplications on a tree's costliest root-to-leaf path (axis guards multiply nothing).
fn tree_multiplies(tree: &crate::nn::DecisionTree) -> usize {
    use crate::nn::{Leaf, Node};
    let mut cost = vec![0usize; tree.num_nodes()];
    let mut worst = 0;
    for (k, n) in tree.nodes().iter().enumerate() {
        match n {
            Node::Split { guard, then, otherwise } => {
                let c = cost[k] + if guard.axis_index().is_some() { 0 } else { guard.terms.len() };
                cost[*then] = c;
                cost[*otherwise] = c;
            }
            Node::Leaf(Leaf::Affine { terms, .. }) => {
                worst = worst.max(cost[k] + terms.iter().map(Vec::len).sum::<usize>())
            }
            Node::Leaf(Leaf::Action(_)) => worst = worst.max(cost[k]),
        }
    }
    worst
}

fn outputs_doc(space: &Space) -> &'static str {
    match space {
        Space::Discrete(_) => "logits, the action is their argmax",
        Space::Box(_) => "action means, the action is their clip to the action box",
    }
}

/// The observation space with infinite bounds replaced by the largest finite f32 (NNet
/// readers parse numbers, not `inf`).
pub fn finite_domain(space: &BoxSpace) -> (Vec<f32>, Vec<f32>) {
    let fin = |v: f32| v.clamp(f32::MIN, f32::MAX);
    (space.low.iter().map(|v| fin(*v)).collect(), space.high.iter().map(|v| fin(*v)).collect())
}

/// Bound of the sampling box where the observation space is unbounded (or wider than this).
pub const SAMPLE_CAP: f32 = 10.0;

/// `n` random states inside the observation space (infinite or very wide bounds capped at
/// ±`SAMPLE_CAP`), reproducible from `seed`.
pub fn sample_states(space: &BoxSpace, n: usize, seed: u64) -> Vec<Vec<f32>> {
    use rand::RngExt;
    let mut rng = crate::seeds::stream(seed, crate::seeds::EXPORT_STATES);
    (0..n)
        .map(|_| {
            space
                .low
                .iter()
                .zip(&space.high)
                .map(|(lo, hi)| {
                    let (lo, hi) = (lo.max(-SAMPLE_CAP), hi.min(SAMPLE_CAP));
                    lo + (hi - lo) * rng.random::<f32>()
                })
                .collect()
        })
        .collect()
}

/// The IR's outputs and deterministic action (discrete only) on each state.
pub fn reference_outputs(policy: &PolicyFile, states: &[Vec<f32>]) -> Vec<(Vec<f32>, Option<usize>)> {
    let mut runner = policy.runner();
    states
        .iter()
        .map(|s| {
            let out = runner.outputs(s).to_vec();
            let act = matches!(policy.action_space, Space::Discrete(_)).then(|| crate::policy::argmax(&out));
            (out, act)
        })
        .collect()
}

/// Number of states the AVR profile times.
pub const PROFILE_STATES: usize = 16;

/// Export the C program of `input` into `dir`, profile it on the ATmega328P, and write
/// `dir/profile.json`.
pub fn profile_avr(input: &ExportInput, dir: &Path, seed: u64) -> Result<avr::ProfileOutcome, ExportError> {
    if let Err(line) = avr::tools_present() {
        return Ok(avr::ProfileOutcome::Skipped(line));
    }
    let exported = export(input, &[Format::C], dir)?;
    let Some(program) = &exported.program else {
        return Ok(avr::ProfileOutcome::Skipped(
            "the AVR profile times network programs; a decision tree is none".into(),
        ));
    };
    // A lower bound on the program's flash, past which compiling (minutes for a 256 x 256
    // network, and avr-gcc's timeout) could only say that it does not fit. Weight tables hold
    // every nonzero weight as a 4-byte float. Straight-line code: the AVR has no floating-point
    // unit, so each term `w * x` is a soft-float call (a multiply, and an add into its unit; a
    // unit's first term by ±1 onto a zero bias may fold away), at least one 2-byte instruction,
    // and gcc does not roll straight-line code into loops.
    let multiplies = program.num_multiplies();
    let units: usize = program.blocks.iter().map(|b| b.units.len()).sum::<usize>() + program.outputs.len();
    let (least_flash, form, why) = if input.c_tables {
        (4 * multiplies, "as weight tables", "a 4-byte float each")
    } else {
        (2 * multiplies.saturating_sub(units), "as straight-line C", "a soft-float call each")
    };
    if least_flash > avr::FLASH_BYTES {
        let line = format!(
            "does not fit an ATmega328P {form}: {multiplies} multiplies need at least {least_flash} B of flash ({why}), {} available; not compiled",
            avr::FLASH_BYTES
        );
        return Ok(avr::ProfileOutcome::Skipped(line));
    }
    let states = sample_states(&input.observation_space, PROFILE_STATES, seed);
    let reference = reference_outputs(&program_policy(input), &states);
    let outcome = avr::profile(program, dir, &states, &reference).map_err(ExportError::Invalid)?;
    let path = dir.join("profile.json");
    write_atomic(&path, serde_json::to_string_pretty(&outcome).expect("profile serializes").as_bytes())
        .map_err(io(&path))?;
    Ok(outcome)
}
