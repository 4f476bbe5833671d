//! `docs/model.md` is the mathematics of the project in the repository, with
//! the section numbers of the project's contract (§1 … §12). Code, tests,
//! the README and the other pages cite it as `docs/model.md §N`; these tests
//! check that every such citation names a section that exists, and that the
//! page keeps the contract's numbering. They hold before and after
//! `scripts/cite_model.sh` rewrites the old citations (`SPEC §N`): before,
//! the code cites none this way, and the README and docs/ cite valid ones.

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
