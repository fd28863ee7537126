//! `coopnav plot`: the archive's 2-D Pareto projections as SVG files, like the paper's
//! Fig. 8 and 9: (cost × comm), (cost × comp) and (comm × comp), each coloured by the third
//! objective, for the weighted objectives and for each baseline (per-baseline communication
//! and computation re-evaluated with the evaluator).
//!
//! Files: `DIR/<set>-cost-comm.svg`, `DIR/<set>-cost-comp.svg`, `DIR/<set>-comm-comp.svg`,
//! where `<set>` is `weighted` or `baseline<k>-<name>`.

use super::{CliError, CliResult, PlotArgs, load_scenario, output};
use crate::eval::Evaluator;
use crate::model::archive_file::{archive_from_toml_str, scenario_name_from_toml_str};
use crate::model::text::{fixed, name, number};
use crate::model::{ArchiveFile, ArchivedSolution, Scenario, read_text};
use crate::optimize::{hypervolume, reference_point};
use plotters::prelude::*;
use std::path::Path;

/// Axis names of the three objectives.
const NAMES: [&str; 3] = [
    "sensor cost (CNY)",
    "communication cost (items/epoch)",
    "computation complexity",
];
const SHORT: [&str; 3] = ["cost", "comm", "comp"];

/// Runs the command.
pub fn run(args: PlotArgs) -> CliResult {
    if let Ok(meta) = std::fs::metadata(&args.out)
        && !meta.is_dir()
    {
        return Err(CliError::input(format!(
            "--out {}: not a directory; --out names the directory for the SVG files",
            args.out.display()
        )));
    }
    let text = read_text(&args.archive)?;
    let shown = args.archive.display().to_string();
    let named = scenario_name_from_toml_str(&text, &shown)?;
    let scenario = scenario_for(args.scenario.as_deref(), named.as_deref(), &shown)?;
    let archive = archive_from_toml_str(&text, &shown, &scenario)?;
    super::files::warn_if_trusted(
        &shown,
        &text,
        "the weighted projections show them as stored",
    );
    if archive.solutions.is_empty() {
        return Err(CliError::input(format!(
            "{}: the archive has no solutions to plot",
            args.archive.display()
        )));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::failure(format!("cannot create {}: {e}", args.out.display())))?;
    let sets = projection_sets(&scenario, &archive);
    let written = write_projections(&args.out, &sets)?;
    let reference = args
        .reference_point
        .unwrap_or_else(|| reference_point(&scenario));
    let hv = hypervolume(&sets[0].2, reference);
    output::print(&format!(
        "wrote {written} SVG files for {} solutions to {}; hypervolume {hv:.6e} \
         (reference point {}, {}, {})\n",
        archive.solutions.len(),
        args.out.display(),
        number(reference[0]),
        number(reference[1]),
        number(reference[2])
    ))
}

/// One set of points to plot: its file-name stem, its title and the points.
type PointSet = (String, String, Vec<[f64; 3]>);

/// The sets to plot: the weighted objectives as stored, then per baseline its own
/// communication and computation (re-evaluated).
fn projection_sets(scenario: &Scenario, archive: &ArchiveFile) -> Vec<PointSet> {
    let mut evaluator = Evaluator::new(scenario);
    let evaluations: Vec<_> = archive
        .solutions
        .iter()
        .map(|s| evaluator.evaluate(&s.design))
        .collect();
    let mut sets: Vec<PointSet> = vec![(
        "weighted".to_string(),
        format!("{}: weighted objectives", name(&scenario.name)),
        archive
            .solutions
            .iter()
            .map(ArchivedSolution::objectives)
            .collect(),
    )];
    for (b, base) in scenario.baselines.iter().enumerate() {
        let slug: String = base
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        sets.push((
            format!("baseline{}-{slug}", b + 1),
            format!(
                "{}: baseline {} `{}`",
                name(&scenario.name),
                b + 1,
                name(&base.name)
            ),
            evaluations
                .iter()
                .map(|e| {
                    [
                        e.sensor_cost,
                        e.baselines[b].communication_cost as f64,
                        e.baselines[b].computation_complexity as f64,
                    ]
                })
                .collect(),
        ));
    }
    sets
}

