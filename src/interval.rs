//! Interval arithmetic over f64 for the envs' step equations.
//!
//! Every operation rounds outward by one ulp of its result. That alone contains the env's own
//! f64 arithmetic: round-to-nearest is monotone, so the env's rounded result for operands inside
//! the intervals lies between the rounded results at the interval's extreme operands, and the
//! ulp covers libm's sin/cos (within one ulp of the truth) and any fused multiply-add.
//! Quantities Gymnasium computes in float32 get [`Iv::round_f32`] after each operation (the
//! relative float32 rounding, 2^-24, plus the smallest subnormal).

/// A closed interval `[lo, hi]` (`lo <= hi`; infinite ends allowed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iv {
    pub lo: f64,
    pub hi: f64,
}

/// The whole real line (what a division by an interval holding 0 gives).
pub const ENTIRE: Iv = Iv { lo: f64::NEG_INFINITY, hi: f64::INFINITY };

impl Iv {
    /// `[lo, hi]`.
    pub fn new(lo: f64, hi: f64) -> Iv {
        debug_assert!(lo <= hi, "interval [{lo}, {hi}]");
        Iv { lo, hi }
    }
    /// The point `v`.
    pub fn point(v: f64) -> Iv {
        Iv { lo: v, hi: v }
    }
    /// The smallest interval holding `a` and `b`.
    pub fn of(a: f64, b: f64) -> Iv {
        Iv { lo: a.min(b), hi: a.max(b) }
    }
    /// A constant as Gymnasium may use it: the f64 value, or rounded to float32 where numpy's
    /// promotion rounds it (the interval holds both).
    pub fn const_f32_or_f64(c: f64) -> Iv {
        Iv::of(c, c as f32 as f64)
    }
    /// Widened by one ulp on each side.
    fn out(lo: f64, hi: f64) -> Iv {
        Iv { lo: lo.next_down(), hi: hi.next_up() }
    }
    /// Widened to hold the float32 rounding of every value inside.
    pub fn round_f32(self) -> Iv {
        let m = |v: f64| v.abs() * (1.0 / (1u64 << 23) as f64) + 1e-45;
        Iv { lo: self.lo - m(self.lo), hi: self.hi + m(self.hi) }
    }
    /// Its float32 rounding, as an observation stores it (rounding is monotone: exact).
    pub fn to_f32(self) -> Iv {
        Iv { lo: self.lo as f32 as f64, hi: self.hi as f32 as f64 }
    }
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }
    pub fn mid(self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
    /// Whether every value of `self` lies in `other`.
    pub fn within(self, other: Iv) -> bool {
        self.lo >= other.lo && self.hi <= other.hi
    }
    /// Whether the two share a value.
    pub fn meets(self, other: Iv) -> bool {
        self.lo <= other.hi && other.lo <= self.hi
    }
    /// The common part, if any.
    pub fn intersect(self, other: Iv) -> Option<Iv> {
        let (lo, hi) = (self.lo.max(other.lo), self.hi.min(other.hi));
        (lo <= hi).then_some(Iv { lo, hi })
    }
    /// The smallest interval holding both.
    pub fn hull(self, other: Iv) -> Iv {
        Iv { lo: self.lo.min(other.lo), hi: self.hi.max(other.hi) }
    }
    pub fn add(self, o: Iv) -> Iv {
        Iv::out(self.lo + o.lo, self.hi + o.hi)
    }
    pub fn sub(self, o: Iv) -> Iv {
        Iv::out(self.lo - o.hi, self.hi - o.lo)
    }
    pub fn neg(self) -> Iv {
        Iv { lo: -self.hi, hi: -self.lo }
    }
    pub fn mul(self, o: Iv) -> Iv {
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        // 0 * inf is NaN: the product of an unbounded interval with one holding 0 is unbounded
        if p.iter().any(|v| v.is_nan()) {
            return ENTIRE;
        }
        Iv::out(p.iter().copied().fold(f64::INFINITY, f64::min), p.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    }
    /// Times the constant `c`.
    pub fn scale(self, c: f64) -> Iv {
        self.mul(Iv::point(c))
    }
    /// Plus the constant `c`.
    pub fn shift(self, c: f64) -> Iv {
        self.add(Iv::point(c))
    }
    pub fn div(self, o: Iv) -> Iv {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            return ENTIRE;
        }
        let q = [self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi];
        if q.iter().any(|v| v.is_nan()) {
            return ENTIRE;
        }
        Iv::out(q.iter().copied().fold(f64::INFINITY, f64::min), q.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    }
    /// `x * x` of one quantity (tighter than `mul` of the interval with itself).
    pub fn sqr(self) -> Iv {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Iv { lo: 0.0, hi: a.max(b).next_up() }
        } else {
            Iv { lo: a.min(b).next_down().max(0.0), hi: a.max(b).next_up() }
        }
    }
    /// `clamp(x, lo, hi)` of every value (monotone: exact).
    pub fn clamp(self, lo: f64, hi: f64) -> Iv {
        Iv { lo: self.lo.clamp(lo, hi), hi: self.hi.clamp(lo, hi) }
    }
    /// `sin` over the interval.
    pub fn sin(self) -> Iv {
        // sin peaks at pi/2 + 2k pi and bottoms at -pi/2 + 2k pi
        trig(self, f64::sin, std::f64::consts::FRAC_PI_2)
    }
    /// `cos` over the interval.
    pub fn cos(self) -> Iv {
        trig(self, f64::cos, 0.0)
    }
}

