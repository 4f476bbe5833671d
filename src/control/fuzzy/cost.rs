//! What a step of the fuzzy term costs, for the shard cost model
//! ([`super::TERM`]'s `step_cost`), in picoseconds on one core of the
//! reference machine (release build).
//!
//! Where the numbers come from:
//! - `cargo bench --bench fuzzy_step` (docs/performance.md): the loop with
//!   model feedforward + PD runs at 7.96 M steps/s, i.e. 125.6 ns per step;
//!   with the fuzzy term and 27 / 125 / 343 rules (3 inputs) at 3.85 / 2.65 /
//!   1.89 M steps/s, i.e. 259.7 / 377.4 / 529.1 ns. The term therefore costs
//!   134.1 / 251.8 / 403.5 ns. That is not a straight line in the rule count
//!   (1.20 ns per rule from 27 to 125, 0.70 ns from 125 to 343), so the model
//!   interpolates linearly between the measured points, extends the first
//!   segment down to r = 0 (101.7 ns: the fixed part) and the last one beyond
//!   343. With centres and widths learning (27 rules) the loop runs at
//!   2.20 M steps/s, 454.5 ns: the term costs 328.9 ns.
//! - `scripts/shard_costs.sh`: with centres and widths learning, 125 rules
//!   cost 3.9 times what 27 rules cost (over the loop), i.e. 1,291 ns at the
//!   bench's scale: 9.8 ns per added rule.

use crate::config::RunConfig;
use crate::control::term::piecewise_linear;

/// Fixed antecedents at 3 inputs: (rules, cost per step) at the measured
/// points, with the fixed part at 0 rules.
const POINTS: [(u64, u64); 4] = [(0, 101_670), (27, 134_100), (125, 251_800), (343, 403_500)];
/// Fixed antecedents: per rule beyond the last point.
const RULE_PS: u64 = 696;
/// Centres and widths learning, at 3 inputs: (rules, cost per step), the
/// same fixed part at 0 rules.
const LEARNING_POINTS: [(u64, u64); 3] = [(0, 101_670), (27, 328_900), (125, 1_291_000)];
/// Centres and widths learning: per rule beyond the last point.
const LEARNING_RULE_PS: u64 = 9_800;

/// Expected cost of one step of the term [ps], 0 when it is off.
pub(super) fn step_cost(config: &RunConfig) -> u64 {
    match &config.controller.fuzzy {
        None => 0,
        Some(f) => fuzzy_step_cost(
            (f.labels as u64).saturating_pow(f.inputs.len() as u32),
            f.inputs.len() as u32,
            f.eta_center > 0.0 || f.eta_width > 0.0,
        ),
    }
}

/// Cost of a step of a term of `rules` rules on `inputs` inputs [ps]:
/// measured at 3 inputs; every rule's work is a product (or a sum of
/// squares) over the n inputs, so the part above the fixed one scales with
/// n/3.
pub(crate) fn fuzzy_step_cost(rules: u64, inputs: u32, learns_antecedents: bool) -> u64 {
    let fixed = POINTS[0].1;
    let at_three_inputs = if learns_antecedents {
        piecewise_linear(&LEARNING_POINTS, LEARNING_RULE_PS, rules)
    } else {
        piecewise_linear(&POINTS, RULE_PS, rules)
    };
    let inputs = u64::from(inputs.max(1));
    fixed.saturating_add((at_three_inputs - fixed).saturating_mul(inputs) / 3)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FuzzyConfig;

    #[test]
    fn interpolates_between_measured_points_and_scales_with_inputs() {
        // Halfway between 27 and 125 rules: (134.1 + 251.8) / 2 = 192.95 ns.
        assert_eq!(fuzzy_step_cost(76, 3, false), 192_950);
        // Beyond 343: 403.5 + (1000 − 343) · 0.696 = 860.772 ns.
        assert_eq!(fuzzy_step_cost(1000, 3, false), 860_772);
        // Below 27 on the first segment: 101.67 + 1 · (134.1 − 101.67) / 27.
        assert_eq!(fuzzy_step_cost(1, 3, false), 101_670 + 32_430 / 27);
        // Six inputs, 27 rules: the part above the fixed 101.67 ns doubles.
        assert_eq!(fuzzy_step_cost(27, 6, false), 101_670 + 2 * 32_430);
        // Learning: 328.9 ns at 27 rules; at one input a third of the part
        // above the fixed one; halfway to 125 rules (1,291 ns): 809.95 ns;
        // beyond: 9.8 ns per rule.
        assert_eq!(fuzzy_step_cost(27, 3, true), 328_900);
        assert_eq!(
            fuzzy_step_cost(27, 1, true),
            101_670 + (328_900 - 101_670) / 3
        );
        assert_eq!(fuzzy_step_cost(76, 3, true), 809_950);
        assert_eq!(fuzzy_step_cost(225, 3, true), 1_291_000 + 100 * 9_800);
    }

    #[test]
    fn reproduces_the_bench_rates_it_is_taken_from() {
        // fuzzy_step bench: 259.7 / 377.4 / 529.1 ns with the 125.6 ns
        // loop of model feedforward + PD, within 0.5 %.
        for (rules, ns) in [(27u64, 259.7), (125, 377.4), (343, 529.1)] {
            let model = (125_600 + fuzzy_step_cost(rules, 3, false)) as f64 / 1e3;
            assert!(
                (model / ns - 1.0).abs() < 0.005,
                "{rules} rules: {model} vs {ns}"
            );
        }
        // Learning centres and widths, 27 rules: 2.20 M steps/s = 454.5 ns.
        let model = (125_600 + fuzzy_step_cost(27, 3, true)) as f64 / 1e3;
        assert!((model / 454.5 - 1.0).abs() < 0.005, "{model}");
    }

    #[test]
    fn rules_and_learning_antecedents_make_a_step_dearer_in_that_order() {
        let with = |labels: usize, eta_center: f64| {
            let mut config = RunConfig::default();
            config.controller.fuzzy = Some(FuzzyConfig {
                labels,
                eta_center,
                ..FuzzyConfig::default()
            });
            step_cost(&config)
        };
        assert_eq!(step_cost(&RunConfig::default()), 0);
        assert!(0 < with(3, 0.0));
        assert!(with(3, 0.0) < with(5, 0.0));
        assert!(with(3, 0.0) < with(3, 0.1));
        assert!(with(5, 0.0) < with(5, 0.1));
        assert_eq!(with(3, 0.0), 134_100);
    }
}
