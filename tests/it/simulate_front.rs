//! Validation of a whole front: verdicts equal to validating each design alone, the same for
//! a seed whatever the number of threads, progress up to the total, cancellation.

use coopnav::model::{Design, Scenario};
use coopnav::simulate::{Cancelled, DesignVerdict, Settings, Truth, validate, validate_front};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn scenario() -> Scenario {
    let mut s = Scenario::paper();
    s.dynamics.horizon_steps = 30;
    s.dynamics.settle_steps = 20;
    s
}

fn designs(s: &Scenario) -> Vec<Design> {
    [
        "fully-centralized",
        "locally-decentralized",
        "fully-decentralized",
    ]
    .iter()
    .map(|name| {
        let path = format!("{}/docs/designs/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).expect("design file");
        Design::from_toml_str(&text, &path, s).expect("design")
    })
    .collect()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
}

#[test]
fn front_is_deterministic_and_equals_single_validations() {
    let s = scenario();
    let ds = designs(&s);
    let settings = Settings::new(&s, 7, 5);
    let never = AtomicBool::new(false);
    let front = |threads| {
        pool(threads)
            .install(|| validate_front(&s, &ds, &settings, &|_, _| {}, &never))
            .expect("not cancelled")
    };
    let one = front(1);
    let three = front(3);
    assert_eq!(one, three);
    assert_eq!(one.len(), 3);
    for (d, verdict) in ds.iter().zip(&one) {
        let alone = validate(&s, d, &settings, &|_, _| {}, &never).expect("not cancelled");
        let expected = DesignVerdict::from(&alone.report);
        assert_eq!(verdict, &expected);
        // The compact verdict is the worst UAV of the full report.
        for (b, bv) in verdict.baselines.iter().zip(&alone.report.baselines) {
            let worst = bv.uavs.iter().map(|u| u.sample_ratio).fold(0.0, f64::max);
            assert_eq!(b.simulated_ratio, worst);
            assert_eq!(b.requirement_met, worst <= 1.0);
        }
        let worst = verdict
            .baselines
            .iter()
            .map(|b| b.simulated_ratio)
            .fold(0.0, f64::max);
        assert_eq!(verdict.simulated_worst_ratio, worst);
    }
    let other = validate_front(&s, &ds, &Settings::new(&s, 7, 6), &|_, _| {}, &never)
        .expect("not cancelled");
    assert_ne!(one, other);
}

#[test]
fn open_loop_and_closed_loop_differ() {
    let s = scenario();
    let ds = designs(&s);
    let never = AtomicBool::new(false);
    let closed = Settings::new(&s, 5, 1);
    let open = Settings {
        truth: Truth::OpenLoop,
        ..closed
    };
    let a = validate_front(&s, &ds[..1], &closed, &|_, _| {}, &never).expect("runs");
    let b = validate_front(&s, &ds[..1], &open, &|_, _| {}, &never).expect("runs");
    assert_ne!(a, b);
    // The prediction does not depend on the truth model.
    assert_eq!(a[0].predicted_worst_ratio, b[0].predicted_worst_ratio);
}

#[test]
fn progress_counts_every_run_of_every_design() {
    let s = scenario();
    let ds = designs(&s);
    let calls = AtomicUsize::new(0);
    let top = AtomicUsize::new(0);
    let verdicts = validate_front(
        &s,
        &ds,
        &Settings::new(&s, 4, 1),
        &|done, total| {
            assert_eq!(total, 3 * 2 * 4);
            calls.fetch_add(1, Ordering::Relaxed);
            top.fetch_max(done, Ordering::Relaxed);
        },
        &AtomicBool::new(false),
    )
    .expect("not cancelled");
    assert_eq!(verdicts.len(), 3);
    assert_eq!(calls.into_inner(), 24);
    assert_eq!(top.into_inner(), 24);
}

#[test]
fn cancel_stops_the_validation() {
    let s = scenario();
    let ds = designs(&s);
    let cancel = AtomicBool::new(true);
    let calls = AtomicUsize::new(0);
    let result = validate_front(
        &s,
        &ds,
        &Settings::new(&s, 50, 1),
        &|_, _| {
            calls.fetch_add(1, Ordering::Relaxed);
        },
        &cancel,
    );
    assert_eq!(result, Err(Cancelled));
    assert_eq!(calls.into_inner(), 0);
    // Cancelled part-way: the flag set from the progress callback.
    let cancel = AtomicBool::new(false);
    let result = pool(1).install(|| {
        validate_front(
            &s,
            &ds,
            &Settings::new(&s, 200, 1),
            &|done, _| {
                if done == 3 {
                    cancel.store(true, Ordering::Relaxed);
                }
            },
            &cancel,
        )
    });
    assert_eq!(result, Err(Cancelled));
}

/// `max_runs`: every baseline flies batches until decided or at the cap, whatever the
/// threads; a baseline that flew R runs has exactly the figures of a fixed validation with R
/// runs (its runs are seeded by their index, not by batch or thread).
#[test]
fn batches_until_decided_equal_a_fixed_count_and_ignore_the_threads() {
    let s = scenario();
    let ds = designs(&s);
    let auto = Settings {
        max_runs: Some(32),
        ..Settings::new(&s, 4, 2)
    };
    let never = AtomicBool::new(false);
    for d in &ds {
        let on = |threads| {
            pool(threads)
                .install(|| validate(&s, d, &auto, &|_, _| {}, &never))
                .expect("not cancelled")
        };
        let one = on(1);
        assert_eq!(one, on(3));
        let report = &one.report;
        for (b, bv) in report.baselines.iter().enumerate() {
            assert!([4, 8, 16, 32].contains(&bv.runs), "{}", bv.runs);
            let decided = bv.verdict != coopnav::simulate::Verdict::Undecided;
            // Undecided below the cap flies on, unless only the design's worst was left
            // undecided (then every baseline flies).
            assert!(
                decided || bv.runs == 32,
                "{} undecided at {}",
                bv.name,
                bv.runs
            );
            let fixed = validate(&s, d, &Settings::new(&s, bv.runs, 2), &|_, _| {}, &never)
                .expect("not cancelled");
            assert_eq!(&fixed.report.baselines[b], bv);
        }
    }
}
