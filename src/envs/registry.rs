//! The registry: Gymnasium ids and short aliases mapped to constructors.

use super::{
    Acrobot, CartPole, Env, EnvError, LunarLander, LunarLanderOptions, MountainCar, MountainCarContinuous, Pendulum,
    TimeLimited,
};

/// One registered env.
pub struct EnvEntry {
    /// Gymnasium id, e.g. `CartPole-v1`.
    pub id: &'static str,
    /// Short alias, e.g. `cartpole`; also the name of its defaults, `assets/<alias>.toml`.
    pub alias: &'static str,
    /// Native constructor; `None` for envs bridged from Python's Gymnasium (the `gym` feature).
    make: Option<fn() -> Box<dyn Env>>,
    /// Constructor with options (`key=value` pairs), for envs that take any.
    make_with: Option<fn(&[(String, String)]) -> Result<Box<dyn Env>, String>>,
}

impl EnvEntry {
    /// Whether the env runs in Python's Gymnasium through the `gym` feature's bridge.
    pub fn is_bridged(&self) -> bool {
        self.make.is_none()
    }
    /// A fresh env of this entry (`make(id)`; a bridged one needs the `gym` feature).
    pub fn make(&self) -> Result<Box<dyn Env>, EnvError> {
        make(self.id)
    }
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

fn lunar_lander_with(continuous: bool, opts: &[(String, String)]) -> Result<Box<dyn Env>, String> {
    let mut o = LunarLanderOptions { continuous, ..Default::default() };
    for (k, v) in opts {
        let num = || v.parse::<f64>().map_err(|_| format!("{k}={v}: not a number"));
        let flag = || v.parse::<bool>().map_err(|_| format!("{k}={v}: not true or false"));
        match k.as_str() {
            "continuous" => o.continuous = flag()?,
            "gravity" => o.gravity = num()? as f32,
            "enable_wind" => o.enable_wind = flag()?,
            "wind_power" => o.wind_power = num()?,
            "turbulence_power" => o.turbulence_power = num()?,
            other => {
                return Err(format!(
                    "unknown option '{other}' (LunarLander takes continuous, gravity, enable_wind, wind_power, turbulence_power)"
                ))
            }
        }
    }
    o.validate()?;
    Ok(boxed(LunarLander::new(o)))
}

fn boxed<D: super::Dynamics>(d: D) -> Box<dyn Env> {
    Box::new(TimeLimited::new(d))
}

static ENTRIES: &[EnvEntry] = &[
    EnvEntry { id: "CartPole-v1", alias: "cartpole", make: Some(|| boxed(CartPole::new())), make_with: None },
    EnvEntry { id: "MountainCar-v0", alias: "mountaincar", make: Some(|| boxed(MountainCar::new())), make_with: None },
    EnvEntry {
        id: "MountainCarContinuous-v0",
        alias: "mountaincar-continuous",
        make: Some(|| boxed(MountainCarContinuous::new())),
        make_with: None,
    },
    EnvEntry { id: "Acrobot-v1", alias: "acrobot", make: Some(|| boxed(Acrobot::new())), make_with: None },
    EnvEntry { id: "Pendulum-v1", alias: "pendulum", make: Some(|| boxed(Pendulum::new())), make_with: None },
    EnvEntry {
        id: "LunarLander-v3",
        alias: "lunarlander",
        make: Some(|| boxed(LunarLander::new(LunarLanderOptions::default()))),
        make_with: Some(|o| lunar_lander_with(false, o)),
    },
    EnvEntry {
        id: "LunarLanderContinuous-v3",
        alias: "lunarlander-continuous",
        make: Some(|| boxed(LunarLander::new(LunarLanderOptions { continuous: true, ..Default::default() }))),
        make_with: Some(|o| lunar_lander_with(true, o)),
    },
    // MuJoCo tasks, run by Python's gymnasium through the `gym` feature
    EnvEntry { id: "InvertedPendulum-v5", alias: "inverted-pendulum", make: None, make_with: None },
    EnvEntry { id: "Hopper-v5", alias: "hopper", make: None, make_with: None },
    EnvEntry { id: "HalfCheetah-v5", alias: "halfcheetah", make: None, make_with: None },
    EnvEntry { id: "Ant-v5", alias: "ant", make: None, make_with: None },
];

/// The entry `gym:<Id>` ids resolve to when `<Id>` is not registered: defaults in `assets/gym.toml`.
#[cfg(feature = "gym")]
static GYM_ENTRY: EnvEntry = EnvEntry { id: "gym", alias: "gym", make: None, make_with: None };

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
