//! `PyGymEnv`: a Python `gymnasium.make(id)` env driven in this process through pyo3.
//!
//! Everything the Python env does happens under the GIL, so envs of one process step one at a
//! time; [`super::RemoteEnv`] runs each in a worker process of its own for parallel stepping.

use super::{install_hint, GymRequest};
use crate::envs::time_limit::EpisodeGuard;
use crate::envs::{Action, BoxSpace, Env, EnvError, EnvFailure, EnvSpec, Space, StepOutcome};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// How the env's internal state is read and written.
#[derive(Clone, Copy, Debug)]
enum StateAccess {
    /// A MuJoCo env: `data.qpos` and `data.qvel`, written with `set_state(qpos, qvel)`.
    Mujoco { nq: usize, nv: usize },
    /// A classic-control env: the `state` attribute.
    Attribute { dim: usize },
    /// No state the bridge knows how to read.
    Opaque,
}

/// A Gymnasium env in this process.
pub struct PyGymEnv {
    spec: EnvSpec,
    env: Py<PyAny>,
    unwrapped: Py<PyAny>,
    numpy: Py<PyModule>,
    state: StateAccess,
    state_layout: &'static str,
    /// Gymnasium's `Discrete(n, start)`: our action `a` is Gymnasium's `start + a`.
    discrete_start: i64,
    guard: EpisodeGuard,
}

/// A Python error as one line: its type and message.
fn describe(py: Python<'_>, e: &PyErr) -> String {
    let ty = e.get_type(py).name().map(|n| n.to_string()).unwrap_or_else(|_| "Exception".to_string());
    let msg = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
    if msg.is_empty() {
        ty
    } else {
        format!("{ty}: {msg}")
    }
}

/// Interned layout strings: `Env::state_layout` hands out `&'static str`, and every env of one
/// id shares its layout, so each distinct layout is leaked once.
pub(super) fn intern(layout: String) -> &'static str {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static LAYOUTS: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut set = LAYOUTS.get_or_init(Default::default).lock().expect("layout table");
    if let Some(s) = set.get(layout.as_str()) {
        return s;
    }
    let s: &'static str = Box::leak(layout.into_boxed_str());
    set.insert(s);
    s
}

/// A Gymnasium `Box` or `Discrete` as ours; `what` names it in errors.
fn space_of(space: &Bound<'_, PyAny>, what: &str) -> Result<(Space, i64), String> {
    let py_err = |e: PyErr| describe(space.py(), &e);
    let class = space.get_type().name().map_err(py_err)?.to_string();
    match class.as_str() {
        "Discrete" => {
            let n: usize = space.getattr("n").and_then(|v| v.extract()).map_err(py_err)?;
            let start: i64 = space.getattr("start").and_then(|v| v.extract()).map_err(py_err)?;
            Ok((Space::Discrete(n), start))
        }
        "Box" => {
            let shape: Vec<usize> = space.getattr("shape").and_then(|v| v.extract()).map_err(py_err)?;
            if shape.len() != 1 {
                return Err(format!("the {what} space is a Box of shape {shape:?}; only flat (1-D) boxes are bridged"));
            }
            let bound = |name: &str| -> Result<Vec<f32>, String> {
                let v: Vec<f64> = space
                    .getattr(name)
                    .and_then(|b| b.call_method0("tolist"))
                    .and_then(|l| l.extract())
                    .map_err(py_err)?;
                Ok(v.into_iter().map(|x| x as f32).collect())
            };
            Ok((Space::Box(BoxSpace::new(bound("low")?, bound("high")?)), 0))
        }
        other => Err(format!("the {what} space is a {other}; only Box and Discrete spaces are bridged")),
    }
}

/// Observation names: the native env's where the id is one of ours, Gymnasium's documented
/// names for InvertedPendulum, `obs_i` otherwise.
fn observation_names(gym_id: &str, dim: usize) -> Vec<String> {
    if let Ok(native) = crate::envs::registry::make_native(gym_id) {
        if native.spec().obs_dim() == dim {
            return native.spec().observation_names.clone();
        }
    }
    if gym_id.starts_with("InvertedPendulum-") && dim == 4 {
        return crate::envs::names(&["cart_position", "pole_angle", "cart_velocity", "pole_angular_velocity"]);
    }
    (0..dim).map(|i| format!("obs_{i}")).collect()
}

impl PyGymEnv {
    /// `gymnasium.make(request.gym_id, **request.kwargs)`; `spec_id` is the id our spec reports.
    pub fn new(request: &GymRequest) -> Result<Self, String> {
        Python::attach(|py| Self::create(py, request))
    }

