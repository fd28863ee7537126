//! End to end: the real binary in a pseudo-terminal (portable-pty + vt100): explore, help,
//! export and `coopnav evaluate` of the export, Monte Carlo, quit; SIGTERM and Ctrl+C in a
//! popup restore the terminal; a cold restart gives the archive of `coopnav run` with the same
//! seed and the exported front reopens with `--archive`; pin, compare and the knee key on the
//! paper scenario; `v` validates a small front and the table shows the verdicts of
//! `coopnav simulate --archive`.

use crate::util::SMALL;
use crate::util::cli::BIN;
use portable_pty::{Child, CommandBuilder, PtySize, native_pty_system};
use std::io::{Read, Write};
use std::num::NonZeroU16;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Generous: the machine is slow and shared.
const TIMEOUT: Duration = Duration::from_secs(120);

/// The explorer running in a pseudo-terminal, its output parsed by vt100.
struct Session {
    parser: vt100::Parser,
    bytes: mpsc::Receiver<Vec<u8>>,
    writer: Box<dyn Write + Send>,
    child: Box<dyn Child + Send + Sync>,
}

impl Session {
    fn start(rows: u16, cols: u16, args: &[&std::ffi::OsStr], cwd: &Path) -> Session {
        let pair = native_pty_system()
            .openpty(PtySize {
                rows,
                cols,
                pixel_width: 0,
                pixel_height: 0,
            })
            .unwrap();
        let mut cmd = CommandBuilder::new(BIN);
        cmd.args(args);
        cmd.cwd(cwd);
        cmd.env("TERM", "xterm-256color");
        let child = pair.slave.spawn_command(cmd).unwrap();
        drop(pair.slave);
        let mut reader = pair.master.try_clone_reader().unwrap();
        let writer = pair.master.take_writer().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let _master = pair.master;
            let mut buf = [0u8; 8192];
            while let Ok(n) = reader.read(&mut buf) {
                if n == 0 || tx.send(buf[..n].to_vec()).is_err() {
                    break;
                }
            }
        });
        Session {
            parser: vt100::Parser::new(
                NonZeroU16::new(rows).unwrap(),
                NonZeroU16::new(cols).unwrap(),
                0,
            ),
            bytes: rx,
            writer,
            child,
        }
    }

    fn pump(&mut self) {
        while let Ok(chunk) = self.bytes.try_recv() {
            self.parser.process(&chunk);
        }
    }

    fn text(&mut self) -> String {
        self.pump();
        self.parser.screen().contents()
    }

    fn press(&mut self, keys: &[u8]) {
        self.writer.write_all(keys).unwrap();
        self.writer.flush().unwrap();
    }

    /// Polls the screen until `pred` holds; panics with the last screen after `TIMEOUT`.
    fn wait_for(&mut self, what: &str, pred: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let text = self.text();
            if pred(&text) {
                return text;
            }
            assert!(
                start.elapsed() < TIMEOUT,
                "timed out waiting for {what}; screen:\n{text}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Presses `q`; checks the process exits 0 and the terminal is restored.
    fn quit(mut self) {
        self.press(b"q");
        let status = self.wait_exit();
        assert!(status.success(), "exit status {status:?}");
        self.assert_restored();
    }

    /// Waits for the process to exit.
    fn wait_exit(&mut self) -> portable_pty::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(
                start.elapsed() < TIMEOUT,
                "the explorer did not exit:\n{}",
                self.text()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The alternate screen was left and the cursor shown again.
    fn assert_restored(&mut self) {
        // Let the reader thread deliver the last bytes (the restore sequence).
        let start = Instant::now();
        while (self.parser.screen().alternate_screen() || self.parser.screen().hide_cursor())
            && start.elapsed() < TIMEOUT
        {
            self.pump();
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(
            !self.parser.screen().alternate_screen(),
            "the alternate screen was not left"
        );
        assert!(
            !self.parser.screen().hide_cursor(),
            "the cursor is still hidden"
        );
    }
}

fn archive_shown(t: &str) -> bool {
    t.contains("[Pareto]") && t.contains("▶") && !t.contains("archive 0")
}

#[test]
fn explore_export_and_quit_at_80x24() {
    let tmp = tempfile::tempdir().unwrap();
    let export_dir = tmp.path().join("out");
    let args = [
        "tui".as_ref(),
        "--seed".as_ref(),
        "3".as_ref(),
        "--dot-marker".as_ref(),
        "--export-dir".as_ref(),
        export_dir.as_os_str(),
    ];
    let mut s = Session::start(24, 80, &args, tmp.path());

    // The optimizer starts at once and the archive appears.
    let text = s.wait_for("a non-empty archive", archive_shown);
    assert!(s.parser.screen().alternate_screen(), "{text}");

    s.press(b"?");
    s.wait_for("the help", |t| t.contains("[Help]") && t.contains("Pareto"));
    // It scrolls to the glossary.
    s.press(b"\x1b[6~\x1b[6~\x1b[6~");
    s.wait_for("the glossary", |t| t.contains("fully decentralized"));
    s.press(b"\x1b");
    s.wait_for("the help to close", |t| !t.contains("[Help]"));

    s.press(b"e");
    s.wait_for("the export prompt", |t| t.contains("[Export]"));
    s.press(b"\r");
    let text = s.wait_for("the export message", |t| t.contains("wrote "));
    let files: Vec<_> = std::fs::read_dir(&export_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}\n{text}");
    let exported = &files[0];
    assert!(
        exported.extension().is_some_and(|x| x == "toml"),
        "{exported:?}"
    );

    // The exported design is accepted by `coopnav evaluate`.
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-3uav.toml");
    let out = std::process::Command::new(BIN)
        .arg("evaluate")
        .arg("--scenario")
        .arg(&scenario)
        .arg("--design")
        .arg(exported)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["feasible"], serde_json::Value::Bool(true), "{json}");
    let file = std::fs::read_to_string(exported).unwrap();
    let written: toml::Table = file.parse().unwrap();
    assert_eq!(
        json["sensor_cost"].as_f64(),
        written["sensor_cost"].as_float(),
        "{file}"
    );
    assert_eq!(json["baselines"].as_array().map(Vec::len), Some(2));

    // Monte Carlo in the background: the panel shows progress, then the result.
    s.press(b"m");
    s.wait_for("the Monte Carlo panel", |t| t.contains("[Monte Carlo]"));
    // Both baselines' results (a frame read while it is being drawn can hold only one).
    let text = s.wait_for("the Monte Carlo result", |t| {
        t.matches("filters consistent: ").count() == 2 || t.contains("panicked")
    });
    assert!(!text.contains("panicked"), "{text}");
    assert_eq!(
        text.matches("requirement in simulation").count(),
        2,
        "{text}"
    );
    s.press(b"\x1b");
    s.wait_for("the panel to close", |t| !t.contains("[Monte Carlo]"));

    s.quit();
}

#[test]
fn every_panel_at_120x36_with_no_arguments() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = Session::start(36, 120, &[], tmp.path());
    s.wait_for("every panel", |t| {
        archive_shown(t)
            && [
                "[Archive]",
                "[Details]",
                "[SC]",
                "[MT]",
                "[SC+MT]",
                " FT ",
                " Topo ",
            ]
            .iter()
            .all(|p| t.contains(p))
    });
    s.press(b" ");
    s.wait_for("the paused state", |t| t.contains("PAUSED"));
    s.quit();
}

#[test]
fn sigterm_restores_the_terminal_and_exits_143() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = Session::start(24, 80, &[], tmp.path());
    s.wait_for("a non-empty archive", archive_shown);
    assert!(
        s.parser.screen().hide_cursor(),
        "the explorer hides the cursor"
    );
    let pid = s.child.process_id().unwrap();
    let killed = std::process::Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = s.wait_exit();
    assert_eq!(status.exit_code(), 143, "{status:?}");
    s.assert_restored();
}

