//! NSGA-II on coopnav's problem, to compare with the annealer at an equal number of covariance
//! analyses (docs/model.md#the-nsga2-example). Not part of the product: an established
//! optimizer as a yardstick.
//!
//! `cargo run --release --example nsga2 -- <scenario.toml> <seed> [analyses] [population]
//! [crossover] [x,y,z] [start-up]`
//!
//! - analyses: budget of covariance analyses, start-up included (default 14249, what the
//!   default `coopnav run` of the paper scenario with seed 1 uses);
//! - population: default 200;
//! - crossover: probability of the block crossover (default 0.9);
//! - x,y,z: hypervolume reference point (default coopnav's own for the scenario; `-` for it);
//! - start-up: how many repaired random designs the first population has (default: the
//!   population size; a smaller one grows to the population size through the generations, a
//!   larger one is cut to it by the first survival).
//!
//! The algorithm:
//! - **Start-up.** Each member starts as a uniformly random genome, repaired by the annealer's
//!   start-up enrichments until it is feasible.
//! - **Selection.** Parents are drawn by binary tournament on rank, then crowding.
//! - **Block crossover.** The child takes the SC block from either parent, and each
//!   baseline's MT/FT block from either parent.
//! - **Mutation.** The adaptive operator's move, redrawn up to 20 times while the child is a
//!   design already analysed.
//! - **Constraints.** Deb's rules: a feasible design beats an infeasible one; among infeasible
//!   ones, the smaller excess of the worst ratio over 1 wins.
//! - **Survival.** NSGA-II's elitist survival on rank and crowding distance.
//!
//! Every feasible design analysed is offered to an archive, whose hypervolume is printed.

use coopnav::eval::Evaluator;
use coopnav::model::Scenario;
use coopnav::optimize::annealer::repair_round;
use coopnav::optimize::archive::dominates;
use coopnav::optimize::neighbourhood::adaptive_move;
use coopnav::optimize::{Archive, Encoding, hypervolume, reference_point};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;

/// A population member: its genome, objectives and constraint violation (0 when feasible).
#[derive(Clone)]
struct Member {
    genome: Vec<u8>,
    objectives: [f64; 3],
    violation: f64,
}

/// Deb's constrained domination.
fn beats(a: &Member, b: &Member) -> bool {
    match (a.violation == 0.0, b.violation == 0.0) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => dominates(&a.objectives, &b.objectives),
    }
}

/// Non-dominated sorting: the fronts of `pop` as index lists, best first.
fn fronts(pop: &[Member]) -> Vec<Vec<usize>> {
    let n = pop.len();
    let mut beaten_by = vec![0usize; n];
    let mut beats_list: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i != j && beats(&pop[i], &pop[j]) {
                beats_list[i].push(j);
                beaten_by[j] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| beaten_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &beats_list[i] {
                beaten_by[j] -= 1;
                if beaten_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        out.push(current);
        current = next;
    }
    out
}

/// Crowding distance of each member of `front` (infeasible members by their violation).
fn crowding(pop: &[Member], front: &[usize]) -> Vec<f64> {
    let mut d = vec![0.0; front.len()];
    for k in 0..3 {
        let key = |i: usize| {
            let m = &pop[front[i]];
            if m.violation > 0.0 {
                m.violation
            } else {
                m.objectives[k]
            }
        };
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&a, &b| key(a).total_cmp(&key(b)));
        let (Some(&first), Some(&last)) = (order.first(), order.last()) else {
            continue;
        };
        d[first] = f64::INFINITY;
        d[last] = f64::INFINITY;
        let span = key(last) - key(first);
        if span > 0.0 {
            for w in 1..order.len().saturating_sub(1) {
                d[order[w]] += (key(order[w + 1]) - key(order[w - 1])) / span;
            }
        }
    }
    d
}

