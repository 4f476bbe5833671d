//! `controller.fuzzy:` — the adaptive fuzzy compensator (docs/model.md §10).

use serde::{Deserialize, Serialize};

use super::check::Checker;

/// Largest rule count ℓⁿ accepted. Each step costs O(r·n), measured at about
/// 1 ns per rule with fixed antecedents and 12 ns when they learn, so at 10⁵
/// rules one 60 s run takes 0.3–4 s and a batch of hundreds takes minutes to
/// hours. No ablation of this stack needs more rules; a larger count is almost
/// surely a typo in `labels` or `inputs`.
pub(crate) const MAX_RULES: usize = 100_000;

/// A fuzzy input variable (docs/model.md §10).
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

/// What the fuzzy output means (docs/model.md §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FuzzyOutput {
    /// τ_FZ = u (§III.B); default.
    #[default]
    Torque,
    /// τ_FZ = T_I u (§III.D, Fig. 7).
    Acceleration,
}

/// The unit the fuzzy term measures lengths in (a reading of Eq. 23,
/// docs/model.md §10): s = 1, 100 or 1000 per metre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LengthUnit {
    /// Metres, s = 1; default.
    #[default]
    M,
    /// Centimetres, s = 100.
    Cm,
    /// Millimetres, s = 1000.
    Mm,
}

impl LengthUnit {
    /// s, the unit's count per metre.
    pub fn per_metre(self) -> f64 {
        match self {
            Self::M => 1.0,
            Self::Cm => 100.0,
            Self::Mm => 1000.0,
        }
    }

    /// Whether this is the default (metres): then it is left out of the
    /// resolved configuration's text, so run ids stay what they were.
    fn is_default(&self) -> bool {
        *self == Self::M
    }
}

/// The default power of Δt in G (Eq. 23 as printed).
pub const DEFAULT_JACOBIAN_DT: u32 = 2;

/// Whether `p` is the default power of Δt (then it is left out of the
/// resolved configuration's text, so run ids stay what they were).
fn is_default_jacobian_dt(p: &u32) -> bool {
    *p == DEFAULT_JACOBIAN_DT
}

fn default_jacobian_dt() -> u32 {
    DEFAULT_JACOBIAN_DT
}