    fn create(py: Python<'_>, request: &GymRequest) -> Result<Self, String> {
        let py_err = |e: PyErr| describe(py, &e);
        let (gymnasium, numpy) = import_gymnasium(py)?;
        let env = make_env(py, &gymnasium, request)?;
        let (observation_space, _) = space_of(&env.getattr("observation_space").map_err(py_err)?, "observation")?;
        let Space::Box(observation_space) = observation_space else {
            return Err(format!(
                "{}: the observation space is Discrete; only Box observations are bridged",
                request.gym_id
            ));
        };
        let (action_space, discrete_start) = space_of(&env.getattr("action_space").map_err(py_err)?, "action")?;
        let (max_episode_steps, reward_threshold) = spec_limits(py, &env)?;
        let unwrapped = env.getattr("unwrapped").map_err(py_err)?;
        let state = state_access(py, &unwrapped, &numpy)?;
        let state_layout = intern(match state {
            StateAccess::Mujoco { nq, nv } => format!("MuJoCo data.qpos[0..{nq}] then data.qvel[0..{nv}]"),
            StateAccess::Attribute { .. } => format!("{}'s env.unwrapped.state", request.gym_id),
            StateAccess::Opaque => format!("{} exposes no state", request.gym_id),
        });
        let dim = observation_space.dim();
        let spec = EnvSpec {
            id: request.spec_id.clone(),
            observation_space,
            action_space,
            observation_names: observation_names(&request.gym_id, dim),
            max_episode_steps,
            reward_threshold,
        };
        Ok(PyGymEnv {
            spec,
            env: env.unbind(),
            unwrapped: unwrapped.unbind(),
            numpy: numpy.unbind(),
            state,
            state_layout,
            discrete_start,
            guard: EpisodeGuard::new(),
        })
    }

    fn bridge_error(&self, py: Python<'_>, what: &str, e: PyErr) -> EnvError {
        EnvError::Bridge { env: self.spec.id.clone(), msg: format!("{what}: {}", describe(py, &e)) }
    }

    /// Write a Python observation (any array-like) into `obs`, checking its length.
    fn write_obs(&self, py: Python<'_>, value: &Bound<'_, PyAny>, obs: &mut [f32]) -> Result<(), EnvError> {
        let flat: Vec<f64> = self
            .numpy
            .bind(py)
            .call_method1("ravel", (value,))
            .and_then(|a| a.call_method0("tolist"))
            .and_then(|l| l.extract())
            .map_err(|e| self.bridge_error(py, "reading the observation", e))?;
        if flat.len() != obs.len() {
            return Err(EnvError::Bridge {
                env: self.spec.id.clone(),
                msg: format!("the observation has {} values, the observation space {}", flat.len(), obs.len()),
            });
        }
        for (o, v) in obs.iter_mut().zip(flat) {
            *o = v as f32;
        }
        Ok(())
    }

    /// Restart the wrappers' episode bookkeeping (TimeLimit's step count, OrderEnforcing's
    /// reset flag) without drawing a new initial state.
    fn restart_wrappers(&self, py: Python<'_>) -> PyResult<()> {
        let mut layer = self.env.bind(py).clone();
        loop {
            if layer.hasattr("_elapsed_steps")? {
                layer.setattr("_elapsed_steps", 0)?;
            }
            if layer.hasattr("_has_reset")? {
                layer.setattr("_has_reset", true)?;
            }
            if !layer.hasattr("env")? {
                return Ok(());
            }
            layer = layer.getattr("env")?;
        }
    }

    fn set_state_py(&self, py: Python<'_>, state: &[f64], obs: &mut [f32]) -> Result<(), EnvError> {
        let err = |e| self.bridge_error(py, "setting the state", e);
        let np = self.numpy.bind(py);
        let unwrapped = self.unwrapped.bind(py);
        self.restart_wrappers(py).map_err(err)?;
        let array = |v: &[f64]| np.call_method1("array", (v.to_vec(),));
        match self.state {
            StateAccess::Mujoco { nq, .. } => {
                unwrapped
                    .call_method1("set_state", (array(&state[..nq]).map_err(err)?, array(&state[nq..]).map_err(err)?))
                    .map_err(err)?;
                let o = unwrapped.call_method0("_get_obs").map_err(err)?;
                self.write_obs(py, &o, obs)
            }
            StateAccess::Attribute { .. } => {
                unwrapped.setattr("state", array(state).map_err(err)?).map_err(err)?;
                if unwrapped.hasattr("steps_beyond_terminated").map_err(err)? {
                    unwrapped.setattr("steps_beyond_terminated", py.None()).map_err(err)?;
                }
                // the observation as the env computes it, where it has a method for it
                for method in ["_get_obs", "_get_ob"] {
                    if unwrapped.hasattr(method).map_err(err)? {
                        let o = unwrapped.call_method0(method).map_err(err)?;
                        return self.write_obs(py, &o, obs);
                    }
                }
                let o = unwrapped.getattr("state").map_err(err)?;
                self.write_obs(py, &o, obs)
            }
            StateAccess::Opaque => unreachable!("checked by set_state_into"),
        }
    }
}

