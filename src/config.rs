//! Run configuration: per-env defaults from `assets/<alias>.toml` (compiled in), overridden
//! key by key by a user's TOML file; the resolved config is written into the run directory.

use crate::distill::MagnetsConfig;
use crate::envs::{resolve_id, EnvError};
use crate::ppo::PpoConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything configurable about a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub ppo: PpoConfig,
    pub magnets: MagnetsConfig,
    pub verify: VerifyConfig,
    #[serde(default)]
    pub export: ExportConfig,
    /// How the pipeline measures what it reports (`[report]`).
    #[serde(default)]
    pub report: ReportConfig,
    /// Closed-loop reachability (`[reach]`): the env's default property and the tube's
    /// settings; envs without dynamics over boxes have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach: Option<ReachConfig>,
    /// How `pipeline --teacher` trains the modified policy from a teacher (`[imitation]`).
    #[serde(default)]
    pub imitation: crate::imitate::ImitationConfig,
    /// How `magnets baseline viper` fits its trees (`[viper]`).
    #[serde(default)]
    pub viper: crate::baselines::ViperConfig,
    /// How `magnets baseline pirl` searches its programs (`[pirl]`).
    #[serde(default)]
    pub pirl: crate::baselines::PirlConfig,
    /// Env options (`[env]`), as Gymnasium's `make` takes them, e.g. LunarLander's
    /// `enable_wind = true`, `gravity = -5.0`; they become part of the env id
    /// (`LunarLander-v3:enable_wind=true,gravity=-5`, see `RunConfig::env_id`).
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub env: toml::Table,
}

/// What the pipeline reports on (`[report]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportConfig {
    /// Episodes per reported return (from `seeds::REPORT_SEED`): 100 by default; the safety
    /// tasks report on 1000, where a 100-episode mean cost has a standard error of 2-4 against
    /// a limit of 25.
    pub episodes: usize,
}

impl Default for ReportConfig {
    fn default() -> Self {
        ReportConfig { episodes: 100 }
    }
}

/// Export settings (`[export]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportConfig {
    /// Decimals of the rounded programs the pipeline writes beside the exact ones (the paper
    /// prints its programs with 2); their return is measured too.
    pub decimals: u32,
    /// Profile the C programs on the ATmega328P (needs avr-gcc and simavr; skipped without).
    pub avr_profile: bool,
}

impl Default for ExportConfig {
    fn default() -> Self {
        ExportConfig { decimals: 2, avr_profile: true }
    }
}

/// Closed-loop reachability settings (`[reach]`): the default property (`init`, `safe`,
/// `goal` as `"lo:hi,..."` over the env's state; `inf` allowed in `safe` and `goal`) and how
/// the tube is computed (see `reach::ReachSettings`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachConfig {
    pub init: String,
    #[serde(default)]
    pub safe: Option<String>,
    /// The first step the safe set applies to (0: every step, the initial box included).
    #[serde(default)]
    pub safe_from: usize,
    #[serde(default)]
    pub goal: Option<String>,
    pub steps: usize,
    pub split: usize,
    pub resolution: Vec<f64>,
    pub refine_depth: usize,
    pub max_boxes: usize,
    pub max_init_boxes: usize,
    pub budget_s: f64,
    /// The time budget of the pipeline's reach stage (it runs on every `pipeline` call).
    pub pipeline_budget_s: f64,
    pub report_boxes: usize,
    /// Initial states simulated (counterexample search and drawn trajectories).
    pub simulations: usize,
    /// Search an invariant for all time first (`--invariant`).
    #[serde(default)]
    pub invariant: bool,
    /// Cells per dimension of the invariant's grid, and the region's margin around the
    /// simulated states (a fraction of their span per dimension).
    pub invariant_cells: usize,
    pub invariant_pad: f64,
    /// Boxes the exact verifier may bound per action decision.
    pub action_max_boxes: usize,
}

