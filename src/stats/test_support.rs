//! Helpers shared by the statistics tests.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Two independent standard normal draws by Box–Muller on the platform's
/// libm: an independent generator, so that coverage checks do not rest on
/// this module's own normal quantile.
pub fn normal_pair(rng: &mut ChaCha8Rng) -> (f64, f64) {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    let r = (-2.0 * u1.ln()).sqrt();
    let angle = std::f64::consts::TAU * u2;
    (r * angle.cos(), r * angle.sin())
}

/// Assert that `got` is within `tol` of `want`, relative to `want`
/// (absolute where `want` is 0, where a relative error has no meaning).
pub fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
    let err = if want == 0.0 {
        got.abs()
    } else {
        ((got - want) / want).abs()
    };
    assert!(
        err <= tol,
        "{what}: got {got:.17e}, want {want:.17e}, rel. error {err:e}"
    );
}

/// Values keyed by their replicate index 0, 1, 2, … (the pairing key of
/// `compare_paired` and `best_vs_runner_up`).
pub fn indexed<T: Copy>(values: &[T]) -> Vec<(u32, T)> {
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| (i as u32, v))
        .collect()
}
