//! `docs/model.md` is the mathematics of the project in the repository, with
//! the section numbers of the project's contract (§1 … §12). Code, tests,
//! the README and the other pages cite it as `docs/model.md §N`; these tests
//! check that every such citation names a section that exists, and that the
//! page keeps the contract's numbering. They hold before and after
//! `scripts/cite_model.sh` rewrites the old citations (`SPEC §N`): before,
//! the code cites none this way, and the README and docs/ cite valid ones.
//!
//! Also the docs a newcomer navigates: the README stays short, starts with
//! its two commands and links every page of docs/, and every relative link
//! of the README and docs/ reaches a file (and a heading, for `#anchor`).

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// The crate's root.
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The section numbers of a markdown page: every heading `## N. Title`.
fn section_numbers(markdown: &str) -> BTreeSet<u32> {
    markdown
        .lines()
        .filter_map(|line| line.strip_prefix("## "))
        .filter_map(|title| {
            let (number, rest) = title.split_once(". ")?;
            (!rest.is_empty()).then_some(())?;
            number.parse().ok()
        })
        .collect()
}

/// The leading decimal digits of `text`, as a number, and the text after them.
fn leading_number(text: &str) -> Option<(u32, &str)> {
    let end = text
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(text.len());
    let number = text[..end].parse().ok()?;
    Some((number, &text[end..]))
}

/// The sections cited in `text` as `docs/model.md §N`, with what may follow
/// in one citation: a range (`§2–3`, `§2-3`) and further sections
/// (`§4, §6, §9`, `§3/§6`, `§10 and §11`). A `§N` written as a placeholder
/// (not digits) is not a citation.
fn cited_sections(text: &str) -> Vec<u32> {
    const CITE: &str = "docs/model.md §";
    let mut cited = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find(CITE) {
        rest = &rest[at + CITE.len()..];
        while let Some((number, after)) = leading_number(rest) {
            cited.push(number);
            rest = after;
            if let Some(range) = rest.strip_prefix('–').or_else(|| rest.strip_prefix('-'))
                && let Some((end, after)) = leading_number(range)
            {
                cited.push(end);
                rest = after;
            }
            match [", §", "/§", " and §", ", and §"]
                .iter()
                .find_map(|sep| rest.strip_prefix(sep))
            {
                Some(next) => rest = next,
                None => break,
            }
        }
    }
    cited
}

/// Every file under `dir` (recursively) whose name ends with one of `exts`.
fn files_under(dir: &Path, exts: &[&str], found: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files_under(&path, exts, found);
        } else if exts.iter().any(|ext| path.to_string_lossy().ends_with(ext)) {
            found.push(path);
        }
    }
}

/// The files that may cite the page: code, tests, benches, snapshots, the
/// experiment files, the README, the docs and the committed reports.
fn citing_files() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md")];
    for (dir, exts) in [
        ("src", &[".rs", ".snap"][..]),
        ("tests", &[".rs", ".snap"][..]),
        ("benches", &[".rs"][..]),
        ("experiments", &[".yaml"][..]),
        ("docs", &[".md"][..]),
        ("reports", &[".md"][..]),
    ] {
        files_under(&root().join(dir), exts, &mut files);
    }
    files
}

fn model_page() -> String {
    fs::read_to_string(root().join("docs/model.md")).expect("docs/model.md exists")
}

/// The citation parser on hand-written lines.
#[test]
fn citations_are_parsed_with_ranges_and_lists() {
    assert_eq!(cited_sections("(docs/model.md §12)"), [12]);
    assert_eq!(cited_sections("robot (docs/model.md §2–3)"), [2, 3]);
    assert_eq!(
        cited_sections("terms (docs/model.md §4, §6, §9) and docs/model.md §10 step 3"),
        [4, 6, 9, 10]
    );
    assert_eq!(cited_sections("docs/model.md §3/§6 as written"), [3, 6]);
    assert_eq!(cited_sections("[docs/model.md §7](model.md#7-x)"), [7]);
    // A placeholder and an uncited § are no citations; so is the old form.
    assert_eq!(
        cited_sections("`docs/model.md §N` cites; paper §V.B, §2"),
        [] as [u32; 0]
    );
    assert_eq!(cited_sections("SPEC §10"), [] as [u32; 0]);
}

/// The page has the contract's twelve sections, numbered 1 … 12 in order.
#[test]
fn the_page_has_sections_one_to_twelve_in_order() {
    let page = model_page();
    let numbers: Vec<u32> = page
        .lines()
        .filter_map(|line| line.strip_prefix("## "))
        .filter_map(|title| leading_number(title).map(|(n, _)| n))
        .collect();
    assert_eq!(numbers, (1..=12).collect::<Vec<_>>());
}

/// Every `docs/model.md §N` in the repository names a section of the page.
/// The README and docs/ cite it, so the scan cannot come back empty.
#[test]
fn every_cited_section_exists() {
    let sections = section_numbers(&model_page());
    let mut dangling = Vec::new();
    let mut count = 0;
    let mut in_readme_and_docs = 0;
    for file in citing_files() {
        let Ok(text) = fs::read_to_string(&file) else {
            continue;
        };
        let relative = file.strip_prefix(root()).unwrap().to_path_buf();
        for (line_number, line) in text.lines().enumerate() {
            for section in cited_sections(line) {
                count += 1;
                if relative.starts_with("docs") || relative == Path::new("README.md") {
                    in_readme_and_docs += 1;
                }
                if !sections.contains(&section) {
                    dangling.push(format!(
                        "{}:{}: §{section}",
                        relative.display(),
                        line_number + 1
                    ));
                }
            }
        }
    }
    assert!(
        dangling.is_empty(),
        "cited sections that docs/model.md does not have (it has {sections:?}):\n{}",
        dangling.join("\n")
    );
    assert!(
        in_readme_and_docs > 0 && count >= in_readme_and_docs,
        "{count} citations found"
    );
}

