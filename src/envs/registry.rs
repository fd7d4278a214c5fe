//! The registry: Gymnasium ids and short aliases mapped to constructors and defaults.
//!
//! Each native env declares its own entry next to its dynamics (`cartpole::ENTRY`, ...): id,
//! alias, constructor and its defaults file `assets/<alias>.toml` (which holds the verification
//! grid too). Adding an env is its file plus one line in `ENTRIES`.

use super::box_dynamics::BoxDynamics;
use super::{
    acrobot, arch_single_pendulum, bipedal_walker, cartpole, lunar_lander, mountain_car, mountain_car_continuous,
    pendulum, safety,
};
use super::{Dynamics, Env, EnvError, TimeLimited};

/// A constructor from options (`key=value` pairs, Gymnasium's `make` kwargs).
type MakeWith = fn(&[(String, String)]) -> Result<Box<dyn Env>, String>;

/// One registered env.
pub struct EnvEntry {
    /// Gymnasium id, e.g. `CartPole-v1`.
    pub id: &'static str,
    /// Short alias, e.g. `cartpole`; also the name of its defaults, `assets/<alias>.toml`.
    pub alias: &'static str,
    /// The text of `assets/<alias>.toml` (compiled in): every default of a run on this env.
    pub defaults: &'static str,
    /// Native constructor; `None` for envs bridged from Python's Gymnasium (the `gym` feature).
    make: Option<fn() -> Box<dyn Env>>,
    /// Constructor with options, for envs that take any.
    make_with: Option<MakeWith>,
    /// Its step over boxes of states (`envs/box_dynamics/`), for envs that `reach` runs on.
    box_dynamics: Option<fn() -> Box<dyn BoxDynamics>>,
}

impl EnvEntry {
    /// A native env: its id, alias, defaults and constructor (no options).
    pub(super) const fn native(
        id: &'static str,
        alias: &'static str,
        defaults: &'static str,
        make: fn() -> Box<dyn Env>,
    ) -> Self {
        EnvEntry { id, alias, defaults, make: Some(make), make_with: None, box_dynamics: None }
    }
    /// The same env taking options.
    pub(super) const fn with_options(self, make_with: MakeWith) -> Self {
        EnvEntry { make_with: Some(make_with), ..self }
    }
    /// The same env with its step over boxes (what `reach` composes with a policy).
    pub(super) const fn with_box_dynamics(self, box_dynamics: fn() -> Box<dyn BoxDynamics>) -> Self {
        EnvEntry { box_dynamics: Some(box_dynamics), ..self }
    }
    /// Its step over boxes, if it has one.
    pub fn box_dynamics(&self) -> Option<fn() -> Box<dyn BoxDynamics>> {
        self.box_dynamics
    }
    /// An env run by Python's Gymnasium through the `gym` feature's bridge.
    const fn bridged(id: &'static str, alias: &'static str, defaults: &'static str) -> Self {
        EnvEntry { id, alias, defaults, make: None, make_with: None, box_dynamics: None }
    }
    /// Whether the env runs in Python's Gymnasium through the `gym` feature's bridge.
    pub fn is_bridged(&self) -> bool {
        self.make.is_none()
    }
    /// A fresh env of this entry (`make(id)`; a bridged one needs the `gym` feature).
    pub fn make(&self) -> Result<Box<dyn Env>, EnvError> {
        make(self.id)
    }
}

/// A native env: its dynamics with Gymnasium's time limit and the shared checks.
pub(super) fn boxed<D: Dynamics>(d: D) -> Box<dyn Env> {
    Box::new(TimeLimited::new(d))
}

/// The prefix of Gymnasium ids bridged as they are: `gym:<Id>` (with the `gym` feature).
pub const GYM_PREFIX: &str = "gym:";

/// Whether `id` names a bridged Gymnasium env by the `gym:` prefix (case-insensitive).
pub fn is_gym_id(id: &str) -> bool {
    id.get(..GYM_PREFIX.len()).is_some_and(|p| p.eq_ignore_ascii_case(GYM_PREFIX))
}

