//! Shell completions and man pages through the binary
//! (`neurointerface completions SHELL`, `neurointerface man`): generated from
//! the same clap definitions as `--help`, so they name every subcommand, the
//! bash script sources, and the pages are well-formed roff.

mod common;

use std::path::Path;
use std::process::Command as Process;

use common::{assert_success, bin, stderr, stdout, write};

/// The subcommands as the binary's own `--help` lists them (the lines of
/// its `Commands:` section), without clap's `help`.
fn subcommands_from_help() -> Vec<String> {
    let out = bin().arg("--help").output().unwrap();
    assert_success(&out);
    let help = stdout(&out);
    let section = help
        .split_once("Commands:\n")
        .expect("--help has a Commands: section")
        .1;
    section
        .lines()
        .take_while(|line| !line.trim().is_empty())
        .filter_map(|line| line.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect()
}

/// Every subcommand, written out by hand: the help parser above must find
/// at least these (so that an empty parse cannot pass the checks below).
const KNOWN: [&str; 9] = [
    "simulate",
    "plan",
    "run",
    "report",
    "compare",
    "merge",
    "slurm",
    "completions",
    "man",
];

fn subcommands() -> Vec<String> {
    let listed = subcommands_from_help();
    for name in KNOWN {
        assert!(listed.iter().any(|l| l == name), "{name} not in {listed:?}");
    }
    listed
}

/// `completions SHELL`, its stdout.
fn completion_script(shell: &str) -> String {
    let out = bin().args(["completions", shell]).output().unwrap();
    assert_success(&out);
    stdout(&out)
}

/// `program` is on PATH.
fn have(program: &str) -> bool {
    Process::new("sh")
        .arg("-c")
        .arg(format!("command -v {program}"))
        .output()
        .is_ok_and(|out| out.status.success())
}

#[test]
fn every_shells_script_names_every_subcommand() {
    let names = subcommands();
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let script = completion_script(shell);
        assert!(script.len() > 1000, "{shell}: {} bytes", script.len());
        assert!(script.contains("neurointerface"), "{shell}");
        for name in &names {
            assert!(
                script.contains(name.as_str()),
                "{shell} script lacks {name}"
            );
        }
    }
}

/// The bash script parses (`bash -n`), sources without a message, registers
/// a completion for `neurointerface`, and completes `neurointerface ru` to
/// `run` and `neurointerface run --jo` to `--jobs`.
#[test]
fn the_bash_script_sources_and_completes() {
    let dir = tempfile::tempdir().unwrap();
    let script = write(
        dir.path(),
        "neurointerface.bash",
        &completion_script("bash"),
    );
    let out = Process::new("bash")
        .arg("-n")
        .arg(&script)
        .output()
        .unwrap();
    assert_success(&out);
    assert_eq!(stderr(&out), "");

    let complete = |words: &str| {
        let program = format!(
            "source {script}\n\
             complete -p neurointerface\n\
             COMP_WORDS=({words}); COMP_CWORD=$(( ${{#COMP_WORDS[@]}} - 1 ))\n\
             COMP_LINE=\"{words}\"; COMP_POINT=${{#COMP_LINE}}\n\
             _neurointerface neurointerface \"${{COMP_WORDS[COMP_CWORD]}}\" \"${{COMP_WORDS[COMP_CWORD-1]}}\"\n\
             printf '%s\\n' \"${{COMPREPLY[@]}}\"",
            script = script.display()
        );
        let out = Process::new("bash")
            .arg("--norc")
            .arg("-c")
            .arg(program)
            .output()
            .unwrap();
        assert_success(&out);
        assert_eq!(stderr(&out), "", "sourcing printed something");
        stdout(&out)
    };
    let first = complete("neurointerface ru");
    let mut lines = first.lines();
    assert!(
        lines.next().unwrap().starts_with("complete ") && first.contains("neurointerface"),
        "{first}"
    );
    let replies: Vec<&str> = lines.collect();
    assert_eq!(replies, ["run"], "{first}");
    let jobs = complete("neurointerface run --jo");
    assert!(jobs.lines().skip(1).any(|l| l == "--jobs"), "{jobs}");
}

/// The `.TH` line of a page: `.TH NAME 1 "NAME VERSION"`.
fn title_line(page: &str) -> &str {
    page.lines()
        .find(|line| line.starts_with(".TH "))
        .expect("a .TH header")
}

