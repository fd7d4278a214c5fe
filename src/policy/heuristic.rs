//! Hand-written controllers, one per env, usable wherever a policy is taken (`--policy
//! heuristic`): Gymnasium's own `heuristic` for LunarLander (ported from `lunar_lander.py`),
//! and simple ones for the classic tasks (CartPole pushes towards where the pole falls, the
//! mountain cars push along their velocity, Acrobot torques along the first joint's velocity,
//! Pendulum damps and lifts).

/// The heuristic's action for `obs`: a discrete index, or a continuous vector written to `out`.
pub fn heuristic_action(env_id: &str, obs: &[f32], out: &mut [f32]) -> Option<i64> {
    // options after ':' (wind, gravity) do not change the controller
    match env_id.split(':').next().unwrap_or(env_id) {
        "CartPole-v1" => Some((obs[2] + 0.5 * obs[3] > 0.0) as i64),
        "MountainCar-v0" => Some(if obs[1] < 0.0 { 0 } else { 2 }),
        "MountainCarContinuous-v0" => {
            out[0] = if obs[1] < 0.0 { -1.0 } else { 1.0 };
            None
        }
        "Acrobot-v1" => Some(if obs[4] < 0.0 { 0 } else { 2 }),
        "Pendulum-v1" => {
            let theta = obs[1].atan2(obs[0]);
            out[0] = (-(8.0 * theta + 2.0 * obs[2])).clamp(-2.0, 2.0);
            None
        }
        "LunarLander-v3" => Some(lunar_lander(obs, None)),
        "LunarLanderContinuous-v3" => {
            lunar_lander(obs, Some(out));
            None
        }
        _ => Some(0),
    }
}

/// Gymnasium's `heuristic(env, s)` for LunarLander, in f64 as numpy computes it. With `out`,
/// the continuous action (main, lateral) clipped to [-1, 1] is written there.
pub fn lunar_lander(obs: &[f32], out: Option<&mut [f32]>) -> i64 {
    let s: [f64; 8] = std::array::from_fn(|i| obs[i] as f64);
    let angle_targ = (s[0] * 0.5 + s[2] * 1.0).clamp(-0.4, 0.4);
    let hover_targ = 0.55 * s[0].abs();
    let mut angle_todo = (angle_targ - s[4]) * 0.5 - s[5] * 1.0;
    let mut hover_todo = (hover_targ - s[1]) * 0.5 - s[3] * 0.5;
    if s[6] != 0.0 || s[7] != 0.0 {
        angle_todo = 0.0;
        hover_todo = -s[3] * 0.5;
    }
    match out {
        Some(out) => {
            out[0] = (hover_todo * 20.0 - 1.0).clamp(-1.0, 1.0) as f32;
            out[1] = (-angle_todo * 20.0).clamp(-1.0, 1.0) as f32;
            0
        }
        None => {
            if hover_todo > angle_todo.abs() && hover_todo > 0.05 {
                2
            } else if angle_todo < -0.05 {
                3
            } else if angle_todo > 0.05 {
                1
            } else {
                0
            }
        }
    }
}