/// `controller.fuzzy:` section. Defaults are docs/model.md §10's and the paper's §V.B.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FuzzyConfig {
    /// Input variables, distinct; default [e_x, e_y, e_theta].
    pub inputs: Vec<FuzzyInput>,
    /// Labels ℓ per input, ≥ 1; rules r = ℓⁿ ≤ `MAX_RULES` (100 000); default 3.
    pub labels: usize,
    /// Clipping range E_j per input (same length as `inputs`), > 0; default 0.5 each.
    pub range: Option<Vec<f64>>,
    /// Output space; default `torque`.
    pub output: FuzzyOutput,
    /// Consequent learning rate η (Eqs. 20, 27; it absorbs 1/(m r), Eq. 23), ≥ 0;
    /// default 0.1 (paper §V.B). The output Jacobian carries Δt², so on the
    /// default robot 0.1 barely acts; ~150 is needed with torque output (README).
    pub eta: f64,
    /// Centre learning rate η_c (Eq. 39), ≥ 0; default 0 (fixed).
    pub eta_center: f64,
    /// Width learning rate η_wd (Eq. 48), ≥ 0; default 0 (fixed).
    pub eta_width: f64,
    /// p, the power of Δt in the output Jacobian G (Eq. 23): 2 (default,
    /// the paper's Δt², the product Δt·Δt), 1 (one Euler step of ∂q̇/∂τ:
    /// Δt·M⁻¹B) or 0 (no Δt).
    #[serde(
        default = "default_jacobian_dt",
        skip_serializing_if = "is_default_jacobian_dt"
    )]
    pub jacobian_dt: u32,
    /// The unit of the term's lengths; default `m`. In `cm` or `mm` the
    /// length inputs (e_x, e_y, e_long, e_lat, de_x, de_y) are multiplied
    /// by s = 100 or 1000 before clipping (so their `range` is in that
    /// unit), and the position errors and G's position rows of the learning
    /// signal by s; heading inputs, the heading row and the output are
    /// unchanged (docs/model.md §10).
    #[serde(skip_serializing_if = "LengthUnit::is_default")]
    pub length_unit: LengthUnit,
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
            jacobian_dt: DEFAULT_JACOBIAN_DT,
            length_unit: LengthUnit::M,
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
    pub(crate) fn validate(&self, c: &mut Checker) {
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
                     (each step costs rules x inputs: a run at the limit takes seconds, a batch of them hours)",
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
        if self.jacobian_dt > 2 {
            c.fail(
                "controller.fuzzy.jacobian_dt",
                format!(
                    "must be 2, 1 or 0 (the power of Δt in the output Jacobian of Eq. 23); got {}",
                    self.jacobian_dt
                ),
            );
        }
    }

    /// Δt^p of G for time step `dt` [s]: Δt·Δt for p = 2 (as Eq. 23 is
    /// printed), Δt for p = 1, 1 for p = 0.
    pub fn jacobian_scale(&self, dt: f64) -> f64 {
        match self.jacobian_dt {
            0 => 1.0,
            1 => dt,
            _ => dt * dt,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::config::{FuzzyInput, FuzzyOutput, RunConfig};

    /// The problems of a `controller.fuzzy` section, as (key path, message).
    fn problems(fuzzy: &str) -> Vec<(String, String)> {
        let text = format!("controller:\n  pd: {{}}\n  fuzzy: {fuzzy}\n");
        match RunConfig::from_yaml_str(&text, "test.yaml") {
            Ok(_) => Vec::new(),
            Err(e) => e
                .problems
                .into_iter()
                .map(|p| (p.path, p.message))
                .collect(),
        }
    }

    fn assert_refused(fuzzy: &str, path: &str, says: &str) {
        let found = problems(fuzzy);
        assert!(
            found.iter().any(|(p, m)| p == path && m.contains(says)),
            "{fuzzy}: expected {path} saying {says:?}, got {found:?}"
        );
    }

    #[test]
    fn readings_of_eq_23_default_to_the_printed_one_and_stay_out_of_the_text() {
        let cfg = RunConfig::from_yaml_str("controller:\n  fuzzy: {}\n", "t.yaml").unwrap();
        let fz = cfg.into_inner().controller.fuzzy.unwrap();
        assert_eq!((fz.jacobian_dt, fz.length_unit), (2, super::LengthUnit::M));
        let json = serde_json::to_string(&fz).unwrap();
        assert!(
            !json.contains("jacobian_dt") && !json.contains("length_unit"),
            "{json}"
        );
        let cfg = RunConfig::from_yaml_str(
            "controller:\n  fuzzy: {jacobian_dt: 1, length_unit: cm}\n",
            "t.yaml",
        )
        .unwrap();
        let fz = cfg.into_inner().controller.fuzzy.unwrap();
        assert_eq!((fz.jacobian_dt, fz.length_unit), (1, super::LengthUnit::Cm));
        let json = serde_json::to_string(&fz).unwrap();
        assert!(json.contains(r#""jacobian_dt":1"#) && json.contains(r#""length_unit":"cm""#));
        assert_eq!(
            (fz.jacobian_scale(0.02), fz.length_unit.per_metre()),
            (0.02, 100.0)
        );
        assert_refused(
            "{jacobian_dt: 3}",
            "controller.fuzzy.jacobian_dt",
            "must be 2, 1 or 0",
        );
        assert_refused("{length_unit: km}", "controller.fuzzy.length_unit", "");
    }

    #[test]
    fn empty_section_means_on_with_defaults() {
        let cfg = RunConfig::from_yaml_str("controller:\n  fuzzy: {}\n", "t.yaml").unwrap();
        let fz = cfg.into_inner().controller.fuzzy.unwrap();
        assert_eq!(
            fz.inputs,
            [FuzzyInput::EX, FuzzyInput::EY, FuzzyInput::ETheta]
        );
        assert_eq!(
            (fz.labels, fz.eta, fz.eta_center, fz.eta_width),
            (3, 0.1, 0.0, 0.0)
        );
        assert_eq!(fz.output, FuzzyOutput::Torque);
        // Resolved: the implicit ranges are written out.
        assert_eq!(fz.range, Some(vec![0.5; 3]));
        assert_eq!(fz.rule_count(), Some(27));
    }

    #[test]
    fn absent_or_null_section_means_off() {
        for text in ["controller: {}\n", "controller:\n  fuzzy: null\n"] {
            let cfg = RunConfig::from_yaml_str(text, "t.yaml").unwrap();
            assert!(cfg.controller.fuzzy.is_none());
        }
    }

    #[test]
    fn every_input_name_parses() {
        let names = FuzzyInput::NAMES.join(", ");
        assert!(problems(&format!("{{inputs: [{names}], labels: 2}}")).is_empty());
    }

    #[test]
    fn duplicate_input_is_refused() {
        assert_refused(
            "{inputs: [e_x, e_y, e_x]}",
            "controller.fuzzy.inputs[2]",
            "appears twice",
        );
    }

    #[test]
    fn unknown_input_is_refused_with_the_allowed_names() {
        assert_refused(
            "{inputs: [e_x, e_z]}",
            "controller.fuzzy.inputs[1]",
            "e_long",
        );
    }

    #[test]
    fn no_inputs_is_refused() {
        assert_refused("{inputs: []}", "controller.fuzzy.inputs", "at least one");
    }

    #[test]
    fn range_of_the_wrong_length_is_refused() {
        assert_refused(
            "{range: [0.5, 0.5]}",
            "controller.fuzzy.range",
            "one range per input",
        );
    }

    #[test]
    fn non_positive_range_is_refused() {
        assert_refused(
            "{range: [0.5, 0.0, 0.5]}",
            "controller.fuzzy.range[1]",
            "> 0",
        );
        assert_refused(
            "{range: [0.5, 0.5, -1]}",
            "controller.fuzzy.range[2]",
            "> 0",
        );
    }

    #[test]
    fn zero_labels_is_refused() {
        assert_refused("{labels: 0}", "controller.fuzzy.labels", "at least 1");
    }

    #[test]
    fn too_many_rules_is_refused_with_the_limit() {
        // 10⁶ rules: over MAX_RULES = 10⁵.
        assert_refused(
            "{inputs: [e_x, e_y, e_theta, de_x, de_y, de_theta], labels: 10}",
            "controller.fuzzy.labels",
            "at most 100000",
        );
        // ℓⁿ overflowing usize is reported, not a panic.
        assert_refused(
            &format!(
                "{{inputs: [{}], labels: 1000000000}}",
                FuzzyInput::NAMES.join(", ")
            ),
            "controller.fuzzy.labels",
            "too many",
        );
    }

    #[test]
    fn negative_learning_rates_are_refused() {
        assert_refused("{eta: -0.1}", "controller.fuzzy.eta", ">= 0");
        assert_refused("{eta_center: -1}", "controller.fuzzy.eta_center", ">= 0");
        assert_refused("{eta_width: -1}", "controller.fuzzy.eta_width", ">= 0");
    }

    #[test]
    fn a_section_built_in_code_is_refused_by_validation_with_its_key_paths() {
        // Nothing downstream checks again (the fuzzy term is built from a
        // ValidRunConfig only), so validation must find these.
        let mut config = RunConfig::default();
        config.controller.fuzzy = Some(super::FuzzyConfig {
            labels: 0,
            range: Some(vec![0.5, -1.0, 0.5]),
            ..super::FuzzyConfig::default()
        });
        let issues = config.validate().unwrap_err();
        let paths: Vec<_> = issues.iter().map(|i| i.path.as_str()).collect();
        assert!(paths.contains(&"controller.fuzzy.labels"), "{paths:?}");
        assert!(paths.contains(&"controller.fuzzy.range[1]"), "{paths:?}");
    }

    #[test]
    fn a_nominal_mass_to_inertia_ratio_that_overflows_is_refused_with_the_fuzzy_term() {
        // m̂ and Î are each finite and > 0, but ρ = m̂/Î of Eq. 23 is not finite.
        let text = "robot: {model: consistent, mass: 1.0e300, inertia: 1.0e-10, offset: 0.0}\n";
        assert!(
            RunConfig::from_yaml_str(text, "t.yaml").is_ok(),
            "fine without the term"
        );
        let with_fuzzy = format!("{text}controller: {{fuzzy: {{}}}}\n");
        let err = RunConfig::from_yaml_str(&with_fuzzy, "t.yaml").unwrap_err();
        assert_eq!(err.problems.len(), 1, "{err}");
        assert_eq!(err.problems[0].path, "controller.nominal");
        assert!(err.problems[0].message.contains("m/I"), "{err}");
    }

    #[test]
    fn unknown_key_is_refused() {
        assert_refused("{etta: 0.1}", "controller.fuzzy.etta", "unknown field");
    }
}
