//! Whole-run behaviour of the loop (docs/model.md §11): exactness of the lookahead
//! feedforward, drift on the consistent plant, what PD and a mass change do,
//! divergence, determinism.

use super::*;
use crate::config::{
    FeedforwardKind, FeedforwardTiming, InitialVelocity, MassChange, PdConfig, PlantModel,
    ReferenceConfig, RunConfig,
};
use crate::control::BuildError;
use crate::control::nn::tests::default_network;
use crate::metrics::Metrics;
use crate::reference::{Reference, sample_at};
use crate::robot::pseudoinverse;
use crate::trajectory::StepRow;
use approx::assert_relative_eq;

fn run(config: &RunConfig) -> (RunOutcome, Vec<StepRow>) {
    let mut rows = Vec::new();
    let outcome = simulate(&valid(config), None, &mut rows).expect("runs");
    (outcome, rows)
}

/// The configuration, validated (as a test writes it in code).
fn valid(config: &RunConfig) -> ValidRunConfig {
    config
        .clone()
        .validate()
        .expect("a valid test configuration")
}

fn frictionless_circle() -> RunConfig {
    let mut c = RunConfig {
        reference: ReferenceConfig::Circle {
            speed: 0.5,
            radius: 2.0,
        },
        ..RunConfig::default()
    };
    c.robot.coulomb_friction = [0.0, 0.0];
    c.controller.known_friction = [0.0, 0.0];
    c.controller.feedforward_timing = FeedforwardTiming::Lookahead;
    c.resolved()
}

#[test]
fn lookahead_feedforward_makes_the_velocity_follow_the_estimate_exactly() {
    // With lookahead timing and no friction, ν(k+1) = ν(k) + (v̂_r(k+1) − v̂_r(k)),
    // so ν(k) = v̂_r(k) for every k: check against v̂_r computed here from the
    // reference formulas, independently of the loop's bookkeeping.
    let config = frictionless_circle();
    let (outcome, rows) = run(&config);
    assert_eq!(outcome.status, RunStatus::Ok);
    let reference = Reference::from_config(&config.reference);
    let (dt, d) = (config.sim.dt, config.robot.offset);
    let mut previous = sample_at(&reference.point(0.0), d, None);
    for (k, row) in rows.iter().enumerate().skip(1).take(500) {
        let current = sample_at(&reference.point(k as f64 * dt), d, Some(previous.q[2]));
        let v_hat = pseudoinverse(current.q[2], d) * ((current.q - previous.q) / dt);
        assert_relative_eq!(row.v, v_hat[0], epsilon = 1e-10);
        assert_relative_eq!(row.omega, v_hat[1], epsilon = 1e-10);
        previous = current;
    }
}

#[test]
fn lookahead_feedforward_tracks_a_circle_within_one_step_of_travel_when_d_is_zero() {
    // With d = 0, J⁺ recovers ω exactly from the sampled q_r, so the heading is
    // exact; the position then lags by the explicit-Euler left sum of a
    // backward-difference velocity: at most one step of travel, v Δt = 1 cm.
    // (The issue hoped for "a few millimetres"; docs/model.md §3/§6 as written give
    // this bound, see the note on the issue.)
    let mut config = frictionless_circle();
    config.robot.offset = 0.0;
    let (outcome, _) = run(&config);
    let m = outcome.metrics;
    assert!(
        m.max_position_error.unwrap() <= 0.5 * 0.02 + 1e-6,
        "{:?}",
        m.max_position_error
    );
    assert!(m.rms_heading_error.unwrap() < 1e-12);
}

#[test]
fn lookahead_feedforward_heading_drift_matches_the_predicted_bias_when_d_is_positive() {
    // With d > 0 the backward difference of q_r, whose chord lags the heading
    // by ωΔt/2, gives through J⁺ (Eq. 6) ω̂ = ω − d v ω Δt / (2(1 + d²)): the
    // heading error grows linearly, so its RMS over [0, T] is bias · T / √3.
    let config = frictionless_circle();
    let (outcome, rows) = run(&config);
    let (d, v, w, dt) = (0.1, 0.5, 0.25, 0.02);
    let bias = d * v * w * dt / (2.0 * (1.0 + d * d));
    let expected_final = bias * 59.98;
    let final_heading = rows.last().unwrap().e_theta;
    assert_relative_eq!(final_heading, expected_final, max_relative = 0.02);
    assert_relative_eq!(
        outcome.metrics.rms_heading_error.unwrap(),
        expected_final / 3f64.sqrt(),
        max_relative = 0.02
    );
    // A circle of radius 2 m turned by that angle: a few centimetres at most.
    assert!(outcome.metrics.max_position_error.unwrap() < 0.03);
}

#[test]
fn feedforward_alone_drifts_on_the_consistent_plant() {
    let mut config = frictionless_circle();
    config.robot.model = PlantModel::Consistent;
    let (outcome, _) = run(&config);
    let max = outcome.metrics.max_position_error.unwrap();
    assert!(
        max > 0.1,
        "expected a drift of more than 10 cm, got {max} m"
    );
}

