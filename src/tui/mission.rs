//! Reading the mission for the \[Mission\] view: which phase holds an epoch, and which of a
//! design's measurements the analysis fuses at that epoch of the nominal flight. Plain
//! functions of the scenario and design, unit-tested; the fusion rule is the evaluator's own
//! (range, field of view and separation, docs/spec.md §1).

use crate::eval::dynamics::for_each_jacobian_row;
use crate::eval::structure::{Measurement, measurements};
use crate::model::scenario::NominalFlight;
use crate::model::{Design, Scenario};

/// Whether baseline `b`'s window (its `window`, or settle_steps..=horizon_steps) holds epoch
/// `k`.
pub fn in_window(scenario: &Scenario, b: usize, k: usize) -> bool {
    let (first, last) = scenario.window(b);
    (first..=last).contains(&k)
}

/// The phase at epoch `k`: the first baseline whose window holds it, if any.
pub fn phase_at(scenario: &Scenario, k: usize) -> Option<usize> {
    (0..scenario.baselines.len()).find(|&b| in_window(scenario, b, k))
}

/// The measurements of `design`'s baseline `b` that the analysis fuses at epoch `k` of
/// `flight`: those its MT switches on, kept when the evaluator's rule lets them through at
/// the nominal positions and headings of that epoch. Epoch 0 is the prior: nothing is fused
/// there, nor at an epoch past the flight or for a baseline the design lacks.
pub fn fused_at(
    scenario: &Scenario,
    design: &Design,
    b: usize,
    flight: &NominalFlight,
    k: usize,
) -> Vec<Measurement> {
    let (Some(t), Some(p)) = (design.topologies.get(b), flight.positions.get(k)) else {
        return Vec::new();
    };
    if k == 0 {
        return Vec::new();
    }
    let headings = flight.headings.get(k).map_or(&[][..], Vec::as_slice);
    measurements(scenario, &design.sc, t)
        .into_iter()
        .filter(|m| for_each_jacobian_row(m, p, headings, |_, _| {}))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::structure::MeasurementKind;
    use crate::tui::testdata::two_uav_mission;

    fn kinds(s: &Scenario, k: usize) -> Vec<MeasurementKind> {
        let design = Design::richest(s);
        let flight = s.nominal_flight();
        let mut out: Vec<_> = fused_at(s, &design, 0, &flight, k)
            .iter()
            .map(|m| m.kind)
            .filter(|kind| !matches!(kind, MeasurementKind::Gnss { .. }))
            .collect();
        out.sort();
        out
    }

    #[test]
    fn a_range_drops_out_of_range_and_a_bearing_outside_the_view_is_never_fused() {
        let s = two_uav_mission();
        let range = MeasurementKind::Range { a: 0, b: 1 };
        // A looks along +x at B (bearing 0, inside ±45 degrees); B looks along +x away from
        // A (bearing 180 degrees, outside): never fused.
        let seen_by_a = MeasurementKind::Bearing {
            observer: 0,
            target: 1,
        };
        // 10 m and 15 m apart: within 17 m.
        assert_eq!(kinds(&s, 1), vec![range, seen_by_a]);
        assert_eq!(kinds(&s, 2), vec![range, seen_by_a]);
        // 20 m and 25 m: out of range.
        assert_eq!(kinds(&s, 3), vec![seen_by_a]);
        assert_eq!(kinds(&s, 4), vec![seen_by_a]);
        // The prior and past the flight: nothing.
        assert_eq!(kinds(&s, 0), vec![]);
        assert_eq!(kinds(&s, 5), vec![]);
        // GNSS fixes have no range or view: both fused at every epoch of the flight.
        let design = Design::richest(&s);
        let gnss = fused_at(&s, &design, 0, &s.nominal_flight(), 4)
            .iter()
            .filter(|m| matches!(m.kind, MeasurementKind::Gnss { .. }))
            .count();
        assert_eq!(gnss, 2);
    }

    #[test]
    fn the_phase_is_the_first_baseline_whose_window_holds_the_epoch() {
        let s = two_uav_mission();
        // cruise: t 1..2 s (epochs 1, 2); approach: 2..4 s (2, 3, 4).
        let phases: Vec<Option<usize>> = (0..=4).map(|k| phase_at(&s, k)).collect();
        assert_eq!(phases, vec![None, Some(0), Some(0), Some(1), Some(1)]);
        assert!(in_window(&s, 1, 2) && !in_window(&s, 0, 3));
        // Without windows every baseline shares settle_steps..=horizon_steps.
        let paper = Scenario::paper();
        assert_eq!(phase_at(&paper, 99), None);
        assert_eq!(phase_at(&paper, 100), Some(0));
        assert!(in_window(&paper, 1, 200) && !in_window(&paper, 1, 201));
    }
}