/// Analyses a genome, offers it to the archive when feasible and counts the analysis.
struct Analyst {
    encoding: Encoding,
    evaluator: Evaluator,
    archive: Archive<()>,
    analyses: u64,
}

impl Analyst {
    fn analyse(&mut self, genome: &[u8]) -> Member {
        let e = self.evaluator.evaluate(&self.encoding.decode(genome));
        self.analyses += 1;
        let worst = e
            .baselines
            .iter()
            .map(|b| {
                if b.worst_ratio.is_finite() {
                    b.worst_ratio
                } else {
                    f64::MAX
                }
            })
            .fold(0.0, f64::max);
        let violation = if e.feasible() {
            self.archive.insert(e.objectives(), true, ());
            0.0
        } else {
            (worst - 1.0).max(f64::MIN_POSITIVE)
        };
        Member {
            genome: genome.to_vec(),
            objectives: e.objectives(),
            violation,
        }
    }
}

fn arg<T: std::str::FromStr>(
    args: &[String],
    k: usize,
    default: T,
    name: &str,
) -> Result<T, String> {
    match args.get(k) {
        None => Ok(default),
        Some(s) => s.parse().map_err(|_| format!("{name}: cannot read `{s}`")),
    }
}

/// The command line: the scenario and the search's settings.
struct Options {
    scenario: Scenario,
    seed: u64,
    budget: u64,
    size: usize,
    crossover: f64,
    reference: [f64; 3],
    /// Members of the first population.
    first: usize,
}

impl Options {
    fn parse() -> Result<Options, String> {
        let args: Vec<String> = std::env::args().collect();
        let Some(path) = args.get(1) else {
            return Err(
                "usage: nsga2 <scenario.toml> <seed> [analyses] [population] [crossover] [x,y,z]"
                    .into(),
            );
        };
        let scenario = Scenario::load(std::path::Path::new(path)).map_err(|e| e.to_string())?;
        let seed: u64 = arg(&args, 2, 1, "seed")?;
        let budget: u64 = arg(&args, 3, 14_249, "analyses")?;
        let size: usize = arg(&args, 4, 200, "population")?;
        let crossover: f64 = arg(&args, 5, 0.9, "crossover")?;
        let reference = match args.get(6) {
            None => reference_point(&scenario),
            Some(s) if s == "-" => reference_point(&scenario),
            Some(s) => {
                let v: Vec<f64> = s.split(',').filter_map(|x| x.trim().parse().ok()).collect();
                <[f64; 3]>::try_from(v)
                    .map_err(|_| format!("reference point: cannot read `{s}`"))?
            }
        };
        let first: usize = arg(&args, 7, size, "start-up")?;
        if size < 2 || first < 2 {
            return Err("population and start-up: at least 2".into());
        }
        Ok(Options {
            scenario,
            seed,
            budget,
            size,
            crossover,
            reference,
            first,
        })
    }
}

/// The search's state: the encoding, the analyses so far and the designs already analysed.
struct Search {
    encoding: Encoding,
    /// Block k is [bounds[k], bounds[k + 1]): the SC, then each baseline's MT/FT genes.
    bounds: Vec<usize>,
    analyst: Analyst,
    seen: HashSet<Vec<u8>>,
    rng: ChaCha8Rng,
    budget: u64,
}

impl Search {
    /// The first population: random genomes, each repaired until it is feasible.
    fn start_up(&mut self, first: usize) -> Vec<Member> {
        let encoding = &self.encoding;
        let mut pop: Vec<Member> = Vec::new();
        while pop.len() < first && self.analyst.analyses < self.budget {
            let mut genome = encoding.random(&mut self.rng);
            loop {
                let m = self.analyst.analyse(&genome);
                if m.violation == 0.0 {
                    self.seen.insert(encoding.canonical(&genome));
                    pop.push(m);
                    break;
                }
                if self.analyst.analyses >= self.budget
                    || !repair_round(encoding, &mut genome, &mut self.rng)
                {
                    break;
                }
            }
        }
        pop
    }

