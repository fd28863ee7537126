//! Reading the front: stable design numbers, the knee point and the table filter. Plain
//! functions of the archive, unit-tested.

use crate::eval::Architecture;
use crate::model::Design;
use crate::worker::ArchiveMember;
use std::collections::HashMap;

/// Design numbers that never change: a design keeps the number it got when first seen, for
/// the whole session (restarts included).
#[derive(Debug, Clone, Default)]
pub struct Numbering {
    /// By the bits of the objective vector (cheap to hash), the designs seen with it.
    seen: HashMap<[u64; 3], Vec<(Design, u64)>>,
    next: u64,
}

impl Numbering {
    /// The number of `m`, given on first sight (1, 2, 3 …).
    pub fn number(&mut self, m: &ArchiveMember) -> u64 {
        let key = m.evaluation.objectives().map(f64::to_bits);
        let bucket = self.seen.entry(key).or_default();
        if let Some((_, n)) = bucket.iter().find(|(d, _)| *d == m.design) {
            return *n;
        }
        self.next += 1;
        bucket.push((m.design.clone(), self.next));
        self.next
    }
}

/// The knee of the front: the member with the smallest sum of its objectives, each scaled to
/// [0, 1] over the archive (the one farthest below the plane through the three unit points);
/// ties go to the earlier member. `None` for an empty archive.
pub fn knee(archive: &[ArchiveMember]) -> Option<usize> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for m in archive {
        for (i, x) in m.evaluation.objectives().into_iter().enumerate() {
            lo[i] = lo[i].min(x);
            hi[i] = hi[i].max(x);
        }
    }
    let score = |m: &ArchiveMember| -> f64 {
        let o = m.evaluation.objectives();
        (0..3)
            .map(|i| {
                if hi[i] > lo[i] {
                    (o[i] - lo[i]) / (hi[i] - lo[i])
                } else {
                    0.0
                }
            })
            .sum()
    };
    archive
        .iter()
        .enumerate()
        .map(|(k, m)| (k, score(m)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
        .map(|(k, _)| k)
}

/// One condition of the table filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Condition {
    /// The architecture class in a baseline (index) is this one.
    Class(usize, Architecture),
    /// Objective `k` (sensor cost, communication, computation) at most this value.
    AtMost(usize, f64),
    /// The largest worst ratio over the baselines at most this value.
    RatioAtMost(f64),
}

/// The table filter: every condition must hold.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TableFilter {
    /// The conditions, as typed.
    pub conditions: Vec<Condition>,
    /// The text they were read from.
    pub text: String,
}

/// The objective names the filter accepts, with their index.
const OBJECTIVE_KEYS: [(&str, usize); 6] = [
    ("cost", 0),
    ("sensor", 0),
    ("comm", 1),
    ("communication", 1),
    ("comp", 2),
    ("computation", 2),
];

impl TableFilter {
    /// Parses `text`: conditions separated by commas, each a class tag (`FC`, `LC`, `LD`,
    /// `FD`: in baseline `baseline`) or `cost|comm|comp|ratio <= number`. Empty text: no
    /// filter (`None`).
    pub fn parse(text: &str, baseline: usize) -> Result<Option<TableFilter>, String> {
        let mut conditions = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            conditions.push(parse_condition(part, baseline)?);
        }
        Ok((!conditions.is_empty()).then(|| TableFilter {
            conditions,
            text: text.trim().to_string(),
        }))
    }

    /// `m` passes every condition.
    pub fn accepts(&self, m: &ArchiveMember) -> bool {
        let e = &m.evaluation;
        self.conditions.iter().all(|c| match *c {
            Condition::Class(b, a) => e.baselines.get(b).is_some_and(|x| x.architecture == a),
            Condition::AtMost(k, x) => e.objectives()[k] <= x,
            Condition::RatioAtMost(x) => crate::tui::app::worst_ratio(m) <= x,
        })
    }
}

