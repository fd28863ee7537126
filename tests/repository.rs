//! The repository stands alone: its docs do not send the reader outside it, and the CI runs
//! exactly the test commands the README gives.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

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
    assert!(commands.iter().any(|c| c.contains("cargo doc --no-deps")));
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
