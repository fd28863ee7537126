//! End to end: the real binary in a pseudo-terminal (portable-pty + vt100). Waits until the
//! archive is shown, opens the help, exports a design into a temporary directory, checks that
//! `coopnav evaluate` accepts it, simulates it with `m` until the [Monte Carlo] panel shows the
//! result, quits with `q` and checks that the terminal was restored.
// The helpers below are test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use portable_pty::{Child, CommandBuilder, PtySize, native_pty_system};
use std::io::{Read, Write};
use std::num::NonZeroU16;
use std::path::Path;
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
        let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_coopnav"));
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

    /// Presses `q`; checks the process exits 0 and the alternate screen is left.
    fn quit(mut self) {
        self.press(b"q");
        let start = Instant::now();
        let status = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status;
            }
            assert!(
                start.elapsed() < TIMEOUT,
                "the explorer did not exit:\n{}",
                self.text()
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(status.success(), "exit status {status:?}");
        // Let the reader thread deliver the last bytes (the restore sequence).
        let start = Instant::now();
        while self.parser.screen().alternate_screen() && start.elapsed() < TIMEOUT {
            self.pump();
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(
            !self.parser.screen().alternate_screen(),
            "the alternate screen was not left"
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
    s.wait_for("the help", |t| t.contains("[Help]") && t.contains("quit"));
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
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coopnav"))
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
    let text = s.wait_for("the Monte Carlo result", |t| {
        t.contains("requirement in simulation") || t.contains("panicked")
    });
    assert!(!text.contains("panicked"), "{text}");
    assert_eq!(text.matches("filters consistent: ").count(), 2, "{text}");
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
            && ["[Archive]", "[SC]", "[MT]", "[FT]", "[Topology]"]
                .iter()
                .all(|p| t.contains(p))
    });
    s.press(b" ");
    s.wait_for("the paused state", |t| t.contains("PAUSED"));
    s.quit();
}
