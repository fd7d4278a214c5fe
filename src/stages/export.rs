//! The export stage: a policy as programs (Python, C, Rust) and for verification tools (ONNX,
//! NNet, VNN-LIB), and, with rounded constants, the rounded policy's return.

use super::StageError;
use crate::config::RunConfig;
use crate::envs::{BoxSpace, Space};
use crate::export::program::round_policy;
use crate::export::{export, ExportInput, Exported, Format};
use crate::policy::{evaluate, read_net_file, EvalResult, NetFile, PolicyFile, PolicyKind, PolicyNet};
use crate::progress::Progress;
use crate::verify::grid::{Grid, GridReport};
use std::path::Path;

/// What is exported: a policy with the names of its inputs and their domain.
pub struct Subject {
    pub policy: PolicyFile,
    /// One name per state component: the env's observation names, or `x0, x1, ...`.
    pub names: Vec<String>,
    /// The input domain: the env's observation space, or what a bare network's file declares.
    pub observation_space: BoxSpace,
    /// Whether the policy belongs to a registered env (bare networks do not).
    pub is_env: bool,
}

impl Subject {
    /// A policy file of an env (checked against it), or a bare network (NNet, ONNX, network
    /// JSON) taken as a discrete policy over inputs `x0, x1, ...` — or, with `env`, as a
    /// policy of that env (its outputs the logits or action means; sizes checked).
    pub fn read(path: &Path, env: Option<&str>) -> Result<Subject, StageError> {
        if let Some(env) = env {
            let (policy, spec) = PolicyFile::load_for(path, env)?;
            return Ok(Subject {
                policy,
                names: spec.observation_names,
                observation_space: spec.observation_space,
                is_env: true,
            });
        }
        let (net, space) = match read_net_file(path)? {
            NetFile::Policy(p) => {
                let spec = crate::envs::make(&p.env)?.spec().clone();
                p.check_env(&spec, &path.display().to_string())?;
                return Ok(Subject {
                    policy: p,
                    names: spec.observation_names,
                    observation_space: spec.observation_space,
                    is_env: true,
                });
            }
            NetFile::Net { net, domain } => (net, domain),
        };
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("network").to_string();
        let policy = PolicyFile {
            env: name,
            kind: PolicyKind::Original,
            action_space: Space::Discrete(net.out_dim()),
            layer_m: None,
            net: PolicyNet::Relu(net),
            log_std: None,
            live_neurons: None,
        };
        let names = (0..policy.in_dim()).map(|i| format!("x{i}")).collect();
        Ok(Subject { policy, names, observation_space: space, is_env: false })
    }

    /// The formats an export writes when none are asked for: a decision tree's programs
    /// (`TREE_FORMATS`: a tree is no network for ONNX, NNet or VNN-LIB); every format for an
    /// env's policy or a network with a grid report; every format but VNN-LIB for a bare
    /// network (its properties need a grid). The second value says why VNN-LIB was left out.
    pub fn default_formats(&self, has_report: bool) -> (Vec<Format>, Option<String>) {
        if matches!(self.policy.net, PolicyNet::Tree(_)) {
            (crate::export::TREE_FORMATS.to_vec(), None)
        } else if self.is_env || has_report {
            (Format::ALL.to_vec(), None)
        } else {
            let why = "a bare network: no VNN-LIB properties without a grid (--env ENV, or --verify verify.json)";
            (Format::ALL.into_iter().filter(|f| *f != Format::Vnnlib).collect(), Some(why.into()))
        }
    }

    /// The grid of VNN-LIB properties: the report's, else (for an env's policy) the env's
    /// default or the one in `grid_file`; `None` when no VNN-LIB is written.
    pub fn vnnlib_grid(
        &self,
        formats: &[Format],
        report: Option<&GridReport>,
        grid_file: Option<&Path>,
    ) -> Result<Option<Grid>, StageError> {
        Ok(match (report, self.is_env, formats.contains(&Format::Vnnlib)) {
            (Some(r), _, _) => Some(r.grid.clone()),
            (None, true, true) => Some(RunConfig::load(&self.policy.env, grid_file)?.verify.grid),
            (None, false, true) => {
                return Err(StageError::Invalid(
                    "--format vnnlib of a bare network needs --verify verify.json (for its grid)".into(),
                ))
            }
            _ => None,
        })
    }
}

/// An export and what to measure besides.
pub struct ExportOptions<'a> {
    pub input: ExportInput<'a>,
    pub formats: &'a [Format],
    pub out: &'a Path,
    /// With `input.decimals`: the return of the rounded policy over this many episodes from
    /// `seeds::REPORT_SEED` (an env's policy only).
    pub rounded_episodes: Option<usize>,
}

/// What the export stage wrote and measured.
pub struct ExportOutput {
    pub exported: Exported,
    /// The rounded policy's return, when asked for.
    pub rounded_return: Option<EvalResult>,
}

/// Export; then measure the rounded policy if asked.
pub fn run(opts: &ExportOptions, progress: &dyn Progress) -> Result<ExportOutput, StageError> {
    progress.begin("export", None, "files");
    let exported = export(&opts.input, opts.formats, opts.out);
    progress.end();
    let exported = exported?;
    let rounded_return = match (opts.input.decimals, opts.rounded_episodes) {
        (Some(d), Some(episodes)) => {
            if episodes == 0 {
                return Err(StageError::Invalid("--episodes must be at least 1".into()));
            }
            let policy = opts.input.policy;
            let rounded = round_policy(policy, d);
            Some(evaluate(&rounded, &policy.env, episodes, crate::seeds::REPORT_SEED)?)
        }
        _ => None,
    };
    Ok(ExportOutput { exported, rounded_return })
}
