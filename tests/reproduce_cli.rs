//! `neurointerface reproduce`: the three experiments run and the claims
//! report is written, on shortened copies of the shipped experiment files
//! (30 s runs, 8 replicates) under `--root`.

mod common;

use common::{assert_success, bin, root, stdout};

#[test]
fn reproduce_writes_every_claim_with_a_verdict_and_the_plot() {
    let dir = tempfile::tempdir().unwrap();
    let fake_root = dir.path().join("repo");
    for file in neurointerface::output::reproduction::EXPERIMENT_FILES {
        let text = std::fs::read_to_string(root().join(file)).unwrap();
        let short = text
            .replace("duration: 60.0", "duration: 30.0")
            .replace("count: 16", "count: 8");
        assert_ne!(short, text, "{file} was shortened");
        let path = fake_root.join(file);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, short).unwrap();
    }
    let out = bin()
        .arg("reproduce")
        .arg("--root")
        .arg(&fake_root)
        .arg("--results")
        .arg(dir.path().join("results"))
        .arg("--out")
        .arg(dir.path().join("report"))
        .args(["--quiet", "--jobs", "2"])
        .output()
        .unwrap();
    assert_success(&out);
    let text = stdout(&out);
    assert!(text.contains("fig8_claim: 16 runs"), "{text}");
    assert!(text.contains("antecedents: 24 runs"), "{text}");
    let md = std::fs::read_to_string(dir.path().join("report/README.md")).unwrap();
    // One row per claim, each with a verdict.
    for claim in ["| 1. Fig. 8", "| 2. Fig. 9", "| 3. Antecedent learning"] {
        let row = md
            .lines()
            .find(|l| l.starts_with(claim))
            .unwrap_or_else(|| panic!("{md}"));
        assert!(
            row.contains("**holds**")
                || row.contains("**holds only under")
                || row.contains("**does not hold**"),
            "{row}"
        );
    }
    // NN alone against NN + PD is not close, even in 30 s.
    assert!(md.contains("| 1. Fig. 8: the NN feedforward alone deviates; NN + PD is better | `experiments/reproduction/fig8_claim.yaml` | **holds** |"), "{md}");
    // Every reading of Eq. 23 is in the table: 12 × 3.
    // (Names are markdown text: `_` is escaped.)
    let readings = md
        .lines()
        .filter(|l| {
            ["| m\\_", "| cm\\_", "| mm\\_", "| etaprime\\_"]
                .iter()
                .any(|p| l.starts_with(p))
        })
        .count();
    assert_eq!(readings, 36, "{md}");
    assert!(md.contains("8 pairs"), "{md}");
    assert!(md.contains("![position error over time"), "{md}");
    let svg = std::fs::read_to_string(dir.path().join("report/error_over_time.svg")).unwrap();
    assert!(svg.contains("NN + PD (reference)"));
}

#[test]
fn reproduce_refuses_a_root_without_the_experiments_before_running_anything() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .arg("reproduce")
        .arg("--root")
        .arg(dir.path())
        .arg("--results")
        .arg(dir.path().join("results"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(!dir.path().join("results").exists());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fig8_claim.yaml"), "{err}");
}
