//! The registry: Gymnasium ids and short aliases mapped to constructors.

use super::{
    Acrobot, CartPole, Env, EnvError, LunarLander, LunarLanderOptions, MountainCar, MountainCarContinuous, Pendulum,
    TimeLimited,
};

/// One registered env.
pub struct EnvEntry {
    /// Gymnasium id, e.g. `CartPole-v1`.
    pub id: &'static str,
    /// Short alias, e.g. `cartpole`.
    pub alias: &'static str,
    make: fn() -> Box<dyn Env>,
    /// Constructor with options (`key=value` pairs), for envs that take any.
    make_with: Option<fn(&[(String, String)]) -> Result<Box<dyn Env>, String>>,
}

impl EnvEntry {
    /// A fresh env of this entry.
    pub fn make(&self) -> Box<dyn Env> {
        (self.make)()
    }
}

/// Split `"Id:key=value,key=value"` into the id and its options (Gymnasium's `make` kwargs).
fn split_options(id: &str) -> Result<(&str, Vec<(String, String)>), String> {
    let Some((base, rest)) = id.split_once(':') else { return Ok((id, Vec::new())) };
    let opts = rest
        .split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let (k, v) = p.split_once('=').ok_or_else(|| format!("'{p}' is not key=value"))?;
            Ok((k.trim().to_string(), v.trim().to_string()))
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok((base, opts))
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
    EnvEntry { id: "CartPole-v1", alias: "cartpole", make: || boxed(CartPole::new()), make_with: None },
    EnvEntry { id: "MountainCar-v0", alias: "mountaincar", make: || boxed(MountainCar::new()), make_with: None },
    EnvEntry {
        id: "MountainCarContinuous-v0",
        alias: "mountaincar-continuous",
        make: || boxed(MountainCarContinuous::new()),
        make_with: None,
    },
    EnvEntry { id: "Acrobot-v1", alias: "acrobot", make: || boxed(Acrobot::new()), make_with: None },
    EnvEntry { id: "Pendulum-v1", alias: "pendulum", make: || boxed(Pendulum::new()), make_with: None },
    EnvEntry {
        id: "LunarLander-v3",
        alias: "lunarlander",
        make: || boxed(LunarLander::new(LunarLanderOptions::default())),
        make_with: Some(|o| lunar_lander_with(false, o)),
    },
    EnvEntry {
        id: "LunarLanderContinuous-v3",
        alias: "lunarlander-continuous",
        make: || boxed(LunarLander::new(LunarLanderOptions { continuous: true, ..Default::default() })),
        make_with: Some(|o| lunar_lander_with(true, o)),
    },
];

/// Every registered env, in a stable order.
pub fn registered() -> &'static [EnvEntry] {
    ENTRIES
}

/// The entry for a Gymnasium id or alias (case-insensitive); options after `:` are ignored here.
pub fn resolve_id(id: &str) -> Result<&'static EnvEntry, EnvError> {
    let id = id.split_once(':').map_or(id, |(b, _)| b);
    ENTRIES.iter().find(|e| e.id.eq_ignore_ascii_case(id) || e.alias.eq_ignore_ascii_case(id)).ok_or_else(|| {
        EnvError::UnknownEnv {
            id: id.to_string(),
            known: ENTRIES.iter().map(|e| format!("{} ({})", e.alias, e.id)).collect::<Vec<_>>().join(", "),
        }
    })
}

/// A fresh env for a Gymnasium id or alias, with options as Gymnasium's `make` takes them:
/// `LunarLander-v3:enable_wind=true,gravity=-5`. The env's `spec().id` names its options, so a
/// policy trained on it records them and `make(policy.env)` rebuilds the same env.
pub fn make(id: &str) -> Result<Box<dyn Env>, EnvError> {
    let entry = resolve_id(id)?;
    let (_, opts) = split_options(id).map_err(|msg| EnvError::BadOption { env: entry.id.to_string(), msg })?;
    if opts.is_empty() {
        return Ok(entry.make());
    }
    let make_with = entry.make_with.ok_or_else(|| EnvError::BadOption {
        env: entry.id.to_string(),
        msg: format!("{} takes no options", entry.id),
    })?;
    make_with(&opts).map_err(|msg| EnvError::BadOption { env: entry.id.to_string(), msg })
}
