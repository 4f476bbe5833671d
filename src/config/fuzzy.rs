//! `controller.fuzzy:` — the adaptive fuzzy compensator (SPEC §10).

use serde::{Deserialize, Serialize};

use super::check::Checker;

/// Largest rule count ℓⁿ accepted. Each step costs O(r·n); at 10⁵ rules a
/// 60 s run takes minutes, and no ablation of this stack needs more — a larger
/// count is almost surely a typo in `labels` or `inputs`.
pub const MAX_RULES: usize = 100_000;

/// A fuzzy input variable (SPEC §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FuzzyInput {
    /// e_x [m].
    EX,
    /// e_y [m].
    EY,
    /// e_θ [rad].
    ETheta,
    /// Error along the robot's heading, cos θ e_x + sin θ e_y [m].
    ELong,
    /// Error across the robot's heading, −sin θ e_x + cos θ e_y [m].
    ELat,
    /// ė_x [m/s].
    DeX,
    /// ė_y [m/s].
    DeY,
    /// ė_θ [rad/s].
    DeTheta,
}

impl FuzzyInput {
    /// Every input name, as written in YAML.
    pub const NAMES: [&'static str; 8] = [
        "e_x", "e_y", "e_theta", "e_long", "e_lat", "de_x", "de_y", "de_theta",
    ];
}

/// What the fuzzy output means (SPEC §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FuzzyOutput {
    /// τ_FZ = u (§III.B); default.
    #[default]
    Torque,
    /// τ_FZ = T_I u (§III.D, Fig. 7).
    Acceleration,
}

/// `controller.fuzzy:` section. Defaults are SPEC §10's and the paper's §V.B.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FuzzyConfig {
    /// Input variables, distinct; default [e_x, e_y, e_theta].
    pub inputs: Vec<FuzzyInput>,
    /// Labels ℓ per input, ≥ 1; rules r = ℓⁿ ≤ [`MAX_RULES`]; default 3.
    pub labels: usize,
    /// Clipping range E_j per input (same length as `inputs`), > 0; default 0.5 each.
    pub range: Option<Vec<f64>>,
    /// Output space; default `torque`.
    pub output: FuzzyOutput,
    /// Consequent learning rate η (Eqs. 20, 27), ≥ 0; default 0.1.
    pub eta: f64,
    /// Centre learning rate η_c (Eq. 39), ≥ 0; default 0 (fixed).
    pub eta_center: f64,
    /// Width learning rate η_wd (Eq. 48), ≥ 0; default 0 (fixed).
    pub eta_width: f64,
}

impl Default for FuzzyConfig {
    fn default() -> Self {
        Self {
            inputs: vec![FuzzyInput::EX, FuzzyInput::EY, FuzzyInput::ETheta],
            labels: 3,
            range: None,
            output: FuzzyOutput::Torque,
            eta: 0.1,
            eta_center: 0.0,
            eta_width: 0.0,
        }
    }
}

impl FuzzyConfig {
    /// The clipping ranges in force: `range`, or 0.5 per input.
    pub fn ranges(&self) -> Vec<f64> {
        self.range
            .clone()
            .unwrap_or_else(|| vec![0.5; self.inputs.len()])
    }

    /// r = ℓⁿ, or None when it overflows.
    pub fn rule_count(&self) -> Option<usize> {
        let n = u32::try_from(self.inputs.len()).ok()?;
        self.labels.checked_pow(n)
    }

    /// Check names, lengths, ranges and the rule count.
    pub fn validate(&self, c: &mut Checker) {
        if self.inputs.is_empty() {
            c.fail(
                "controller.fuzzy.inputs",
                format!(
                    "needs at least one input; allowed: {}",
                    FuzzyInput::NAMES.join(", ")
                ),
            );
        }
        for (i, input) in self.inputs.iter().enumerate() {
            if self.inputs[..i].contains(input) {
                c.fail(
                    format!("controller.fuzzy.inputs[{i}]"),
                    "appears twice; each input may be used once",
                );
            }
        }
        if self.labels == 0 {
            c.fail("controller.fuzzy.labels", "must be at least 1");
        }
        match self.rule_count() {
            Some(r) if r <= MAX_RULES => {}
            count => c.fail(
                "controller.fuzzy.labels",
                format!(
                    "{} labels on {} inputs give {} rules; at most {MAX_RULES} are allowed \
                     (each step costs rules x inputs; more would take minutes per run)",
                    self.labels,
                    self.inputs.len(),
                    count.map_or_else(|| "too many".to_string(), |r| r.to_string())
                ),
            ),
        }
        if let Some(range) = &self.range {
            if range.len() != self.inputs.len() {
                c.fail(
                    "controller.fuzzy.range",
                    format!(
                        "has {} entries but there are {} inputs; give one range per input",
                        range.len(),
                        self.inputs.len()
                    ),
                );
            }
            c.require_all_positive("controller.fuzzy.range", range);
        }
        c.require_non_negative("controller.fuzzy.eta", self.eta);
        c.require_non_negative("controller.fuzzy.eta_center", self.eta_center);
        c.require_non_negative("controller.fuzzy.eta_width", self.eta_width);
    }
}
