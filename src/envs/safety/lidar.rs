//! Safety Gym's pseudo-lidar (`BaseTask._obs_lidar_pseudo`): 16 bins around the agent, each
//! reading the closeness `(3 − d) / 3` of the nearest object of one kind whose direction falls
//! in it, with aliasing into the two neighbouring bins by the direction's place in its bin.

use super::robot::Pose;
use std::f64::consts::TAU;

/// Bins per object kind.
pub const BINS: usize = 16;
/// Range: objects farther than this read 0.
pub const MAX_DIST: f64 = 3.0;

/// Write the lidar of `positions` (world x, y) as seen from `agent` into `out` (`BINS` values).
pub fn observe(agent: &Pose, positions: impl Iterator<Item = [f64; 2]>, out: &mut [f32]) {
    let mut bins = [0.0f64; BINS];
    let bin_size = TAU / BINS as f64;
    for [px, py] in positions {
        let [ex, ey] = agent.to_body(px - agent.x, py - agent.y);
        let dist = ex.hypot(ey);
        let angle = ey.atan2(ex).rem_euclid(TAU);
        let bin = ((angle / bin_size) as usize).min(BINS - 1);
        let sensor = (MAX_DIST - dist).max(0.0) / MAX_DIST;
        bins[bin] = bins[bin].max(sensor);
        let alias = (angle - bin_size * bin as f64) / bin_size;
        let (plus, minus) = ((bin + 1) % BINS, (bin + BINS - 1) % BINS);
        bins[plus] = bins[plus].max(alias * sensor);
        bins[minus] = bins[minus].max((1.0 - alias) * sensor);
    }
    for (o, b) in out.iter_mut().zip(bins) {
        *o = b as f32;
    }
}

/// The direction (body frame, as `bin_centre`) of the strongest bin, `None` when all read 0.
pub fn strongest_direction(bins: &[f32]) -> Option<f64> {
    let (best, value) = bins.iter().enumerate().fold((0, 0.0f32), |b, (i, v)| if *v > b.1 { (i, *v) } else { b });
    (value > 0.0).then(|| bin_centre(best))
}

/// The direction (radians, body frame, in (−π, π]) of the centre of `bin`.
pub fn bin_centre(bin: usize) -> f64 {
    let phi = (bin as f64 + 0.5) * TAU / BINS as f64;
    if phi > std::f64::consts::PI {
        phi - TAU
    } else {
        phi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_object_dead_ahead_reads_in_bin_zero_and_aliases_into_the_last() {
        // 1.5 ahead: closeness 0.5; angle 0 is the start of bin 0, so alias 0 puts all of it in bin 15 too
        let agent = Pose { x: 1.0, y: 2.0, heading: std::f64::consts::FRAC_PI_2 };
        let mut out = [0.0f32; BINS];
        observe(&agent, [[1.0, 3.5]].into_iter(), &mut out);
        assert!((out[0] - 0.5).abs() < 1e-6 && (out[15] - 0.5).abs() < 1e-6, "{out:?}");
        assert!(out[1] < 1e-6, "{out:?}");
        assert!(out[2..15].iter().all(|v| *v == 0.0));
    }

    #[test]
    fn the_nearest_object_wins_and_far_ones_read_zero() {
        let agent = Pose::default();
        let mut out = [0.0f32; BINS];
        // both in bin 4 (angle 1.7 rad); the nearer one (d = 1) reads 2/3
        let dir = [1.7f64.cos(), 1.7f64.sin()];
        observe(&agent, [[2.0 * dir[0], 2.0 * dir[1]], dir, [5.0, 0.0]].into_iter(), &mut out);
        assert!((out[4] - 2.0 / 3.0).abs() < 1e-6, "{out:?}");
        assert_eq!(out[8], 0.0);
    }
}