/// Writes the three projections of every set into `dir`; how many files were written.
fn write_projections(dir: &Path, sets: &[PointSet]) -> Result<usize, CliError> {
    let mut written = 0;
    for (slug, title, points) in sets {
        for (x, y, c) in [(0, 1, 2), (0, 2, 1), (1, 2, 0)] {
            let path = dir.join(format!("{slug}-{}-{}.svg", SHORT[x], SHORT[y]));
            let svg = draw(title, points, [x, y, c])
                .map_err(|e| CliError::failure(format!("cannot draw {}: {e}", path.display())))?;
            // Drawn in memory, then written atomically: a full disk leaves no empty SVG.
            crate::files::write_atomic(&path, &svg, true)?;
            written += 1;
        }
    }
    Ok(written)
}

/// The scenario to plot against: the `--scenario` file (with a warning when the archive names
/// another), else the shipped scenario the archive names. An archive that names a scenario
/// not shipped is refused; one that names none is plotted against the paper scenario, with a
/// warning.
fn scenario_for(
    given: Option<&Path>,
    named: Option<&str>,
    archive: &str,
) -> Result<Scenario, CliError> {
    if let Some(path) = given {
        let scenario = load_scenario(Some(path))?;
        if let Some(n) = named.filter(|n| *n != scenario.name) {
            eprintln!(
                "coopnav: warning: {archive} was made for scenario \"{}\", \
                 plotting it against \"{}\" ({})",
                name(n),
                name(&scenario.name),
                path.display()
            );
        }
        return Ok(scenario);
    }
    match named {
        Some(n) => Scenario::shipped(n).ok_or_else(|| {
            CliError::input(format!(
                "{archive}: the archive was made for scenario \"{}\", \
                 which is not embedded in coopnav; pass its scenario file with --scenario",
                name(n)
            ))
        }),
        None => {
            eprintln!(
                "coopnav: warning: {archive} names no scenario; \
                 plotting it against the embedded paper scenario \"paper-3uav\""
            );
            Ok(Scenario::paper())
        }
    }
}

/// A colour from blue (t = 0) through green to yellow (t = 1), like viridis.
fn colour(t: f64) -> RGBColor {
    let stops = [
        (68.0, 1.0, 84.0),
        (33.0, 145.0, 140.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * 2.0;
    let k = (t.floor() as usize).min(1);
    let f = t - k as f64;
    let (a, b) = (stops[k], stops[k + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The range of `v` padded by 5 % (a unit when flat).
fn padded(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
        (l.min(x), h.max(x))
    });
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    (lo - pad, hi + pad)
}

/// The SVG text of one projection.
fn draw(
    title: &str,
    points: &[[f64; 3]],
    axes: [usize; 3],
) -> Result<String, Box<dyn std::error::Error>> {
    let mut svg = String::new();
    draw_into(&mut svg, title, points, axes)?;
    Ok(svg)
}

fn draw_into(
    svg: &mut String,
    title: &str,
    points: &[[f64; 3]],
    axes: [usize; 3],
) -> Result<(), Box<dyn std::error::Error>> {
    let [x, y, c] = axes;
    let root = SVGBackend::with_string(svg, (720, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    // The chart above, the colour legend in its own strip below the x axis label.
    let (upper, lower) = root.split_vertically(530);
    let (x0, x1) = padded(points.iter().map(|p| p[x]));
    let (y0, y1) = padded(points.iter().map(|p| p[y]));
    let (c0, c1) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p[c]), h.max(p[c]))
        });
    let mut chart = ChartBuilder::on(&upper)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(NAMES[x])
        .y_desc(NAMES[y])
        .draw()?;
    let span = if c1 > c0 { c1 - c0 } else { 1.0 };
    chart.draw_series(
        points
            .iter()
            .map(|p| Circle::new((p[x], p[y]), 5, colour((p[c] - c0) / span).filled())),
    )?;
    lower.draw(&Text::new(
        format!(
            "colour: {} from {} (dark blue) to {} (yellow); {} points",
            NAMES[c],
            fixed(c0, 1),
            fixed(c1, 1),
            points.len()
        ),
        (80, 6),
        ("sans-serif", 14),
    ))?;
    root.present()?;
    Ok(())
}
