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
