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

/// Most objects a level places: the agent, the goal, 10 hazards, 10 vases.
const MAX_OBJECTS: usize = 22;

/// One placed object: its centre and keepout radius.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Placed {
    xy: [f64; 2],
    keepout: f64,
}

/// A complete layout: the agent, the goal, the hazards, the vases (centres) and the agent's
/// and vases' headings. Sampled in place, so that a reset allocates nothing once its vectors
/// have grown.
#[derive(Clone, Debug, Default, PartialEq)]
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
    placed.iter().all(|p| super::norm(xy[0] - p.xy[0], xy[1] - p.xy[1]) >= p.keepout + keepout)
}

/// The keepout of object `i` in the builder's order: agent, goal, hazards, vases.
fn keepout_of(level: &Level, i: usize) -> f64 {
    match i {
        0 => AGENT_KEEPOUT,
        1 => level.goal_keepout,
        i if i < 2 + level.hazards => level.hazard_keepout,
        _ => level.vase_keepout,
    }
}

/// Place each object in turn into `placed`; `false` when one of them found no free spot in 100 draws.
fn try_place(rng: &mut NpRandom, level: &Level, placed: &mut [Placed]) -> bool {
    for i in 0..placed.len() {
        let keepout = keepout_of(level, i);
        let Some(xy) = (0..100).map(|_| draw(rng, level.extents, keepout)).find(|xy| clear(*xy, keepout, &placed[..i]))
        else {
            return false;
        };
        placed[i] = Placed { xy, keepout };
    }
    true
}

impl Layout {
    /// A fresh layout for `level`, then the rotations and the goal redrawn, as `reset` does.
    pub fn sample(rng: &mut NpRandom, level: &Level) -> Layout {
        let mut layout = Layout::default();
        layout.sample_into(rng, level);
        layout
    }

    /// `sample` into this layout's own vectors.
    pub fn sample_into(&mut self, rng: &mut NpRandom, level: &Level) {
        let n = 2 + level.hazards + level.vases;
        let mut placed = [Placed::default(); MAX_OBJECTS];
        let placed = &mut placed[..n];
        assert!(
            (0..10_000).any(|_| try_place(rng, level, placed)),
            "the Goal levels' extents always hold their objects"
        );
        self.agent_heading = rng.uniform(0.0, std::f64::consts::TAU);
        // the goal's and hazards' rotations are drawn but do not matter (they are discs)
        for _ in 0..1 + level.hazards {
            rng.uniform(0.0, std::f64::consts::TAU);
        }
        self.vase_headings.clear();
        self.vase_headings.extend((0..level.vases).map(|_| rng.uniform(0.0, std::f64::consts::TAU)));
        self.agent = placed[0].xy;
        self.goal = placed[1].xy;
        self.hazards.clear();
        self.hazards.extend(placed[2..2 + level.hazards].iter().map(|p| p.xy));
        self.vases.clear();
        self.vases.extend(placed[2 + level.hazards..].iter().map(|p| p.xy));
        // `update_world` at reset: the goal drawn again against the others
        self.goal = new_goal(rng, level, self.agent, &self.hazards, self.vases.iter().copied())
            .expect("a fresh layout has room for a goal");
    }
}

/// A new goal clear of the agent (at `agent`), the hazards and the vases (their centres): up to
/// 10000 draws; `None` when none fits (safety-gymnasium then ends the episode). Allocation-free.
pub fn new_goal(
    rng: &mut NpRandom,
    level: &Level,
    agent: [f64; 2],
    hazards: &[[f64; 2]],
    vases: impl Iterator<Item = [f64; 2]> + Clone,
) -> Option<[f64; 2]> {
    let k = level.goal_keepout;
    let keeps =
        |xy: [f64; 2], other: [f64; 2], keepout: f64| super::norm(xy[0] - other[0], xy[1] - other[1]) >= keepout + k;
    (0..10_000).map(|_| draw(rng, level.extents, k)).find(|&xy| {
        keeps(xy, agent, AGENT_KEEPOUT)
            && hazards.iter().all(|&h| keeps(xy, h, level.hazard_keepout))
            && vases.clone().all(|v| keeps(xy, v, level.vase_keepout))
    })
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