/// The first word of each section's title, by number: `## 3. Slave robot
/// (the plant)` → (3, "slave").
fn section_topics(markdown: &str) -> Vec<(u32, String)> {
    markdown
        .lines()
        .filter_map(|line| line.strip_prefix("## "))
        .filter_map(|title| {
            let (number, rest) = title.split_once(". ")?;
            let word = rest.split([' ', ',']).next()?.to_lowercase();
            Some((number.parse().ok()?, word))
        })
        .collect()
}

/// Where the contract itself is at hand (a checkout with it beside the
/// repository, as in CI), the page has its sections: the same numbers, each
/// on the same topic (the title's first word).
#[test]
fn the_page_keeps_the_contracts_numbering() {
    let contract = root().join("../shared/SPEC.md");
    let Ok(spec) = fs::read_to_string(&contract) else {
        eprintln!("{} not present: nothing to compare", contract.display());
        return;
    };
    let spec_topics = section_topics(&spec);
    assert_eq!(spec_topics.len(), 12, "{spec_topics:?}");
    assert_eq!(section_topics(&model_page()), spec_topics);
}

/// GitHub's anchor of a heading: lower case, spaces to `-`, every other
/// character but letters, digits, `-` and `_` dropped.
fn slug(heading: &str) -> String {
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

/// The anchors of a markdown page's headings (outside code blocks).
fn anchors(markdown: &str) -> BTreeSet<String> {
    let mut in_code = false;
    let mut found = BTreeSet::new();
    for line in markdown.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.starts_with('#') {
            found.insert(slug(line.trim_start_matches('#')));
        }
    }
    found
}

/// The targets of the inline links `[text](target)` of a markdown page,
/// outside code blocks and code spans.
fn link_targets(markdown: &str) -> Vec<String> {
    let mut in_code = false;
    let mut targets = Vec::new();
    for line in markdown.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        // Drop code spans, whose brackets are no links.
        let text: String = line.split('`').step_by(2).collect::<Vec<_>>().join("");
        let mut rest = text.as_str();
        while let Some(at) = rest.find("](") {
            rest = &rest[at + 2..];
            if let Some(end) = rest.find(')') {
                targets.push(rest[..end].to_string());
                rest = &rest[end..];
            }
        }
    }
    targets
}

#[test]
fn the_link_helpers_on_hand_written_text() {
    assert_eq!(
        slug(" Outputs (under `DIR/<name>/`)"),
        "outputs-under-dirname"
    );
    assert_eq!(
        slug(" 1. State, kinematics, time"),
        "1-state-kinematics-time"
    );
    assert_eq!(
        link_targets("see [a](x.md#b) and `[c](not)`, [d](../e/f.md)\n```\n[g](h)\n```"),
        ["x.md#b", "../e/f.md"]
    );
}

/// Every relative link of README.md and docs/*.md reaches a file, and an
/// `#anchor` a heading of that page.
#[test]
fn every_relative_link_of_the_docs_resolves() {
    let mut pages = vec![root().join("README.md")];
    files_under(&root().join("docs"), &[".md"], &mut pages);
    assert!(pages.len() > 10, "{pages:?}");
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in &pages {
        let text = fs::read_to_string(page).unwrap();
        for target in link_targets(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            checked += 1;
            let (path, anchor) = target.split_once('#').unwrap_or((&target, ""));
            let file = if path.is_empty() {
                page.clone()
            } else {
                page.parent().unwrap().join(path)
            };
            if !file.exists() {
                broken.push(format!("{}: {target}: no such file", page.display()));
            } else if !anchor.is_empty() {
                let headings = anchors(&fs::read_to_string(&file).unwrap());
                if !headings.contains(anchor) {
                    broken.push(format!("{}: {target}: no such heading", page.display()));
                }
            }
        }
    }
    assert!(broken.is_empty(), "{}", broken.join("\n"));
    assert!(checked > 50, "{checked} links");
}

/// The README stays short (≤ 350 lines), opens with its two commands, the
/// main job on a shipped experiment and the test command that CI runs, and
/// links every page of docs/.
#[test]
fn the_readme_is_short_starts_with_two_commands_and_links_every_page() {
    let readme = fs::read_to_string(root().join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(lines <= 350, "README.md has {lines} lines");
    let first_block: Vec<&str> = readme
        .split("```")
        .nth(1)
        .expect("a first code block")
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split('#').next().unwrap().trim())
        .collect();
    assert_eq!(
        first_block,
        [
            "cargo run --release -- run experiments/fig9.yaml",
            "cargo test"
        ]
    );
    assert!(root().join("experiments/fig9.yaml").exists());
    let ci = fs::read_to_string(root().join(".ci/run")).unwrap();
    assert_eq!(ci.lines().last().map(str::trim), Some("cargo test"), "{ci}");

    let linked: BTreeSet<String> = link_targets(&readme)
        .into_iter()
        .filter_map(|t| {
            t.strip_prefix("docs/")
                .map(|p| p.split('#').next().unwrap().to_string())
        })
        .collect();
    let mut pages = Vec::new();
    files_under(&root().join("docs"), &[".md"], &mut pages);
    for page in pages {
        let name = page
            .strip_prefix(root().join("docs"))
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert!(
            linked.contains(&name),
            "README.md does not link docs/{name}"
        );
    }
}
