//! The tour in README.md is true: every `$ qov ...` command of its console blocks runs with the built
//! binary and succeeds, and the output shown under it is what the binary prints. A shown output without
//! `...` lines is the whole output (`qov list`); otherwise `...` marks lines left out, and every run of
//! shown lines between them appears in the output as consecutive lines, the runs in order. And the
//! Newton's equations that docs/paper-model.md shows are the ones `qov show quarter-7dof` prints.

use std::path::Path;
use std::process::{Command, Stdio};

const README: &str = include_str!("../../README.md");

/// One command of the tour and the output lines shown under it.
#[derive(Debug)]
struct Shown {
    command: String,
    args: Vec<String>,
    lines: Vec<String>,
}

/// The section of README.md from `## A five-minute tour` to the next `## ` heading.
fn tour() -> &'static str {
    let start = README
        .find("\n## A five-minute tour\n")
        .expect("README.md has a section `## A five-minute tour`");
    let body = &README[start + 1..];
    let end = body[3..].find("\n## ").map_or(body.len(), |at| at + 3);
    &body[..end]
}

/// The commands of every ```console block of `text`, each with the lines shown under it.
fn console_commands(text: &str) -> Vec<Shown> {
    let mut shown: Vec<Shown> = Vec::new();
    let mut in_block = false;
    for line in text.lines() {
        if !in_block {
            in_block = line == "```console";
            continue;
        }
        if line == "```" {
            in_block = false;
        } else if let Some(command) = line.strip_prefix("$ ") {
            let words: Vec<String> = command.split_whitespace().map(String::from).collect();
            assert_eq!(
                words.first().map(String::as_str),
                Some("qov"),
                "the tour's commands are qov commands: {line}"
            );
            shown.push(Shown {
                command: command.to_string(),
                args: words[1..].to_vec(),
                lines: Vec::new(),
            });
        } else {
            shown
                .last_mut()
                .unwrap_or_else(|| panic!("output before any command in a console block: {line}"))
                .lines
                .push(line.trim_end().to_string());
        }
    }
    assert!(!in_block, "a ```console block in the tour is not closed");
    shown
}

/// Checks `shown` against the real `output`; returns what is wrong, if anything.
fn mismatch(shown: &[String], output: &str) -> Option<String> {
    let real: Vec<&str> = output.lines().map(str::trim_end).collect();
    if !shown.iter().any(|l| l == "...") {
        return (shown != real.as_slice()).then(|| {
            format!(
                "the shown output is not the whole output:\n--- shown\n{}\n--- real\n{}",
                shown.join("\n"),
                real.join("\n")
            )
        });
    }
    let mut from = 0;
    for group in shown.split(|l| l == "...").filter(|g| !g.is_empty()) {
        let found = (from..=real.len().saturating_sub(group.len()))
            .find(|&at| real.len() >= at + group.len() && real[at..at + group.len()] == *group);
        match found {
            Some(at) => from = at + group.len(),
            None => {
                return Some(format!(
                    "these consecutive lines are not in the output (after line {from}):\n{}\n--- real\n{}",
                    group.join("\n"),
                    real.join("\n")
                ));
            }
        }
    }
    None
}