impl Env for PyGymEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) {
        Python::attach(|py| {
            let kwargs = PyDict::new(py);
            kwargs.set_item("seed", seed).expect("dict item");
            let result = self.env.bind(py).call_method("reset", (), Some(&kwargs)).and_then(|r| r.get_item(0));
            match result {
                Ok(o) => self.write_obs(py, &o, obs),
                Err(e) => Err(self.bridge_error(py, "reset", e)),
            }
        })
        .unwrap_or_else(|e| EnvFailure::raise(e));
        self.guard.started();
    }

    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        self.guard.check_step(&self.spec, action)?;
        let outcome = Python::attach(|py| {
            let err = |e| self.bridge_error(py, "step", e);
            let a = match action {
                Action::Discrete(a) => (a + self.discrete_start).into_pyobject(py).expect("an int converts").into_any(),
                Action::Continuous(v) => {
                    let kwargs = PyDict::new(py);
                    kwargs.set_item("dtype", self.numpy.bind(py).getattr("float32").map_err(err)?).map_err(err)?;
                    self.numpy.bind(py).call_method("array", (v.to_vec(),), Some(&kwargs)).map_err(err)?
                }
            };
            let r = self.env.bind(py).call_method1("step", (a,)).map_err(err)?;
            let r = r.cast::<PyTuple>().map_err(|e| self.bridge_error(py, "step", e.into()))?;
            self.write_obs(py, &r.get_item(0).map_err(err)?, obs)?;
            let reward: f64 = r.get_item(1).and_then(|v| v.extract()).map_err(err)?;
            let terminated = r.get_item(2).and_then(|v| v.is_truthy()).map_err(err)?;
            let truncated = r.get_item(3).and_then(|v| v.is_truthy()).map_err(err)?;
            Ok(StepOutcome { reward, cost: 0.0, terminated, truncated })
        })?;
        self.guard.stepped(outcome.terminated || outcome.truncated);
        Ok(outcome)
    }

    fn state(&self) -> Vec<f64> {
        Python::attach(|py| {
            let u = self.unwrapped.bind(py);
            let read = |v: PyResult<Bound<'_, PyAny>>| -> PyResult<Vec<f64>> {
                self.numpy.bind(py).call_method1("ravel", (v?,))?.call_method0("tolist")?.extract()
            };
            let state = match self.state {
                StateAccess::Mujoco { .. } => (|| {
                    let data = u.getattr("data")?;
                    let mut qpos = read(data.getattr("qpos"))?;
                    qpos.extend(read(data.getattr("qvel"))?);
                    Ok(qpos)
                })(),
                StateAccess::Attribute { .. } => match u.getattr("state") {
                    Ok(s) if s.is_none() => Ok(Vec::new()),
                    s => read(s),
                },
                StateAccess::Opaque => Ok(Vec::new()),
            };
            state.unwrap_or_else(|e| EnvFailure::raise(self.bridge_error(py, "reading the state", e)))
        })
    }

    fn state_layout(&self) -> &'static str {
        self.state_layout
    }

    fn set_state_into(&mut self, state: &[f64], obs: &mut [f32]) -> Result<(), EnvError> {
        let expected = match self.state {
            StateAccess::Mujoco { nq, nv } => nq + nv,
            StateAccess::Attribute { dim } if dim > 0 => dim,
            // made before its first reset: the state's length is known once it has one, so a
            // fresh env is reset first (seeded with 0, as a native env that was never reset is);
            // setting the state then starts the episode, as it does on native envs
            StateAccess::Attribute { .. } => match self.state().len() {
                0 => {
                    self.reset_into(Some(0), obs);
                    self.state().len()
                }
                n => n,
            },
            StateAccess::Opaque => {
                return Err(EnvError::Bridge { env: self.spec.id.clone(), msg: self.state_layout.to_string() })
            }
        };
        if state.len() != expected {
            return Err(EnvError::StateDim {
                env: self.spec.id.clone(),
                got: state.len(),
                expected,
                layout: self.state_layout,
            });
        }
        if let Some((index, value)) = state.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EnvError::StateNotFinite { env: self.spec.id.clone(), index, value: *value });
        }
        Python::attach(|py| self.set_state_py(py, state, obs))?;
        self.guard.started();
        Ok(())
    }
}