fn parse_condition(part: &str, baseline: usize) -> Result<Condition, String> {
    let tag = part.to_ascii_uppercase();
    if let Some(a) = Architecture::ALL
        .iter()
        .find(|a| crate::tui::views::arch_tag(**a) == tag)
    {
        return Ok(Condition::Class(baseline, *a));
    }
    let Some((name, value)) = part.split_once("<=") else {
        return Err(format!(
            "`{part}`: type a class (FC LC LD FD) or a limit like cost<=2000"
        ));
    };
    let name = name.trim().to_ascii_lowercase();
    let value = value.trim();
    let x: f64 = value
        .parse()
        .ok()
        .filter(|x: &f64| x.is_finite())
        .ok_or_else(|| format!("`{value}` in `{part}` is not a number"))?;
    if name == "ratio" {
        return Ok(Condition::RatioAtMost(x));
    }
    OBJECTIVE_KEYS
        .iter()
        .find(|(k, _)| *k == name)
        .map(|&(_, k)| Condition::AtMost(k, x))
        .ok_or_else(|| format!("`{name}` in `{part}`: limit one of cost, comm, comp, ratio"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::testdata::archive;

    #[test]
    fn numbers_are_given_once_and_kept() {
        let a = archive();
        let mut n = Numbering::default();
        let first: Vec<u64> = a.iter().map(|m| n.number(m)).collect();
        assert_eq!(first, vec![1, 2, 3, 4, 5, 6]);
        let again: Vec<u64> = a.iter().rev().map(|m| n.number(m)).collect();
        assert_eq!(again, vec![6, 5, 4, 3, 2, 1]);
        // A different design with the same objectives gets its own number.
        let mut twin = a[0].clone();
        twin.design = a[1].design.clone();
        assert_eq!(n.number(&twin), 7);
    }

    #[test]
    fn the_knee_by_hand() {
        // Objectives of testdata: cost 850..2100 (range 1250), comm 3..12 (9), comp 900..3000
        // (2100). Scaled sums: 850/12/1900 = 0+1+0.476 = 1.476; 1000/9.5/1500 = 0.12+0.722+
        // 0.286 = 1.128; 1200/7.1/1058.4 = 0.28+0.456+0.075 = 0.811; 1200/9.5/900 = 0.28+0.722
        // +0 = 1.002; 1600/5/2500 = 0.6+0.222+0.762 = 1.584; 2100/3/3000 = 1+0+1 = 2.
        let a = archive();
        assert_eq!(knee(&a), Some(2));
        assert_eq!(knee(&[]), None);
        assert_eq!(knee(&a[..1]), Some(0), "a single member is its own knee");
    }

    #[test]
    fn filter_by_class_and_limits() {
        let a = archive();
        let f = TableFilter::parse("cost<=1200, comm <= 9.5", 0)
            .unwrap()
            .unwrap();
        let kept: Vec<usize> = (0..a.len()).filter(|&k| f.accepts(&a[k])).collect();
        assert_eq!(kept, vec![1, 2, 3]);
        let fd = TableFilter::parse("fd", 0).unwrap().unwrap();
        assert_eq!(
            fd.conditions,
            vec![Condition::Class(0, Architecture::FullyDecentralized)]
        );
        let kept: Vec<usize> = (0..a.len()).filter(|&k| fd.accepts(&a[k])).collect();
        // Hosts [0,1,2] in baseline 0: members 0 and 4 (every UAV its own filter).
        for &k in &kept {
            assert_eq!(
                a[k].evaluation.baselines[0].architecture,
                Architecture::FullyDecentralized
            );
        }
        assert!(kept.contains(&0));
        let r = TableFilter::parse("ratio<=0.9", 1).unwrap().unwrap();
        assert!(!r.accepts(&a[0]) && r.accepts(&a[5]));
        assert_eq!(TableFilter::parse("  ", 0), Ok(None));
        assert!(
            TableFilter::parse("cost<2000", 0)
                .unwrap_err()
                .contains("class")
        );
        assert!(
            TableFilter::parse("mass<=3", 0)
                .unwrap_err()
                .contains("limit one of")
        );
        assert!(
            TableFilter::parse("cost<=x", 0)
                .unwrap_err()
                .contains("not a number")
        );
    }
}