/// `f` (sin or cos) over `x`, where `f` peaks (1) at `peak + 2k pi` and bottoms (-1) at
/// `peak + pi + 2k pi` and is monotone in between.
fn trig(x: Iv, f: fn(f64) -> f64, peak: f64) -> Iv {
    use std::f64::consts::{PI, TAU};
    if !(x.lo.is_finite() && x.hi.is_finite()) || x.width() >= TAU {
        return Iv { lo: -1.0, hi: 1.0 };
    }
    // whether some peak + offset + 2k pi lies in x, deciding near-misses as hits (pi is rounded)
    let holds = |offset: f64| {
        let k = ((x.lo - peak - offset) / TAU - 1e-9).ceil();
        peak + offset + k * TAU <= x.hi + 1e-9 * (1.0 + x.hi.abs())
    };
    let (a, b) = (f(x.lo), f(x.hi));
    // libm's sin and cos are within an ulp of the truth; values are at most 1 in magnitude
    let slack = 4.0 * f64::EPSILON;
    let hi = if holds(0.0) { 1.0 } else { (a.max(b) + slack).min(1.0) };
    let lo = if holds(PI) { -1.0 } else { (a.min(b) - slack).max(-1.0) };
    Iv { lo, hi }
}

/// A box of intervals (one per state dimension).
pub type IvBox = Vec<Iv>;

/// Whether box `a` lies inside box `b`.
pub fn box_within(a: &[Iv], b: &[Iv]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.within(*y))
}

/// The smallest box holding both.
pub fn box_hull(a: &[Iv], b: &[Iv]) -> IvBox {
    a.iter().zip(b).map(|(x, y)| x.hull(*y)).collect()
}

/// Whether the point `x` lies in the box.
pub fn box_contains(b: &[Iv], x: &[f64]) -> bool {
    b.iter().zip(x).all(|(i, v)| i.lo <= *v && *v <= i.hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trig_bounds_hold_sampled_values_and_reach_the_extremes() {
        use rand::RngExt;
        let mut rng = crate::seeds::stream(7, 0);
        let mut next = || rng.random::<f64>();
        for _ in 0..2000 {
            let lo = -10.0 + 20.0 * next();
            let hi = lo + 3.0 * next() * next();
            let (s, c) = (Iv::new(lo, hi).sin(), Iv::new(lo, hi).cos());
            for k in 0..=50 {
                let v = lo + (hi - lo) * k as f64 / 50.0;
                assert!(s.lo <= v.sin() && v.sin() <= s.hi, "sin {v} not in {s:?}");
                assert!(c.lo <= v.cos() && v.cos() <= c.hi, "cos {v} not in {c:?}");
            }
        }
        // the peak of sin at pi/2 and the trough of cos at pi are inside
        assert_eq!(Iv::new(1.5, 1.6).sin().hi, 1.0);
        assert_eq!(Iv::new(3.1, 3.2).cos().lo, -1.0);
        // a monotone piece is tight
        let s = Iv::new(0.1, 0.2).sin();
        assert!(s.lo > 0.0998 && s.hi < 0.1988);
    }

    #[test]
    fn arithmetic_holds_the_rounded_results() {
        let (a, b) = (Iv::new(-0.3, 0.7), Iv::new(1.1, 2.5));
        for &x in &[-0.3, 0.0, 0.1, 0.7] {
            for &y in &[1.1, 1.7, 2.5] {
                assert!(a.mul(b).lo <= x * y && x * y <= a.mul(b).hi);
                assert!(a.div(b).lo <= x / y && x / y <= a.div(b).hi);
                assert!(a.sub(b).lo <= x - y && x - y <= a.sub(b).hi);
            }
        }
        assert_eq!(b.div(a), ENTIRE);
        assert_eq!(a.sqr().lo, 0.0);
        assert!(Iv::point(0.1).round_f32().within(Iv::new(0.0999999, 0.1000001)));
        assert!(Iv::point(0.1).round_f32().lo <= 0.1f32 as f64 && 0.1f32 as f64 <= Iv::point(0.1).round_f32().hi);
    }
}
