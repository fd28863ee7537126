//! Bad mission keys (docs/spec.md §1): each is refused with the key, its place in the file and
//! what is wrong; a path file's problems name the file, its row and column; `coopnav` exits
//! with code 2.

use crate::mission::two_uavs;
use crate::util::cli;

use coopnav::model::{FileError, Scenario};

const A: &str = "state = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]";

fn refused(text: &str) -> FileError {
    match Scenario::from_toml_str(text, "s.toml") {
        Err(e) => e,
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

/// The 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn check(text: &str, key: &str, line_has: &str, says: &str) {
    let e = refused(text);
    assert_eq!(e.key, key, "{e}");
    let (line, _) = e.position.unwrap_or_else(|| panic!("no place: {e}"));
    assert_eq!(line, line_of(text, line_has), "{e}");
    assert!(e.message.contains(says), "{e}");
}

#[test]
fn bad_waypoints_name_the_point_at_fault() {
    for (points, key, says) in [
        (
            "[[0, 0, 0], [3, 1, 0], [2, 2, 0], [6, 3, 0]]",
            "agent[2].waypoints[3]",
            "t must increase strictly: t = 2 follows t = 3",
        ),
        (
            "[[1, 0, 0], [6, 1, 0]]",
            "agent[2].waypoints[1]",
            "the first point must be at t = 0, got t = 1",
        ),
        (
            "[[0, 0, 0], [5.5, 1, 0]]",
            "agent[2].waypoints[2]",
            "the path ends at t = 5.5 s, before the end of the flight",
        ),
        (
            "[[0, 0, 0], [6, 1]]",
            "agent[2].waypoints[2]",
            "must be [t, x, y]",
        ),
    ] {
        let text = two_uavs(A, &format!("waypoints = {points}"), "", "", "");
        check(&text, key, "waypoints", says);
    }
    let text = two_uavs(
        A,
        "state = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]\nwaypoints = [[0, 0, 0], [6, 1, 0]]",
        "",
        "",
        "",
    );
    check(&text, "agent[2].waypoints", "waypoints", "give one of");
}

#[test]
fn bad_path_files_name_the_file_row_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("s.toml");
    let shown = scenario.display().to_string();
    let load = |csv: Option<&str>| {
        let text = two_uavs(A, "path = \"b.csv\"", "", "", "");
        if let Some(c) = csv {
            std::fs::write(dir.path().join("b.csv"), c).unwrap();
        }
        std::fs::write(&scenario, &text).unwrap();
        (Scenario::load(&scenario), text)
    };
    let (missing, text) = load(None);
    let e = missing.unwrap_err();
    assert_eq!(e.key, "agent[2].path");
    assert_eq!(e.position.unwrap().0, line_of(&text, "path ="));
    assert!(
        e.message.contains("b.csv: cannot read the path file"),
        "{e}"
    );
    for (csv, says) in [
        (
            "t,x,y\n0,0,0\n3,1,abc\n6,2,0\n",
            "row 3, column 3 (`y`): `abc` is not a number",
        ),
        (
            "t,x,y\n0,0,0\n3,1\n6,2,0\n",
            "row 3: must have 3 columns (t,x,y), got 2",
        ),
        (
            "time,x,y\n0,0,0\n6,2,0\n",
            "row 1: the header must be `t,x,y`",
        ),
        ("t,x,y\n0,0,0\n\n4,2,0\n", "row 4: the path ends at t = 4 s"),
        (
            "t,x,y\n0,0,0\n4,2,0\n4,3,0\n6,3,0\n",
            "row 4: t must increase strictly",
        ),
    ] {
        let (result, _) = load(Some(csv));
        let e = result.unwrap_err();
        assert_eq!(e.key, "agent[2].path", "{e}");
        assert!(e.message.contains(says), "{csv:?}: {e}");
    }
    // Unreadable: not UTF-8.
    std::fs::write(dir.path().join("b.csv"), b"t,x,y\n0,\xff,0\n").unwrap();
    let e = Scenario::load(&scenario).unwrap_err();
    assert!(
        e.message.contains("b.csv: cannot read the path file"),
        "{e}"
    );
    // A good file is read relative to the scenario, and `coopnav` reports a bad one with the
    // scenario's file:line:col and exit code 2.
    let (good, _) = load(Some("t,x,y\n0,5,0\n6,5,6\n"));
    assert_eq!(good.unwrap().agents[1].path.as_ref().unwrap().len(), 2);
    assert!(load(Some("t,x,y\n0,5,0\n6,5\n")).0.is_err());
    let design = dir.path().join("d.toml");
    std::fs::write(&design, "sc = [[1, 1], [0, 0], [0, 0]]\n[[baseline]]\nname = \"b\"\nmt = [[[1, 0], [0, 1]], [[0, 0], [0, 0]], [[0, 0], [0, 0]]]\nft = [[1, 0], [0, 1]]\n").unwrap();
    let o = cli::coopnav(&[
        "evaluate",
        "--scenario",
        &shown,
        "--design",
        &design.display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = cli::stderr(&o);
    let place = format!("{shown}:{}:", line_of(&load(None).1, "path ="));
    assert!(err.contains(&place) && err.contains("row 3"), "{err}");
}

#[test]
fn bad_limits_windows_and_headings_are_refused() {
    for (uwb, vision, key, says) in [
        (
            "max_range = 0.0",
            "",
            "sensors.uwb.max_range",
            "must be a distance > 0",
        ),
        (
            "",
            "max_range = -2",
            "sensors.vision.max_range",
            "must be a distance > 0",
        ),
        (
            "",
            "field_of_view = 0.0",
            "sensors.vision.field_of_view",
            "(0, 2 pi]",
        ),
        (
            "",
            "field_of_view = 6.3",
            "sensors.vision.field_of_view",
            "(0, 2 pi]",
        ),
        (
            "field_of_view = 1.0",
            "",
            "sensors.uwb.field_of_view",
            "only a camera",
        ),
    ] {
        let text = two_uavs(A, A, uwb, vision, "");
        let line = if uwb.is_empty() { vision } else { uwb };
        check(&text, key, line, says);
    }
    for (window, says) in [
        (
            "window = [2.0, 6.5]",
            "must lie inside the flight, 0 to 6 s",
        ),
        ("window = [-1.0, 3.0]", "must lie inside the flight"),
        ("window = [4.0, 3.0]", "t_to must not be before t_from"),
        ("window = [3.01, 3.09]", "holds no epoch"),
    ] {
        let text = two_uavs(A, A, "", "", window);
        check(&text, "baseline[1].window", "window", says);
    }
    let standing = "waypoints = [[0, 0, 0], [2, 2, 0], [3, 2, 0], [6, 4, 0]]\nheading = \"course\"";
    let text = two_uavs(A, standing, "", "", "");
    check(
        &text,
        "agent[2].heading",
        "course",
        "its nominal velocity is 0 at t = 2 s",
    );
    let text = two_uavs(
        A,
        "state = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nheading = \"course\"",
        "",
        "",
        "",
    );
    check(
        &text,
        "agent[2].heading",
        "course",
        "nominal velocity is 0 at t = 0 s",
    );
    let text = two_uavs(
        A,
        "state = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]\nheading = \"north\"",
        "",
        "",
        "",
    );
    check(
        &text,
        "agent[2].heading",
        "north",
        "must be a number (rad) or \"course\"",
    );
    let text = two_uavs(
        A,
        "state = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]\nsensors = { gnss = 4 }",
        "",
        "",
        "",
    );
    check(
        &text,
        "agent[2].sensors.gnss",
        "sensors = {",
        "from 0 to 3 (the catalogue's levels)",
    );
}

#[test]
fn paths_that_collide_are_named_in_a_warning() {
    // B crosses A's line 0.2 m ahead of it at t = 3 s (A flies up the y axis at 1 m/s, B
    // along x at 1 m/s); they are closest at t = 2.9 s, 0.1 sqrt 2 = 0.141 m apart.
    let b = "waypoints = [[0, -2.8, 3], [3, 0.2, 3], [6, 3.2, 3]]";
    let text = two_uavs(A, b, "", "", "");
    let (_, warnings) = Scenario::from_toml_str_with_warnings(&text, "s.toml").unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = &warnings[0];
    assert_eq!(w.key, "agent[2]");
    for part in [
        "UAV 1 \"A\" and UAV 2 \"B\"",
        "pass 0.141 m apart at t = 2.9 s (epoch 29)",
        "analysis.warn_separation (0.5 m)",
    ] {
        assert!(w.message.contains(part), "{w}");
    }
    // With the threshold below their closest approach, no warning.
    let quiet = format!("{text}[analysis]\nwarn_separation = 0.14\n");
    let (_, none) = Scenario::from_toml_str_with_warnings(&quiet, "s.toml").unwrap();
    assert!(none.is_empty(), "{none:?}");
}

/// The designs of a run of the small optimizer scenario with `limits` on UAV A.
fn front_with(limits: &str) -> Vec<coopnav::model::Design> {
    let dir = tempfile::tempdir().unwrap();
    let text = crate::util::SmallScenario::new()
        .replace(
            "state = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]",
            &format!("state = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]\n{limits}"),
        )
        .write(dir.path(), "s.toml");
    let out = dir.path().join("a.toml");
    let o = cli::coopnav(&[
        "run",
        "--scenario",
        &text.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{limits}: {}", cli::stderr(&o));
    let s = Scenario::load(&text).unwrap();
    let archive = std::fs::read_to_string(&out).unwrap();
    let a = coopnav::model::archive_file::archive_from_toml_str(&archive, "a.toml", &s).unwrap();
    a.solutions.into_iter().map(|m| m.design).collect()
}

#[test]
fn the_optimizer_never_fits_more_than_an_airframe_takes() {
    // Unlimited, the front fits A with a camera above level 1.
    let above = |d: &coopnav::model::Design| d.sc.vision[0] > 1;
    let free = front_with("");
    assert!(free.iter().any(above), "{free:?}");
    let limited = front_with("sensors = { vision = 1 }");
    assert!(!limited.is_empty());
    assert!(!limited.iter().any(above), "{limited:?}");
}

#[test]
fn a_design_beyond_an_airframe_is_refused_with_the_entry_named() {
    let b = "state = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]\nsensors = { vision = 1 }";
    let s = Scenario::from_toml_str(&two_uavs(A, b, "", "", ""), "s.toml").unwrap();
    let design = "sc = [[1, 1], [0, 0], [0, 2]]\n[[baseline]]\nname = \"b\"\n\
                  mt = [[[1, 0], [0, 1]], [[0, 0], [0, 0]], [[0, 0], [0, 0]]]\n\
                  ft = [[1, 0], [0, 1]]\n";
    let e = coopnav::model::Design::from_toml_str(design, "d.toml", &s).unwrap_err();
    assert_eq!(e.key, "sc[3][2]", "{e}");
    assert_eq!(e.position.unwrap().0, 1);
    assert!(
        e.message
            .contains("UAV 2 can carry vision up to level 1 (agent[2].sensors), got 2"),
        "{e}"
    );
    let fits = design.replace("[0, 2]]", "[0, 1]]");
    assert!(coopnav::model::Design::from_toml_str(&fits, "d.toml", &s).is_ok());
    assert_eq!(coopnav::model::Design::richest(&s).sc.vision, vec![3, 1]);
    // Whatever the genes say, the decoded design fits: a genome of top levels decodes to
    // B's limit.
    let enc = coopnav::optimize::encoding::Encoding::new(&s);
    let top = enc.decode(&vec![3; enc.len()]);
    assert_eq!(top.sc.vision, vec![3, 1]);
    assert_eq!(top.sc.beyond_limits(&s), None);
}

#[test]
fn no_shipped_scenario_flies_its_uavs_into_each_other() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios");
    let mut missions = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let (s, warnings) = Scenario::load_with_warnings(&path).unwrap();
        let collisions: Vec<_> = warnings
            .iter()
            .filter(|w| w.message.contains("warn_separation"))
            .collect();
        assert!(collisions.is_empty(), "{}: {collisions:?}", path.display());
        missions += usize::from(s.agents.iter().any(|a| a.path.is_some()));
    }
    assert!(missions >= 2, "the survey and corridor missions");
    // The relay trios pass at least 2 m apart (2.5 m: A3 and B1 at t = 10 s).
    let relay = Scenario::load(std::path::Path::new(&format!("{dir}/relay-6uav.toml"))).unwrap();
    let closest = relay
        .nominal_flight()
        .positions
        .iter()
        .flat_map(|p| {
            (0..6).flat_map(move |a| {
                (a + 1..6).map(move |b| (p[a][0] - p[b][0]).hypot(p[a][1] - p[b][1]))
            })
        })
        .fold(f64::INFINITY, f64::min);
    assert!((closest - 2.5).abs() < 1e-9, "{closest}");
    // The corridor's leader flies the CSV beside it.
    let corridor =
        Scenario::load(std::path::Path::new(&format!("{dir}/corridor-4uav.toml"))).unwrap();
    assert_eq!(
        corridor.agents[0].path.as_ref().unwrap()[6],
        [60.0, 200.0, 0.0]
    );
}
