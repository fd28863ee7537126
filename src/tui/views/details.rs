//! [Details]: the selected design's weighted and per-baseline objectives, each baseline's
//! worst ratio with pass/fail, margin and binding UAV and direction, its class spelled out, its
//! UAVs at flight risk with the reason in short (`eval::risk`); or,
//! with a pinned design A, A and the selected B side by side with their differences marked.

use super::{accent, arch_tag, compact, muted, panel};
use crate::eval::BaselineEvaluation;
use crate::eval::risk::{UavRisk, design_risk};
use crate::model::{Design, Scenario};
use crate::tui::app::App;
use crate::worker::ArchiveMember;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

/// State component names, in state order.
pub(crate) const STATE_NAMES: [&str; 6] = ["px", "vx", "ax", "py", "vy", "ay"];

/// The binding UAV of a baseline (largest ratio) and its tightest state component (largest
/// worst variance over the requirement's diagonal).
pub(crate) fn binding(be: &BaselineEvaluation, requirement: &[f64; 6]) -> Option<(usize, usize)> {
    let u = (0..be.uav_ratio.len()).max_by(|&a, &b| be.uav_ratio[a].total_cmp(&be.uav_ratio[b]))?;
    let v = be.worst_variance.get(u)?;
    let d = (0..6).max_by(|&a, &b| (v[a] / requirement[a]).total_cmp(&(v[b] / requirement[b])))?;
    Some((u, d))
}

fn pass(r: f64) -> Span<'static> {
    if r <= 1.0 {
        Span::styled(
            "pass",
            Style::default()
                .fg(Color::Green)
                .add_modifier(Modifier::BOLD),
        )
    } else {
        Span::styled(
            "FAIL",
            Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
        )
    }
}

/// Cells in which two designs differ: SC, then MT and FT per baseline.
pub(crate) fn differences(a: &Design, b: &Design) -> (usize, Vec<(usize, usize)>) {
    let sc = [
        (&a.sc.gnss, &b.sc.gnss),
        (&a.sc.uwb, &b.sc.uwb),
        (&a.sc.vision, &b.sc.vision),
    ]
    .iter()
    .map(|(x, y)| x.iter().zip(y.iter()).filter(|(p, q)| p != q).count())
    .sum();
    let per = a
        .topologies
        .iter()
        .zip(&b.topologies)
        .map(|(ta, tb)| {
            let n = ta.n();
            let mut mt = 0;
            let mut ft = 0;
            for i in 0..n {
                for j in 0..n {
                    mt += (0..3).filter(|&l| ta.mt(l, i, j) != tb.mt(l, i, j)).count();
                    ft += usize::from(ta.ft(i, j) != tb.ft(i, j));
                }
            }
            (mt, ft)
        })
        .collect();
    (sc, per)
}

fn uav_name(scenario: &Scenario, i: usize) -> String {
    scenario
        .agents
        .get(i)
        .map_or_else(|| format!("UAV{}", i + 1), |a| a.name.clone())
}

/// One baseline's UAVs at flight risk in one short line (`evaluate` gives the full sentences):
/// `UAV 2 3: no fix, links 1.8-3.6 m, sd 2.2 m` (links of their chains, largest initial
/// standard deviation), then the weakest interaction link's length and relative standard
/// deviation when one is weak (`, interaction 4.5 m under sd 4.6 m`).
fn risk_summary(uavs: &[UavRisk]) -> String {
    let names: Vec<String> = uavs.iter().map(|r| (r.uav + 1).to_string()).collect();
    let links: Vec<(f64, f64)> = uavs
        .iter()
        .filter(|r| !r.chain.is_empty())
        .map(UavRisk::link_lengths)
        .collect();
    let short = links.iter().map(|l| l.0).fold(f64::INFINITY, f64::min);
    let long = links.iter().map(|l| l.1).fold(0.0, f64::max);
    let std = uavs.iter().map(|r| r.initial_std).fold(0.0, f64::max);
    let links = match links.len() {
        0 => "no chain".to_string(),
        _ if long - short < 0.05 => format!("links {short:.1} m"),
        _ => format!("links {short:.1}-{long:.1} m"),
    };
    let interaction = uavs
        .iter()
        .filter_map(|r| r.interaction)
        .min_by(|a, b| a.ratio().total_cmp(&b.ratio()))
        .map_or(String::new(), |l| {
            format!(
                ", interaction {:.1} m under sd {:.1} m",
                l.length, l.relative_std
            )
        });
    format!(
        "UAV {}: no fix, {links}, sd {std:.1} m{interaction}",
        names.join(" ")
    )
}

