//! Archive invariants under any sequence of insertions.

use coopnav::optimize::archive::{Archive, dominates, same_objectives};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = ([f64; 3], bool)> {
    // Small integer grids make ties and dominance frequent; the scale tests the tolerance.
    (
        0u8..6,
        0u8..6,
        0u8..6,
        any::<bool>(),
        prop_oneof![Just(1.0), Just(0.1), Just(1e6)],
    )
        .prop_map(|(a, b, c, f, s)| {
            (
                [f64::from(a) * s, f64::from(b) * 0.1 * 3.0, f64::from(c) * s],
                f,
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn members_stay_feasible_non_dominated_and_distinct(
        points in prop::collection::vec(point(), 0..60),
    ) {
        let mut a = Archive::new();
        for (k, (p, feasible)) in points.iter().enumerate() {
            let ins = a.insert(*p, *feasible, k);
            if !feasible {
                prop_assert!(!ins.entered());
            }
        }
        let m = a.members();
        for x in m {
            prop_assert!(points[x.item].1, "an infeasible point entered");
        }
        for (i, x) in m.iter().enumerate() {
            for (j, y) in m.iter().enumerate() {
                if i != j {
                    prop_assert!(!dominates(&x.objectives, &y.objectives));
                    prop_assert!(!same_objectives(&x.objectives, &y.objectives));
                }
            }
        }
        // Every feasible point offered is dominated by or equal to a member.
        for (p, feasible) in &points {
            if *feasible {
                prop_assert!(m
                    .iter()
                    .any(|x| same_objectives(&x.objectives, p) || dominates(&x.objectives, p)));
            }
        }
    }
}
