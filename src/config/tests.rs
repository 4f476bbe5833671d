//! Parsing and validation of run configurations: defaults, and errors that
//! name the file, line and key path.

use super::*;

fn parse(text: &str) -> Result<ValidRunConfig, ConfigError> {
    RunConfig::from_yaml_str(text, "run.yaml")
}

fn problems(text: &str) -> Vec<Problem> {
    parse(text).expect_err("should be refused").problems
}

#[test]
fn empty_file_is_every_default() {
    let config = parse("").unwrap();
    assert_eq!(*config, RunConfig::default().resolved());
    assert_eq!(config.sim.steps(), 3000);
    assert_eq!(config.controller.pd, None);
    assert_eq!(
        config.reference,
        ReferenceConfig::Eight {
            size: 2.0,
            period: 40.0
        }
    );
}

#[test]
fn the_issue_example_parses_with_every_key() {
    let text = r#"
robot: {model: fierro_lewis, mass: 10.0, inertia: 5.0, half_tread: 0.5,
        wheel_radius: 0.05, offset: 0.1, coulomb_friction: [0.005, 0.005],
        viscous_friction: [0.0, 0.0]}
sim: {dt: 0.02, duration: 60.0, divergence_threshold: 100.0}
reference: {kind: eight, size: 2.0, period: 40.0}
initial: {offset: [0.0, 0.0, 0.0], velocity: reference}
disturbance: {mass_change: {at: 20.0, factor: 2.0, inertia_factor: 2.0}}
controller:
  nominal: {mass: 10.0, inertia: 5.0, half_tread: 0.5, wheel_radius: 0.05}
  known_friction: [0.005, 0.005]
  feedforward: model
  feedforward_timing: backward
  pd: {kp: [1.0, 1.0, 1.0], kd: [2.0, 2.0, 2.0]}
  torque_limit: null
"#;
    let config = parse(text).unwrap();
    let mut expected = RunConfig::default();
    expected.disturbance.mass_change = Some(MassChange {
        at: 20.0,
        factor: 2.0,
        inertia_factor: Some(2.0),
    });
    expected.controller.pd = Some(PdConfig::default());
    assert_eq!(*config, expected.resolved());
}

#[test]
fn pd_empty_mapping_is_on_with_default_gains_and_null_is_off() {
    let on = parse("controller: {pd: {}}").unwrap();
    assert_eq!(
        on.controller.pd,
        Some(PdConfig {
            kp: [1.0; 3],
            kd: [2.0; 3]
        })
    );
    let off = parse("controller: {pd: null}").unwrap();
    assert_eq!(off.controller.pd, None);
}

#[test]
fn nominal_defaults_to_the_robot_and_can_differ() {
    let c = parse("robot: {mass: 12}\ncontroller: {nominal: {inertia: 4}}").unwrap();
    let n = c.nominal();
    assert_eq!(
        (n.mass, n.inertia, n.half_tread, n.wheel_radius),
        (12.0, 4.0, 0.5, 0.05)
    );
}

#[test]
fn reference_kinds_take_their_own_keys_and_defaults() {
    let c = parse("reference: {kind: circle, radius: 3}").unwrap();
    assert_eq!(
        c.reference,
        ReferenceConfig::Circle {
            speed: 0.5,
            radius: 3.0
        }
    );
    let c = parse("reference: {kind: sine}").unwrap();
    assert_eq!(
        c.reference,
        ReferenceConfig::Sine {
            speed: 0.5,
            amplitude: 0.5,
            wavelength: 5.0
        }
    );
    let p = problems("reference:\n  kind: line\n  radius: 3\n");
    assert_eq!(p[0].path, "reference.radius");
    assert_eq!(p[0].location.map(|l| l.line), Some(3));
    assert!(p[0].message.contains("expected `speed`"), "{:?}", p);
    let p = problems("reference: {kind: spiral}");
    assert!(p[0].message.contains("spiral"), "{:?}", p);
    assert!(
        p[0].message.contains("circle"),
        "lists what is allowed: {:?}",
        p
    );
}

