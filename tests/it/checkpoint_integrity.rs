//! Checkpoints that nothing can corrupt, with the built binary: a changed digit is refused by
//! the checksum, a value no run writes is refused even under a valid checksum, and an older
//! build's checkpoint resumes with a warning.

use crate::util::SmallScenario;
use crate::util::cli::{coopnav, stderr};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The small optimizer scenario with `inner` candidates per level (11 levels).
fn scenario(dir: &Path, inner: usize) -> PathBuf {
    SmallScenario::new()
        .inner_iterations(inner)
        .write(dir, &format!("s{inner}.toml"))
}

/// 64-bit FNV-1a, written out from its definition (offset basis, then per byte: xor, times
/// the prime).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The checkpoint `v` as a file sealed with a valid checksum (docs/cluster.md: FNV-1a of the
/// text before the `checksum` key, closed by a brace): what a hand edit that recomputes the
/// checksum, or a faulty writer, would leave.
fn sealed(v: &Value) -> String {
    let mut v = v.clone();
    v.as_object_mut().unwrap().remove("checksum");
    let content = serde_json::to_string(&v).unwrap();
    let open = content.strip_suffix('}').unwrap();
    format!(
        "{open},\"checksum\":\"fnv1a64:{:016x}\"}}",
        fnv1a(content.as_bytes())
    )
}

/// `text` with the last digit of the first number after `key` changed (to the next digit).
fn flip_digit_after(text: &str, key: &str) -> String {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("{key} not in the checkpoint"))
        + key.len();
    let start = at + text[at..].find(|c: char| c.is_ascii_digit()).unwrap();
    let len = text[start..]
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(text.len() - start);
    let last = start + len - 1;
    let d = text.as_bytes()[last] - b'0';
    let mut bytes = text.as_bytes().to_vec();
    bytes[last] = b'0' + (d + 1) % 10;
    String::from_utf8(bytes).unwrap()
}

/// Resumes from checkpoint `path` and checks the refusal: exit 2, one line naming the file
/// and containing `expected`, the checkpoint and the archive `out` untouched.
fn refused(path: &Path, out: &Path, expected: &str) {
    let (before, out_before) = (std::fs::read(path).unwrap(), std::fs::read(out).ok());
    let o = coopnav(&["run", "--resume", s(path), "--out", s(out), "--force"]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{expected}: {msg}");
    assert!(msg.contains(s(path)), "{msg}");
    assert!(msg.contains(expected), "{expected}: {msg}");
    assert_eq!(msg.lines().count(), 1, "{msg}");
    assert_eq!(
        std::fs::read(path).unwrap(),
        before,
        "the checkpoint was touched"
    );
    assert_eq!(
        std::fs::read(out).ok(),
        out_before,
        "the archive was touched"
    );
}

/// A finished three-chain run of the small scenario in `dir`: its checkpoint and archive.
fn finished_run(dir: &Path) -> (PathBuf, PathBuf) {
    let sc = scenario(dir, 20);
    let (ck, out) = (dir.join("ck.json"), dir.join("a.toml"));
    let o = coopnav(&[
        "run",
        "--scenario",
        s(&sc),
        "--chains",
        "3",
        "--checkpoint",
        s(&ck),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    (ck, out)
}

#[test]
fn a_checkpoint_with_one_digit_changed_is_refused_as_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let (ck, out) = finished_run(dir.path());
    let text = std::fs::read_to_string(&ck).unwrap();
    // A random stream's position, a gene of an archive member, the temperature.
    for key in [
        "\"stream\":2,\"word_pos\":",
        "\"archive\":[[",
        "\"temperature\":",
    ] {
        let damaged = dir.path().join("damaged.json");
        std::fs::write(&damaged, flip_digit_after(&text, key)).unwrap();
        refused(&damaged, &out, "the checkpoint is damaged");
    }
    // Undamaged, it resumes.
    let o = coopnav(&["run", "--resume", s(&ck)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// An edit of a checkpoint's JSON.
type Edit = Box<dyn Fn(&mut Value)>;

#[test]
fn values_no_run_writes_are_refused_under_a_valid_checksum() {
    let dir = tempfile::tempdir().unwrap();
    let (ck, out) = finished_run(dir.path());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    // The sealing of this test is the file's: the unedited state resealed resumes.
    let same = dir.path().join("same.json");
    std::fs::write(&same, sealed(&v)).unwrap();
    let o = coopnav(&["run", "--resume", s(&same), "--out", s(&out), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 10 · 0.8³ as the run multiplies it: the temperature of level 3.
    let t3 = 10.0f64 * 0.8 * 0.8 * 0.8;
    let cases: [(&str, Edit); 7] = [
        (
            "`state.temperature` is -1",
            Box::new(|v| v["state"]["temperature"] = (-1.0).into()),
        ),
        (
            "`state.temperature` is 0",
            Box::new(|v| v["state"]["temperature"] = 0.0.into()),
        ),
        (
            "`state.temperature` is 0.86, not the temperature of level 11",
            Box::new(|v| v["state"]["temperature"] = 0.86.into()),
        ),
        (
            "`state.level` is 100000, beyond the schedule's 11 levels",
            Box::new(|v| v["state"]["level"] = 100000.into()),
        ),
        (
            "`state.finished` is true at level 3 of 11",
            Box::new(move |v| {
                v["state"]["level"] = 3.into();
                v["state"]["temperature"] = t3.into();
            }),
        ),
        (
            "`seed` (4) is not the seed of its random streams (`state.chains[0].rng`)",
            Box::new(|v| v["seed"] = 4.into()),
        ),
        (
            "`elapsed_s` is 1e308",
            Box::new(|v| v["elapsed_s"] = 1e308.into()),
        ),
    ];
    for (expected, edit) in cases {
        let mut edited = v.clone();
        edit(&mut edited);
        let bad = dir.path().join("bad.json");
        std::fs::write(&bad, sealed(&edited)).unwrap();
        refused(&bad, &out, expected);
    }
    // A start-up checkpoint (no state) with an impossible time.
    let mut startup = v.clone();
    startup["state"] = Value::Null;
    startup["elapsed_s"] = 1e308.into();
    let bad = dir.path().join("startup.json");
    std::fs::write(&bad, sealed(&startup)).unwrap();
    refused(&bad, &out, "`elapsed_s` is 1e308, not a run's time");
}

#[test]
fn a_checkpoint_of_an_older_build_resumes_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (ck, out) = finished_run(dir.path());
    let whole = std::fs::read_to_string(&out).unwrap();
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("checksum");
    v["version"] = 1.into();
    std::fs::write(&ck, serde_json::to_string(&v).unwrap()).unwrap();
    let o = coopnav(&["run", "--resume", s(&ck)]);
    let msg = stderr(&o);
    assert!(o.status.success(), "{msg}");
    assert!(
        msg.contains("an older coopnav (version 1, without a checksum)"),
        "{msg}"
    );
    let timing = |t: &str| -> String {
        t.lines()
            .filter(|l| !l.starts_with("elapsed_s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        timing(&std::fs::read_to_string(&out).unwrap()),
        timing(&whole)
    );
}
