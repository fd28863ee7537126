//! Whatever the bytes, reading a scenario or design gives a value or an error, never a panic.

use coopnav::model::Scenario;
use coopnav::model::archive_file::design_or_solution_from_toml_str;
use proptest::prelude::*;

const DESIGN: &str = include_str!("../data/paper-ld.toml");

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn mutated_scenarios_never_panic(
        pos in any::<prop::sample::Index>(),
        len in 0usize..40,
        junk in "[ -~\n]{0,12}",
    ) {
        let text = coopnav::model::scenario::PAPER_SCENARIO;
        let at = pos.index(text.len());
        let end = (at + len).min(text.len());
        if text.is_char_boundary(at) && text.is_char_boundary(end) {
            let mutated = format!("{}{}{}", &text[..at], junk, &text[end..]);
            if let Err(e) = Scenario::from_toml_str(&mutated, "m.toml") {
                prop_assert!(e.to_string().starts_with("m.toml"));
            }
        }
    }

    #[test]
    fn mutated_designs_never_panic(
        pos in any::<prop::sample::Index>(),
        len in 0usize..20,
        junk in "[0-9,\\[\\] \n]{0,8}",
        index in prop::option::of(0usize..4),
    ) {
        let s = Scenario::paper();
        let at = pos.index(DESIGN.len());
        let end = (at + len).min(DESIGN.len());
        let mutated = format!("{}{}{}", &DESIGN[..at], junk, &DESIGN[end..]);
        if let Err(e) = design_or_solution_from_toml_str(&mutated, "d.toml", &s, index) {
            prop_assert!(e.to_string().starts_with("d.toml"));
        }
    }
}
