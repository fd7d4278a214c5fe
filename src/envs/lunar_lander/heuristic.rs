//! Gymnasium's own scripted controller for LunarLander (`heuristic` in `lunar_lander.py`):
//! aim the hull at the helipad, hover lower the closer it gets, cut the engines on touchdown.

/// Gymnasium's `heuristic(env, s)` for LunarLander, in f64 as numpy computes it. With `out`,
/// the continuous action (main, lateral) clipped to [-1, 1] is written there.
pub fn heuristic(obs: &[f32], out: Option<&mut [f32]>) -> i64 {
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
