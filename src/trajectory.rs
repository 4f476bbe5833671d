//! Per-step rows of a run and where they go (SPEC §11 step 5).

/// Everything recorded at step k: the state before the step, the reference,
/// the error and each torque term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepRow {
    /// Step index k.
    pub k: usize,
    /// t_k = kΔt [s].
    pub t: f64,
    /// x [m].
    pub x: f64,
    /// y [m].
    pub y: f64,
    /// θ [rad], continuous.
    pub theta: f64,
    /// v [m/s].
    pub v: f64,
    /// ω [rad/s].
    pub omega: f64,
    /// x_r [m].
    pub x_ref: f64,
    /// y_r [m].
    pub y_ref: f64,
    /// θ_r [rad], continuous.
    pub theta_ref: f64,
    /// v_r [m/s].
    pub v_ref: f64,
    /// ω_r [rad/s].
    pub omega_ref: f64,
    /// e_x [m].
    pub e_x: f64,
    /// e_y [m].
    pub e_y: f64,
    /// e_θ [rad], wrapped to (−π, π].
    pub e_theta: f64,
    /// Applied right-wheel torque (after saturation) [N m].
    pub tau_r: f64,
    /// Applied left-wheel torque (after saturation) [N m].
    pub tau_l: f64,
    /// Feedforward, right [N m].
    pub tau_ff_r: f64,
    /// Feedforward, left [N m].
    pub tau_ff_l: f64,
    /// PD, right [N m].
    pub tau_pd_r: f64,
    /// PD, left [N m].
    pub tau_pd_l: f64,
    /// Fuzzy, right [N m].
    pub tau_fz_r: f64,
    /// Fuzzy, left [N m].
    pub tau_fz_l: f64,
    /// The robot's true mass in force at this step [kg].
    pub mass: f64,
}

impl StepRow {
    /// Column names of the f64 fields, in [`StepRow::values`] order.
    pub const FLOAT_COLUMNS: [&'static str; 23] = [
        "t",
        "x",
        "y",
        "theta",
        "v",
        "omega",
        "x_ref",
        "y_ref",
        "theta_ref",
        "v_ref",
        "omega_ref",
        "e_x",
        "e_y",
        "e_theta",
        "tau_r",
        "tau_l",
        "tau_ff_r",
        "tau_ff_l",
        "tau_pd_r",
        "tau_pd_l",
        "tau_fz_r",
        "tau_fz_l",
        "mass",
    ];

    /// The f64 fields, in [`StepRow::FLOAT_COLUMNS`] order.
    pub fn values(&self) -> [f64; 23] {
        [
            self.t,
            self.x,
            self.y,
            self.theta,
            self.v,
            self.omega,
            self.x_ref,
            self.y_ref,
            self.theta_ref,
            self.v_ref,
            self.omega_ref,
            self.e_x,
            self.e_y,
            self.e_theta,
            self.tau_r,
            self.tau_l,
            self.tau_ff_r,
            self.tau_ff_l,
            self.tau_pd_r,
            self.tau_pd_l,
            self.tau_fz_r,
            self.tau_fz_l,
            self.mass,
        ]
    }
}

/// Receives each recorded row. `()` records nothing, at no cost.
pub trait Recorder {
    /// Called once before the loop with the number of steps planned.
    fn begin(&mut self, _steps: usize) {}
    /// Called once per step, in order.
    fn record(&mut self, row: &StepRow);
}

impl Recorder for () {
    #[inline]
    fn record(&mut self, _row: &StepRow) {}
}

impl Recorder for Vec<StepRow> {
    fn begin(&mut self, steps: usize) {
        self.reserve(steps);
    }

    #[inline]
    fn record(&mut self, row: &StepRow) {
        self.push(*row);
    }
}
