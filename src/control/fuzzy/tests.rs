//! Tests of the fuzzy compensator against hand-computed values and against
//! finite-difference derivatives of its own output (docs/model.md §10).

use approx::assert_relative_eq;
use nalgebra::{Matrix3x2, Vector2, Vector3};

use super::*;

fn master() -> MasterModel {
    MasterModel::new(10.0, 5.0, 0.5, 0.05, 0.1, Vector2::new(0.005, 0.005))
}

fn config(inputs: &[FuzzyInput], labels: usize) -> FuzzyConfig {
    FuzzyConfig {
        inputs: inputs.to_vec(),
        labels,
        ..FuzzyConfig::default()
    }
}

fn step<'a>(
    master: &'a MasterModel,
    theta: f64,
    error: [f64; 3],
    rate: [f64; 3],
) -> StepContext<'a> {
    StepContext {
        dt: 0.02,
        q: Vector3::new(0.3, -0.2, theta),
        error: Vector3::from(error),
        error_rate: Vector3::from(rate),
        velocity_now: Vector2::zeros(),
        velocity_previous: Vector2::zeros(),
        master,
    }
}

const XYT: [FuzzyInput; 3] = [FuzzyInput::EX, FuzzyInput::EY, FuzzyInput::ETheta];

/// Deterministic, varied consequents so that δ_i ≠ 0.
fn spread_consequents(fz: &mut FuzzyCompensator) {
    for (i, w) in fz.core.consequents.iter_mut().enumerate() {
        *w = (1.7 * i as f64 + 0.3).sin();
    }
}