#[test]
fn pd_reduces_the_drift_of_the_consistent_plant() {
    let mut config = frictionless_circle();
    config.robot.model = PlantModel::Consistent;
    let (without, _) = run(&config);
    config.controller.pd = Some(PdConfig::default());
    let (with, _) = run(&config);
    let (a, b) = (
        without.metrics.rms_position_error.unwrap(),
        with.metrics.rms_position_error.unwrap(),
    );
    assert!(
        b < 0.2 * a,
        "PD should cut the RMS error well down: {a} → {b}"
    );
}

#[test]
fn pd_reduces_the_error_on_the_default_eight() {
    let mut config = RunConfig::default();
    let (without, _) = run(&config);
    config.controller.pd = Some(PdConfig::default());
    let (with, _) = run(&config);
    assert!(with.metrics.rms_position_error.unwrap() < without.metrics.rms_position_error.unwrap());
}

fn eight_with_pd_and_change(factor: f64) -> RunConfig {
    let mut c = RunConfig::default();
    c.controller.pd = Some(PdConfig::default());
    c.disturbance.mass_change = Some(MassChange {
        at: 20.0,
        factor,
        inertia_factor: None,
    });
    c.resolved()
}

#[test]
fn a_mass_change_raises_the_error_after_it() {
    let (unchanged, _) = run(&eight_with_pd_and_change(1.0));
    let (changed, rows) = run(&eight_with_pd_and_change(3.0));
    let m = changed.metrics;
    // Before the change both runs are the same run.
    assert_eq!(
        m.rms_position_error_before_change,
        unchanged.metrics.rms_position_error_before_change
    );
    assert!(
        m.rms_position_error_after_change.unwrap()
            > 2.0 * unchanged.metrics.rms_position_error_after_change.unwrap()
    );
    // The mass acts from k_c = ⌈20/0.02 − 1e-9⌉ = 1000 on, inertia with it.
    assert_eq!(rows[999].mass, 10.0);
    assert_eq!(rows[1000].mass, 30.0);
}

#[test]
fn divergence_is_detected_and_reported_not_panicked_on() {
    // kp Δt² far beyond the Euler stability limit: the error grows geometrically.
    let mut config = RunConfig::default();
    config.controller.pd = Some(PdConfig {
        kp: [1e5; 3],
        kd: [0.0; 3],
    });
    config.initial.offset = [0.01, 0.0, 0.0];
    let (outcome, rows) = run(&config.resolved());
    assert_eq!(outcome.status, RunStatus::Diverged);
    let k = outcome.steps;
    assert!(k > 0 && k < 3000);
    assert_eq!(rows.len(), k, "rows 0 … k−1 are kept");
    assert_relative_eq!(outcome.diverged_at.unwrap(), k as f64 * 0.02);
    assert_eq!(outcome.metrics, Metrics::default(), "metrics are null");
    // Every recorded row is within the threshold; the next one was not.
    assert!(rows.iter().all(|r| r.e_x.hypot(r.e_y) <= 100.0));
}

#[test]
fn same_config_gives_bit_identical_rows() {
    let config = eight_with_pd_and_change(2.0);
    let (a, rows_a) = run(&config);
    let (b, rows_b) = run(&config);
    assert_eq!(a, b);
    let bits = |rows: &[StepRow]| -> Vec<u64> {
        rows.iter()
            .flat_map(|r| StepRow::COLUMNS.map(|c| c.value(r)))
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&rows_a), bits(&rows_b));
}

#[test]
fn metrics_agree_with_a_recomputation_from_the_rows() {
    let config = eight_with_pd_and_change(2.0);
    let (outcome, rows) = run(&config);
    let p: Vec<f64> = rows.iter().map(|r| r.e_x.hypot(r.e_y)).collect();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let m = outcome.metrics;
    assert_relative_eq!(m.rms_position_error.unwrap(), rms(&p), max_relative = 1e-12);
    assert_relative_eq!(
        m.rms_position_error_before_change.unwrap(),
        rms(&p[..1000]),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        m.rms_position_error_after_change.unwrap(),
        rms(&p[1000..]),
        max_relative = 1e-12
    );
    assert_eq!(m.final_position_error, p.last().copied());
    let effort: f64 = rows
        .iter()
        .map(|r| r.tau_r * r.tau_r + r.tau_l * r.tau_l)
        .sum::<f64>()
        * 0.02;
    assert_relative_eq!(m.control_effort.unwrap(), effort, max_relative = 1e-12);
    let theta: Vec<f64> = rows.iter().map(|r| r.e_theta).collect();
    assert_relative_eq!(
        m.rms_heading_error.unwrap(),
        rms(&theta),
        max_relative = 1e-12
    );
}

