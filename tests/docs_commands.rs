//! The commands the README and docs/ give work as written from the repository's root, after
//! the README's first command (which builds every binary and example into target/release/;
//! here the test profile's directory stands for it).
//!
//! Every command is checked: its program is one the build makes (or a script of the tree), the
//! files it names exist, and its subcommand and flags parse (`--help` appended: clap refuses an
//! unknown subcommand or flag before it prints help). The quick ones, which read files and
//! write nothing, are run for real and must succeed.

use std::path::Path;
use std::time::Duration;
use zeronav::{bin, root, run};

/// A command of the docs: where it stands, its program and its arguments.
#[derive(Debug)]
struct DocCommand {
    place: String,
    program: String,
    args: Vec<String>,
    /// In a `sh` block (a command to copy), not a code span of the text (which may name a
    /// subcommand without its arguments).
    in_block: bool,
}

/// The commands of one Markdown file: every line of a `sh` block, and every code span that
/// starts with `target/release/` or `launch/launch.sh`, without comments and a trailing `&`.
fn commands_of(file: &Path) -> Vec<DocCommand> {
    let text = std::fs::read_to_string(file).unwrap();
    let name = file.strip_prefix(root()).unwrap().display().to_string();
    let mut found = Vec::new();
    let mut in_sh = false;
    for (n, line) in text.lines().enumerate() {
        let mut candidates = Vec::new();
        if line.trim_start().starts_with("```") {
            in_sh = !in_sh && line.trim() == "```sh";
            continue;
        }
        if in_sh {
            candidates.push(line.split(" #").next().unwrap_or("").to_string());
        } else {
            for (k, span) in line.split('`').enumerate() {
                if k % 2 == 1
                    && (span.starts_with("target/release/") || span.starts_with("launch/launch.sh"))
                {
                    candidates.push(span.to_string());
                }
            }
        }
        for c in candidates {
            let c = c.trim().trim_end_matches('&').trim();
            let mut words = c.split_whitespace().map(String::from);
            let Some(program) = words.next() else {
                continue;
            };
            // `target/release/` alone names the folder, not a program
            let runs = (program.starts_with("target/release/") && !program.ends_with('/'))
                || program.ends_with(".sh");
            if runs {
                found.push(DocCommand {
                    place: format!("{name}:{}", n + 1),
                    program,
                    args: words.collect(),
                    in_block: in_sh,
                });
            }
        }
    }
    found
}

fn every_doc_command() -> Vec<DocCommand> {
    let mut files = vec![root().join("README.md")];
    let mut docs: Vec<_> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files.iter().flat_map(|f| commands_of(f)).collect()
}

/// The binary a command runs (`launch/launch.sh` builds and runs the launcher).
fn binary_of(c: &DocCommand) -> Option<String> {
    if c.program == "launch/launch.sh" {
        return Some("launch".into());
    }
    c.program.strip_prefix("target/release/").map(String::from)
}

/// Arguments that name a file of the tree: relative paths with a directory, not outputs
/// (what follows `--out` or `--record`, and the folder `certs` writes).
fn named_files(c: &DocCommand) -> Vec<&str> {
    let mut files = Vec::new();
    // `certs DIR` writes DIR
    let mut after_output_flag = false;
    let certs = c.args.first().is_some_and(|a| a == "certs");
    for (i, a) in c.args.iter().enumerate() {
        let output = after_output_flag || (certs && i == 1);
        after_output_flag = matches!(a.as_str(), "--out" | "--record");
        if !output && !a.starts_with('-') && a.contains('/') && !a.contains(':') {
            files.push(a.as_str());
        }
    }
    files
}

#[test]
fn every_command_of_the_readme_and_docs_names_a_built_binary_files_that_exist_and_flags_it_knows() {
    let commands = every_doc_command();
    assert!(
        commands.len() >= 30,
        "only {} commands found",
        commands.len()
    );
    let mut checked = 0;
    for c in &commands {
        assert!(
            root().join(&c.program).exists() || binary_of(c).is_some(),
            "{}: {} is neither a script of the tree nor a binary of the build",
            c.place,
            c.program
        );
        for f in named_files(c) {
            assert!(root().join(f).exists(), "{}: {f} does not exist", c.place);
        }
        let Some(binary) = binary_of(c) else {
            continue; // a script of the tree (examples/python-base/run.sh, fuzz/run.sh)
        };
        let path = c
            .program
            .strip_prefix("target/release/")
            .map(|p| bin("launch").with_file_name(p));
        if let Some(p) = &path {
            assert!(p.exists(), "{}: the build makes no {}", c.place, c.program);
        }
        // `--help` before a `--` that hands the rest to another program
        let mut args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let end = args.iter().position(|a| *a == "--").unwrap_or(args.len());
        args.insert(end, "--help");
        let (code, out, err) = run(&binary, &args, Duration::from_secs(30));
        assert_eq!(
            code,
            0,
            "{}: `{} {}` is refused: {err}{out}",
            c.place,
            c.program,
            c.args.join(" ")
        );
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} commands parsed");
}

#[test]
fn the_quick_commands_of_the_docs_run_as_written() {
    // those that read files and write nothing
    let quick = |c: &DocCommand| {
        if !c.in_block {
            return false;
        }
        let first = c.args.first().map(String::as_str);
        matches!(
            (binary_of(c).as_deref(), first),
            (Some("lab"), Some("plan" | "compare" | "scen"))
        ) || (binary_of(c).as_deref() == Some("map-server")
            && c.args.iter().any(|a| a == "--check"))
    };
    let commands: Vec<DocCommand> = every_doc_command().into_iter().filter(quick).collect();
    assert!(commands.len() >= 4, "{commands:?}");
    for c in &commands {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let binary = binary_of(c).unwrap();
        let (code, out, err) = run(&binary, &args, Duration::from_secs(60));
        assert_eq!(
            code,
            0,
            "{}: `{} {}`: {err}{out}",
            c.place,
            c.program,
            c.args.join(" ")
        );
        assert!(!out.trim().is_empty(), "{}: printed nothing", c.place);
    }
}
