//! N native envs for Python (`VecEnv`), stepped with the GIL released, on a pool of the
//! threads asked for; every step answers fresh numpy arrays filled from `VecEnv`'s buffers.
//! Autoreset is same-step: where an episode ended, `obs` holds the next episode's first
//! observation and `final_obs` the ended one's last.

use crate::errors::env_err;
use magnets::envs::{make_native, ActionBatch, Space, VecEnv};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// What a step returns: obs, rewards, terminated, truncated, the final observations of the
/// episodes that ended (`None` when none did), and the safety costs (`None` for tasks without).
type VecStep<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Option<Bound<'py, PyArray2<f32>>>,
    Option<Bound<'py, PyArray1<f64>>>,
);

/// A batch of native envs of one id.
#[pyclass(module = "magnets._native", unsendable)]
pub struct NativeVecEnv {
    vec: VecEnv,
    /// The pool steps run in when they split into several tasks; `None`: rayon's global pool.
    pool: Option<rayon::ThreadPool>,
    /// Whether steps carry a safety cost.
    has_costs: bool,
}

#[pymethods]
impl NativeVecEnv {
    /// `num_envs` envs of `id` (options after `:`), stepped on `num_threads` threads
    /// (`None`: every core).
    #[new]
    #[pyo3(signature = (id, num_envs, num_threads=None))]
    fn new(id: &str, num_envs: usize, num_threads: Option<usize>) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let envs = (0..num_envs).map(|_| make_native(id)).collect::<Result<Vec<_>, _>>().map_err(env_err)?;
        let has_costs = envs[0].has_costs();
        let mut vec = VecEnv::from_envs(envs);
        let pool = match num_threads {
            Some(0) => return Err(PyValueError::new_err("num_threads must be at least 1")),
            Some(n) => {
                vec.set_threads(n);
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .thread_name(|i| format!("magnets-vec-{i}"))
                    .build()
                    .map_err(|e| PyValueError::new_err(format!("cannot start {n} threads: {e}")))?;
                Some(pool)
            }
            None => None,
        };
        Ok(NativeVecEnv { vec, pool, has_costs })
    }

    /// Whether steps carry a safety cost (Safety Gym's tasks).
    fn has_costs(&self) -> bool {
        self.has_costs
    }

    /// The envs' shared spec as JSON.
    fn spec_json(&self) -> String {
        serde_json::to_string(self.vec.spec()).expect("a spec serializes")
    }

    /// Reset every env with its own seed (`None`: its stream continues); the first observations.
    fn reset<'py>(&mut self, py: Python<'py>, seeds: Vec<Option<u64>>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let vec = &mut self.vec;
        let done = match &self.pool {
            Some(pool) => py.detach(|| pool.install(|| vec.reset_seeds(&seeds))),
            None => py.detach(|| vec.reset_seeds(&seeds)),
        };
        done.map_err(env_err)?;
        Ok(self.obs_array(py, self.vec.obs()))
    }

    /// Step with one discrete action per env (int64, shape `(num_envs,)`).
    fn step_discrete<'py>(&mut self, py: Python<'py>, actions: PyReadonlyArrayDyn<'py, i64>) -> PyResult<VecStep<'py>> {
        let n = self.vec.len();
        if actions.shape() != [n] {
            return Err(PyValueError::new_err(format!(
                "{}: actions have shape {}; {n} discrete actions need shape ({n},)",
                self.vec.spec().id,
                py_shape(actions.shape())
            )));
        }
        let a = actions.as_slice().map_err(|e| PyValueError::new_err(format!("actions: {e}")))?;
        self.step(py, ActionBatch::Discrete(a))
    }

    /// Step with one continuous action per env (float32, shape `(num_envs, action_dim)`).
    fn step_continuous<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<VecStep<'py>> {
        let n = self.vec.len();
        let d = match &self.vec.spec().action_space {
            Space::Box(b) => b.dim(),
            Space::Discrete(_) => 1,
        };
        if actions.shape() != [n, d] {
            return Err(PyValueError::new_err(format!(
                "{}: actions have shape {}; {n} envs with {d}-dimensional actions need shape ({n}, {d})",
                self.vec.spec().id,
                py_shape(actions.shape())
            )));
        }
        let a = actions.as_slice().map_err(|e| PyValueError::new_err(format!("actions: {e}")))?;
        self.step(py, ActionBatch::Continuous(a))
    }

    /// Internal states of every env, `(num_envs, state_dim)` float64.
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.vec.envs().iter().map(|e| e.state()).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

impl NativeVecEnv {
    fn step<'py>(&mut self, py: Python<'py>, actions: ActionBatch<'_>) -> PyResult<VecStep<'py>> {
        let vec = &mut self.vec;
        // one task steps on this thread: a pool hand-off would cost more than the batch
        let done = match &self.pool {
            Some(pool) if vec.tasks() > 1 => py.detach(|| pool.install(|| vec.step(actions))),
            _ if vec.tasks() > 1 => py.detach(|| vec.step(actions)),
            _ => vec.step(actions),
        };
        done.map_err(env_err)?;
        let v = &self.vec;
        let ended = v.terminated().iter().zip(v.truncated()).any(|(a, b)| *a || *b);
        Ok((
            self.obs_array(py, v.obs()),
            PyArray1::from_slice(py, v.rewards()),
            PyArray1::from_slice(py, v.terminated()),
            PyArray1::from_slice(py, v.truncated()),
            ended.then(|| self.obs_array(py, v.final_obs())),
            self.has_costs.then(|| PyArray1::from_slice(py, v.costs())),
        ))
    }

    /// A fresh `(num_envs, obs_dim)` array holding `flat`.
    fn obs_array<'py>(&self, py: Python<'py>, flat: &[f32]) -> Bound<'py, PyArray2<f32>> {
        let od = self.vec.spec().obs_dim();
        let a = PyArray2::<f32>::zeros(py, [self.vec.len(), od], false);
        a.readwrite().as_slice_mut().expect("a fresh array is contiguous").copy_from_slice(flat);
        a
    }
}

/// A shape as Python writes it: `(3,)`, `(3, 1)`.
fn py_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}
