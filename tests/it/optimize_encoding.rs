//! Genome round trips (docs/spec.md §6 encoding).

use crate::util;

use coopnav::model::Scenario;
use coopnav::optimize::Encoding;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// A valid (masked) design survives encode then decode, for the paper and the small scenario.
    #[test]
    fn decode_of_encode_is_identity(
        seed in any::<u64>(),
        density in 0.0f64..1.0,
        small in any::<bool>(),
    ) {
        let s = if small { util::small_scenario() } else { Scenario::paper() };
        let e = Encoding::new(&s);
        let mut rng = util::rng(seed);
        let d = util::random_design(&s, &mut rng, density);
        let g = e.encode(&d);
        prop_assert_eq!(g.len(), e.len());
        prop_assert_eq!(e.decode(&g), d);
    }

    /// Any genome decodes to a design that the hardware rules accept, and re-encodes to a
    /// canonical genome that decodes to the same design.
    #[test]
    fn encode_of_decode_is_canonical(seed in any::<u64>()) {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut rng = util::rng(seed);
        let g = e.random(&mut rng);
        let d = e.decode(&g);
        let text = d.to_toml(&s, "");
        prop_assert!(coopnav::model::Design::from_toml_str(&text, "x", &s).is_ok());
        let c = e.encode(&d);
        prop_assert_eq!(e.decode(&c), d);
        // Genes in range.
        for (k, v) in c.iter().enumerate() {
            prop_assert!(*v < e.cardinality(k));
        }
    }
}

#[test]
fn gene_layout_matches_the_model() {
    let s = Scenario::paper();
    let e = Encoding::new(&s);
    let n = 3;
    assert_eq!(e.len(), 3 * n + 1 + 2 * (3 * n * n - 2 * n + n));
    let mut d = coopnav::model::Design::richest(&s);
    d.sc.gnss = vec![1, 2, 3];
    d.sc.vision = vec![0, 2, 1];
    d.sc.uwb = vec![2, 0, 2];
    d.topologies[1].host = vec![2, 2, 0];
    d.apply_hardware_mask();
    let g = e.encode(&d);
    assert_eq!(&g[..10], &[1, 1, 0, 2, 0, 2, 3, 1, 1, 2]);
    let ft = e.host_offset(1);
    assert_eq!(&g[ft..ft + 3], &[2, 2, 0]);
    // MT(1,2,1) is a UWB range between UAV 1 and 2; UAV 2 has no UWB, so it is masked.
    assert_eq!(g[10 + 1], 0);
    // MT(1,3,1): both have UWB.
    assert_eq!(g[10 + 2], 1);
}
