//! README.md tells the truth: its two commands on top are the main job and the test command that CI runs,
//! its model-language example is a built-in model file and loads, and its library example is the
//! crate-root doc test. (Its command-line tour is run by `qov-cli/tests/readme_tour.rs`.)

const README: &str = include_str!("../README.md");

/// The body of the first fenced block of README.md that opens with `fence` (e.g. "```qov\n").
fn block(fence: &str) -> &'static str {
    let start = README
        .find(fence)
        .unwrap_or_else(|| panic!("a {fence:?} block in README.md"))
        + fence.len();
    let end = start + README[start..].find("```").expect("the block ends");
    &README[start..end]
}

#[test]
fn the_readme_starts_with_the_main_job_and_the_test_command_that_ci_runs() {
    let first = README.find("```").expect("README.md has a code block");
    assert!(
        README[first..].starts_with("```sh\n"),
        "the first block is the commands"
    );
    assert!(
        !README[..first].contains("\n## "),
        "the commands come before any section"
    );
    let commands: Vec<&str> = block("```sh\n").lines().collect();
    assert_eq!(
        commands,
        ["cargo run --release -- report", "cargo test --workspace"]
    );

    // `.ci/run` runs exactly that test command (with no stdin), and nothing else that runs tests.
    let ci = include_str!("../.ci/run");
    let tests: Vec<&str> = ci
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("cargo test"))
        .collect();
    assert_eq!(tests.len(), 1, "{tests:?}");
    assert_eq!(
        tests[0].trim_end_matches("</dev/null").trim_end(),
        commands[1]
    );
    // and after installing the tools, it makes their absence a failure.
    let install = ci
        .find("install-tools")
        .expect(".ci/run installs the tools");
    let require = ci
        .find("export QOV_REQUIRE_TOOLS=1")
        .expect(".ci/run requires the tools");
    let test = ci.find(tests[0]).unwrap();
    assert!(install < require && require < test);
}

#[test]
fn the_readme_model_example_is_a_built_in_model_file_and_loads() {
    let example = block("```qov\n");
    let builtin = qov::builtin("quarter-2dof").expect("a built-in model");
    // The file without its header comment: from the `model` line to the end.
    let from = builtin
        .text
        .find("\nmodel ")
        .expect("the file has a model line")
        + 1;
    assert_eq!(example, &builtin.text[from..]);
    assert!(
        builtin.text[..from]
            .lines()
            .all(|l| l.is_empty() || l.starts_with('#')),
        "only comments are left out"
    );
    assert!(README.contains(&format!("`{}`", builtin.file)));

    let model = qov::load("README.md", example).unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(model.dof_count(), 2);
    assert_eq!(model.actuators.len(), 1);
}

#[test]
fn the_readme_library_example_is_the_crate_root_doc_test() {
    let example: Vec<&str> = block("```rust\n").lines().collect();
    assert!(example[0].starts_with("use qov::"), "{example:?}");
    let lib: Vec<&str> = include_str!("../src/lib.rs")
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .map(|l| l.strip_prefix(' ').unwrap_or(l))
        .collect();
    let at = lib
        .iter()
        .position(|l| *l == example[0])
        .expect("the crate-root doc test has the README's first line");
    assert_eq!(&lib[at..at + example.len()], &example[..]);
}
