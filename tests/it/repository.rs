//! The repository stands alone: its docs do not send the reader outside it, and the CI runs
//! exactly the test command the README gives, and the API docs build without a warning.

fn read(path: &str) -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/").to_string() + path).unwrap()
}

#[test]
fn the_ci_runs_the_readme_test_commands_verbatim() {
    let readme = read("README.md");
    let block = readme
        .split("The tests (exactly what the CI runs, `.ci/run`):\n\n```sh\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("the README's test block");
    let ci = read(".ci/run");
    let commands: Vec<&str> = ci
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("set ") && !l.starts_with("cd "))
        .filter(|l| !l.trim().is_empty())
        .collect();
    assert_eq!(block.lines().collect::<Vec<_>>(), commands);
    assert_eq!(commands.len(), 1, "one test command: {commands:?}");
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
