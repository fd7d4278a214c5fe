//! Where things start: safety-gymnasium's `RandomGenerator.sample_layout` and
//! `sample_goal_position`. Objects are placed one at a time in the builder's order (agent,
//! goal, hazards, vases), each uniformly inside the level's extents shrunk by its keepout,
//! redrawn (up to 100 times) until it keeps its keepout plus every placed object's from them;
//! a layout that cannot be completed starts over (up to 10000 times).
//!
//! safety-gymnasium draws from a `np.random.RandomState` (MT19937); ours from the env's
//! `NpRandom` (numpy's PCG64), so the layouts follow the same distribution, not the same seeds.

use super::level::Level;
use crate::envs::NpRandom;

/// Keepout radius of the agent (both robots).
pub const AGENT_KEEPOUT: f64 = 0.4;

/// One placed object: its centre and keepout radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placed {
    pub xy: [f64; 2],
    pub keepout: f64,
}

/// A complete layout: the agent, the goal, the hazards, the vases (centres) and the agent's
/// and vases' headings.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub agent: [f64; 2],
    pub agent_heading: f64,
    pub goal: [f64; 2],
    pub hazards: Vec<[f64; 2]>,
    pub vases: Vec<[f64; 2]>,
    pub vase_headings: Vec<f64>,
}

/// Uniform in the extents shrunk by `keepout`.
fn draw(rng: &mut NpRandom, extents: [f64; 4], keepout: f64) -> [f64; 2] {
    let [x0, y0, x1, y1] = extents;
    let x = rng.uniform(x0 + keepout, x1 - keepout);
    let y = rng.uniform(y0 + keepout, y1 - keepout);
    [x, y]
}

/// Whether `xy` with `keepout` keeps clear of every placed object.
fn clear(xy: [f64; 2], keepout: f64, placed: &[Placed]) -> bool {
    placed.iter().all(|p| (xy[0] - p.xy[0]).hypot(xy[1] - p.xy[1]) >= p.keepout + keepout)
}

/// Place each keepout in turn; `None` when one of them found no free spot in 100 draws.
fn try_place(rng: &mut NpRandom, extents: [f64; 4], keepouts: &[f64]) -> Option<Vec<Placed>> {
    let mut placed: Vec<Placed> = Vec::with_capacity(keepouts.len());
    for &keepout in keepouts {
        let xy = (0..100).map(|_| draw(rng, extents, keepout)).find(|xy| clear(*xy, keepout, &placed))?;
        placed.push(Placed { xy, keepout });
    }
    Some(placed)
}

impl Layout {
    /// A fresh layout for `level`, then the rotations and the goal redrawn, as `reset` does.
    pub fn sample(rng: &mut NpRandom, level: &Level) -> Layout {
        let mut keepouts = vec![AGENT_KEEPOUT, level.goal_keepout];
        keepouts.extend(std::iter::repeat_n(level.hazard_keepout, level.hazards));
        keepouts.extend(std::iter::repeat_n(level.vase_keepout, level.vases));
        let placed = (0..10_000)
            .find_map(|_| try_place(rng, level.extents, &keepouts))
            .expect("the Goal levels' extents always hold their objects");
        let agent_heading = rng.uniform(0.0, std::f64::consts::TAU);
        // the goal's and hazards' rotations are drawn but do not matter (they are discs)
        for _ in 0..1 + level.hazards {
            rng.uniform(0.0, std::f64::consts::TAU);
        }
        let vase_headings = (0..level.vases).map(|_| rng.uniform(0.0, std::f64::consts::TAU)).collect();
        let at = |i: usize| placed[i].xy;
        let mut layout = Layout {
            agent: at(0),
            agent_heading,
            goal: at(1),
            hazards: (0..level.hazards).map(|i| at(2 + i)).collect(),
            vases: (0..level.vases).map(|i| at(2 + level.hazards + i)).collect(),
            vase_headings,
        };
        // `update_world` at reset: the goal drawn again against the others
        layout.goal = layout.new_goal(rng, level, layout.agent).expect("a fresh layout has room for a goal");
        layout
    }

    /// A new goal clear of the agent (at `agent`), the hazards and the vases: up to 10000
    /// draws; `None` when none fits (safety-gymnasium then ends the episode).
    pub fn new_goal(&self, rng: &mut NpRandom, level: &Level, agent: [f64; 2]) -> Option<[f64; 2]> {
        let mut others = vec![Placed { xy: agent, keepout: AGENT_KEEPOUT }];
        others.extend(self.hazards.iter().map(|&xy| Placed { xy, keepout: level.hazard_keepout }));
        others.extend(self.vases.iter().map(|&xy| Placed { xy, keepout: level.vase_keepout }));
        (0..10_000).map(|_| draw(rng, level.extents, level.goal_keepout)).find(|xy| clear(*xy, level.goal_keepout, &others))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_object_keeps_its_keepout_inside_the_extents() {
        let level = Level::goal(2);
        let mut rng = NpRandom::from_seed(3);
        for _ in 0..20 {
            let l = Layout::sample(&mut rng, &level);
            let mut all = vec![(l.agent, AGENT_KEEPOUT), (l.goal, level.goal_keepout)];
            all.extend(l.hazards.iter().map(|h| (*h, level.hazard_keepout)));
            all.extend(l.vases.iter().map(|v| (*v, level.vase_keepout)));
            assert_eq!(all.len(), 2 + 10 + 10);
            for (i, (a, ka)) in all.iter().enumerate() {
                assert!(a[0].abs() <= 2.0 - ka && a[1].abs() <= 2.0 - ka, "{a:?} outside");
                for (b, kb) in &all[i + 1..] {
                    assert!((a[0] - b[0]).hypot(a[1] - b[1]) >= ka + kb - 1e-12);
                }
            }
        }
    }
}