/// An id split into its base and its options text: `Id:key=value,..`. A `gym:<Id>` keeps its
/// prefix, and Gymnasium's own `module:Id` form its colon: there the options are the text
/// after the last `:`, when it holds a `=`.
pub fn split_id(id: &str) -> (&str, &str) {
    if is_gym_id(id) {
        return match id.rsplit_once(':') {
            Some((base, opts)) if base.len() >= GYM_PREFIX.len() && opts.contains('=') => (base, opts),
            _ => (id, ""),
        };
    }
    id.split_once(':').unwrap_or((id, ""))
}

/// Options text `key=value,key=value` as pairs (Gymnasium's `make` kwargs).
pub(crate) fn parse_options(text: &str) -> Result<Vec<(String, String)>, String> {
    text.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let (k, v) = p.split_once('=').ok_or_else(|| format!("'{p}' is not key=value"))?;
            Ok((k.trim().to_string(), v.trim().to_string()))
        })
        .collect()
}

/// Split `"Id:key=value,key=value"` into the id and its options.
fn split_options(id: &str) -> Result<(&str, Vec<(String, String)>), String> {
    let (base, opts) = split_id(id);
    Ok((base, parse_options(opts)?))
}

static ENTRIES: &[EnvEntry] = &[
    cartpole::ENTRY,
    mountain_car::ENTRY,
    mountain_car_continuous::ENTRY,
    acrobot::ENTRY,
    pendulum::ENTRY,
    arch_single_pendulum::ENTRY,
    lunar_lander::ENTRY,
    lunar_lander::CONTINUOUS_ENTRY,
    bipedal_walker::ENTRY,
    bipedal_walker::HARDCORE_ENTRY,
    safety::POINT_GOAL0_ENTRY,
    safety::POINT_GOAL1_ENTRY,
    safety::POINT_GOAL2_ENTRY,
    safety::CAR_GOAL0_ENTRY,
    safety::CAR_GOAL1_ENTRY,
    safety::CAR_GOAL2_ENTRY,
    // MuJoCo tasks, run by Python's gymnasium through the `gym` feature
    EnvEntry::bridged("InvertedPendulum-v5", "inverted-pendulum", include_str!("../../assets/inverted-pendulum.toml")),
    EnvEntry::bridged("Hopper-v5", "hopper", include_str!("../../assets/hopper.toml")),
    EnvEntry::bridged("HalfCheetah-v5", "halfcheetah", include_str!("../../assets/halfcheetah.toml")),
    EnvEntry::bridged("Ant-v5", "ant", include_str!("../../assets/ant.toml")),
];

/// The entry `gym:<Id>` ids resolve to when `<Id>` is not registered: defaults in `assets/gym.toml`.
#[cfg(feature = "gym")]
static GYM_ENTRY: EnvEntry = EnvEntry::bridged("gym", "gym", include_str!("../../assets/gym.toml"));

/// Why a bridged env cannot be made in this build.
#[cfg(not(feature = "gym"))]
fn bridge_missing(id: &str) -> EnvError {
    EnvError::Bridge {
        env: id.to_string(),
        msg: "Gymnasium envs are bridged from Python only in a build with the `gym` feature: \
              cargo run --release --features gym -- ... (`--features mujoco` is the same; and \
              pip install \"gymnasium[mujoco]\")"
            .to_string(),
    }
}

/// Every registered env, in a stable order.
pub fn registered() -> &'static [EnvEntry] {
    ENTRIES
}

/// The entry for a Gymnasium id or alias (case-insensitive); options after `:` are ignored here.
/// A `gym:<Id>` id resolves to `<Id>`'s entry where it has one (so that it shares its defaults),
/// else to the generic `gym` entry.
pub fn resolve_id(id: &str) -> Result<&'static EnvEntry, EnvError> {
    #[cfg(feature = "gym")]
    if is_gym_id(id) {
        let request = super::gym::GymRequest::from_prefixed(id)
            .map_err(|msg| EnvError::BadOption { env: id.to_string(), msg })?;
        return Ok(find(&request.gym_id).unwrap_or(&GYM_ENTRY));
    }
    #[cfg(not(feature = "gym"))]
    if is_gym_id(id) {
        return Err(bridge_missing(id));
    }
    let id = split_id(id).0;
    find(id).ok_or_else(|| EnvError::UnknownEnv {
        id: id.to_string(),
        known: ENTRIES.iter().map(|e| format!("{} ({})", e.alias, e.id)).collect::<Vec<_>>().join(", ")
            + ", gym:<GymnasiumId> (with --features gym)",
    })
}

