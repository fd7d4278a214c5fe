//! Box2D's contact events as Gymnasium's `ContactDetector` sees them. Gymnasium keeps one flag
//! per foot, set by `BeginContact` and cleared by `EndContact` of *any* terrain fixture: a foot
//! that slides from one edge onto the next gets the new edge's begin and the old edge's end in
//! one step, and whichever Box2D processes last wins. Box2D keeps its contacts in a list, newest
//! first (a contact is made when two fat AABBs start to overlap and pushed on the list's head;
//! pairs found together are made in ascending proxy order), and walks it from the head at the
//! start of every step: so the flag ends as the event of the *oldest* contact that had one —
//! often the end of the edge being left, while the foot stands on the next (Box2D's walker
//! reports no contact for much of its stance). A hull contact that begins ends the episode.
//!
//! Emulated here per walker part: the terrain colliders in Box2D's broad-phase proximity (fat
//! AABBs: `b2_aabbExtension` = 0.1 m around both; Box2D's hysteresis left out), oldest first,
//! each touching when within the touching distance at the step's start; and Box2D's
//! time-of-impact pass, which begins a contact within the step when a part lands on terrain
//! it was not touching (here: rapier's contact pushed during the step).

/// Contacts a part keeps at most (a foot is near 2–4 edges; a fall on a box can add a few).
const CAPACITY: usize = 16;
/// Box2D's `b2_aabbExtension`: each proxy's AABB is fattened by this much.
pub(super) const AABB_MARGIN: f32 = 0.1;

/// One Box2D contact: the terrain collider (in Box2D's proxy order: boxes, then edges), the
/// step it was made at, and whether its shapes touch.
#[derive(Clone, Copy, Debug, Default)]
struct Contact {
    terrain: u32,
    made: u32,
    touching: bool,
}

/// One walker part's contacts and Gymnasium's flag for it.
#[derive(Clone, Copy, Debug)]
pub(super) struct ContactList {
    items: [Contact; CAPACITY],
    len: usize,
    /// Gymnasium's `ground_contact` (for the hull: that a contact began).
    pub(super) flag: bool,
}

impl Default for ContactList {
    fn default() -> Self {
        ContactList { items: [Contact::default(); CAPACITY], len: 0, flag: false }
    }
}

impl ContactList {
    /// Box2D's collide phase at the start of step `step`, from `proximity`: the terrain now in
    /// proximity and whether each touches. Contacts out of proximity are destroyed (an end if
    /// they touched), new ones made, every one updated, the events applied newest first.
    /// Returns whether a contact began.
    pub(super) fn collide(&mut self, step: u32, proximity: &[(u32, bool)]) -> bool {
        // events of the existing contacts, and the survivors
        let mut oldest_event: Option<(u32, u32, bool)> = None;
        let mut began = false;
        let mut note = |c: &Contact, begin: bool| {
            began |= begin;
            let key = (c.made, c.terrain, begin);
            if oldest_event.is_none_or(|e| (key.0, key.1) < (e.0, e.1)) {
                oldest_event = Some(key);
            }
        };
        let mut kept = 0;
        for k in 0..self.len {
            let mut c = self.items[k];
            match proximity.iter().find(|p| p.0 == c.terrain) {
                None => {
                    if c.touching {
                        note(&c, false);
                    }
                }
                Some(&(_, touching)) => {
                    if touching != c.touching {
                        note(&c, touching);
                    }
                    c.touching = touching;
                    self.items[kept] = c;
                    kept += 1;
                }
            }
        }
        self.len = kept;
        // new contacts, made in ascending proxy order, updated in the same pass
        let mut fresh = [(0u32, false); CAPACITY];
        let mut n_fresh = 0;
        for &(terrain, touching) in proximity {
            if n_fresh < CAPACITY && !self.items[..self.len].iter().any(|c| c.terrain == terrain) {
                fresh[n_fresh] = (terrain, touching);
                n_fresh += 1;
            }
        }
        fresh[..n_fresh].sort_unstable_by_key(|f| f.0);
        for &(terrain, touching) in &fresh[..n_fresh] {
            if self.len == CAPACITY {
                break;
            }
            let c = Contact { terrain, made: step, touching };
            if touching {
                note(&c, true);
            }
            self.items[self.len] = c;
            self.len += 1;
        }
        if let Some((_, _, begin)) = oldest_event {
            self.flag = begin;
        }
        began
    }

    /// Box2D's time-of-impact pass after the solve: `pushed(terrain)` says whether the part hit
    /// that terrain during the step. A contact that did not touch and was hit begins (sets the
    /// flag). Returns whether one began.
    pub(super) fn impacts(&mut self, pushed: impl Fn(u32) -> bool) -> bool {
        let mut began = false;
        for c in self.items[..self.len].iter_mut() {
            if !c.touching && pushed(c.terrain) {
                c.touching = true;
                began = true;
            }
        }
        if began {
            self.flag = true;
        }
        began
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_oldest_contact_with_an_event_sets_the_flag() {
        let mut feet = ContactList::default();
        // step 1: lands on edge 5 (edge 6 near, not touching)
        assert!(feet.collide(1, &[(5, true), (6, false)]));
        assert!(feet.flag);
        // step 2: slides onto 6 and off 5 in the same step: 5 is older, its end wins
        assert!(feet.collide(2, &[(5, false), (6, true)]));
        assert!(!feet.flag, "Box2D processes the newer contact's begin first, then the older's end");
        // step 3: nothing changes: the flag stays cleared although edge 6 touches
        assert!(!feet.collide(3, &[(5, false), (6, true)]));
        assert!(!feet.flag);
        // step 4: edge 5 leaves proximity (no event: it did not touch); edge 7 begins
        assert!(feet.collide(4, &[(6, true), (7, true)]));
        assert!(feet.flag);
        // step 5: lifts off everything: ends clear it
        assert!(!feet.collide(5, &[(6, false), (7, false)]));
        assert!(!feet.flag);
        // a hit during the step begins a contact that did not touch at its start
        assert!(feet.impacts(|t| t == 7));
        assert!(feet.flag);
    }

    #[test]
    fn among_contacts_made_together_the_lower_proxy_is_older() {
        let mut feet = ContactList::default();
        assert!(feet.collide(1, &[(9, false), (8, false)]) == false);
        // both change in one step: 8 (made first, older) wins with its begin over 9's... both begin
        feet.collide(2, &[(8, true), (9, true)]);
        assert!(feet.flag);
        // 8 ends, 9 stays: 8's end is the only event
        feet.collide(3, &[(8, false), (9, true)]);
        assert!(!feet.flag);
        // 9 ends, 8 begins: 8 is older, its begin wins
        feet.collide(4, &[(8, true), (9, false)]);
        assert!(feet.flag);
    }
}
