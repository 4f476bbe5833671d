//! Whole-model tests of the neural inverse model (docs/model.md §7, issue 3): what the
//! default network learns, determinism, the cache, and the config errors.
//! (Fig. 8, the network inside the simulation loop, is in `sim::tests`.)

use std::sync::{Arc, OnceLock};

use nalgebra::Vector2;

use super::cache::cache_path;
use super::*;
use crate::config::{RunConfig, ValidRunConfig};
use crate::control::{InverseModel, MasterModel};
use crate::reference::{Reference, ReferenceStream};
use crate::robot::pseudoinverse;

fn config(yaml: &str) -> ValidRunConfig {
    RunConfig::from_yaml_str(yaml, "test.yaml").expect("valid test config")
}

/// A cheap network: 20 s of data (1000 samples), 300 epochs.
const SMALL: &str =
    "controller:\n  feedforward: nn\n  nn: {epochs: 300, training: {duration: 20.0}}\n";

/// The default network (docs/model.md §7 defaults), trained once for every test of
/// this crate that needs it (`sim::tests` runs Fig. 8 with it).
pub(crate) fn default_network() -> &'static Arc<TrainedNetwork> {
    static NETWORK: OnceLock<Arc<TrainedNetwork>> = OnceLock::new();
    NETWORK.get_or_init(|| {
        Arc::new(train(&config("controller: {feedforward: nn}")).expect("default training"))
    })
}

/// Bits of every weight, for exact comparisons.
fn bits(network: &TrainedNetwork) -> Vec<u64> {
    network.parameters().iter().map(|p| p.to_bits()).collect()
}

#[test]
fn default_network_reproduces_g_m_on_held_out_points() {
    // Held-out points: (a) the validation signal (phases shifted by π/2,
    // never trained on); (b) the (v̂_r(k), v̂_r(k−1)) pairs of the default
    // figure eight (docs/model.md §6), a reference the network never saw, against
    // g_M with the true parameters.
    //
    // Bound: 0.01 N m RMS. The training torques swing ±0.375 N m around
    // B̄⁻¹τ_d; 0.01 N m is < 3 % of that, and through T_I⁻¹ it is an
    // acceleration error of about 0.04 m/s² and 0.04 rad/s², which the PD
    // term (k_p = 1, k_d = 2) holds to centimetres (see the Fig. 8 test).
    // On the eight the bound is tighter, 3e−3 N m RMS and 0.01 N m at worst:
    // its accelerations are small and lie well inside the training range.
    // Measured with the defaults: validation 5.1e−3 N m; eight 7.6e−4 N m
    // RMS, 1.8e−3 N m at worst.
    let net = default_network();
    assert_eq!(net.epochs_run(), 3000);
    assert!(
        net.validation_rmse() < 0.01,
        "validation RMSE {}",
        net.validation_rmse()
    );
    assert!(net.train_rmse() < net.validation_rmse() * 2.0);

    let run = config("controller: {feedforward: nn}");
    let truth = MasterModel::true_robot(&run);
    let (dt, d) = (run.sim.dt, run.robot.offset);
    let mut stream = ReferenceStream::new(Reference::from_config(&run.reference), dt, d);
    let mut scratch = vec![0.0; net.scratch_len()];
    let mut previous_sample = stream.next_sample();
    let mut previous = previous_sample.nu;
    let (mut sum, mut worst, mut count) = (0.0, 0.0f64, 0);
    for _ in 0..run.sim.steps() {
        let sample = stream.next_sample();
        let now = pseudoinverse(sample.q[2], d) * ((sample.q - previous_sample.q) / dt);
        let exact = truth.inverse(&((now - previous) / dt));
        let error = net.torque(&now, &previous, &mut scratch) - exact;
        sum += error.norm_squared();
        worst = worst.max(error.amax());
        count += 2;
        previous = now;
        previous_sample = sample;
    }
    let rms = (sum / count as f64).sqrt();
    eprintln!("eight: RMS {rms:e} N m, max {worst:e} N m");
    assert!(rms < 3e-3, "RMS error on the eight {rms} N m");
    assert!(worst < 0.01, "max error on the eight {worst} N m");
}

#[test]
fn same_seed_gives_bit_identical_weights_and_another_seed_does_not() {
    let a = train(&config(SMALL)).unwrap();
    let b = train(&config(SMALL)).unwrap();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a, b);
    let other = config(&SMALL.replace("epochs: 300", "epochs: 300, seed: 2"));
    let c = train(&other).unwrap();
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn the_small_network_is_pinned_bit_for_bit() {
    // Guards "bit-identical on every machine": the weights after training
    // depend only on IEEE arithmetic in a fixed order (math.rs, mlp.rs), so
    // this digest must be the same on any CPU and OS. If it changes, the
    // numbers of training changed: bump FORMAT_VERSION and update it.
    let net = train(&config(SMALL)).unwrap();
    use sha2::{Digest, Sha256};
    let mut hasher = Sha256::new();
    for p in net.parameters() {
        hasher.update(p.to_bits().to_le_bytes());
    }
    let digest: String = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(
        digest,
        PINNED_SMALL_DIGEST,
        "train RMSE {}",
        net.train_rmse()
    );
}