fn find(id: &str) -> Option<&'static EnvEntry> {
    ENTRIES.iter().find(|e| e.id.eq_ignore_ascii_case(id) || e.alias.eq_ignore_ascii_case(id))
}

/// A fresh env for a Gymnasium id or alias, with options as Gymnasium's `make` takes them:
/// `LunarLander-v3:enable_wind=true,gravity=-5`. The env's `spec().id` names its options, so a
/// policy trained on it records them and `make(policy.env)` rebuilds the same env.
/// With the `gym` feature, `gym:<Id>[:key=value,..]` and the MuJoCo aliases are bridged
/// envs run by Python's gymnasium.
pub fn make(id: &str) -> Result<Box<dyn Env>, EnvError> {
    #[cfg(feature = "gym")]
    if is_gym_id(id) {
        let request = super::gym::GymRequest::from_prefixed(id)
            .map_err(|msg| EnvError::BadOption { env: id.to_string(), msg })?;
        return super::gym::make(&request);
    }
    let entry = resolve_id(id)?;
    let (_, opts) = split_options(id).map_err(|msg| EnvError::BadOption { env: entry.id.to_string(), msg })?;
    let Some(native) = entry.make else {
        #[cfg(feature = "gym")]
        return super::gym::make(&super::gym::GymRequest::from_entry(entry.id, &opts));
        #[cfg(not(feature = "gym"))]
        return Err(bridge_missing(entry.id));
    };
    if opts.is_empty() {
        return Ok(native());
    }
    let make_with = entry.make_with.ok_or_else(|| EnvError::BadOption {
        env: entry.id.to_string(),
        msg: format!("{} takes no options", entry.id),
    })?;
    make_with(&opts).map_err(|msg| EnvError::BadOption { env: entry.id.to_string(), msg })
}

/// A native env only (never bridged): `make` without the Python side.
pub fn make_native(id: &str) -> Result<Box<dyn Env>, EnvError> {
    let entry = resolve_id(id)?;
    if entry.is_bridged() || is_gym_id(id) {
        return Err(EnvError::UnknownEnv { id: id.to_string(), known: "native envs only".to_string() });
    }
    make(id)
}

/// `n` envs of `id` for a `VecEnv`: `make` `n` times, except that bridged Gymnasium envs may
/// run in worker processes, one per core, so that their Pythons step in parallel (where
/// `gym::make_vec` decides so).
pub fn make_group(id: &str, n: usize) -> Result<Vec<Box<dyn Env>>, EnvError> {
    #[cfg(feature = "gym")]
    {
        use super::gym::{make_vec, GymRequest};
        let bad = |msg| EnvError::BadOption { env: id.to_string(), msg };
        if is_gym_id(id) {
            return make_vec(&GymRequest::from_prefixed(id).map_err(bad)?, n);
        }
        let entry = resolve_id(id)?;
        if entry.is_bridged() {
            let (_, opts) = split_options(id).map_err(bad)?;
            return make_vec(&GymRequest::from_entry(entry.id, &opts), n);
        }
    }
    (0..n).map(|_| make(id)).collect()
}

#[cfg(all(test, not(feature = "gym")))]
mod tests {
    #[test]
    fn bridged_envs_name_the_feature_they_need_in_a_default_build() {
        for id in ["gym:CartPole-v1", "inverted-pendulum", "Hopper-v5"] {
            let msg = super::make(id).err().expect("no bridge in this build").to_string();
            assert!(msg.contains("--features mujoco") && msg.contains("gymnasium[mujoco]"), "{msg}");
            assert!(msg.contains("--features gym"), "{msg}");
        }
        assert!(super::make_group("ant", 2).is_err());
        assert_eq!(super::resolve_id("hopper").unwrap().alias, "hopper");
    }
}