/// `gymnasium` and `numpy`, with Python's stdout sent to stderr: stdout carries our own output
/// (JSON lines of `env serve` and `predict`, tables, a worker's protocol).
fn import_gymnasium(py: Python<'_>) -> Result<(Bound<'_, PyModule>, Bound<'_, PyModule>), String> {
    let py_err = |e: PyErr| describe(py, &e);
    let sys = py.import("sys").map_err(py_err)?;
    let version: String = sys.getattr("version").and_then(|v| v.extract()).map_err(py_err)?;
    let version = version.split_whitespace().next().unwrap_or("?").to_string();
    sys.setattr("stdout", sys.getattr("stderr").map_err(py_err)?).map_err(py_err)?;
    let gymnasium = py
        .import("gymnasium")
        .map_err(|e| format!("Python {version} has no gymnasium ({}): {}", describe(py, &e), install_hint()))?;
    let numpy =
        py.import("numpy").map_err(|e| format!("Python {version}: {}: {}", describe(py, &e), install_hint()))?;
    Ok((gymnasium, numpy))
}

/// `gymnasium.make(id, **kwargs)`, its failures told apart: an unknown id, a missing package.
fn make_env<'py>(
    py: Python<'py>,
    gymnasium: &Bound<'py, PyModule>,
    request: &GymRequest,
) -> Result<Bound<'py, PyAny>, String> {
    let py_err = |e: PyErr| describe(py, &e);
    let kwargs = PyDict::new(py);
    let ast = py.import("ast").map_err(py_err)?;
    for (k, v) in &request.kwargs {
        // Python literals (numbers, True/False, strings in quotes, tuples); anything else is a string.
        let value =
            ast.call_method1("literal_eval", (v,)).unwrap_or_else(|_| v.into_pyobject(py).expect("str").into_any());
        kwargs.set_item(k, value).map_err(py_err)?;
    }
    gymnasium.call_method("make", (&request.gym_id,), Some(&kwargs)).map_err(|e| {
        let class = e.get_type(py).name().map(|n| n.to_string()).unwrap_or_default();
        match class.as_str() {
            "NameNotFound" | "VersionNotFound" | "NamespaceNotFound" | "UnregisteredEnv" | "DeprecatedEnv" => {
                format!("unknown Gymnasium id '{}' ({})", request.gym_id, describe(py, &e))
            }
            "DependencyNotInstalled" | "ModuleNotFoundError" | "ImportError" => {
                format!(
                    "{} needs a package that is not installed ({}): {}",
                    request.gym_id,
                    describe(py, &e),
                    install_hint()
                )
            }
            _ => format!("gymnasium.make('{}') failed: {}", request.gym_id, describe(py, &e)),
        }
    })
}

/// The time limit and reward threshold of the env's `spec` (none without one).
fn spec_limits(py: Python<'_>, env: &Bound<'_, PyAny>) -> Result<(Option<u32>, Option<f64>), String> {
    let py_err = |e: PyErr| describe(py, &e);
    let gym_spec = env.getattr("spec").map_err(py_err)?;
    if gym_spec.is_none() {
        return Ok((None, None));
    }
    let steps: Option<u32> = gym_spec.getattr("max_episode_steps").and_then(|v| v.extract()).map_err(py_err)?;
    let threshold: Option<f64> = gym_spec.getattr("reward_threshold").and_then(|v| v.extract()).map_err(py_err)?;
    Ok((steps, threshold))
}

/// How the env's state can be read and set: MuJoCo's `qpos`/`qvel`, a `state` attribute, or not.
fn state_access(
    py: Python<'_>,
    unwrapped: &Bound<'_, PyAny>,
    numpy: &Bound<'_, PyModule>,
) -> Result<StateAccess, String> {
    let py_err = |e: PyErr| describe(py, &e);
    if unwrapped.hasattr("set_state").map_err(py_err)? && unwrapped.hasattr("data").map_err(py_err)? {
        let data = unwrapped.getattr("data").map_err(py_err)?;
        let len = |name: &str| -> Result<usize, String> { data.getattr(name).and_then(|a| a.len()).map_err(py_err) };
        return Ok(StateAccess::Mujoco { nq: len("qpos")?, nv: len("qvel")? });
    }
    if unwrapped.hasattr("state").map_err(py_err)? {
        // classic control envs set `state` in reset; before that it may be None
        let dim = unwrapped
            .getattr("state")
            .and_then(|s| if s.is_none() { Ok(0) } else { numpy.call_method1("size", (s,))?.extract() })
            .map_err(py_err)?;
        return Ok(StateAccess::Attribute { dim });
    }
    Ok(StateAccess::Opaque)
}