/// Runs `qov args` in `dir`; returns its stdout, or why it failed.
fn run(args: &[String], dir: &Path) -> Result<String, String> {
    let out = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("the qov binary does not run: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    String::from_utf8(out.stdout).map_err(|e| format!("stdout is not UTF-8: {e}"))
}

#[test]
fn every_command_of_the_readme_tour_runs_and_prints_what_the_readme_shows() {
    let commands = console_commands(tour());
    // The tour visits every main workflow, skyhook control among them.
    for needed in ["list", "show", "sim", "freq", "report", "sweep", "export"] {
        assert!(
            commands.iter().any(|c| c.args[0] == needed),
            "the tour has no `qov {needed}`"
        );
    }
    assert!(
        commands
            .iter()
            .any(|c| c.args[0] == "sim" && c.command.contains("--controller skyhook")),
        "the tour simulates skyhook control"
    );
    for c in &commands {
        assert!(!c.lines.is_empty(), "`{}` shows no output", c.command);
    }

    // Each command in a folder of its own (report and export may write files), all at once.
    let dir = tempfile::tempdir().expect("a temporary folder");
    let failures: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = commands
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let cwd = dir.path().join(i.to_string());
                scope.spawn(move || {
                    std::fs::create_dir(&cwd).expect("a folder for the command");
                    match run(&c.args, &cwd) {
                        Ok(stdout) => mismatch(&c.lines, &stdout),
                        Err(e) => Some(e),
                    }
                    .map(|why| format!("$ {}: {why}", c.command))
                })
            })
            .collect();
        handles
            .into_iter()
            .filter_map(|h| h.join().expect("the command's thread"))
            .collect()
    });
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));

    // `qov report` (no --out) wrote its report where the README says.
    let report = commands
        .iter()
        .position(|c| c.args == ["report"])
        .expect("the tour runs `qov report` as the README's main job does");
    let written = dir.path().join(report.to_string()).join("report");
    assert!(
        written.join("index.html").is_file(),
        "no index.html in {}",
        written.display()
    );

    // The README's picture is a copy of one of the report's figures, named `report-FIGURE.png` after it.
    let start = README
        .find("](docs/images/")
        .expect("README.md shows a picture")
        + 2;
    let end = start + README[start..].find(')').expect("the picture's link ends");
    let picture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(&README[start..end]);
    let bytes = std::fs::read(&picture).unwrap_or_else(|e| panic!("{}: {e}", picture.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is no PNG",
        picture.display()
    );
    let name = picture.file_name().unwrap().to_str().unwrap();
    let figure = name
        .strip_prefix("report-")
        .unwrap_or_else(|| panic!("{name} is named report-FIGURE.png"))
        .replace('-', "_");
    assert!(
        written.join(&figure).is_file(),
        "qov report writes no {figure}"
    );
}

#[test]
fn the_readme_list_excerpt_is_the_whole_of_qov_list() {
    let commands = console_commands(tour());
    let list = commands
        .iter()
        .find(|c| c.args == ["list"])
        .expect("the tour runs `qov list`");
    assert!(
        !list.lines.iter().any(|l| l == "..."),
        "the `qov list` excerpt leaves nothing out"
    );
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = run(&list.args, dir.path()).unwrap_or_else(|e| panic!("qov list: {e}"));
    let real: Vec<&str> = out.lines().map(str::trim_end).collect();
    assert_eq!(list.lines, real);
}

#[test]
fn the_excerpt_check_rejects_what_the_output_does_not_have() {
    let output = "a\nb\nc\nd\n";
    let lines = |s: &[&str]| s.iter().map(|l| l.to_string()).collect::<Vec<_>>();
    assert_eq!(mismatch(&lines(&["a", "b", "c", "d"]), output), None);
    assert_eq!(mismatch(&lines(&["...", "b", "c", "..."]), output), None);
    assert_eq!(mismatch(&lines(&["a", "...", "d"]), output), None);
    // Whole output expected without `...`.
    assert!(mismatch(&lines(&["a", "b"]), output).is_some());
    // Lines shown together must be consecutive, and groups in order.
    assert!(mismatch(&lines(&["...", "a", "c", "..."]), output).is_some());
    assert!(mismatch(&lines(&["...", "c", "...", "a", "..."]), output).is_some());
    assert!(mismatch(&lines(&["...", "e", "..."]), output).is_some());
}

#[test]
fn the_paper_pages_equations_are_what_qov_show_prints() {
    let page = include_str!("../../docs/paper-model.md");
    let start = page
        .find("```\nm1*z1''")
        .expect("docs/paper-model.md shows Newton's equations")
        + 4;
    let end = start + page[start..].find("```").expect("the block ends");
    let shown: Vec<&str> = page[start..end].lines().collect();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = run(&["show".into(), "quarter-7dof".into()], dir.path())
        .unwrap_or_else(|e| panic!("qov show: {e}"));
    let printed: Vec<&str> = out
        .lines()
        .skip_while(|l| *l != "Newton's equations")
        .skip(1)
        .take_while(|l| !l.is_empty())
        .map(str::trim)
        .collect();
    assert_eq!(shown, printed);
}