/// Verification settings (`[verify]`): the grid of hypercubes and the exact method's budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerifyConfig {
    pub grid: crate::verify::grid::Grid,
    /// Boxes the exact method bounds per extreme of each cube before it settles for a sound,
    /// not exact, range.
    pub max_boxes: usize,
    /// The same budget for MAGNets policies (default: `max_boxes`): they are small enough that
    /// a larger budget closes cubes an original policy's grid could not afford to.
    #[serde(default)]
    pub magnets_max_boxes: Option<usize>,
    /// The `bayesopt` method's settings (`[verify.bayesopt]`: budget, initial, kernel, candidates).
    #[serde(default)]
    pub bayesopt: crate::verify::bayesopt::BayesOptOptions,
}

impl VerifyConfig {
    /// The exact method's budget per extreme for a MAGNets policy (`magnets`) or any other.
    pub fn max_boxes_for(&self, magnets: bool) -> usize {
        if magnets {
            self.magnets_max_boxes.unwrap_or(self.max_boxes)
        } else {
            self.max_boxes
        }
    }
}

/// A config that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{path}: {msg}")]
    Invalid { path: String, msg: String },
}

/// Overlay `over` onto `base`, table by table.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

impl RunConfig {
    /// `env` with the `[env]` options appended (`Id:key=value,...`); `env` itself may carry
    /// options already, which the table's override.
    pub fn env_id(&self, env: &str) -> String {
        if self.env.is_empty() {
            return env.to_string();
        }
        let (base, given) = crate::envs::split_id(env);
        let mut pairs: Vec<(String, String)> = given
            .split(',')
            .filter_map(|p| p.split_once('=').map(|(k, v)| (k.trim().to_string(), v.trim().to_string())))
            .filter(|(k, _)| !self.env.contains_key(k))
            .collect();
        for (k, v) in &self.env {
            let v = match v {
                toml::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            pairs.push((k.clone(), v));
        }
        let opts: Vec<String> = pairs.into_iter().map(|(k, v)| format!("{k}={v}")).collect();
        format!("{base}:{}", opts.join(","))
    }

    /// The defaults of `env`, with `overrides` (a TOML file) applied on top.
    pub fn load(env: &str, overrides: Option<&Path>) -> Result<Self, ConfigError> {
        let entry = resolve_id(env)?;
        let asset = format!("assets/{}.toml", entry.alias);
        let mut table: toml::Table = toml::from_str(entry.defaults)
            .map_err(|e| ConfigError::Invalid { path: asset.clone(), msg: e.to_string() })?;
        let mut source = asset;
        if let Some(p) = overrides {
            source = p.display().to_string();
            let user = std::fs::read_to_string(p).map_err(|e| ConfigError::Io { path: source.clone(), cause: e })?;
            let user: toml::Table =
                toml::from_str(&user).map_err(|e| ConfigError::Invalid { path: source.clone(), msg: e.to_string() })?;
            merge(&mut table, user);
        }
        let cfg: RunConfig = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
            ConfigError::Invalid { path: source.clone(), msg: e.message().to_string() }
        })?;
        cfg.ppo.validate().map_err(|msg| ConfigError::Invalid { path: source.clone(), msg })?;
        cfg.magnets.validate().map_err(|msg| ConfigError::Invalid { path: source.clone(), msg })?;
        cfg.imitation.validate().map_err(|msg| ConfigError::Invalid { path: source.clone(), msg })?;
        if cfg.report.episodes == 0 {
            let msg = "report.episodes must be at least 1".to_string();
            return Err(ConfigError::Invalid { path: source, msg });
        }
        // an env without a default grid (a generic `gym:<Id>`) gets one from the user's config
        if !cfg.verify.grid.axes.is_empty() {
            let dims = crate::envs::make(env)?.spec().obs_dim();
            cfg.verify
                .grid
                .validate(dims)
                .map_err(|msg| ConfigError::Invalid { path: source, msg: format!("verify.{msg}") })?;
        }
        Ok(cfg)
    }

    /// The config as TOML, as written into run directories.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("config serializes")
    }
}
