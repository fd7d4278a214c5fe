//! One native env for Python: reset, step, state, set_state and RGB frames, each observation a
//! fresh float32 numpy array (Gymnasium's checker forbids handing back one buffer twice).

use crate::errors::env_err;
use magnets::envs::{make_native, Action, Env};
use magnets::render::cpu::CpuRenderer;
use magnets::render::frame::Rasterizer;
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// What a step returns to Python: observation, reward, safety cost (0 for tasks without one),
/// terminated, truncated.
type StepTuple<'py> = (Bound<'py, PyArray1<f32>>, f64, f64, bool, bool);

/// A native env (`magnets.envs.make_native`), driven from Python.
#[pyclass(module = "magnets._native", unsendable)]
pub struct NativeEnv {
    env: Box<dyn Env>,
    obs: Vec<f32>,
    /// Made on the first frame: a GPU (or llvmpipe) context is costly and most envs never draw.
    /// Frames are drawn on the CPU: no GPU stack (Mesa's LLVM) is loaded into the user's process.
    renderer: Option<CpuRenderer>,
}

#[pymethods]
impl NativeEnv {
    /// The env of a Gymnasium id or alias, with options: `LunarLander-v3:enable_wind=true`.
    #[new]
    fn new(id: &str) -> PyResult<Self> {
        let env = make_native(id).map_err(env_err)?;
        let obs = vec![0.0; env.spec().obs_dim()];
        Ok(NativeEnv { env, obs, renderer: None })
    }

    /// The env's spec as JSON (id with its options, spaces, names, limits).
    fn spec_json(&self) -> String {
        serde_json::to_string(self.env.spec()).expect("a spec serializes")
    }

    /// Names of the internal state entries, in order.
    fn state_layout(&self) -> &'static str {
        self.env.state_layout()
    }

    /// Gymnasium's `metadata["render_fps"]`.
    fn render_fps(&self) -> u32 {
        self.env.render_fps()
    }

    /// Whether steps carry a safety cost (Safety Gym's tasks).
    fn has_costs(&self) -> bool {
        self.env.has_costs()
    }

    /// Start an episode (`seed`: reseed; `None`: the env's stream continues).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray1<f32>> {
        self.env.reset_into(seed, &mut self.obs);
        PyArray1::from_slice(py, &self.obs)
    }

    /// One step of a discrete env.
    fn step_discrete<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<StepTuple<'py>> {
        self.step(py, Action::Discrete(action))
    }

    /// One step of a continuous env (`action`: float32, one value per dimension).
    fn step_continuous<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<StepTuple<'py>> {
        let a = action.as_slice().map_err(|e| PyValueError::new_err(format!("action: {e}")))?;
        self.step(py, Action::Continuous(a))
    }

    /// The internal state (Gymnasium's `env.unwrapped.state` layout), float64.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.env.state())
    }

    /// Set the internal state and start an episode from it; returns its observation.
    fn set_state<'py>(
        &mut self,
        py: Python<'py>,
        state: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let s = state.as_slice().map_err(|e| PyValueError::new_err(format!("state: {e}")))?;
        self.env.set_state_into(s, &mut self.obs).map_err(env_err)?;
        Ok(PyArray1::from_slice(py, &self.obs))
    }

    /// The current frame as Gymnasium's `rgb_array`: `(height, width, 3)` uint8, at the size
    /// of Gymnasium's pygame screen for this env.
    fn render_rgb<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !self.env.has_scene() {
            return Err(PyRuntimeError::new_err(format!("{} is not drawn natively", self.env.spec().id)));
        }
        let scene = self.env.scene();
        let [x0, y0, x1, y1] = scene.view;
        let (w, h) = ((x1 - x0).round() as u32, (y1 - y0).round() as u32);
        if self.renderer.as_ref().is_none_or(|r| r.size() != (w, h)) {
            let r = CpuRenderer::new(w, h).map_err(|e| PyRuntimeError::new_err(format!("cannot render: {e}")))?;
            self.renderer = Some(r);
        }
        let renderer = self.renderer.as_mut().expect("made above");
        let img = renderer.render(&scene).map_err(|e| PyRuntimeError::new_err(format!("cannot render: {e}")))?;
        let frame = PyArray3::<u8>::zeros(py, [img.height as usize, img.width as usize, 3], false);
        {
            let mut rw = frame.readwrite();
            let rgb = rw.as_slice_mut().expect("a fresh array is contiguous");
            for (px, out) in img.pixels.chunks_exact(4).zip(rgb.chunks_exact_mut(3)) {
                out.copy_from_slice(&px[..3]);
            }
        }
        Ok(frame)
    }
}

impl NativeEnv {
    fn step<'py>(&mut self, py: Python<'py>, action: Action<'_>) -> PyResult<StepTuple<'py>> {
        let out = self.env.step_into(action, &mut self.obs).map_err(env_err)?;
        Ok((PyArray1::from_slice(py, &self.obs), out.reward, out.cost, out.terminated, out.truncated))
    }
}
