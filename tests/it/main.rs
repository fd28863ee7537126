//! The integration tests, in one binary so the crate is linked once: one module per area, and
//! the helpers and scenario builders they share in [`util`].
// Tests panic on a broken invariant; index loops mirror the maths.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod util;

mod analysis_min_separation;
mod checkpoint_cluster;
mod checkpoint_integrity;
mod cli_evaluate;
mod cli_hostile;
mod cli_numbers;
mod evaluate_model;
mod evaluator_vs_reference;
mod exact_cli;
mod file_robustness;
mod input_files;
mod mission;
mod mission_input;
mod optimize_archive;
mod optimize_cancel;
mod optimize_chains;
mod optimize_cli;
mod optimize_determinism;
mod optimize_encoding;
mod optimize_hypervolume;
mod optimize_neighbourhood;
mod optimize_nsga2;
mod optimize_store;
mod optimize_worker;
mod properties;
mod repository;
mod resume_files;
mod risk;
mod risk_interaction;
mod run_effort;
mod run_flight_check;
mod run_interrupts;
mod scenario_extremes;
mod simulate_chi_square;
mod simulate_cli;
mod simulate_formation;
mod simulate_front;
mod simulate_intervals;
mod simulate_one_uav;
mod simulate_three_uav;
mod tui_pty;
mod waves;
