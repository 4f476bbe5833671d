//! Reference trajectories (docs/model.md §5): the path p_o(t) of a virtual robot's
//! axle midpoint, in closed form with its first two derivatives, and the
//! centre-of-mass reference q_r, ν_r derived from it.

use nalgebra::{Vector2, Vector3};
use std::f64::consts::PI;

use crate::config::ReferenceConfig;
use crate::math;
use crate::robot::wrap;

/// Position, velocity and acceleration of the axle midpoint at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PathPoint {
    /// p_o [m].
    pub p: Vector2<f64>,
    /// ṗ_o [m/s].
    pub dp: Vector2<f64>,
    /// p̈_o [m/s²].
    pub ddp: Vector2<f64>,
}

/// A reference path in closed form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Reference {
    /// (v t, 0).
    Line {
        /// v [m/s].
        speed: f64,
    },
    /// (ρ sin ωt, ρ(1 − cos ωt)), ω = v/ρ.
    Circle {
        /// v [m/s].
        speed: f64,
        /// ρ [m].
        radius: f64,
    },
    /// (a/2 · sin 2φ, a sin φ), φ = 2πt/T.
    Eight {
        /// a [m].
        size: f64,
        /// T [s].
        period: f64,
    },
    /// (v t, A sin(2π v t/λ)).
    Sine {
        /// v [m/s].
        speed: f64,
        /// A [m].
        amplitude: f64,
        /// λ [m].
        wavelength: f64,
    },
}

impl Reference {
    /// From the `reference:` section.
    pub(crate) fn from_config(c: &ReferenceConfig) -> Self {
        match *c {
            ReferenceConfig::Line { speed } => Self::Line { speed },
            ReferenceConfig::Circle { speed, radius } => Self::Circle { speed, radius },
            ReferenceConfig::Eight { size, period } => Self::Eight { size, period },
            ReferenceConfig::Sine {
                speed,
                amplitude,
                wavelength,
            } => Self::Sine {
                speed,
                amplitude,
                wavelength,
            },
        }
    }

    /// p_o(t) and its derivatives.
    pub(crate) fn point(&self, t: f64) -> PathPoint {
        match *self {
            Self::Line { speed } => PathPoint {
                p: Vector2::new(speed * t, 0.0),
                dp: Vector2::new(speed, 0.0),
                ddp: Vector2::zeros(),
            },
            Self::Circle { speed, radius } => {
                let w = speed / radius;
                let (s, c) = math::sin_cos(w * t);
                PathPoint {
                    p: Vector2::new(radius * s, radius * (1.0 - c)),
                    dp: Vector2::new(speed * c, speed * s),
                    ddp: Vector2::new(-speed * w * s, speed * w * c),
                }
            }
            Self::Eight { size, period } => {
                let rate = 2.0 * PI / period;
                let phi = rate * t;
                let (s1, c1) = math::sin_cos(phi);
                // sin 2φ, cos 2φ by the double-angle identities (one sin_cos less per step).
                let (s2, c2) = (2.0 * s1 * c1, (c1 - s1) * (c1 + s1));
                PathPoint {
                    p: Vector2::new(0.5 * size * s2, size * s1),
                    dp: Vector2::new(size * rate * c2, size * rate * c1),
                    ddp: Vector2::new(-2.0 * size * rate * rate * s2, -size * rate * rate * s1),
                }
            }
            Self::Sine {
                speed,
                amplitude,
                wavelength,
            } => {
                let k = 2.0 * PI * speed / wavelength; // rad/s
                let (s, c) = math::sin_cos(k * t);
                PathPoint {
                    p: Vector2::new(speed * t, amplitude * s),
                    dp: Vector2::new(speed, amplitude * k * c),
                    ddp: Vector2::new(0.0, -amplitude * k * k * s),
                }
            }
        }
    }
}

/// The reference of the centre of mass at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ReferenceSample {
    /// q_r = [x_o + d cos θ_r, y_o + d sin θ_r, θ_r], θ_r continuous.
    pub q: Vector3<f64>,
    /// (sin θ_r, cos θ_r) = ṗ_o/|ṗ_o|, exact without trigonometry.
    pub sin_cos: (f64, f64),
    /// ν_r = [|ṗ_o|, (ẋ_o ÿ_o − ẏ_o ẍ_o)/|ṗ_o|²].
    pub nu: Vector2<f64>,
}

/// q_r, ν_r at a point, given the heading to unwrap against (docs/model.md §5).
pub(crate) fn sample_at(
    point: &PathPoint,
    d: f64,
    previous_heading: Option<f64>,
) -> ReferenceSample {
    let raw = math::atan2(point.dp[1], point.dp[0]);
    let theta = match previous_heading {
        Some(prev) => prev + wrap(raw - prev),
        None => raw,
    };
    let speed_sq = point.dp.norm_squared();
    let speed = speed_sq.sqrt();
    let omega = (point.dp[0] * point.ddp[1] - point.dp[1] * point.ddp[0]) / speed_sq;
    let (s, c) = (point.dp[1] / speed, point.dp[0] / speed);
    ReferenceSample {
        q: Vector3::new(point.p[0] + d * c, point.p[1] + d * s, theta),
        sin_cos: (s, c),
        nu: Vector2::new(speed, omega),
    }
}

/// Samples k = 0, 1, 2, … of a reference at t_k = kΔt, with θ_r unwrapped
/// continuously from sample to sample.
#[derive(Debug, Clone)]
pub(crate) struct ReferenceStream {
    reference: Reference,
    dt: f64,
    offset: f64,
    next_k: usize,
    last_heading: Option<f64>,
}