#[test]
fn unknown_key_names_its_path_and_line() {
    let err = parse("robot:\n  mass: 10\n  masss: 3\n").unwrap_err();
    let p = &err.problems[0];
    assert_eq!(p.path, "robot.masss");
    assert_eq!(p.location.map(|l| l.line), Some(3));
    assert!(p.message.contains("unknown field `masss`"), "{}", p.message);
    assert!(
        p.message.contains("mass"),
        "lists the allowed keys: {}",
        p.message
    );
    let shown = err.to_string();
    assert!(
        shown.contains("run.yaml:3:3: robot.masss: unknown field"),
        "{shown}"
    );
}

#[test]
fn wrong_type_names_its_path_and_line() {
    let p = problems("sim:\n  dt: fast\n");
    assert_eq!(p[0].path, "sim.dt");
    assert_eq!(p[0].location.map(|l| l.line), Some(2));
    assert!(p[0].message.contains("invalid type"), "{}", p[0].message);
    let p = problems("controller:\n  pd:\n    kp: [1, 2]\n");
    assert_eq!(p[0].path, "controller.pd.kp");
    assert!(
        p[0].message.contains("3"),
        "says the length needed: {}",
        p[0].message
    );
}

#[test]
fn every_invalid_value_is_reported_at_once() {
    let text = "robot:\n  mass: -1\n  wheel_radius: 0\nsim:\n  dt: 0\ncontroller:\n  pd: {kp: [1, -1, 1]}\n  torque_limit: -2\n";
    let p = problems(text);
    let paths: Vec<_> = p.iter().map(|p| p.path.as_str()).collect();
    assert_eq!(
        paths,
        [
            "robot.mass",
            "robot.wheel_radius",
            "sim.dt",
            "controller.pd.kp[1]",
            "controller.torque_limit"
        ]
    );
    let lines: Vec<_> = p.iter().map(|p| p.location.unwrap().line).collect();
    assert_eq!(lines, [2, 3, 5, 7, 8]);
    assert_eq!(p[0].message, "must be > 0 (got -1)");
}

#[test]
fn non_finite_numbers_are_refused() {
    let p = problems("robot: {mass: .nan}\ninitial: {offset: [0, .inf, 0]}");
    assert_eq!(p[0].path, "robot.mass");
    assert!(p[0].message.contains("finite"));
    assert_eq!(p[1].path, "initial.offset[1]");
}

#[test]
fn fierro_lewis_needs_positive_reduced_inertia() {
    let p = problems("robot: {mass: 10, inertia: 0.1, offset: 0.1}");
    assert_eq!(p[0].path, "robot.inertia");
    assert!(p[0].message.contains("I - m d^2"), "{}", p[0].message);
    // The consistent plant has no such limit on the robot, but the master
    // model (Eq. 49) still needs the nominal I − m d² > 0.
    let p = problems("robot: {model: consistent, mass: 10, inertia: 0.1, offset: 0.1}");
    assert_eq!(p[0].path, "controller.nominal.inertia");
    let ok = "robot: {model: consistent, mass: 10, inertia: 0.1, offset: 0.1}\ncontroller: {nominal: {inertia: 1}}";
    assert!(parse(ok).is_ok());
}

#[test]
fn a_mass_change_that_makes_the_plant_singular_is_refused() {
    let p = problems("disturbance: {mass_change: {at: 1, factor: 60, inertia_factor: 1}}");
    assert_eq!(p[0].path, "disturbance.mass_change");
    assert!(p[0].message.contains("inertia_factor"));
}

#[test]
fn duration_must_give_at_least_one_step() {
    let p = problems("sim: {dt: 0.02, duration: 0.005}");
    assert_eq!(p[0].path, "sim.duration");
    let p = problems("sim: {dt: 1e-12, duration: 1000}");
    assert_eq!(p[0].path, "sim.dt");
}

#[test]
fn mass_change_requires_at_and_factor() {
    let p = problems("disturbance:\n  mass_change: {at: 3}\n");
    assert_eq!(p[0].path, "disturbance.mass_change");
    assert!(
        p[0].message.contains("missing field `factor`"),
        "{}",
        p[0].message
    );
    assert_eq!(p[0].location.map(|l| l.line), Some(2));
}

#[test]
fn syntax_errors_carry_the_parser_location() {
    let err = parse("robot:\n  mass: [1, 2\n").unwrap_err();
    assert!(err.problems[0].message.starts_with("not valid YAML"));
    assert!(err.problems[0].location.is_some());
}

