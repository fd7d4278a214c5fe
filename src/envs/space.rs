//! Observation and action spaces (Gymnasium's `Discrete` and `Box`, f32 bounds).

use serde::de::{Deserializer, Error as _};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

/// A box of f32 vectors, per-dimension [low, high]; bounds may be infinite.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxSpace {
    pub low: Vec<f32>,
    pub high: Vec<f32>,
}

impl BoxSpace {
    /// A box from its bounds; both must have the same length.
    pub fn new(low: Vec<f32>, high: Vec<f32>) -> Self {
        assert_eq!(low.len(), high.len(), "BoxSpace bounds differ in length");
        BoxSpace { low, high }
    }
    /// The symmetric box [-high, high].
    pub fn symmetric(high: &[f32]) -> Self {
        BoxSpace::new(high.iter().map(|h| -h).collect(), high.to_vec())
    }
    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.low.len()
    }
    /// Whether `x` has the right length and lies inside the bounds (NaN never does).
    pub fn contains(&self, x: &[f32]) -> bool {
        x.len() == self.dim() && x.iter().zip(&self.low).zip(&self.high).all(|((v, lo), hi)| *v >= *lo && *v <= *hi)
    }
}

/// JSON has no infinity: an unbounded side is written as `null`.
fn finite_or_null(v: &[f32]) -> Vec<Option<f32>> {
    v.iter().map(|x| x.is_finite().then_some(*x)).collect()
}

impl Serialize for BoxSpace {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(4))?;
        m.serialize_entry("type", "box")?;
        m.serialize_entry("shape", &[self.dim()])?;
        m.serialize_entry("low", &finite_or_null(&self.low))?;
        m.serialize_entry("high", &finite_or_null(&self.high))?;
        m.end()
    }
}

/// An action space.
#[derive(Clone, Debug, PartialEq)]
pub enum Space {
    /// Actions 0..n.
    Discrete(usize),
    /// Real vectors in a box.
    Box(BoxSpace),
}

impl Space {
    /// Number of policy outputs this space needs: n logits, or one mean per dimension.
    pub fn num_outputs(&self) -> usize {
        match self {
            Space::Discrete(n) => *n,
            Space::Box(b) => b.dim(),
        }
    }
    /// Short human-readable form, e.g. `Discrete(2)` or `Box(-2..2, (1,))`.
    pub fn describe(&self) -> String {
        match self {
            Space::Discrete(n) => format!("Discrete({n})"),
            Space::Box(b) => describe_box(b),
        }
    }
}

/// A bound as Gymnasium prints it (`inf`, `-inf`, or the number).
fn bound(v: f32) -> String {
    match v {
        f32::INFINITY => "inf".into(),
        f32::NEG_INFINITY => "-inf".into(),
        v => format!("{v}"),
    }
}

/// Short human-readable form of a box.
pub fn describe_box(b: &BoxSpace) -> String {
    let lows: Vec<String> = b.low.iter().map(|v| bound(*v)).collect();
    let highs: Vec<String> = b.high.iter().map(|v| bound(*v)).collect();
    format!("Box([{}], [{}], ({},))", lows.join(", "), highs.join(", "), b.dim())
}

/// Boxes of more dimensions than this are summarized by `describe_brief`.
const BRIEF_DIMS: usize = 8;

/// A line's worth: `describe` for a box of up to 8 dimensions; past that its shape and the
/// range of its bounds, e.g. `Box((60,), low -inf..-1, high 1..inf)`.
pub fn describe_brief(space: &Space) -> String {
    match space {
        Space::Box(b) if b.dim() > BRIEF_DIMS => {
            let range = |v: &[f32]| {
                let (lo, hi) = v.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
                if lo == hi {
                    bound(lo)
                } else {
                    format!("{}..{}", bound(lo), bound(hi))
                }
            };
            format!("Box(({},), low {}, high {})", b.dim(), range(&b.low), range(&b.high))
        }
        s => s.describe(),
    }
}

impl Serialize for Space {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Space::Discrete(n) => {
                let mut m = s.serialize_map(Some(2))?;
                m.serialize_entry("type", "discrete")?;
                m.serialize_entry("n", n)?;
                m.end()
            }
            Space::Box(b) => b.serialize(s),
        }
    }
}

/// The serialized shape of a space: `{"type": "discrete", "n"}` or `{"type": "box", "low", "high"}`.
#[derive(Deserialize)]
struct SpaceJson {
    #[serde(rename = "type")]
    kind: String,
    n: Option<usize>,
    low: Option<Vec<Option<f32>>>,
    high: Option<Vec<Option<f32>>>,
}

fn bounds(v: Option<Vec<Option<f32>>>, inf: f32, what: &str) -> Result<Vec<f32>, String> {
    Ok(v.ok_or_else(|| format!("a box space needs '{what}'"))?.into_iter().map(|x| x.unwrap_or(inf)).collect())
}

impl TryFrom<SpaceJson> for Space {
    type Error = String;
    fn try_from(j: SpaceJson) -> Result<Self, String> {
        match j.kind.as_str() {
            "discrete" => Ok(Space::Discrete(j.n.ok_or("a discrete space needs 'n'")?)),
            "box" => {
                let low = bounds(j.low, f32::NEG_INFINITY, "low")?;
                let high = bounds(j.high, f32::INFINITY, "high")?;
                if low.len() != high.len() {
                    return Err("box bounds differ in length".into());
                }
                Ok(Space::Box(BoxSpace { low, high }))
            }
            other => Err(format!("unknown space type '{other}' (discrete or box)")),
        }
    }
}

impl<'de> Deserialize<'de> for Space {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Space::try_from(SpaceJson::deserialize(d)?).map_err(D::Error::custom)
    }
}

impl<'de> Deserialize<'de> for BoxSpace {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Space::deserialize(d)? {
            Space::Box(b) => Ok(b),
            Space::Discrete(_) => Err(D::Error::custom("expected a box space")),
        }
    }
}