/// SHA-256 of the little-endian bits of the [`SMALL`] network's weights.
const PINNED_SMALL_DIGEST: &str =
    "44145ffd894ffca8a832bb905135551f5fb42768ee02606840d8db304b84a134";

#[test]
fn early_stop_ends_training_at_the_target_mse() {
    let net = train(&config(
        &SMALL.replace("epochs: 300", "epochs: 300, target_mse: 0.5"),
    ))
    .unwrap();
    assert!(net.stopped_early());
    assert!(net.epochs_run() < 300);
    assert!(net.train_mse() < 0.5);
    let full = train(&config(SMALL)).unwrap();
    assert!(!full.stopped_early());
    assert_eq!(full.epochs_run(), 300);
}

#[test]
fn json_round_trip_is_bit_exact() {
    let net = train(&config(SMALL)).unwrap();
    let text = serde_json::to_string(&net).unwrap();
    let back: TrainedNetwork = serde_json::from_str(&text).unwrap();
    assert_eq!(bits(&back), bits(&net));
    assert_eq!(back, net);
    assert_eq!(
        back.validation_rmse().to_bits(),
        net.validation_rmse().to_bits()
    );
    // And it evaluates identically.
    let (now, previous) = (Vector2::new(0.4, 0.1), Vector2::new(0.39, 0.12));
    let mut s1 = vec![0.0; net.scratch_len()];
    let mut s2 = vec![0.0; back.scratch_len()];
    assert_eq!(
        net.torque(&now, &previous, &mut s1),
        back.torque(&now, &previous, &mut s2)
    );
}

#[test]
fn an_inconsistent_network_file_is_an_error_not_a_panic() {
    let net = train(&config(SMALL)).unwrap();
    let mut value = serde_json::to_value(&net).unwrap();
    value["params"].as_array_mut().unwrap().pop();
    let err = serde_json::from_value::<TrainedNetwork>(value).unwrap_err();
    assert!(err.to_string().contains("do not fit layer widths"), "{err}");
    let mut value = serde_json::to_value(&net).unwrap();
    value["widths"] = serde_json::json!([3, 20, 2]);
    assert!(serde_json::from_value::<TrainedNetwork>(value).is_err());
}

#[test]
fn a_cache_hit_returns_the_identical_network() {
    let dir = tempfile::tempdir().unwrap();
    let run = config(SMALL);
    let first = load_or_train(&run, dir.path()).unwrap();
    assert!(first.trained);
    let key = cache_key(&run).unwrap();
    let file = dir.path().join("nn").join(format!("{key}.json"));
    assert!(file.is_file());
    assert_eq!(cache_path(dir.path(), &key), file);
    let second = load_or_train(&run, dir.path()).unwrap();
    assert!(!second.trained);
    assert_eq!(bits(&first.network), bits(&second.network));
    assert_eq!(*first.network, *second.network);
    // Nothing but the cache file (no temporary left behind).
    assert_eq!(std::fs::read_dir(dir.path().join("nn")).unwrap().count(), 1);
}

#[test]
fn a_corrupt_cache_file_is_retrained_and_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let run = config(SMALL);
    let file = cache_path(dir.path(), &cache_key(&run).unwrap());
    let reference = load_or_train(&run, dir.path()).unwrap();
    for garbage in [&b"{\"key\": \"trunc"[..], b"", b"not json at all"] {
        std::fs::write(&file, garbage).unwrap();
        let again = load_or_train(&run, dir.path()).unwrap();
        assert!(again.trained);
        assert_eq!(*again.network, *reference.network);
        let hit = load_or_train(&run, dir.path()).unwrap();
        assert!(!hit.trained, "the overwritten file is used");
    }
    // A sound file stored under another key (renamed by hand) is not trusted.
    let other = config(&SMALL.replace("epochs: 300", "epochs: 299"));
    let other_file = cache_path(dir.path(), &cache_key(&other).unwrap());
    std::fs::copy(&file, &other_file).unwrap();
    let loaded = load_or_train(&other, dir.path()).unwrap();
    assert!(loaded.trained);
    assert_eq!(loaded.network.epochs_run(), 299);
}

