//! The runners-up of a run: per sensor configuration, the objective vectors of the feasible
//! designs analysed with it that no other design of the same SC dominates. At the end of the
//! annealing, the SCs of the front of these vectors, leaving out the archive's own SCs, are the
//! next best SCs the run met; the topology polish (`super::polish`) walks them too.
//!
//! A design dominated by another of its own SC can never be on that front, so the per-SC
//! fronts hold everything the question needs; they are part of a run's checkpoint.

use super::archive::{Archive, Insertion};
use crate::model::SensorConfig;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// One remembered point: an SC and the objectives of a feasible design with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunnerUp {
    /// The SC's genes, GNSS then UWB then vision levels, one per UAV each.
    pub sc: Vec<u8>,
    pub objectives: [f64; 3],
}

/// Per SC, in the order the SCs were first met, its non-dominated objective vectors.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunnersUp {
    fronts: Vec<(SensorConfig, Archive<()>)>,
    index: HashMap<SensorConfig, usize>,
}

impl RunnersUp {
    /// Nothing remembered.
    pub fn new() -> Self {
        Self::default()
    }

    /// Remembers a feasible design's SC and objectives (an infeasible one is ignored, as the
    /// archive ignores it).
    pub fn record(&mut self, sc: &SensorConfig, objectives: [f64; 3], feasible: bool) {
        let k = match self.index.get(sc) {
            Some(&k) => k,
            None => {
                if !feasible {
                    return;
                }
                self.fronts.push((sc.clone(), Archive::new()));
                self.index.insert(sc.clone(), self.fronts.len() - 1);
                self.fronts.len() - 1
            }
        };
        let _: Insertion = self.fronts[k].1.insert(objectives, feasible, ());
    }

    /// Up to `limit` SCs not in `exclude`: those of the front of every remembered point whose
    /// SC is not excluded, each once, from the cheapest (first met first among equals); then
    /// those of the front without these too, and so on.
    pub fn best_outside(&self, exclude: &[&SensorConfig], limit: usize) -> Vec<SensorConfig> {
        let mut taken: Vec<usize> = Vec::new();
        while taken.len() < limit {
            let layer = self.front_without(exclude, &taken);
            if layer.is_empty() {
                break;
            }
            taken.extend(layer);
        }
        taken.truncate(limit);
        taken
            .into_iter()
            .map(|k| self.fronts[k].0.clone())
            .collect()
    }