#[test]
fn missing_file_is_a_clear_error() {
    let err = RunConfig::load(Path::new("/nonexistent/run.yaml")).unwrap_err();
    assert!(err.to_string().contains("cannot read the file"), "{err}");
}

#[test]
fn resolved_is_idempotent_and_fills_every_default() {
    let c =
        parse("controller: {fuzzy: {}}\ndisturbance: {mass_change: {at: 1, factor: 2}}").unwrap();
    assert_eq!(c.clone().into_inner().resolved(), *c);
    assert_eq!(
        c.controller.fuzzy.as_ref().unwrap().range,
        Some(vec![0.5; 3])
    );
    assert_eq!(
        c.disturbance.mass_change.as_ref().unwrap().inertia_factor,
        Some(2.0)
    );
    assert_eq!(c.controller.nominal.mass, Some(10.0));
}

#[test]
fn an_integer_beyond_64_bits_says_what_is_allowed() {
    let p = problems("sim:\n  duration: 99999999999999999999999999\n");
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].path, "sim.duration");
    assert_eq!(
        p[0].location,
        Some(Location {
            line: 2,
            column: 13
        })
    );
    let m = &p[0].message;
    assert!(
        !m.contains("u128") && !m.contains("expected any YAML value"),
        "{m}"
    );
    assert!(m.contains("does not fit in 64 bits"), "{m}");
    assert!(
        m.contains("-9223372036854775808 to 18446744073709551615"),
        "{m}"
    );
    assert!(m.contains("(1e26)"), "{m}");
    // Written as a real number, the key's own range applies.
    let p = problems("sim:\n  duration: 1.0e26\n");
    assert!(p[0].message.contains("at most 1e8"), "{:?}", p);
}

#[test]
fn sections_are_shared_only_when_the_same_bit_for_bit() {
    let valid = |edit: &dyn Fn(&mut NnConfig)| {
        let mut config = RunConfig::default();
        edit(Arc::make_mut(&mut config.controller.nn));
        config.validate().unwrap()
    };
    let mut sections = SharedSections::default();
    let mut first = valid(&|_| {});
    let mut same = valid(&|_| {});
    let mut negative_zero = valid(&|nn| nn.training.right.phase[1] = -0.0);
    let mut other = valid(&|nn| nn.learning_rate = 0.02);
    for config in [&mut first, &mut same, &mut negative_zero, &mut other] {
        sections.share(config);
    }
    let nn = |c: &ValidRunConfig| Arc::clone(&c.controller.nn);
    assert!(Arc::ptr_eq(&nn(&first), &nn(&same)));
    // `==` takes -0.0 for 0.0, but it is written "-0.0": a section of its own.
    assert_eq!(*nn(&first), *nn(&negative_zero));
    assert!(!Arc::ptr_eq(&nn(&first), &nn(&negative_zero)));
    assert_eq!(
        negative_zero.controller.nn.training.right.phase[1].to_bits(),
        (-0.0f64).to_bits()
    );
    assert!(!Arc::ptr_eq(&nn(&first), &nn(&other)));
    assert_eq!(other.controller.nn.learning_rate, 0.02);
    // A configuration shared elsewhere is left as it is.
    let mut held = valid(&|_| {});
    let elsewhere = held.clone();
    sections.share(&mut held);
    assert!(!Arc::ptr_eq(&nn(&first), &nn(&held)));
    assert!(Arc::ptr_eq(&nn(&elsewhere), &nn(&held)));
    // Past the limit the oldest section is forgotten, the recent ones kept.
    for k in 0..MAX_SHARED_SECTIONS + 2 {
        let mut config = valid(&|nn| nn.seed = 100 + k as u64);
        sections.share(&mut config);
    }
    let mut again = valid(&|_| {});
    sections.share(&mut again);
    assert!(!Arc::ptr_eq(&nn(&first), &nn(&again)), "forgotten");
    let mut recent = valid(&|nn| nn.seed = 100 + MAX_SHARED_SECTIONS as u64 + 1);
    let mut recent_again = recent.clone().into_inner().validate().unwrap();
    sections.share(&mut recent);
    sections.share(&mut recent_again);
    assert!(Arc::ptr_eq(&nn(&recent), &nn(&recent_again)));
}