#[test]
fn an_unreadable_cache_path_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let run = config(SMALL);
    // A directory where the file should be: reading fails, not with NotFound.
    let file = cache_path(dir.path(), &cache_key(&run).unwrap());
    std::fs::create_dir_all(&file).unwrap();
    let err = load_or_train(&run, dir.path()).unwrap_err();
    let message = err.to_string();
    assert!(message.contains(&file.display().to_string()), "{message}");
}

#[test]
fn load_or_train_refuses_runs_without_nn_and_invalid_configs_cannot_reach_it() {
    let dir = tempfile::tempdir().unwrap();
    assert!(matches!(
        load_or_train(&config("controller: {feedforward: model}"), dir.path()),
        Err(NnError::NotNn)
    ));
    assert!(matches!(
        train(&config("controller: {feedforward: none}")),
        Err(NnError::NotNn)
    ));
    // `load_or_train` and `train` take a validated configuration; validation
    // refuses this one.
    let mut bad = config(SMALL).into_inner();
    nn_of(&mut bad).epochs = 0;
    let issues = bad.validate().unwrap_err();
    assert!(
        issues.iter().any(|i| i.path == "controller.nn.epochs"),
        "{issues:?}"
    );
}

#[test]
fn cache_key_is_none_without_nn() {
    assert_eq!(cache_key(&config("controller: {feedforward: model}")), None);
    assert_eq!(cache_key(&config("controller: {feedforward: none}")), None);
    let key = cache_key(&config(SMALL)).unwrap();
    assert_eq!(key.len(), 64);
    assert!(key.chars().all(|c| c.is_ascii_hexdigit()));
}

/// The network section of `c`, to edit (its own copy: [`Arc::make_mut`]).
fn nn_of(c: &mut RunConfig) -> &mut crate::config::NnConfig {
    Arc::make_mut(&mut c.controller.nn)
}

#[test]
fn cache_key_changes_with_everything_that_shapes_the_network() {
    let base = config(SMALL).into_inner();
    let key = cache_key(&base).unwrap();
    type Change = Box<dyn Fn(&mut RunConfig)>;
    let changes: Vec<(&str, Change)> = vec![
        ("robot.mass", Box::new(|c| c.robot.mass = 11.0)),
        ("robot.inertia", Box::new(|c| c.robot.inertia = 6.0)),
        ("robot.half_tread", Box::new(|c| c.robot.half_tread = 0.4)),
        (
            "robot.wheel_radius",
            Box::new(|c| c.robot.wheel_radius = 0.06),
        ),
        ("robot.offset", Box::new(|c| c.robot.offset = 0.2)),
        ("sim.dt", Box::new(|c| c.sim.dt = 0.01)),
        (
            "known_friction",
            Box::new(|c| c.controller.known_friction = [0.005, 0.006]),
        ),
        ("nn.hidden", Box::new(|c| nn_of(c).hidden = vec![21])),
        (
            "nn.features",
            Box::new(|c| nn_of(c).features = crate::config::NnFeatures::TapsAndDifference),
        ),
        ("nn.epochs", Box::new(|c| nn_of(c).epochs = 301)),
        (
            "nn.learning_rate",
            Box::new(|c| nn_of(c).learning_rate = 0.02),
        ),
        ("nn.target_mse", Box::new(|c| nn_of(c).target_mse = 1e-6)),
        ("nn.init_range", Box::new(|c| nn_of(c).init_range = 0.4)),
        ("nn.seed", Box::new(|c| nn_of(c).seed = 2)),
        (
            "nn.training.duration",
            Box::new(|c| nn_of(c).training.duration = 21.0),
        ),
        (
            "nn.training.right.amplitude",
            Box::new(|c| nn_of(c).training.right.amplitude[0] = 0.3),
        ),
        (
            "nn.training.right.period",
            Box::new(|c| nn_of(c).training.right.period[1] = 3.0),
        ),
        (
            "nn.training.left.phase",
            Box::new(|c| nn_of(c).training.left.phase[0] = 1.1),
        ),
    ];
    let mut seen = std::collections::HashSet::new();
    for (what, change) in &changes {
        let mut c = base.clone();
        change(&mut c);
        let changed = cache_key(&c).unwrap();
        assert_ne!(changed, key, "{what} must change the key");
        assert!(seen.insert(changed), "{what} collides with another change");
    }
}