impl ReferenceStream {
    /// A stream starting at k = 0; `offset` is d.
    pub(crate) fn new(reference: Reference, dt: f64, offset: f64) -> Self {
        Self {
            reference,
            dt,
            offset,
            next_k: 0,
            last_heading: None,
        }
    }

    /// The next sample.
    #[inline]
    pub(crate) fn next_sample(&mut self) -> ReferenceSample {
        let t = self.next_k as f64 * self.dt;
        let point = self.reference.point(t);
        let sample = sample_at(&point, self.offset, self.last_heading);
        self.last_heading = Some(sample.q[2]);
        self.next_k += 1;
        sample
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::configuration_rate;
    use approx::assert_relative_eq;

    fn all_kinds() -> [Reference; 4] {
        [
            Reference::Line { speed: 0.5 },
            Reference::Circle {
                speed: 0.5,
                radius: 2.0,
            },
            Reference::Eight {
                size: 2.0,
                period: 40.0,
            },
            Reference::Sine {
                speed: 0.5,
                amplitude: 0.5,
                wavelength: 5.0,
            },
        ]
    }

    #[test]
    fn hand_computed_points() {
        // Circle at t = π (ω = 0.25, ωt = π/4): p = 2(√½, 1 − √½).
        let c = Reference::Circle {
            speed: 0.5,
            radius: 2.0,
        }
        .point(PI);
        let h = 0.5f64.sqrt();
        assert_relative_eq!(c.p, Vector2::new(2.0 * h, 2.0 * (1.0 - h)), epsilon = 1e-14);
        assert_relative_eq!(c.dp, Vector2::new(0.5 * h, 0.5 * h), epsilon = 1e-14);
        // Eight at t = 10 (φ = π/2): p = (0, 2), ṗ = (2·(π/20)·(−1), 0).
        let e = Reference::Eight {
            size: 2.0,
            period: 40.0,
        }
        .point(10.0);
        assert_relative_eq!(e.p, Vector2::new(0.0, 2.0), epsilon = 1e-14);
        assert_relative_eq!(e.dp, Vector2::new(-PI / 10.0, 0.0), epsilon = 1e-14);
        assert_relative_eq!(
            e.ddp,
            Vector2::new(0.0, -2.0 * (PI / 20.0).powi(2)),
            epsilon = 1e-14
        );
        // Sine at t = 2.5 (phase 2π·0.5·2.5/5 = π/2): p = (1.25, 0.5).
        let s = Reference::Sine {
            speed: 0.5,
            amplitude: 0.5,
            wavelength: 5.0,
        }
        .point(2.5);
        assert_relative_eq!(s.p, Vector2::new(1.25, 0.5), epsilon = 1e-14);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-5;
        for r in all_kinds() {
            for &t in &[0.0, 1.3, 7.7, 23.0] {
                let (a, b, c) = (r.point(t - h), r.point(t), r.point(t + h));
                let dp = (c.p - a.p) / (2.0 * h);
                let ddp = (c.dp - a.dp) / (2.0 * h);
                assert_relative_eq!(dp, b.dp, epsilon = 1e-8);
                assert_relative_eq!(ddp, b.ddp, epsilon = 1e-7);
            }
        }
    }

    #[test]
    fn sample_sin_cos_is_that_of_the_heading() {
        for r in all_kinds() {
            for &t in &[0.0, 2.2, 17.0, 33.3] {
                let s = sample_at(&r.point(t), 0.1, None);
                let (sin, cos) = s.q[2].sin_cos();
                assert_relative_eq!(s.sin_cos.0, sin, epsilon = 1e-14);
                assert_relative_eq!(s.sin_cos.1, cos, epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn circle_has_constant_speed_and_turn_rate() {
        let r = Reference::Circle {
            speed: 0.5,
            radius: 2.0,
        };
        for &t in &[0.0, 3.0, 11.0] {
            let s = sample_at(&r.point(t), 0.1, None);
            assert_relative_eq!(s.nu, Vector2::new(0.5, 0.25), epsilon = 1e-14);
        }
    }

    #[test]
    fn every_reference_satisfies_the_nonholonomic_kinematics() {
        // q̇_r (central difference) = J(θ_r) ν_r (Eq. 5) for the centre of mass.
        let (d, h) = (0.1, 1e-5);
        for r in all_kinds() {
            for &t in &[0.5, 4.0, 12.3, 31.0] {
                let a = sample_at(&r.point(t - h), d, None);
                let c = sample_at(&r.point(t + h), d, Some(a.q[2]));
                let b = sample_at(&r.point(t), d, Some(a.q[2]));
                let q_dot = (c.q - a.q) / (2.0 * h);
                let model = configuration_rate(b.q[2], d, &b.nu);
                assert_relative_eq!(q_dot, model, epsilon = 1e-7);
                // Forward motion: |ṗ_o| > 0.
                assert!(b.nu[0] > 0.0);
            }
        }
    }

    #[test]
    fn heading_is_unwrapped_continuously() {
        // A circle turns through 2π every 8π s; after 60 s θ_r = 0.25·60 + π/... grows past π.
        let mut stream = ReferenceStream::new(
            Reference::Circle {
                speed: 0.5,
                radius: 2.0,
            },
            0.02,
            0.1,
        );
        let mut last = stream.next_sample().q[2];
        for _ in 0..3000 {
            let theta = stream.next_sample().q[2];
            assert!((theta - last - 0.25 * 0.02).abs() < 1e-9);
            last = theta;
        }
        assert_relative_eq!(last, 0.25 * 60.0, epsilon = 1e-9);
    }
}
