//! The reference as the loop sees it: samples k and k+1, and the estimated
//! velocities v̂_r(k−1), v̂_r(k), v̂_r(k+1) the feedforward reads (docs/model.md §6).

use nalgebra::Vector2;

use crate::reference::{ReferenceSample, ReferenceStream};
use crate::robot::pseudoinverse_sc;

/// v̂_r(k) = J⁺(θ_r(k)) (q_r(k) − q_r(k−1))/Δt (Eqs. 6–7).
#[inline]
fn estimated_velocity(
    previous: &ReferenceSample,
    current: &ReferenceSample,
    d: f64,
    dt: f64,
) -> Vector2<f64> {
    let (s, c) = current.sin_cos;
    pseudoinverse_sc(s, c, d) * ((current.q - previous.q) / dt)
}

/// A sliding window over a [`ReferenceStream`], at step k.
#[derive(Debug, Clone)]
pub(crate) struct ReferenceWindow {
    stream: ReferenceStream,
    /// d [m].
    offset: f64,
    /// Δt [s].
    dt: f64,
    /// Sample k.
    current: ReferenceSample,
    /// Sample k + 1.
    next: ReferenceSample,
    /// v̂_r(k−1).
    v_hat_previous: Vector2<f64>,
    /// v̂_r(k).
    v_hat_current: Vector2<f64>,
    /// v̂_r(k+1).
    v_hat_next: Vector2<f64>,
}

impl ReferenceWindow {
    /// The window at k = 0; `offset` is d [m], `dt` is Δt [s].
    pub(crate) fn start(mut stream: ReferenceStream, offset: f64, dt: f64) -> Self {
        let current = stream.next_sample();
        let next = stream.next_sample();
        Self {
            stream,
            offset,
            dt,
            // v̂_r(k) = ν_r(0) for k ≤ 0 (docs/model.md §6).
            v_hat_previous: current.nu,
            v_hat_current: current.nu,
            v_hat_next: estimated_velocity(&current, &next, offset, dt),
            current,
            next,
        }
    }

    /// Sample k.
    #[inline(always)]
    pub(crate) fn current(&self) -> &ReferenceSample {
        &self.current
    }

    /// The feedforward's (now, previous) pair: (v̂_r(k+1), v̂_r(k)) with
    /// `lookahead`, else (v̂_r(k), v̂_r(k−1)) (docs/model.md §6, Eq. 4).
    #[inline(always)]
    pub(crate) fn feedforward_velocities(&self, lookahead: bool) -> (Vector2<f64>, Vector2<f64>) {
        if lookahead {
            (self.v_hat_next, self.v_hat_current)
        } else {
            (self.v_hat_current, self.v_hat_previous)
        }
    }

    /// Move to step k + 1.
    #[inline(always)]
    pub(crate) fn advance(&mut self) {
        let after_next = self.stream.next_sample();
        self.v_hat_previous = self.v_hat_current;
        self.v_hat_current = self.v_hat_next;
        self.v_hat_next = estimated_velocity(&self.next, &after_next, self.offset, self.dt);
        self.current = self.next;
        self.next = after_next;
    }
}