#[test]
fn cache_key_ignores_what_does_not_shape_the_network() {
    // PD gains, the reference, the duration, the plant model and its
    // friction, the nominal parameters, disturbances, the fuzzy term, the
    // timing and the torque limit do not enter the training (docs/model.md §7).
    let base = config(SMALL);
    let key = cache_key(&base).unwrap();
    let same = [
        "controller: {feedforward: nn, pd: {kp: [3, 3, 3]}, nn: {epochs: 300, training: {duration: 20.0}}}",
        "reference: {kind: circle}\ncontroller: {feedforward: nn, nn: {epochs: 300, training: {duration: 20.0}}}",
        "sim: {duration: 10.0, divergence_threshold: 5.0}\ncontroller: {feedforward: nn, nn: {epochs: 300, training: {duration: 20.0}}}",
        "robot: {model: consistent, coulomb_friction: [0.01, 0.0], viscous_friction: [0.1, 0.1]}\ncontroller: {feedforward: nn, nn: {epochs: 300, training: {duration: 20.0}}}",
        "controller: {feedforward: nn, nominal: {mass: 12.0}, nn: {epochs: 300, training: {duration: 20.0}}}",
        "disturbance: {mass_change: {at: 10.0, factor: 1.5}}\ncontroller: {feedforward: nn, nn: {epochs: 300, training: {duration: 20.0}}}",
        "initial: {offset: [0.1, 0.0, 0.0]}\ncontroller: {feedforward: nn, feedforward_timing: lookahead, torque_limit: 1.0, nn: {epochs: 300, training: {duration: 20.0}}}",
    ];
    for yaml in same {
        assert_eq!(cache_key(&config(yaml)), Some(key.clone()), "{yaml}");
    }
    // Spelling out a default changes nothing either.
    let explicit = config(
        "controller:\n  feedforward: nn\n  nn:\n    hidden: [20]\n    features: taps\n    seed: 1\n    epochs: 300\n    training: {duration: 20.0}\n",
    );
    assert_eq!(cache_key(&explicit), Some(key));
}

/// The error text of a YAML file that should be refused.
fn refused(yaml: &str) -> String {
    RunConfig::from_yaml_str(yaml, "bad.yaml")
        .expect_err("the config must be refused")
        .to_string()
}

#[test]
fn an_empty_hidden_list_is_refused() {
    let err = refused("controller:\n  feedforward: nn\n  nn:\n    hidden: []\n");
    assert!(
        err.contains("bad.yaml:4:5: controller.nn.hidden: needs at least one hidden layer"),
        "{err}"
    );
    let err = refused("controller:\n  feedforward: nn\n  nn: {hidden: [20, 0]}\n");
    assert!(
        err.contains("controller.nn.hidden[1]: a layer needs 1 to 4096 units (got 0)"),
        "{err}"
    );
}

#[test]
fn zero_epochs_are_refused() {
    let err = refused("controller:\n  feedforward: nn\n  nn:\n    epochs: 0\n");
    assert!(
        err.contains("bad.yaml:4:5: controller.nn.epochs: must be at least 1"),
        "{err}"
    );
}

#[test]
fn mismatched_sinusoid_lists_are_refused() {
    let err = refused(
        "controller:\n  feedforward: nn\n  nn:\n    training:\n      right: {amplitude: [0.25, 0.125], period: [7.0], phase: [0.0, 0.0, 0.0]}\n",
    );
    assert!(
        err.contains("controller.nn.training.right.period: has 1 entries but amplitude has 2"),
        "{err}"
    );
    assert!(
        err.contains("controller.nn.training.right.phase: has 3 entries but amplitude has 2"),
        "{err}"
    );
    assert!(err.contains("2 problems"), "{err}");
}

#[test]
fn non_positive_periods_are_refused() {
    let err = refused(
        "controller:\n  feedforward: nn\n  nn:\n    training:\n      left: {amplitude: [0.25, 0.125], period: [0.0, -2.3], phase: [1.0, 0.0]}\n",
    );
    assert!(
        err.contains("controller.nn.training.left.period[0]: must be > 0 (got 0)"),
        "{err}"
    );
    assert!(
        err.contains("controller.nn.training.left.period[1]: must be > 0 (got -2.3)"),
        "{err}"
    );
}

#[test]
fn other_bad_nn_values_are_refused_with_their_key() {
    for (yaml, expected) in [
        (
            "nn: {learning_rate: 0}",
            "controller.nn.learning_rate: must be > 0",
        ),
        (
            "nn: {target_mse: -1}",
            "controller.nn.target_mse: must be >= 0",
        ),
        (
            "nn: {init_range: -0.5}",
            "controller.nn.init_range: must be > 0",
        ),
        (
            "nn: {training: {duration: 0.001}}",
            "controller.nn.training.duration: gives 0 samples",
        ),
        ("nn: {features: delays}", "unknown variant `delays`"),
        ("nn: {hiden: [20]}", "unknown field `hiden`"),
    ] {
        let err = refused(&format!("controller:\n  feedforward: nn\n  {yaml}\n"));
        assert!(err.contains(expected), "{yaml}: {err}");
    }
}
