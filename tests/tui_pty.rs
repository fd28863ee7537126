//! End to end: the real binary in a pseudo-terminal (portable-pty + vt100). Waits until the
//! archive is shown, opens the help, exports a design into a temporary directory, checks that
//! `coopnav evaluate` accepts it, quits with `q` and checks that the terminal was restored.

use portable_pty::{CommandBuilder, PtySize, native_pty_system};
use std::io::{Read, Write};
use std::num::NonZeroU16;
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

const ROWS: u16 = 24;
const COLS: u16 = 80;
/// Generous: the machine is slow and shared, and the binary is a debug build.
const TIMEOUT: Duration = Duration::from_secs(120);

struct Screen {
    parser: vt100::Parser,
    bytes: mpsc::Receiver<Vec<u8>>,
}

impl Screen {
    fn pump(&mut self) {
        while let Ok(chunk) = self.bytes.try_recv() {
            self.parser.process(&chunk);
        }
    }

    fn text(&mut self) -> String {
        self.pump();
        self.parser.screen().contents()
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
}

fn scenario_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-3uav.toml")
}

#[test]
fn explore_export_and_quit_in_a_pty() {
    let tmp = tempfile::tempdir().unwrap();
    let export_dir = tmp.path().join("out");
    let pty = native_pty_system();
    let pair = pty
        .openpty(PtySize {
            rows: ROWS,
            cols: COLS,
            pixel_width: 0,
            pixel_height: 0,
        })
        .unwrap();
    let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_coopnav"));
    cmd.args(["tui", "--seed", "3", "--dot-marker", "--export-dir"]);
    cmd.arg(&export_dir);
    cmd.cwd(tmp.path());
    cmd.env("TERM", "xterm-256color");
    let mut child = pair.slave.spawn_command(cmd).unwrap();
    drop(pair.slave);
    let mut reader = pair.master.try_clone_reader().unwrap();
    let mut writer = pair.master.take_writer().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 8192];
        while let Ok(n) = reader.read(&mut buf) {
            if n == 0 || tx.send(buf[..n].to_vec()).is_err() {
                break;
            }
        }
    });
    let mut screen = Screen {
        parser: vt100::Parser::new(
            NonZeroU16::new(ROWS).unwrap(),
            NonZeroU16::new(COLS).unwrap(),
            0,
        ),
        bytes: rx,
    };
    let mut press = |keys: &[u8]| {
        writer.write_all(keys).unwrap();
        writer.flush().unwrap();
    };

    // The optimizer starts at once and the archive appears.
    let text = screen.wait_for("a non-empty archive", |t| {
        t.contains("[Pareto]") && t.contains("▶") && !t.contains("archive 0")
    });
    assert!(screen.parser.screen().alternate_screen(), "{text}");

    press(b"?");
    screen.wait_for("the help", |t| t.contains("[Help]") && t.contains("quit"));
    press(b"\x1b");
    screen.wait_for("the help to close", |t| !t.contains("[Help]"));

    press(b"e");
    screen.wait_for("the export prompt", |t| t.contains("[Export]"));
    press(b"\r");
    let text = screen.wait_for("the export message", |t| t.contains("wrote "));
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
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coopnav"))
        .arg("evaluate")
        .arg("--scenario")
        .arg(scenario_path())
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

    // q quits, the process exits 0 and the alternate screen is left.
    press(b"q");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(
            start.elapsed() < TIMEOUT,
            "the explorer did not exit:\n{}",
            screen.text()
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "exit status {status:?}");
    // Let the reader thread deliver the last bytes (the restore sequence).
    let start = Instant::now();
    while screen.parser.screen().alternate_screen() && start.elapsed() < TIMEOUT {
        screen.pump();
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        !screen.parser.screen().alternate_screen(),
        "the alternate screen was not left"
    );
}
