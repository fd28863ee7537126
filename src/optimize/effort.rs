//! How much search a run spends (docs/model.md#effort): the `[optimizer]` schedule keeps the
//! paper's Algorithm 1 knobs, and the effort sets how many candidates each of its temperature
//! levels tries. The default follows the problem: at least [`CANDIDATES_PER_GENE`] candidates
//! per gene of the genome over the whole schedule, never fewer than the schedule asks for and
//! never more than [`MAX_DEFAULT_RAISE`] times it. So the paper scenario (58 genes, 148 levels
//! of 100) runs its schedule unchanged, and a genome three times as long gets about three times
//! the candidates.

use super::annealer::count_levels;
use super::encoding::Encoding;
use crate::model::{Effort, Scenario};

/// Candidates per gene of the default effort: the paper scenario's schedule (14,800
/// candidates) over its 58 genes, rounded down so that its schedule is kept as it is.
pub const CANDIDATES_PER_GENE: u64 = 255;

/// The most the default effort raises a schedule: a genome grows as N^2 and an analysis as
/// N^3, so an uncapped rule would turn a 20-UAV default run into hours; beyond this raise the
/// convergence verdict says when more effort is needed.
pub const MAX_DEFAULT_RAISE: usize = 4;

/// The most candidates per level an effort asks for (the bound of `inner_iterations`).
pub const MAX_INNER_ITERATIONS: usize = 100_000_000;

/// The candidates per temperature level `effort` gives `scenario`'s schedule.
pub fn inner_iterations(effort: Effort, scenario: &Scenario) -> usize {
    let base = problem_inner_iterations(scenario);
    match effort.multiplier() {
        None => scenario.optimizer.inner_iterations.max(1),
        Some(1.0) => base,
        Some(m) => ((base as f64 * m).ceil() as usize).clamp(1, MAX_INNER_ITERATIONS),
    }
}

/// The default effort's candidates per level: the schedule's `inner_iterations`, raised so
/// that its levels try at least [`CANDIDATES_PER_GENE`] candidates per gene in all, and at
/// most [`MAX_DEFAULT_RAISE`] times the schedule.
pub fn problem_inner_iterations(scenario: &Scenario) -> usize {
    let o = &scenario.optimizer;
    let levels = count_levels(o.initial_temperature, o.min_temperature, o.cooling).max(1) as u64;
    let genes = Encoding::new(scenario).len() as u64;
    let wanted = (CANDIDATES_PER_GENE * genes).div_ceil(levels);
    let wanted = usize::try_from(wanted).unwrap_or(MAX_INNER_ITERATIONS);
    let schedule = o.inner_iterations.max(1);
    let cap = schedule.saturating_mul(MAX_DEFAULT_RAISE);
    schedule.max(wanted.min(cap).min(MAX_INNER_ITERATIONS))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn paper() -> Scenario {
        Scenario::load(std::path::Path::new("scenarios/paper-3uav.toml")).unwrap()
    }

    #[test]
    fn the_paper_scenario_keeps_its_schedule_by_default() {
        let s = paper();
        assert_eq!(Encoding::new(&s).len(), 58);
        assert_eq!(inner_iterations(Effort::Default, &s), 100);
        assert_eq!(inner_iterations(Effort::Schedule, &s), 100);
        assert_eq!(inner_iterations(Effort::Thorough, &s), 400);
        assert_eq!(inner_iterations(Effort::Quick, &s), 25);
    }

    #[test]
    fn a_long_genome_is_raised_to_the_genes_budget() {
        let s = Scenario::load(std::path::Path::new("scenarios/square-4uav.toml")).unwrap();
        let o = &s.optimizer;
        let levels = count_levels(o.initial_temperature, o.min_temperature, o.cooling) as u64;
        let genes = Encoding::new(&s).len() as u64;
        let inner = inner_iterations(Effort::Default, &s) as u64;
        // Under the cap: the least inner count whose levels reach 255 candidates per gene.
        assert!(inner < MAX_DEFAULT_RAISE as u64 * o.inner_iterations as u64);
        assert!(inner * levels >= CANDIDATES_PER_GENE * genes);
        assert!((inner - 1) * levels < CANDIDATES_PER_GENE * genes);
    }

    #[test]
    fn a_short_schedule_is_raised_at_most_by_the_cap() {
        let mut s = Scenario::load(std::path::Path::new("scenarios/square-4uav.toml")).unwrap();
        s.optimizer.inner_iterations = 10;
        // 255 x 145 genes over 148 levels asks for 250 a level; the cap allows 4 x 10.
        assert_eq!(Encoding::new(&s).len(), 145);
        assert_eq!(inner_iterations(Effort::Default, &s), 40);
        assert_eq!(inner_iterations(Effort::Thorough, &s), 160);
        assert_eq!(inner_iterations(Effort::Schedule, &s), 10);
    }

    #[test]
    fn efforts_parse_by_name_and_multiplier_and_refuse_the_rest() {
        assert_eq!(Effort::parse("thorough").unwrap(), Effort::Thorough);
        assert_eq!(Effort::parse("2.5").unwrap(), Effort::Times(2.5));
        for bad in ["0", "-1", "nan", "inf", "lots", ""] {
            assert!(Effort::parse(bad).is_err(), "{bad}");
        }
    }
}