    /// The SCs (indices) of the front of the points whose SC is neither in `exclude` nor in
    /// `taken`, from the cheapest.
    fn front_without(&self, exclude: &[&SensorConfig], taken: &[usize]) -> Vec<usize> {
        let mut front: Archive<usize> = Archive::new();
        for (k, (sc, points)) in self.fronts.iter().enumerate() {
            if taken.contains(&k) || exclude.contains(&sc) {
                continue;
            }
            for m in points.members() {
                front.insert(m.objectives, true, k);
            }
        }
        let mut found: Vec<(f64, usize)> = Vec::new();
        for m in front.members() {
            match found.iter_mut().find(|(_, k)| *k == m.item) {
                Some(f) => f.0 = f.0.min(m.objectives[0]),
                None => found.push((m.objectives[0], m.item)),
            }
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        found.into_iter().map(|(_, k)| k).collect()
    }

    /// Every remembered point, SCs in the order first met (a checkpoint's form).
    pub fn points(&self) -> Vec<RunnerUp> {
        self.fronts
            .iter()
            .flat_map(|(sc, points)| {
                let genes: Vec<u8> = [&sc.gnss, &sc.uwb, &sc.vision]
                    .into_iter()
                    .flatten()
                    .copied()
                    .collect();
                points.members().iter().map(move |m| RunnerUp {
                    sc: genes.clone(),
                    objectives: m.objectives,
                })
            })
            .collect()
    }

    /// The runners-up of `points` ([`RunnersUp::points`]) of an `n`-UAV run whose levels go
    /// up to `top`; the error names the first point that does not fit.
    pub fn from_points(points: &[RunnerUp], n: usize, top: u8) -> Result<Self, String> {
        let mut r = Self::new();
        for (k, p) in points.iter().enumerate() {
            if p.sc.len() != 3 * n || p.sc.iter().any(|&l| l > top) {
                return Err(format!(
                    "runner-up {} has {} sensor levels (expected {}, each at most {top})",
                    k + 1,
                    p.sc.len(),
                    3 * n
                ));
            }
            if p.objectives.iter().any(|x| !x.is_finite()) {
                return Err(format!("runner-up {} has a non-finite objective", k + 1));
            }
            let sc = SensorConfig {
                gnss: p.sc[..n].to_vec(),
                uwb: p.sc[n..2 * n].to_vec(),
                vision: p.sc[2 * n..].to_vec(),
            };
            r.record(&sc, p.objectives, true);
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // tests panic on a broken invariant
    use super::*;
    use crate::optimize::archive::dominates;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn sc(k: u8) -> SensorConfig {
        SensorConfig {
            gnss: vec![k / 4, 1],
            uwb: vec![0, 0],
            vision: vec![k % 4, 2],
        }
    }

    #[test]
    fn the_best_outside_are_the_scs_of_the_front_without_the_excluded() {
        let mut r = RunnersUp::new();
        r.record(&sc(1), [1.0, 5.0, 5.0], true);
        r.record(&sc(2), [2.0, 4.0, 5.0], true);
        r.record(&sc(3), [2.0, 4.5, 6.0], true); // dominated by sc(2)'s point only
        r.record(&sc(4), [3.0, 1.0, 9.0], true);
        r.record(&sc(4), [0.5, 9.0, 9.0], false); // infeasible: ignored
        r.record(&sc(5), [0.5, 9.0, 9.0], false); // never feasible: not remembered
        // sc(3) only once the front's SCs are taken.
        assert_eq!(r.best_outside(&[], 10), vec![sc(1), sc(2), sc(4), sc(3)]);
        assert_eq!(r.best_outside(&[], 2), vec![sc(1), sc(2)]);
        // Without sc(2), sc(3)'s point is no longer dominated.
        assert_eq!(r.best_outside(&[&sc(2)], 10), vec![sc(1), sc(3), sc(4)]);
        assert_eq!(r.points().len(), 4);
    }

    /// Against the definition, by brute force: layer after layer, the SCs of the points (all
    /// of them, not only the per-SC fronts) that no point of an SC neither excluded nor taken
    /// dominates, or equals with an SC met earlier.
    #[test]
    fn best_outside_agrees_with_a_brute_force_front_and_survives_its_checkpoint_form() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let mut r = RunnersUp::new();
            let mut all: Vec<(SensorConfig, [f64; 3])> = Vec::new();
            for _ in 0..rng.random_range(1..40) {
                let s = sc(rng.random_range(0..12));
                let o = [
                    f64::from(rng.random_range(0..6u8)),
                    f64::from(rng.random_range(0..6u8)),
                    f64::from(rng.random_range(0..6u8)),
                ];
                r.record(&s, o, true);
                all.push((s, o));
            }
            let excluded = sc(rng.random_range(0..12));
            let first = |s: &SensorConfig| all.iter().position(|(t, _)| t == s).unwrap();
            let mut expected: Vec<SensorConfig> = Vec::new();
            loop {
                let kept: Vec<&(SensorConfig, [f64; 3])> = all
                    .iter()
                    .filter(|(s, _)| *s != excluded && !expected.contains(s))
                    .collect();
                let mut layer: Vec<(f64, usize, SensorConfig)> = Vec::new();
                for (s, o) in &kept {
                    let beaten = kept
                        .iter()
                        .any(|(t, p)| dominates(p, o) || (p == o && first(t) < first(s)));
                    if !beaten {
                        match layer.iter_mut().find(|e| e.2 == *s) {
                            Some(e) => e.0 = e.0.min(o[0]),
                            None => layer.push((o[0], first(s), s.clone())),
                        }
                    }
                }
                if layer.is_empty() {
                    break;
                }
                layer.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                expected.extend(layer.into_iter().map(|e| e.2));
            }
            for limit in [1, 3, 100] {
                let mut want = expected.clone();
                want.truncate(limit);
                assert_eq!(r.best_outside(&[&excluded], limit), want);
            }
            let back = RunnersUp::from_points(&r.points(), 2, 3).unwrap();
            assert_eq!(back, r);
        }
    }

    #[test]
    fn a_point_that_does_not_fit_the_run_is_refused() {
        let bad = RunnerUp {
            sc: vec![1, 2, 3],
            objectives: [1.0, 1.0, 1.0],
        };
        let e = RunnersUp::from_points(&[bad], 2, 3).unwrap_err();
        assert!(e.contains("runner-up 1 has 3 sensor levels"), "{e}");
        let nan = RunnerUp {
            sc: vec![1; 6],
            objectives: [1.0, f64::NAN, 1.0],
        };
        assert!(RunnersUp::from_points(&[nan], 2, 3).is_err());
    }
}