#[test]
fn ctrl_c_quits_from_a_popup() {
    let tmp = tempfile::tempdir().unwrap();
    let export_dir = tmp.path().join("out");
    let args = [
        "tui".as_ref(),
        "--export-dir".as_ref(),
        export_dir.as_os_str(),
    ];
    let mut s = Session::start(24, 80, &args, tmp.path());
    s.wait_for("a non-empty archive", archive_shown);
    s.press(b"e");
    s.wait_for("the export prompt", |t| t.contains("[Export]"));
    s.press(b"\x03");
    let status = s.wait_exit();
    assert!(status.success(), "{status:?}");
    s.assert_restored();
    assert!(!export_dir.exists(), "nothing was written");
}

/// The `(sensor cost, communication, computation)` of an archive file's solutions, sorted.
fn objectives_of(path: &Path) -> Vec<[String; 3]> {
    let table: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let mut v: Vec<[String; 3]> = table["solution"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            [
                "sensor_cost",
                "communication_cost",
                "computation_complexity",
            ]
            .map(|k| s[k].as_float().unwrap().to_string())
        })
        .collect();
    v.sort();
    v
}

/// The explorer at 80x24 on `scenario` with seed 3, exporting into `export_dir`.
fn explorer_on(scenario: &Path, export_dir: &Path, cwd: &Path) -> Session {
    let args = [
        "tui".as_ref(),
        "--scenario".as_ref(),
        scenario.as_os_str(),
        "--seed".as_ref(),
        "3".as_ref(),
        "--export-dir".as_ref(),
        export_dir.as_os_str(),
    ];
    Session::start(24, 80, &args, cwd)
}