fn single(app: &App, k: usize, m: &ArchiveMember) -> Vec<Line<'static>> {
    let e = &m.evaluation;
    let risk = design_risk(&app.archive.scenario, &m.design);
    let mut tags = String::new();
    if app.archive.knee == Some(k) {
        tags.push_str(" knee");
    }
    let mut lines = vec![Line::from(vec![
        Span::styled(format!("#{}{tags}", app.archive.number(k)), accent()),
        Span::styled(" sensor ", muted()),
        Span::raw(compact(e.sensor_cost)),
        Span::styled(" weighted comm ", muted()),
        Span::raw(format!("{:.2}", e.communication_cost)),
        Span::styled(" comp ", muted()),
        Span::raw(format!("{:.0}", e.computation_complexity)),
    ])];
    for (b, base) in app.archive.scenario.baselines.iter().enumerate() {
        let Some(be) = e.baselines.get(b) else {
            continue;
        };
        lines.push(Line::from(vec![
            Span::styled(format!("{} ", base.name), accent()),
            Span::styled(format!("w{} ", compact(base.weight)), muted()),
            Span::raw(format!(
                "{} {}",
                arch_tag(be.architecture),
                be.architecture.name()
            )),
            Span::styled("  comm ", muted()),
            Span::raw(be.communication_cost.to_string()),
            Span::styled(" comp ", muted()),
            Span::raw(be.computation_complexity.to_string()),
        ]));
        let mut row = vec![
            Span::styled("  ratio ", muted()),
            Span::raw(format!("{:.3} ", be.worst_ratio)),
            pass(be.worst_ratio),
            Span::raw(format!(" margin {:+.1}%", 100.0 * (1.0 - be.worst_ratio))),
        ];
        if let Some((u, d)) = binding(be, &base.requirement) {
            row.push(Span::styled(" binding ", muted()));
            row.push(Span::raw(format!(
                "{} {}",
                uav_name(&app.archive.scenario, u),
                STATE_NAMES[d]
            )));
        }
        lines.push(Line::from(row));
        if let Some(uavs) = risk.get(b).filter(|u| !u.is_empty()) {
            lines.push(Line::from(vec![
                Span::styled("  risk ", Style::default().fg(Color::Yellow)),
                Span::raw(risk_summary(uavs)),
            ]));
        }
    }
    lines
}

fn compare(
    app: &App,
    na: u64,
    a: &ArchiveMember,
    kb: usize,
    b: &ArchiveMember,
) -> Vec<Line<'static>> {
    let differ = |x: bool| if x { accent() } else { Style::default() };
    let nb = app.archive.number(kb);
    let mut lines = vec![Line::from(vec![
        Span::styled(format!("{:<7}", ""), muted()),
        Span::styled(format!("{:>9}", format!("A #{na}")), accent()),
        Span::styled(format!("{:>9}", format!("B #{nb}")), accent()),
        Span::styled(format!("{:>9}", "B − A"), muted()),
    ])];
    let (oa, ob) = (a.evaluation.objectives(), b.evaluation.objectives());
    for (i, name) in ["sensor", "comm", "comp"].iter().enumerate() {
        let dec = if i == 1 { 2 } else { 0 };
        let d = ob[i] - oa[i];
        lines.push(Line::from(vec![
            Span::styled(format!("{name:<7}"), muted()),
            Span::raw(format!("{:>9.dec$}", oa[i])),
            Span::styled(format!("{:>9.dec$}", ob[i]), differ(d != 0.0)),
            Span::styled(format!("{:>+9.dec$}", d), differ(d != 0.0)),
        ]));
    }
    let (sc, per) = differences(&a.design, &b.design);
    lines.push(Line::from(vec![
        Span::styled(format!("{:<7}", "SC"), muted()),
        Span::styled(
            if sc == 0 {
                "same levels; MT FT: cells that differ".to_string()
            } else {
                format!("{sc} levels differ; MT FT: cells that differ")
            },
            differ(sc > 0),
        ),
    ]));
    for (k, base) in app.archive.scenario.baselines.iter().enumerate() {
        let (Some(ea), Some(eb)) = (a.evaluation.baselines.get(k), b.evaluation.baselines.get(k))
        else {
            continue;
        };
        let (mt, ft) = per.get(k).copied().unwrap_or((0, 0));
        let name: String = base.name.chars().take(6).collect();
        lines.push(Line::from(vec![
            Span::styled(format!("{name:<7}"), accent()),
            Span::raw(format!(
                "{:>3} {:.3}",
                arch_tag(ea.architecture),
                ea.worst_ratio
            )),
            Span::styled(
                format!("{:>3} {:.3}", arch_tag(eb.architecture), eb.worst_ratio),
                differ(ea.architecture != eb.architecture || ea.worst_ratio != eb.worst_ratio),
            ),
            Span::styled(format!(" MT{mt} FT{ft}"), differ(mt + ft > 0)),
        ]));
    }
    lines
}

fn lines(app: &App) -> Vec<Line<'static>> {
    let Some(k) = app.archive.selected else {
        return vec![Line::from("no design selected")];
    };
    let m = &app.archive.members[k];
    match &app.archive.pinned {
        Some(a) if a.member.design != m.design => compare(app, a.number, &a.member, k, m),
        _ => single(app, k, m),
    }
}

/// Rows the panel needs at `width` columns (borders included, lines wrapped).
pub fn rows(app: &App, width: u16) -> u16 {
    let inner = usize::from(width.saturating_sub(2)).max(1);
    let wrapped: usize = lines(app)
        .iter()
        .map(|l| l.width().max(1).div_ceil(inner))
        .sum();
    u16::try_from(wrapped + 2).unwrap_or(u16::MAX)
}

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let title = match &app.archive.pinned {
        Some(a) if app.archive.pinned_index().is_none() => {
            format!(
                "[Details] A #{} pinned (left the archive) · a unpins",
                a.number
            )
        }
        Some(a) if app.archive.pinned_index() == app.archive.selected => {
            format!("[Details] #{} pinned as A", a.number)
        }
        Some(a) => format!("[Compare] A #{} with the selected B", a.number),
        None => "[Details] selected design (a pins)".to_string(),
    };
    let p = Paragraph::new(lines(app))
        .wrap(ratatui::widgets::Wrap { trim: false })
        .block(panel(title));
    f.render_widget(p, area);
}