#[test]
fn rows_hold_the_state_before_each_step_and_the_sum_of_terms() {
    let mut config = RunConfig::default();
    config.controller.pd = Some(PdConfig::default());
    config.initial.offset = [0.1, -0.05, 0.02];
    let (_, rows) = run(&config.resolved());
    assert_eq!(rows.len(), 3000);
    let first = rows[0];
    assert_relative_eq!(first.e_x, -0.1, epsilon = 1e-15);
    assert_relative_eq!(first.e_y, 0.05, epsilon = 1e-15);
    assert_relative_eq!(first.e_theta, -0.02, epsilon = 1e-15);
    // ė(0) = 0 and v̂_r(0) = v̂_r(−1): τ_FF(0) = g_M(0) = B̄⁻¹τ_d, τ_PD(0) from e alone.
    let ff = first.terms[0];
    assert_relative_eq!(ff[0], 0.025 * (0.005 + 0.01), epsilon = 1e-15);
    assert_relative_eq!(ff[1], 0.025 * (0.005 - 0.01), epsilon = 1e-15);
    for r in &rows {
        let total: f64 = r.terms.iter().map(|t| t[0]).sum();
        assert_relative_eq!(r.tau_r, total, epsilon = 1e-15);
        assert_eq!(r.terms[2], [0.0, 0.0], "no fuzzy term");
    }
    assert_relative_eq!(rows[2999].t, 59.98, epsilon = 1e-12);
}

#[test]
fn torque_limit_saturates_each_wheel() {
    let mut config = RunConfig::default();
    config.controller.pd = Some(PdConfig::default());
    config.initial.offset = [0.5, 0.5, 0.0];
    config.controller.torque_limit = Some(0.05);
    let (outcome, rows) = run(&config.resolved());
    assert!(outcome.metrics.max_abs_torque.unwrap() <= 0.05);
    assert!(
        rows.iter().any(|r| r.terms[1][0].abs() > 0.05),
        "the limit was reached"
    );
}

#[test]
fn zero_initial_velocity_starts_at_rest() {
    let mut config = RunConfig::default();
    config.initial.velocity = InitialVelocity::Zero;
    let (_, rows) = run(&config);
    assert_eq!((rows[0].v, rows[0].omega), (0.0, 0.0));
    assert!(rows[0].v_ref > 0.0);
}

#[test]
fn nn_feedforward_without_a_network_is_an_error() {
    let mut config = RunConfig::default();
    config.controller.feedforward = FeedforwardKind::Nn;
    let config = valid(&config);
    assert_eq!(
        simulate(&config, None, &mut ()).unwrap_err(),
        SimError::Controller(BuildError::MissingNetwork)
    );
    assert!(Simulation::build(&config, None).is_err());
}

#[test]
fn an_invalid_config_built_in_code_is_refused_before_it_can_run() {
    // `simulate` takes only a validated configuration; validation refuses this one.
    let mut config = RunConfig::default();
    config.sim.dt = -1.0;
    match config.validate() {
        Err(issues) => assert_eq!(issues[0].path, "sim.dt"),
        Ok(valid) => panic!("expected issues, got {valid:?}"),
    }
}

#[test]
fn build_then_run_is_simulate() {
    let config = valid(&eight_with_pd_and_change(2.0));
    let mut rows = Vec::new();
    let built = Simulation::build(&config, None)
        .expect("builds")
        .run(&mut rows);
    let (direct, direct_rows) = run(&config);
    assert_eq!(built, direct);
    assert_eq!(rows, direct_rows);
}

fn parse(yaml: &str) -> ValidRunConfig {
    RunConfig::from_yaml_str(yaml, "test.yaml").expect("valid test config")
}

#[test]
fn nn_feedforward_with_pd_tracks_the_untrained_eight_far_better_than_alone() {
    // Fig. 8's claim (paper §V.A): the NN feedforward alone drifts from the
    // untrained reference (mapping errors integrate, nothing corrects them);
    // adding the PD compensator (k_p = 1, k_d = 2) holds the robot on it.
    let net: Arc<dyn InverseModel> = default_network().clone();
    let alone = parse("reference: {kind: eight}\ncontroller: {feedforward: nn}");
    let with_pd = parse("reference: {kind: eight}\ncontroller: {feedforward: nn, pd: {}}");
    let a = simulate(&alone, Some(net.clone()), &mut ()).expect("runs");
    let b = simulate(&with_pd, Some(net), &mut ()).expect("runs");
    assert_eq!((a.status, b.status), (RunStatus::Ok, RunStatus::Ok));
    let (ea, eb) = (
        a.metrics.rms_position_error.unwrap(),
        b.metrics.rms_position_error.unwrap(),
    );
    let (fa, fb) = (
        a.metrics.final_position_error.unwrap(),
        b.metrics.final_position_error.unwrap(),
    );
    eprintln!("eight, 60 s: NN alone rms {ea:e} final {fa:e}; NN + PD rms {eb:e} final {fb:e}");
    assert!(eb < 0.2 * ea, "NN + PD {eb} m vs NN alone {ea} m");
    assert!(
        fb < 0.2 * fa,
        "final error NN + PD {fb} m vs NN alone {fa} m"
    );
    // Measured: alone 2.09 m RMS (2.0 m at the end), with PD 6.2 mm (7.8 mm).
    assert!(eb < 0.02, "NN + PD RMS position error {eb} m");
    // The metrics report the network's own errors.
    assert_eq!(
        b.metrics.nn_validation_rmse,
        Some(default_network().validation_rmse())
    );
    assert_eq!(
        b.metrics.nn_train_rmse,
        Some(default_network().train_rmse())
    );
}