#[test]
fn two_inputs_two_labels_by_hand() {
    // E = 0.5: centres ∓0.5, widths (2 − 1)/0.5 = 2. At x = (0.1, −0.2):
    // μ = 0.5^((x − c)² · 4), so the exponents are
    // e_x: label 0 → 0.6²·4 = 1.44, label 1 → 0.4²·4 = 0.64;
    // e_y: label 0 → 0.3²·4 = 0.36, label 1 → 0.7²·4 = 1.96.
    let m = master();
    let mut fz = FuzzyCompensator::new(&config(&[FuzzyInput::EX, FuzzyInput::EY], 2), &m, 0.02);
    assert_eq!(fz.rule_count(), 4);
    let x = 0.1;
    let y = -0.2;
    let half: f64 = 0.5;
    for (rule, input, value, exponent) in [
        (0, 0, x, 1.44),
        (2, 0, x, 0.64),
        (0, 1, y, 0.36),
        (1, 1, y, 1.96),
    ] {
        assert_relative_eq!(
            fz.membership(rule, input, value),
            half.powf(exponent),
            epsilon = 1e-15
        );
    }
    // Rules in mixed radix, e_x the most significant digit:
    // (0,0) → 1.44 + 0.36, (0,1) → 1.44 + 1.96, (1,0) → 0.64 + 0.36, (1,1) → 0.64 + 1.96.
    let h = [half.powf(1.80), half.powf(3.40), 0.5, half.powf(2.60)];
    fz.core
        .consequents
        .copy_from_slice(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
    fz.core.eta = 0.0;
    let tau = fz.torque(&step(&m, 0.0, [x, y, 0.0], [0.0; 3]));
    for (got, want) in fz.firing().iter().zip(h) {
        assert_relative_eq!(*got, want, epsilon = 1e-15);
    }
    let s: f64 = h.iter().sum();
    let u0 = (h[0] * 1.0 + h[1] * 3.0 + h[2] * 5.0 + h[3] * 7.0) / s;
    let u1 = (h[0] * 2.0 + h[1] * 4.0 + h[2] * 6.0 + h[3] * 8.0) / s;
    assert_relative_eq!(tau, Vector2::new(u0, u1), epsilon = 1e-14);
}

#[test]
fn rules_enumerate_label_tuples_in_mixed_radix() {
    let fz = FuzzyCompensator::new(&config(&XYT, 3), &master(), 0.02);
    assert_eq!(fz.rule_count(), 27);
    // Rule 11 = 1·9 + 0·3 + 2: labels (1, 0, 2).
    assert_eq!(
        [fz.label_of(11, 0), fz.label_of(11, 1), fz.label_of(11, 2)],
        [1, 0, 2]
    );
    // Centres −0.5, 0, 0.5 and widths 2/0.5 = 4.
    assert_eq!(
        [fz.center(11, 0), fz.center(11, 1), fz.center(11, 2)],
        [0.0, -0.5, 0.5]
    );
    assert_eq!(fz.width(11, 1), 4.0);
}

#[test]
fn inputs_are_clipped_to_their_range() {
    let m = master();
    let mut cfg = config(&[FuzzyInput::EX, FuzzyInput::DeTheta], 3);
    cfg.range = Some(vec![0.5, 2.0]);
    let fz = FuzzyCompensator::new(&cfg, &m, 0.02);
    let x = fz.inputs(&step(&m, 0.0, [3.0, 0.0, 0.0], [0.0, 0.0, -7.0]), 0.0, 1.0);
    assert_eq!(&x[..2], &[0.5, -2.0]);
}

#[test]
fn robot_frame_inputs_rotate_the_error_by_the_measured_heading() {
    let m = master();
    let fz = FuzzyCompensator::new(&config(&[FuzzyInput::ELong, FuzzyInput::ELat], 3), &m, 0.02);
    // θ = π/2: e_long = e_y, e_lat = −e_x.
    let theta = std::f64::consts::FRAC_PI_2;
    let (s, c) = theta.sin_cos();
    let x = fz.inputs(&step(&m, theta, [0.1, 0.2, 0.0], [0.0; 3]), s, c);
    assert_relative_eq!(x[0], 0.2, epsilon = 1e-15);
    assert_relative_eq!(x[1], -0.1, epsilon = 1e-15);
}

#[test]
fn one_label_gives_one_rule_that_always_answers_its_consequent() {
    let m = master();
    let mut fz = FuzzyCompensator::new(&config(&XYT, 1), &m, 0.02);
    assert_eq!(fz.rule_count(), 1);
    assert_eq!(fz.center(0, 2), 0.0);
    assert_eq!(fz.width(0, 2), 2.0); // 1/E
    fz.core.consequents.copy_from_slice(&[0.25, -0.5]);
    fz.core.eta = 0.0;
    let tau = fz.torque(&step(&m, 0.4, [0.3, -0.1, 0.2], [0.0; 3]));
    assert_eq!(tau, Vector2::new(0.25, -0.5));
}

#[test]
fn acceleration_output_goes_through_the_torque_transform() {
    let m = master();
    let mut cfg = config(&XYT, 3);
    cfg.output = FuzzyOutput::Acceleration;
    cfg.eta = 0.0;
    let mut fz = FuzzyCompensator::new(&cfg, &m, 0.02);
    spread_consequents(&mut fz);
    let st = step(&m, 0.4, [0.1, -0.1, 0.05], [0.0; 3]);
    let x = fz.inputs(&st, 0.4f64.sin(), 0.4f64.cos());
    let (u, _) = fz.evaluate(&x);
    let tau = fz.torque(&st);
    assert_relative_eq!(tau, m.torque_transform * u, epsilon = 1e-15);
}

/// g = G_uᵀ e with G of Eq. 23 written out as a matrix (docs/model.md §10).
fn expected_error_signal(
    m: &MasterModel,
    dt: f64,
    theta: f64,
    e: Vector3<f64>,
    output: FuzzyOutput,
) -> Vector2<f64> {
    let rho = m.mass / m.inertia;
    let (s, c) = theta.sin_cos();
    let g = dt * dt * Matrix3x2::new(c, c, s, s, rho * m.half_tread, -rho * m.half_tread);
    let gu = match output {
        FuzzyOutput::Torque => g,
        FuzzyOutput::Acceleration => g * m.torque_transform,
    };
    gu.transpose() * e
}

/// Central difference of u(x; p) with respect to one parameter p.
fn finite_difference(
    fz: &FuzzyCompensator,
    x: &[f64; MAX_INPUTS],
    set: impl Fn(&mut FuzzyCompensator, f64),
    value: f64,
) -> Vector2<f64> {
    let h = 1e-6;
    let mut plus = fz.clone();
    set(&mut plus, value + h);
    let mut minus = fz.clone();
    set(&mut minus, value - h);
    (plus.evaluate(x).0 - minus.evaluate(x).0) / (2.0 * h)
}

/// Check every learned parameter's step against η · Σ_l g_l ∂u_l/∂p with
/// ∂u_l/∂p by central differences, for one step from `error`.
fn check_updates_against_finite_differences(output: FuzzyOutput, eta_center: f64, eta_width: f64) {
    let m = master();
    // Δt = 0.5 keeps g of order one, so the comparison is not lost in rounding.
    let dt = 0.5;
    let mut cfg = config(&XYT, 3);
    cfg.output = output;
    cfg.eta = 0.7;
    cfg.eta_center = eta_center;
    cfg.eta_width = eta_width;
    let mut fz = FuzzyCompensator::new(&cfg, &m, dt);
    spread_consequents(&mut fz);
    if let Some(ant) = &mut fz.antecedents {
        // Move the antecedents off the grid so that no derivative vanishes by symmetry.
        for (k, c) in ant.centers.iter_mut().enumerate() {
            *c += 0.05 * (0.9 * k as f64).cos();
        }
        for (k, w) in ant.widths.iter_mut().enumerate() {
            *w *= 1.0 + 0.1 * (1.3 * k as f64).sin();
        }
    }
    let theta = 0.6;
    let error = [0.12, -0.07, 0.2];
    let st = step(&m, theta, error, [0.0; 3]);
    let x = fz.inputs(&st, theta.sin(), theta.cos());
    let g = expected_error_signal(&m, dt, theta, Vector3::from(error), output);
    let before = fz.clone();
    fz.torque(&st);

    let n = before.core.n;
    let mut checked = 0;
    for i in 0..before.rule_count() {
        for l in 0..2 {
            let w0 = before.core.consequents[2 * i + l];
            let du = finite_difference(&before, &x, |f, v| f.core.consequents[2 * i + l] = v, w0);
            let want = cfg.eta * g.dot(&du);
            assert_relative_eq!(
                fz.core.consequents[2 * i + l] - w0,
                want,
                epsilon = 1e-9,
                max_relative = 1e-5
            );
            checked += 1;
        }
        if before.antecedents.is_none() {
            continue;
        }
        for j in 0..n {
            let c0 = before.center(i, j);
            let du = finite_difference(
                &before,
                &x,
                |f, v| f.antecedents.as_mut().unwrap().centers[i * n + j] = v,
                c0,
            );
            let want = eta_center * g.dot(&du);
            assert_relative_eq!(
                fz.center(i, j) - c0,
                want,
                epsilon = 1e-9,
                max_relative = 1e-5
            );

            let w0 = before.width(i, j);
            let du = finite_difference(
                &before,
                &x,
                |f, v| f.antecedents.as_mut().unwrap().widths[i * n + j] = v,
                w0,
            );
            let want = eta_width * g.dot(&du);
            assert!(
                w0 + want > MIN_WIDTH,
                "the floor must not act in this check"
            );
            assert_relative_eq!(
                fz.width(i, j) - w0,
                want,
                epsilon = 1e-9,
                max_relative = 1e-5
            );
            checked += 2;
        }
    }
    assert!(checked >= 54);
    // The steps are not all zero: the check could fail.
    let moved = fz
        .core
        .consequents
        .iter()
        .zip(&before.core.consequents)
        .filter(|(a, b)| (*a - *b).abs() > 1e-6)
        .count();
    assert!(moved > 10);
}

#[test]
fn consequent_update_matches_finite_differences_for_torque_output() {
    check_updates_against_finite_differences(FuzzyOutput::Torque, 0.0, 0.0);
}

#[test]
fn consequent_update_matches_finite_differences_for_acceleration_output() {
    check_updates_against_finite_differences(FuzzyOutput::Acceleration, 0.0, 0.0);
}

#[test]
fn centre_and_width_updates_match_finite_differences() {
    check_updates_against_finite_differences(FuzzyOutput::Torque, 0.3, 0.2);
    check_updates_against_finite_differences(FuzzyOutput::Acceleration, 0.3, 0.2);
}

#[test]
fn error_signal_matches_the_output_jacobian() {
    let m = master();
    for output in [FuzzyOutput::Torque, FuzzyOutput::Acceleration] {
        let mut cfg = config(&XYT, 2);
        cfg.output = output;
        let fz = FuzzyCompensator::new(&cfg, &m, 0.02);
        let e = [0.1, -0.3, 0.05];
        let st = step(&m, 1.1, e, [0.0; 3]);
        let got = fz.error_signal(&st, 1.1f64.sin(), 1.1f64.cos());
        assert_relative_eq!(
            got,
            expected_error_signal(&m, 0.02, 1.1, Vector3::from(e), output),
            epsilon = 1e-18
        );
    }
}

#[test]
fn zero_learning_rates_leave_every_parameter_unchanged() {
    let m = master();
    for per_rule in [false, true] {
        let mut cfg = config(&XYT, 3);
        cfg.eta = 0.0;
        let mut fz = FuzzyCompensator::build(&cfg, &m, 0.02, per_rule);
        spread_consequents(&mut fz);
        let before = fz.clone();
        for k in 0..50 {
            let t = k as f64 * 0.1;
            fz.torque(&step(
                &m,
                t,
                [0.2 * t.sin(), -0.1 * t.cos(), 0.3],
                [0.1, 0.0, -0.2],
            ));
        }
        assert_eq!(fz.core.consequents, before.core.consequents);
        for i in 0..fz.rule_count() {
            for j in 0..3 {
                assert_eq!(fz.center(i, j), before.center(i, j));
                assert_eq!(fz.width(i, j), before.width(i, j));
            }
        }
    }
}

#[test]
fn fixed_and_per_rule_antecedent_paths_agree() {
    // The per-rule path (used when antecedents learn) with η_c = η_wd = 0
    // must reproduce the fixed-grid fast path.
    let m = master();
    let mut cfg = config(
        &[FuzzyInput::ELong, FuzzyInput::ELat, FuzzyInput::DeTheta],
        4,
    );
    cfg.eta = 50.0;
    let mut fast = FuzzyCompensator::build(&cfg, &m, 0.02, false);
    let mut general = FuzzyCompensator::build(&cfg, &m, 0.02, true);
    assert!(fast.antecedents.is_none() && general.antecedents.is_some());
    for k in 0..200 {
        let t = k as f64 * 0.05;
        let st = step(
            &m,
            t,
            [0.3 * t.sin(), 0.2 * (2.0 * t).cos(), 0.1],
            [0.2 * t.cos(), 0.0, -0.3 * t.sin()],
        );
        let a = fast.torque(&st);
        let b = general.torque(&st);
        assert_relative_eq!(a, b, epsilon = 1e-13, max_relative = 1e-10);
    }
    for (a, b) in fast.core.consequents.iter().zip(&general.core.consequents) {
        assert_relative_eq!(*a, *b, epsilon = 1e-13, max_relative = 1e-10);
    }
    assert!(fast.core.consequents.iter().any(|w| w.abs() > 1e-6));
}

#[test]
fn silent_rules_give_zero_output_and_no_update() {
    // Learned widths can make every rule silent (S underflows to 0): the term
    // then answers zero instead of NaN, and learns nothing from that step.
    let m = master();
    let mut cfg = config(&XYT, 2);
    cfg.eta_width = 1.0;
    let mut fz = FuzzyCompensator::new(&cfg, &m, 0.02);
    spread_consequents(&mut fz);
    fz.antecedents.as_mut().unwrap().widths.fill(1e6);
    let before = fz.clone();
    let tau = fz.torque(&step(&m, 0.0, [0.1, 0.1, 0.1], [0.0; 3]));
    assert_eq!(tau, Vector2::zeros());
    assert_eq!(fz.core.consequents, before.core.consequents);
}

#[test]
fn width_update_stops_at_the_floor() {
    let m = master();
    let mut cfg = config(&[FuzzyInput::EX], 2);
    cfg.eta = 0.0;
    cfg.eta_width = 1e12;
    let mut fz = FuzzyCompensator::new(&cfg, &m, 1.0);
    fz.core.consequents.copy_from_slice(&[1.0, 1.0, -1.0, -1.0]);
    // Try both error signs: one of them pushes some width down hard.
    for e in [0.3, -0.3] {
        fz.torque(&step(&m, 0.0, [e, 0.0, 0.0], [0.0; 3]));
    }
    let widths = &fz.antecedents.as_ref().unwrap().widths;
    assert!(widths.iter().all(|&w| w >= MIN_WIDTH));
    assert!(widths.contains(&MIN_WIDTH), "{widths:?}");
}

#[test]
fn fused_fixed_step_matches_evaluate_then_learn() {
    // The one-pass fixed-antecedent step (used by `torque`) against the
    // two-pass reference (Eqs. 10–12, then 20/27), over many steps.
    let m = master();
    for (inputs, labels) in [(&XYT[..], 3), (&XYT[..1], 4), (&XYT[..2], 1), (&XYT[..], 5)] {
        let mut cfg = config(inputs, labels);
        cfg.eta = 80.0;
        let mut fused = FuzzyCompensator::new(&cfg, &m, 0.02);
        let mut reference = fused.clone();
        for k in 0..100 {
            let t = k as f64 * 0.07;
            let st = step(
                &m,
                t,
                [0.4 * t.sin(), 0.3 * t.cos(), 0.2 * (3.0 * t).sin()],
                [0.0; 3],
            );
            let a = fused.torque(&st);
            let (s, c) = t.sin_cos();
            let x = reference.inputs(&st, s, c);
            let g = reference.error_signal(&st, s, c);
            let (u, sum) = reference.evaluate(&x);
            reference.learn(&x, &u, sum, &g);
            assert_relative_eq!(a, u, epsilon = 1e-14, max_relative = 1e-12);
            for (p, q) in fused.firing.iter().zip(&reference.firing) {
                assert_relative_eq!(*p, *q, epsilon = 1e-15, max_relative = 1e-12);
            }
        }
        for (p, q) in fused
            .core
            .consequents
            .iter()
            .zip(&reference.core.consequents)
        {
            assert_relative_eq!(*p, *q, epsilon = 1e-14, max_relative = 1e-10);
        }
        assert!(fused.core.consequents.iter().any(|w| w.abs() > 1e-4));
    }
}

#[test]
fn grid_memberships_match_eq_11_for_every_label_count() {
    // The two-exponential recurrence of the fixed grid against Eq. 11 directly.
    let m = master();
    for labels in 1..=12 {
        let mut cfg = config(&[FuzzyInput::EX, FuzzyInput::DeTheta], labels);
        cfg.range = Some(vec![0.05, 1.7]);
        let mut fz = FuzzyCompensator::new(&cfg, &m, 0.02);
        for k in 0..=200 {
            let mut x = [0.0; MAX_INPUTS];
            x[0] = -0.05 + 0.1 * k as f64 / 200.0;
            x[1] = 1.7 - 3.4 * k as f64 / 200.0;
            let s = fz.label_memberships_for(&x);
            let mut sums = [0.0; 2];
            for j in 0..2 {
                for a in 0..labels {
                    let rule = a * if j == 0 { labels } else { 1 };
                    let want = fz.membership(rule, j, x[j]);
                    let got = fz.core.memberships[j * labels + a];
                    // Far labels: exp of an argument ~300 is itself only good to ~1e-13.
                    assert_relative_eq!(got, want, epsilon = 1e-15, max_relative = 1e-12);
                    sums[j] += want;
                }
            }
            assert_relative_eq!(s, sums[0] * sums[1], max_relative = 1e-13);
        }
    }
}

/// The readings of Eq. 23 on a one-step case, by hand: G = Δt^p
/// [[s c, s c], [s sn, s sn], [ρR̂, −ρR̂]] applied to (s e_x, s e_y, e_θ),
/// the length inputs in the unit, and the consequent step η g_l h_i / S
/// (torque and acceleration output).
#[test]
fn readings_of_eq_23_by_hand_on_one_step() {
    use crate::config::LengthUnit;
    let m = master();
    let (dt, theta) = (0.02, 0.7f64);
    let e = [0.004, -0.003, 0.05];
    let rho_r = m.mass / m.inertia * m.half_tread;
    let (sn, c) = theta.sin_cos();
    for output in [FuzzyOutput::Torque, FuzzyOutput::Acceleration] {
        for (p, scale_dt) in [(2u32, dt * dt), (1, dt), (0, 1.0)] {
            for (unit, s) in [
                (LengthUnit::M, 1.0),
                (LengthUnit::Cm, 100.0),
                (LengthUnit::Mm, 1000.0),
            ] {
                let mut cfg = config(&XYT, 2);
                cfg.output = output;
                cfg.jacobian_dt = p;
                cfg.length_unit = unit;
                cfg.eta = 3.0;
                // Ranges in the unit, wide enough that nothing clips.
                cfg.range = Some(vec![10.0 * s, 10.0 * s, 1.0]);
                let mut fz = FuzzyCompensator::new(&cfg, &m, dt);
                let st = step(&m, theta, e, [0.0; 3]);
                let x = fz.inputs(&st, sn, c);
                assert_eq!(&x[..3], &[e[0] * s, e[1] * s, e[2]], "inputs in the unit");
                let g_hand = {
                    let g = scale_dt * Matrix3x2::new(s * c, s * c, s * sn, s * sn, rho_r, -rho_r);
                    let gu = match output {
                        FuzzyOutput::Torque => g,
                        FuzzyOutput::Acceleration => g * m.torque_transform,
                    };
                    gu.transpose() * Vector3::new(s * e[0], s * e[1], e[2])
                };
                let g = fz.error_signal(&st, sn, c);
                // g_2 nearly cancels (planar − turn): compare to the scale.
                assert_relative_eq!(g, g_hand, epsilon = 1e-14 * g_hand.norm());
                // The default is the printed Eq. 23, bit for bit.
                if p == 2 && s == 1.0 {
                    let printed = expected_error_signal(&m, dt, theta, Vector3::from(e), output);
                    assert_relative_eq!(g, printed, max_relative = 1e-15);
                }
                // One step from zero consequents: w_il = η g_l h_i / S.
                let (_, s_sum) = fz.evaluate(&x);
                let h: Vec<f64> = fz.firing().to_vec();
                fz.torque(&st);
                for (i, hi) in h.iter().enumerate() {
                    let want = [3.0 * g_hand[0] * hi / s_sum, 3.0 * g_hand[1] * hi / s_sum];
                    let got = [fz.core.consequents[2 * i], fz.core.consequents[2 * i + 1]];
                    let tol = 1e-13 * 3.0 * g_hand.norm();
                    assert_relative_eq!(got[0], want[0], epsilon = tol);
                    assert_relative_eq!(got[1], want[1], epsilon = tol);
                }
            }
        }
    }
}
