//! Per-step rows of a run and where they go (docs/model.md §11 step 5): [`StepRow`],
//! its column table [`StepRow::COLUMNS`], and the [`Recorder`] the loop
//! sends each row to (`()` records nothing, `Vec<StepRow>` everything).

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

/// One f64 column of a trajectory: its name (in Parquet), its unit, and
/// where its value is in a [`StepRow`]. (`k`, the one integer column, comes
/// first and is not in the table.)
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryColumn {
    /// Column name.
    pub name: &'static str,
    /// SI unit (`s`, `m`, `rad`, `m/s`, `rad/s`, `N m`, `kg`).
    pub unit: &'static str,
    /// The value in a row.
    pub get: fn(&StepRow) -> f64,
}

impl StepRow {
    /// Every f64 column, in file order: the one place that pairs a column
    /// name with its unit and its field.
    pub const COLUMNS: [TrajectoryColumn; 23] = [
        TrajectoryColumn {
            name: "t",
            unit: "s",
            get: |r| r.t,
        },
        TrajectoryColumn {
            name: "x",
            unit: "m",
            get: |r| r.x,
        },
        TrajectoryColumn {
            name: "y",
            unit: "m",
            get: |r| r.y,
        },
        TrajectoryColumn {
            name: "theta",
            unit: "rad",
            get: |r| r.theta,
        },
        TrajectoryColumn {
            name: "v",
            unit: "m/s",
            get: |r| r.v,
        },
        TrajectoryColumn {
            name: "omega",
            unit: "rad/s",
            get: |r| r.omega,
        },
        TrajectoryColumn {
            name: "x_ref",
            unit: "m",
            get: |r| r.x_ref,
        },
        TrajectoryColumn {
            name: "y_ref",
            unit: "m",
            get: |r| r.y_ref,
        },
        TrajectoryColumn {
            name: "theta_ref",
            unit: "rad",
            get: |r| r.theta_ref,
        },
        TrajectoryColumn {
            name: "v_ref",
            unit: "m/s",
            get: |r| r.v_ref,
        },
        TrajectoryColumn {
            name: "omega_ref",
            unit: "rad/s",
            get: |r| r.omega_ref,
        },
        TrajectoryColumn {
            name: "e_x",
            unit: "m",
            get: |r| r.e_x,
        },
        TrajectoryColumn {
            name: "e_y",
            unit: "m",
            get: |r| r.e_y,
        },
        TrajectoryColumn {
            name: "e_theta",
            unit: "rad",
            get: |r| r.e_theta,
        },
        TrajectoryColumn {
            name: "tau_r",
            unit: "N m",
            get: |r| r.tau_r,
        },
        TrajectoryColumn {
            name: "tau_l",
            unit: "N m",
            get: |r| r.tau_l,
        },
        TrajectoryColumn {
            name: "tau_ff_r",
            unit: "N m",
            get: |r| r.tau_ff_r,
        },
        TrajectoryColumn {
            name: "tau_ff_l",
            unit: "N m",
            get: |r| r.tau_ff_l,
        },
        TrajectoryColumn {
            name: "tau_pd_r",
            unit: "N m",
            get: |r| r.tau_pd_r,
        },
        TrajectoryColumn {
            name: "tau_pd_l",
            unit: "N m",
            get: |r| r.tau_pd_l,
        },
        TrajectoryColumn {
            name: "tau_fz_r",
            unit: "N m",
            get: |r| r.tau_fz_r,
        },
        TrajectoryColumn {
            name: "tau_fz_l",
            unit: "N m",
            get: |r| r.tau_fz_l,
        },
        TrajectoryColumn {
            name: "mass",
            unit: "kg",
            get: |r| r.mass,
        },
    ];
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_column_table_has_one_unique_row_per_float_field() {
        let names: Vec<&str> = StepRow::COLUMNS.iter().map(|c| c.name).collect();
        assert_eq!(
            names,
            [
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
            ]
        );
        // k and one f64 per column: nothing else in the struct.
        assert_eq!(
            std::mem::size_of::<StepRow>(),
            std::mem::size_of::<usize>() + StepRow::COLUMNS.len() * std::mem::size_of::<f64>()
        );
        // Each accessor reads its own field: give every field a different value.
        let row = StepRow {
            k: 7,
            t: 1.0,
            x: 2.0,
            y: 3.0,
            theta: 4.0,
            v: 5.0,
            omega: 6.0,
            x_ref: 7.0,
            y_ref: 8.0,
            theta_ref: 9.0,
            v_ref: 10.0,
            omega_ref: 11.0,
            e_x: 12.0,
            e_y: 13.0,
            e_theta: 14.0,
            tau_r: 15.0,
            tau_l: 16.0,
            tau_ff_r: 17.0,
            tau_ff_l: 18.0,
            tau_pd_r: 19.0,
            tau_pd_l: 20.0,
            tau_fz_r: 21.0,
            tau_fz_l: 22.0,
            mass: 23.0,
        };
        let values: Vec<f64> = StepRow::COLUMNS.iter().map(|c| (c.get)(&row)).collect();
        assert_eq!(values, (1..=23).map(f64::from).collect::<Vec<_>>());
    }

    #[test]
    fn units_follow_the_fields() {
        let unit = |name: &str| {
            StepRow::COLUMNS
                .iter()
                .find(|c| c.name == name)
                .unwrap()
                .unit
        };
        assert_eq!(
            [
                "t",
                "x",
                "theta_ref",
                "v",
                "omega_ref",
                "e_theta",
                "tau_fz_l",
                "mass"
            ]
            .map(unit),
            ["s", "m", "rad", "m/s", "rad/s", "rad", "N m", "kg"]
        );
    }
}
