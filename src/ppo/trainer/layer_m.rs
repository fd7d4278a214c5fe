//! How alive the modified policy's Layer-M is: the share of the latest rollout's states on which
//! at least one Layer-M neuron is positive. A Layer-M that is zero on every state passes no
//! gradient to the actor's body, so it never recovers, and it leaves MAGNets nothing to distil:
//! the train stage restarts such an attempt (`ppo.dead_layer_m_below`).

use super::Trainer;
use crate::policy::PolicyNet;

/// At most this many of the rollout's states are looked at, evenly spaced through it.
const SAMPLED_STATES: usize = 1024;

impl Trainer {
    /// The share of (up to 1024 evenly spaced) states of the latest rollout on which some
    /// Layer-M neuron of the current actor is positive; `None` without a Layer-M or a rollout.
    pub fn layer_m_activity(&self) -> Option<f64> {
        if self.cfg.layer_m == 0 || self.updates == 0 {
            return None;
        }
        let PolicyNet::Relu(net) = self.policy().net else { return None };
        let (body, _head) = net.split_last()?;
        Some(active_share(&body, &self.buf.raw_obs, self.spec.obs_dim()))
    }
}

/// The share of the rows of `states` (`od` numbers each; at most 1024 of them, evenly spaced)
/// on which some output of `body` is positive.
pub(crate) fn active_share(body: &crate::nn::ReluNet, states: &[f32], od: usize) -> f64 {
    let rows = states.len() / od;
    if rows == 0 {
        return 0.0;
    }
    let stride = rows.div_ceil(SAMPLED_STATES);
    let (mut ws, mut out) = (body.workspace(), vec![0.0f32; body.out_dim()]);
    let (mut seen, mut active) = (0usize, 0usize);
    for row in states.chunks_exact(od).step_by(stride) {
        body.forward(row, &mut ws, &mut out);
        seen += 1;
        active += out.iter().any(|&h| h > 0.0) as usize;
    }
    active as f64 / seen as f64
}

#[cfg(test)]
mod tests {
    use super::active_share;
    use crate::nn::{Dense, ReluNet};

    #[test]
    fn the_share_counts_states_where_some_neuron_fires() {
        // two Layer-M neurons over a 1-D state: relu(x - 1) and relu(-x - 2)
        let body =
            ReluNet::new(vec![Dense::new(vec![vec![1.0], vec![-1.0]], vec![-1.0, -2.0], true).unwrap()]).unwrap();
        // x = -4..=5: the first fires at 2..=5 (4 states), the second at -4, -3 (2 states)
        let states: Vec<f32> = (-4..=5).map(|x| x as f32).collect();
        assert_eq!(active_share(&body, &states, 1), 0.6);
        // a dead Layer-M: no state fires
        let dead = ReluNet::new(vec![Dense::new(vec![vec![0.0], vec![0.0]], vec![-1.0, -0.5], true).unwrap()]).unwrap();
        assert_eq!(active_share(&dead, &states, 1), 0.0);
        // past 1024 rows every k-th is looked at: 3000 rows, stride 3, rows 0, 3, 6, ...
        let long: Vec<f32> = (0..3000).map(|k| if k % 3 == 0 { 5.0 } else { 0.0 }).collect();
        assert_eq!(active_share(&body, &long, 1), 1.0);
    }
}
