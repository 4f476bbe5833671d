//! The adaptive fuzzy compensator (docs/model.md §10) inside the simulation loop
//! (docs/model.md §11): a sudden mass change on the figure eight, with model
//! feedforward + PD.

use neurointerface::config::RunConfig;
use neurointerface::sim::{RunOutcome, RunStatus, simulate};
use neurointerface::trajectory::StepRow;

/// Model feedforward + PD on the 60 s eight; the mass doubles at 20 s.
const MASS_CHANGE: &str = "
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
  pd: {}
";

/// The settings found by experiment (README): robot-frame inputs, a 5 cm
/// range, η = 150.
const TUNED: &str = "inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05]";

fn run(fuzzy: Option<&str>) -> (RunOutcome, Vec<StepRow>) {
    let mut text = MASS_CHANGE.to_string();
    if let Some(fz) = fuzzy {
        text.push_str(&format!("  fuzzy: {{{fz}}}\n"));
    }
    let config = RunConfig::from_yaml_str(&text, "test.yaml").expect("valid configuration");
    let mut rows = Vec::new();
    let outcome = simulate(&config, None, &mut rows).expect("run builds");
    (outcome, rows)
}

fn after_change(outcome: &RunOutcome) -> f64 {
    outcome
        .metrics
        .rms_position_error_after_change
        .expect("a completed run with a mass change has this metric")
}

#[test]
fn learning_fuzzy_term_lowers_the_error_after_a_mass_change() {
    let (pd, _) = run(None);
    let (fz, rows) = run(Some(&format!("{TUNED}, eta: 150.0")));
    assert_eq!(pd.status, RunStatus::Ok);
    assert_eq!(fz.status, RunStatus::Ok);
    let (without, with) = (after_change(&pd), after_change(&fz));
    // Measured: 0.094 m without, 0.019 m with.
    assert!(
        with < 0.5 * without,
        "with fuzzy {with} m, without {without} m"
    );
    // The term's torque is in the trajectory and is part of the total.
    let v = |r: &StepRow, column| r.value(column).unwrap();
    assert_eq!(
        (v(&rows[0], "tau_fz_r"), v(&rows[0], "tau_fz_l")),
        (0.0, 0.0),
        "consequents start at 0"
    );
    assert!(rows.iter().any(|r| v(r, "tau_fz_r").abs() > 1e-3));
    for r in &rows {
        let parts = [
            v(r, "tau_ff_r") + v(r, "tau_pd_r") + v(r, "tau_fz_r"),
            v(r, "tau_ff_l") + v(r, "tau_pd_l") + v(r, "tau_fz_l"),
        ];
        assert!((parts[0] - r.tau_r).abs() < 1e-12 && (parts[1] - r.tau_l).abs() < 1e-12);
    }
}

#[test]
fn paper_learning_rate_barely_moves_this_plant() {
    // η = 0.1 (paper §V.B) with the docs/model.md §10 defaults: the Δt² of Eq. 23
    // makes each step ~1e-6 N m, so the run stays within 1 % of PD alone.
    let (pd, _) = run(None);
    let (fz, _) = run(Some(""));
    let (without, with) = (after_change(&pd), after_change(&fz));
    assert!(
        (with - without).abs() < 0.01 * without,
        "{with} vs {without}"
    );
    assert_ne!(with, without, "the term is active");
}

#[test]
fn too_large_learning_rate_diverges_and_is_reported() {
    let (outcome, rows) = run(Some(&format!("{TUNED}, eta: 100000.0")));
    assert_eq!(outcome.status, RunStatus::Diverged);
    let t = outcome.diverged_at.expect("diverged_at is set");
    assert!(t > 0.0 && t < 60.0, "diverged at {t} s");
    assert_eq!(outcome.steps, rows.len());
    assert!(outcome.metrics.rms_position_error.is_none());
}

#[test]
fn antecedent_learning_runs_the_loop_and_changes_the_result() {
    // Centres and widths learning (Eqs. 39, 48, the paper's future work).
    // Their gradients carry Δt² e (w − u)/S, hence the large rates.
    // Measured: 0.0161 m against 0.0187 m with fixed antecedents.
    let (pd, _) = run(None);
    let (fixed, _) = run(Some(&format!("{TUNED}, eta: 150.0")));
    let (learned, _) = run(Some(&format!(
        "{TUNED}, eta: 150.0, eta_center: 3.0, eta_width: 1.0e6"
    )));
    assert_eq!(learned.status, RunStatus::Ok);
    assert_ne!(after_change(&learned), after_change(&fixed));
    assert!(after_change(&learned) < 0.5 * after_change(&pd));
}

#[test]
fn every_compensator_combination_runs_from_the_example_configs() {
    // Feedforward only, + PD, + PD + fuzzy (both output spaces), + fuzzy only.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/experiments/runs");
    for name in [
        "mass_change_ff.yaml",
        "mass_change_ff_pd.yaml",
        "fig9_model.yaml",
        "fig9_model_paper_settings.yaml",
        "fig9_model_acceleration.yaml",
        "fig6_model_fuzzy_only.yaml",
    ] {
        let path = std::path::Path::new(dir).join(name);
        let config = RunConfig::load(&path).unwrap_or_else(|e| panic!("{e:#}"));
        let outcome = simulate(&config, None, &mut ()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(outcome.status, RunStatus::Ok, "{name}");
    }
}