/// Render a page with `man -l` where man is installed (it must come out as
/// text naming `expect`), else check the roff by hand.
fn assert_renders(page_file: &Path, expect: &[&str]) {
    let page = std::fs::read_to_string(page_file).unwrap();
    assert!(
        page.starts_with(".ie \\n(.g .ds Aq") || page.starts_with(".TH"),
        "{}",
        &page[..80]
    );
    assert!(page.contains("\n.SH NAME\n"), "no NAME section");
    assert!(page.contains("\n.SH SYNOPSIS\n"), "no SYNOPSIS section");
    if have("man") {
        let out = Process::new("man")
            .arg("-l")
            .arg(page_file)
            .env("MANPAGER", "cat")
            .env("MANWIDTH", "100")
            .output()
            .unwrap();
        assert_success(&out);
        let text = stdout(&out);
        for word in expect {
            assert!(text.contains(word), "rendered page lacks {word}:\n{text}");
        }
        assert!(
            !text.contains(".SH") && !text.contains("\\fB"),
            "unrendered roff:\n{text}"
        );
    }
}

#[test]
fn the_tools_page_parses_and_names_every_subcommand() {
    let out = bin().arg("man").output().unwrap();
    assert_success(&out);
    let page = stdout(&out);
    let title = title_line(&page);
    assert!(title.starts_with(".TH neurointerface 1 "), "{title}");
    assert!(title.contains(env!("CARGO_PKG_VERSION")), "{title}");
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "neurointerface.1", &page);
    let names = subcommands();
    let mut expect: Vec<&str> = vec!["NAME", "SYNOPSIS", "neurointerface"];
    expect.extend(names.iter().map(String::as_str));
    assert_renders(&file, &expect);
    for name in &names {
        assert!(
            page.contains(&format!("neurointerface\\-{name}(1)")),
            "no reference to {name}'s page"
        );
    }
}

#[test]
fn a_subcommands_page_has_its_own_options() {
    let out = bin().args(["man", "run"]).output().unwrap();
    assert_success(&out);
    let page = stdout(&out);
    assert!(
        title_line(&page).starts_with(".TH neurointerface-run 1 "),
        "{}",
        title_line(&page)
    );
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "neurointerface-run.1", &page);
    assert_renders(
        &file,
        &["neurointerface-run", "--jobs", "--shard", "--networks-only"],
    );
}

/// `man --dir DIR` writes the tool's page and one per subcommand, and
/// names each file it wrote.
#[test]
fn man_dir_writes_every_page() {
    let dir = tempfile::tempdir().unwrap();
    let pages = dir.path().join("man1");
    let out = bin().arg("man").arg("--dir").arg(&pages).output().unwrap();
    assert_success(&out);
    let names = subcommands();
    let mut expected = vec!["neurointerface.1".to_string()];
    expected.extend(names.iter().map(|n| format!("neurointerface-{n}.1")));
    let mut written: Vec<String> = std::fs::read_dir(&pages)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    let mut sorted = expected.clone();
    sorted.sort();
    assert_eq!(written, sorted);
    // The tool's page refers to exactly the subcommands' pages written.
    let tool = std::fs::read_to_string(pages.join("neurointerface.1")).unwrap();
    let mut referred: Vec<String> = tool
        .split("neurointerface\\-")
        .skip(1)
        .filter_map(|rest| rest.split_once("(1)"))
        .map(|(name, _)| format!("neurointerface-{name}.1"))
        .collect();
    referred.sort();
    let mut subcommand_pages = expected[1..].to_vec();
    subcommand_pages.sort();
    assert_eq!(referred, subcommand_pages, "{tool}");
    let listed = stdout(&out);
    for file in &expected {
        assert!(
            listed.contains(file.as_str()),
            "{file} not listed:\n{listed}"
        );
        let page = std::fs::read_to_string(pages.join(file)).unwrap();
        let stem = file.trim_end_matches(".1");
        assert!(
            title_line(&page).starts_with(&format!(".TH {stem} 1 ")),
            "{file}"
        );
    }
}

#[test]
fn unknown_shells_and_subcommands_are_bad_input() {
    let out = bin().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("bash"), "{}", stderr(&out));
    let out = bin().args(["man", "nosuch"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let message = stderr(&out);
    assert!(
        message.contains("not a subcommand") && message.contains("simulate"),
        "{message}"
    );
}