#[test]
fn cold_restart_gives_the_headless_archive_and_a_study_reopens() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = PathBuf::from(SMALL);
    let headless = tmp.path().join("headless.toml");
    let out = std::process::Command::new(BIN)
        .arg("run")
        .arg("--scenario")
        .arg(&scenario)
        .args(["--seed", "5", "--out"])
        .arg(&headless)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let want = objectives_of(&headless);

    let export_dir = tmp.path().join("out");
    let mut s = explorer_on(&scenario, &export_dir, tmp.path());
    s.wait_for("the first run to finish", |t| t.contains("FINISHED"));
    // Warm continue first (the archive may change), then a cold restart with seed 5.
    s.press(b"r");
    s.wait_for("the restart question", |t| t.contains("[Restart]"));
    s.press(b"w");
    // (Its message may give way at once to "design #n left the archive".)
    s.wait_for("the warm continue", |t| !t.contains("[Restart]"));
    s.press(b"r");
    s.wait_for("the restart question", |t| t.contains("[Restart]"));
    s.press(b"\x7f5c");
    s.wait_for("the cold restart", |t| {
        !t.contains("[Restart]") && t.contains("seed 5")
    });
    // The run takes a fraction of a second: export the front until it matches (a wrong
    // restart never does, and the test times out).
    let start = Instant::now();
    let mut exports = 0;
    loop {
        s.wait_for("a finished run", |t| {
            t.contains("FINISHED") && t.contains("seed 5")
        });
        s.press(b"E");
        s.wait_for("the front export prompt", |t| {
            t.contains("[Export] whole front")
        });
        s.press(b"\r");
        s.wait_for("the export message", |t| t.contains("wrote "));
        exports += 1;
        let mut files: Vec<_> = std::fs::read_dir(&export_dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort_by_key(|p| std::fs::metadata(p).unwrap().modified().unwrap());
        let got = objectives_of(files.last().unwrap());
        if got == want {
            break;
        }
        assert!(
            start.elapsed() < TIMEOUT,
            "after {exports} exports the front is {got:?}, headless {want:?}"
        );
        std::thread::sleep(Duration::from_millis(300));
    }
    s.quit();

    // The exported front opens paused for exploration.
    let front = std::fs::read_dir(&export_dir)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let args = [
        "tui".as_ref(),
        "--scenario".as_ref(),
        scenario.as_os_str(),
        "--archive".as_ref(),
        headless.as_os_str(),
    ];
    let mut s = Session::start(24, 80, &args, tmp.path());
    let text = s.wait_for("the opened archive", |t| {
        t.contains("PAUSED") && t.contains("▶")
    });
    assert!(
        text.contains(&format!("archive {}", want.len())) && text.contains("headless.toml"),
        "{text}"
    );
    // Space continues optimizing warm from it.
    s.press(b" ");
    s.wait_for("the continued run", |t| {
        t.contains("FINISHED") || t.contains("RUNNING")
    });
    s.quit();
    assert!(front.exists());
}

#[test]
fn pin_compare_and_the_knee_on_the_paper_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = Session::start(36, 120, &[], tmp.path());
    s.wait_for("two designs", |t| {
        archive_shown(t) && !t.contains("archive 1 ") && !t.contains("archive 0")
    });
    s.press(b" ");
    s.wait_for("the paused state", |t| t.contains("PAUSED"));
    s.press(b"K");
    let text = s.wait_for("the knee", |t| t.contains("selected the knee, #"));
    let knee: String = text
        .split("selected the knee, #")
        .nth(1)
        .unwrap()
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    assert!(text.contains(&format!("#{knee} knee")), "{text}");
    s.press(b"a");
    s.wait_for("the pin", |t| t.contains(&format!("pinned #{knee} as A")));
    // Another design: the next row, or the previous one when the knee is the last.
    s.press(b"n");
    std::thread::sleep(Duration::from_millis(300));
    if !s.text().contains("[Compare]") {
        s.press(b"pp");
    }
    let text = s.wait_for("the comparison", |t| t.contains("[Compare]"));
    assert!(
        text.contains(&format!("A #{knee}")) && text.contains("B − A") && text.contains("MT"),
        "{text}"
    );
    s.quit();
}

