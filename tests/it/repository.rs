//! The repository stands alone: its docs do not send the reader outside it, and the CI runs
//! exactly the test command the README gives, and the API docs build without a warning.

fn read(path: &str) -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/").to_string() + path).unwrap()
}

#[test]
fn the_ci_runs_the_readme_test_commands_verbatim() {
    let readme = read("README.md");
    let block = readme
        .split("The tests:\n\n```sh\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("the README's test block");
    let ci = read(".ci/run");
    let commands: Vec<&str> = ci
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("set ") && !l.starts_with("cd "))
        .filter(|l| !l.trim().is_empty())
        .collect();
    let (tests, after) = commands.split_at(1);
    assert_eq!(
        block.lines().collect::<Vec<_>>(),
        tests,
        "the README's test command first"
    );
    for script in after {
        assert!(
            (script.starts_with("tests/cluster/") && script.ends_with(".sh"))
                || *script == "python/ci.sh",
            "after the tests, the CI runs only the cluster recipes and the Python tests: {script}"
        );
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/").to_string() + script;
        assert!(std::path::Path::new(&path).is_file(), "{script} exists");
        assert!(readme.contains(script), "the README names {script}");
    }
}

/// `cargo doc --no-deps` with warnings denied, in the workspace's own target directory: cargo
/// releases its lock on it before it runs the tests, and there the dependencies' metadata from
/// `cargo check` or `cargo clippy`, and the proc macros from the test build, are reused, so a
/// cold run checks the dependencies once instead of building everything in a directory of its
/// own. It runs at the lowest priority: the tests beside it in this binary that wait on a
/// child process with a deadline keep the processor.
#[test]
fn the_api_docs_build_without_a_warning() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let out = std::process::Command::new("nice")
        .args(["-n", "19", &cargo, "doc", "--no-deps", "--quiet"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RUSTDOCFLAGS", "-D warnings")
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo doc failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn no_document_points_outside_the_repository() {
    let mut docs = vec!["README.md".to_string(), "src/lib.rs".to_string()];
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/docs")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().to_string();
        if name.ends_with(".md") {
            docs.push(format!("docs/{name}"));
        }
    }
    for doc in &docs {
        assert!(
            !read(doc).contains("../shared"),
            "{doc} points to ../shared"
        );
    }
    assert!(read("README.md").contains("docs/spec.md"));
}

/// The GitHub anchor of a Markdown heading: lower case, spaces to hyphens, other punctuation
/// dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of every heading of `docs/<name>`.
fn anchors_of(name: &str) -> Vec<String> {
    read(&format!("docs/{name}"))
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| anchor(l.trim_start_matches('#')))
        .collect()
}

/// Every `docs/<file>.md#<anchor>` cited in the sources and every `<file>.md#<anchor>` link
/// in the docs and README names a heading that exists, so code can cite decisions by anchor.
#[test]
fn every_cited_anchor_names_a_heading() {
    assert_eq!(anchor("Covered failures"), "covered-failures");
    assert_eq!(
        anchor("7. Interfaces: JSON and archive files"),
        "7-interfaces-json-and-archive-files"
    );
    let root = env!("CARGO_MANIFEST_DIR");
    let mut texts = Vec::new();
    let mut stack = vec![
        format!("{root}/src"),
        format!("{root}/docs"),
        format!("{root}/tests"),
    ];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path.to_string_lossy().to_string());
            } else if path.extension().is_some_and(|e| e == "rs" || e == "md") {
                texts.push((path.clone(), std::fs::read_to_string(&path).unwrap()));
            }
        }
    }
    texts.push((format!("{root}/README.md").into(), read("README.md")));
    let mut checked = 0;
    for (path, text) in &texts {
        let mut rest = text.as_str();
        while let Some(at) = rest.find(".md#") {
            let start = rest[..at]
                .rfind(|c: char| !(c.is_alphanumeric() || c == '-' || c == '_'))
                .map_or(0, |i| i + 1);
            let file = format!("{}.md", &rest[start..at]);
            let tail = &rest[at + 4..];
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '-' || c == '_'))
                .unwrap_or(tail.len());
            let name = &tail[..end];
            if std::path::Path::new(&format!("{root}/docs/{file}")).exists() && !name.is_empty() {
                assert!(
                    anchors_of(&file).iter().any(|a| a == name),
                    "{}: {file}#{name} names no heading of docs/{file}",
                    path.display()
                );
                checked += 1;
            }
            rest = &tail[end..];
        }
    }
    assert!(
        checked > 30,
        "only {checked} anchors found: the scan is broken"
    );
}
