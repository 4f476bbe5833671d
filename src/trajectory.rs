//! Per-step rows of a run and where they go (docs/model.md §11 step 5): [`StepRow`],
//! its column table [`StepRow::COLUMNS`], and the [`Recorder`] the loop
//! sends each row to (`()` records nothing, `Vec<StepRow>` everything).

use crate::control::{TERM_COUNT, TERMS};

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
    /// Each term's torque [τ_r, τ_l] [N m], in the order of the stack's
    /// terms (feedforward, PD, fuzzy; zero for a term that is off). Their
    /// columns are `tau_ff_*`, `tau_pd_*`, `tau_fz_*`; [`StepRow::value`]
    /// reads one by its column name.
    pub terms: [[f64; 2]; TERM_COUNT],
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
    /// Where the value is in a row.
    field: Field,
}

/// Where a column's value is in a [`StepRow`].
#[derive(Debug, Clone, Copy)]
enum Field {
    /// A named field.
    Named(fn(&StepRow) -> f64),
    /// `terms[term][wheel]`.
    Term { term: usize, wheel: usize },
}

impl TrajectoryColumn {
    /// A column read from a named field.
    const fn named(name: &'static str, unit: &'static str, get: fn(&StepRow) -> f64) -> Self {
        Self {
            name,
            unit,
            field: Field::Named(get),
        }
    }

    /// The column's value in `row`.
    #[inline]
    pub fn value(&self, row: &StepRow) -> f64 {
        match self.field {
            Field::Named(get) => get(row),
            Field::Term { term, wheel } => row.terms[term][wheel],
        }
    }
}

/// The columns before the terms' torques, in file order.
const LEADING: [TrajectoryColumn; 16] = [
    TrajectoryColumn::named("t", "s", |r| r.t),
    TrajectoryColumn::named("x", "m", |r| r.x),
    TrajectoryColumn::named("y", "m", |r| r.y),
    TrajectoryColumn::named("theta", "rad", |r| r.theta),
    TrajectoryColumn::named("v", "m/s", |r| r.v),
    TrajectoryColumn::named("omega", "rad/s", |r| r.omega),
    TrajectoryColumn::named("x_ref", "m", |r| r.x_ref),
    TrajectoryColumn::named("y_ref", "m", |r| r.y_ref),
    TrajectoryColumn::named("theta_ref", "rad", |r| r.theta_ref),
    TrajectoryColumn::named("v_ref", "m/s", |r| r.v_ref),
    TrajectoryColumn::named("omega_ref", "rad/s", |r| r.omega_ref),
    TrajectoryColumn::named("e_x", "m", |r| r.e_x),
    TrajectoryColumn::named("e_y", "m", |r| r.e_y),
    TrajectoryColumn::named("e_theta", "rad", |r| r.e_theta),
    TrajectoryColumn::named("tau_r", "N m", |r| r.tau_r),
    TrajectoryColumn::named("tau_l", "N m", |r| r.tau_l),
];

/// The last column.
const MASS: TrajectoryColumn = TrajectoryColumn::named("mass", "kg", |r| r.mass);

/// Every column: [`LEADING`], each term's two torques (its names from
/// `control::TERMS`), then [`MASS`].
const fn all_columns() -> [TrajectoryColumn; COLUMN_COUNT] {
    let mut out = [MASS; COLUMN_COUNT];
    let mut i = 0;
    while i < LEADING.len() {
        out[i] = LEADING[i];
        i += 1;
    }
    let mut term = 0;
    while term < TERM_COUNT {
        let mut wheel = 0;
        while wheel < 2 {
            out[LEADING.len() + 2 * term + wheel] = TrajectoryColumn {
                name: TERMS[term].columns[wheel],
                unit: "N m",
                field: Field::Term { term, wheel },
            };
            wheel += 1;
        }
        term += 1;
    }
    out
}

/// How many f64 columns a trajectory has.
const COLUMN_COUNT: usize = 16 + 2 * TERM_COUNT + 1;

impl StepRow {
    /// Every f64 column, in file order: the one place that pairs a column
    /// name with its unit and its field.
    pub const COLUMNS: [TrajectoryColumn; COLUMN_COUNT] = all_columns();

    /// The value of the column named `column`, if there is one.
    pub fn value(&self, column: &str) -> Option<f64> {
        Self::COLUMNS
            .iter()
            .find(|c| c.name == column)
            .map(|c| c.value(self))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_column_table_has_one_unique_row_per_float_field() {
        let names: Vec<&str> = StepRow::COLUMNS.iter().map(|c| c.name).collect();
        // The state, reference, error and applied torque; the three terms
        // of docs/model.md §11 step 3 (a term added later follows them); mass.
        assert_eq!(
            names[..22],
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
            ]
        );
        assert_eq!(names.last(), Some(&"mass"));
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{names:?}");
        // k and one f64 per column: nothing else in the struct.
        assert_eq!(
            std::mem::size_of::<StepRow>(),
            std::mem::size_of::<usize>() + StepRow::COLUMNS.len() * std::mem::size_of::<f64>()
        );
        // Each accessor reads its own field: give every field a different value.
        let mut row = StepRow {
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
            ..StepRow::default()
        };
        for (i, term) in row.terms.iter_mut().enumerate() {
            *term = [(17 + 2 * i) as f64, (18 + 2 * i) as f64];
        }
        row.mass = (17 + 2 * TERM_COUNT) as f64;
        let values: Vec<f64> = StepRow::COLUMNS.iter().map(|c| c.value(&row)).collect();
        let expected: Vec<f64> = (1..=StepRow::COLUMNS.len()).map(|v| v as f64).collect();
        assert_eq!(values, expected);
        assert_eq!(row.value("tau_ff_r"), Some(17.0));
        assert_eq!(row.value("tau_pd_l"), Some(20.0));
        assert_eq!(row.value("tau_xx_r"), None);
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