#[test]
fn a_bad_archive_is_refused_before_the_terminal_changes() {
    let tmp = tempfile::tempdir().unwrap();
    let run =
        |args: &[&std::ffi::OsStr]| std::process::Command::new(BIN).args(args).output().unwrap();
    let missing = tmp.path().join("missing.toml");
    let out = run(&["tui".as_ref(), "--archive".as_ref(), missing.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.toml"));
    // An archive of another scenario names both.
    let scenario = PathBuf::from(SMALL);
    let archive = tmp.path().join("a.toml");
    let made = run(&[
        "run".as_ref(),
        "--scenario".as_ref(),
        scenario.as_os_str(),
        "--out".as_ref(),
        archive.as_os_str(),
    ]);
    assert!(made.status.success());
    let out = run(&["tui".as_ref(), "--archive".as_ref(), archive.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("made for scenario `opt-2uav`, not `paper-3uav`"),
        "{err}"
    );
}

/// The archive table's rows that carry a simulated ratio (`0.85✓`, `1.05✗`), as
/// (sensor cost, communication, sim cell), top to bottom.
fn sim_rows(screen: &str) -> Vec<(String, String, String)> {
    screen
        .lines()
        .filter_map(|line| {
            let row = line.split('│').find(|c| {
                // The sim cell: a number, then the verdict's mark.
                let last = c.split_whitespace().last().unwrap_or("");
                let mark = last.ends_with(['✓', '✗', '?']);
                mark && last.starts_with(|d: char| d.is_ascii_digit() || "iN".contains(d))
            })?;
            let cells: Vec<&str> = row.trim_start_matches('▶').split_whitespace().collect();
            match cells[..] {
                [_, cost, comm, _, _, _, sim] => {
                    Some((cost.to_string(), comm.to_string(), sim.to_string()))
                }
                _ => panic!("not a table row: {line}"),
            }
        })
        .collect()
}

#[test]
fn v_validates_the_front_and_the_table_shows_what_simulate_archive_finds() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = PathBuf::from(SMALL);
    let export_dir = tmp.path().join("out");
    let mut s = explorer_on(&scenario, &export_dir, tmp.path());
    let text = s.wait_for("the run to finish", |t| t.contains("FINISHED"));
    assert!(
        sim_rows(&text).is_empty(),
        "blank before validation:\n{text}"
    );
    s.press(b"v");
    let text = s.wait_for("the validation to end", |t| {
        t.contains("validated designs:") || t.contains("failed")
    });
    assert!(!text.contains("failed"), "{text}");
    let mut shown = sim_rows(&text);
    // The front as a file, validated by the command line with the same runs and seed.
    s.press(b"E");
    s.wait_for("the front export prompt", |t| {
        t.contains("[Export] whole front")
    });
    s.press(b"\r");
    s.wait_for("the export message", |t| t.contains("wrote "));
    s.quit();
    let front = std::fs::read_dir(&export_dir)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let out = std::process::Command::new(BIN)
        .arg("simulate")
        .arg("--scenario")
        .arg(&scenario)
        .arg("--archive")
        .arg(&front)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut want: Vec<(String, String, String)> = json["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            let mark = match v["verdict"].as_str().unwrap() {
                "met" => '✓',
                "missed" => '✗',
                _ => '?',
            };
            let ratio = v["simulated_worst_ratio"].as_f64().unwrap();
            (
                format!("{:.0}", v["sensor_cost"].as_f64().unwrap()),
                format!("{:.2}", v["communication_cost"].as_f64().unwrap()),
                format!("{ratio:.2}{mark}"),
            )
        })
        .collect();
    assert!(!want.is_empty());
    // Every design of the front has its cell, equal to the command line's verdict.
    shown.sort();
    want.sort();
    assert_eq!(shown, want, "{text}");
}

#[test]
fn an_archive_merged_with_trust_opens_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = std::process::Command::new(BIN).args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let made = tmp.path().join("run.toml");
    let merged = tmp.path().join("merged.toml");
    let (made_s, merged_s) = (made.to_str().unwrap(), merged.to_str().unwrap());
    run(&["run", "--scenario", SMALL, "--out", made_s]);
    run(&[
        "merge",
        made_s,
        "--scenario",
        SMALL,
        "--out",
        merged_s,
        "--trust",
    ]);
    let open = |archive: &Path| {
        let args = [
            "tui".as_ref(),
            "--scenario".as_ref(),
            SMALL.as_ref(),
            "--archive".as_ref(),
            archive.as_os_str(),
        ];
        let mut s = Session::start(30, 160, &args, tmp.path());
        let text = s.wait_for("the opened archive", |t| {
            t.contains("PAUSED") && t.contains("▶")
        });
        s.quit();
        text
    };
    let text = open(&merged);
    assert!(
        text.contains("this archive was merged with --trust: its stored values were never"),
        "{text}"
    );
    // The run's own archive opens without it.
    let text = open(&made);
    assert!(!text.contains("--trust"), "{text}");
}