    /// Up to `size` children of `pop`: tournament parents, block crossover, a mutation that
    /// avoids designs already analysed.
    fn offspring(&mut self, pop: &[Member], size: usize, crossover: f64) -> Vec<Member> {
        let encoding = &self.encoding;
        let rng = &mut self.rng;
        let mut rank = vec![0usize; pop.len()];
        let mut crowd = vec![0.0; pop.len()];
        for (r, front) in fronts(pop).iter().enumerate() {
            for (k, d) in crowding(pop, front).into_iter().enumerate() {
                rank[front[k]] = r;
                crowd[front[k]] = d;
            }
        }
        let mut offspring = Vec::new();
        while offspring.len() < size && self.analyst.analyses < self.budget {
            let mut pick = || {
                let a = rng.random_range(0..pop.len());
                let b = rng.random_range(0..pop.len());
                if rank[a] < rank[b] || (rank[a] == rank[b] && crowd[a] > crowd[b]) {
                    a
                } else {
                    b
                }
            };
            let (a, b) = (pick(), pick());
            let mut child = pop[a].genome.clone();
            if rng.random::<f64>() < crossover {
                for w in self.bounds.windows(2) {
                    if rng.random_bool(0.5) {
                        child[w[0]..w[1]].copy_from_slice(&pop[b].genome[w[0]..w[1]]);
                    }
                }
            }
            let mut candidate = adaptive_move(encoding, &child, rng);
            for _ in 0..20 {
                if !self.seen.contains(&encoding.canonical(&candidate)) {
                    break;
                }
                candidate = adaptive_move(encoding, &candidate, rng);
            }
            self.seen.insert(encoding.canonical(&candidate));
            offspring.push(self.analyst.analyse(&candidate));
        }
        offspring
    }
}

/// NSGA-II's elitist survival: whole fronts while they fit, then the most crowded-apart
/// members of the next.
fn survivors(pop: &[Member], size: usize) -> Vec<Member> {
    let mut next: Vec<Member> = Vec::with_capacity(size);
    for front in fronts(pop) {
        if next.len() + front.len() <= size {
            next.extend(front.iter().map(|&i| pop[i].clone()));
            continue;
        }
        let d = crowding(pop, &front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&x, &y| d[y].total_cmp(&d[x]));
        let room = size - next.len();
        next.extend(order.into_iter().take(room).map(|k| pop[front[k]].clone()));
        break;
    }
    next
}

fn main() -> Result<(), String> {
    let options = Options::parse()?;
    let scenario = &options.scenario;
    let rng = ChaCha8Rng::seed_from_u64(options.seed);
    let encoding = Encoding::new(scenario);
    let nb = encoding.baselines();
    let bounds: Vec<usize> = std::iter::once(0)
        .chain((0..nb).map(|b| encoding.baseline_offset(b)))
        .chain([encoding.len()])
        .collect();
    let analyst = Analyst {
        evaluator: Evaluator::new(scenario),
        encoding: encoding.clone(),
        archive: Archive::new(),
        analyses: 0,
    };
    let mut search = Search {
        encoding,
        bounds,
        analyst,
        seen: HashSet::new(),
        rng,
        budget: options.budget,
    };
    let mut pop = search.start_up(options.first);
    let start_up = search.analyst.analyses;
    while search.analyst.analyses < options.budget && pop.len() >= 2 {
        let offspring = search.offspring(&pop, options.size, options.crossover);
        pop.extend(offspring);
        pop = survivors(&pop, options.size);
    }
    let reference = options.reference;
    let points = search.analyst.archive.points();
    println!(
        "hypervolume {:e} at ({}, {}, {}), archive {}, analyses {} ({} start-up)",
        hypervolume(&points, reference),
        reference[0],
        reference[1],
        reference[2],
        points.len(),
        search.analyst.analyses,
        start_up
    );
    Ok(())
}
