//! The Pareto archive (docs/spec.md §6): feasible, mutually non-dominated members, one per
//! objective vector. Objective values within [`REL_TOL`] relative of each other count as equal.

/// Relative tolerance under which two objective values are equal.
pub const REL_TOL: f64 = 1e-9;

/// `a` and `b` are equal within [`REL_TOL`] relative.
pub fn approx_eq(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= REL_TOL * a.abs().max(b.abs())
}

/// `a` is strictly better (smaller) than `b`, beyond the tolerance.
fn less(a: f64, b: f64) -> bool {
    a < b && !approx_eq(a, b)
}

/// Every objective of `a` equals that of `b` within the tolerance.
pub fn same_objectives(a: &[f64; 3], b: &[f64; 3]) -> bool {
    (0..3).all(|k| approx_eq(a[k], b[k]))
}

/// `a` dominates `b` (minimisation): no worse in every objective, better in one.
pub fn dominates(a: &[f64; 3], b: &[f64; 3]) -> bool {
    (0..3).all(|k| !less(b[k], a[k])) && (0..3).any(|k| less(a[k], b[k]))
}

/// What an insertion did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Insertion {
    /// The candidate entered; `removed` members it dominates left.
    Entered { removed: usize },
    /// Infeasible: never archived.
    Infeasible,
    /// A member dominates the candidate.
    Dominated,
    /// A member has the same objective vector (the incumbent stays).
    Duplicate,
}

impl Insertion {
    /// The candidate is now a member.
    pub fn entered(self) -> bool {
        matches!(self, Insertion::Entered { .. })
    }
}

/// One member: its objective vector and its payload.
#[derive(Debug, Clone, PartialEq)]
pub struct Member<T> {
    pub objectives: [f64; 3],
    pub item: T,
}

/// The archive, in insertion order of its surviving members.
#[derive(Debug, Clone, PartialEq)]
pub struct Archive<T> {
    members: Vec<Member<T>>,
}

impl<T> Default for Archive<T> {
    fn default() -> Self {
        Self {
            members: Vec::new(),
        }
    }
}

impl<T> Archive<T> {
    /// An empty archive.
    pub fn new() -> Self {
        Self::default()
    }

    /// Offers a candidate; only feasible, non-dominated, new objective vectors enter.
    pub fn insert(&mut self, objectives: [f64; 3], feasible: bool, item: T) -> Insertion {
        if !feasible || objectives.iter().any(|x| !x.is_finite()) {
            return Insertion::Infeasible;
        }
        for m in &self.members {
            if same_objectives(&m.objectives, &objectives) {
                return Insertion::Duplicate;
            }
            if dominates(&m.objectives, &objectives) {
                return Insertion::Dominated;
            }
        }
        let before = self.members.len();
        self.members
            .retain(|m| !dominates(&objectives, &m.objectives));
        let removed = before - self.members.len();
        self.members.push(Member { objectives, item });
        Insertion::Entered { removed }
    }

    /// Whether a feasible candidate with these objectives would enter: finite, not dominated
    /// by a member and not equal to one. Exactly the test [`Archive::insert`] applies.
    pub fn would_enter(&self, objectives: [f64; 3]) -> bool {
        objectives.iter().all(|x| x.is_finite())
            && self.members.iter().all(|m| {
                !same_objectives(&m.objectives, &objectives)
                    && !dominates(&m.objectives, &objectives)
            })
    }

    /// The members.
    pub fn members(&self) -> &[Member<T>] {
        &self.members
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// No members.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// The objective vectors.
    pub fn points(&self) -> Vec<[f64; 3]> {
        self.members.iter().map(|m| m.objectives).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominance_and_duplicates() {
        let mut a = Archive::new();
        assert!(a.insert([2.0, 2.0, 2.0], true, 0).entered());
        assert_eq!(
            a.insert([2.0, 2.0, 2.0 + 1e-12], true, 1),
            Insertion::Duplicate
        );
        assert_eq!(a.insert([3.0, 2.0, 2.0], true, 2), Insertion::Dominated);
        assert_eq!(a.insert([1.0, 1.0, 1.0], false, 3), Insertion::Infeasible);
        assert_eq!(
            a.insert([1.0, 2.0, 2.0], true, 4),
            Insertion::Entered { removed: 1 }
        );
        assert!(a.insert([5.0, 0.5, 2.0], true, 5).entered());
        assert_eq!(a.len(), 2);
        assert!(!a.would_enter([5.0, 0.5, 2.0]));
        assert!(!a.would_enter([6.0, 0.5, 2.0]));
        assert!(!a.would_enter([0.0, f64::NAN, 0.0]));
        assert!(a.would_enter([4.0, 0.5, 2.0]));
        assert!(a.would_enter([9.0, 0.1, 9.0]));
    }

    #[test]
    fn weighted_sums_that_round_differently_are_equal() {
        // 0.7 * 8 + 0.3 * 13 and 0.7 * 11 + 0.3 * 6 are both 9.5 in exact arithmetic.
        let x = 0.7 * 8.0 + 0.3 * 13.0;
        let y = 0.7 * 11.0 + 0.3 * 6.0;
        let mut a = Archive::new();
        assert!(a.insert([1.0, x, 1.0], true, 0).entered());
        assert_eq!(a.insert([1.0, y, 1.0], true, 1), Insertion::Duplicate);
    }
}
