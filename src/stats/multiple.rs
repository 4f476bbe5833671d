//! Adjusted p-values for a family of tests: Holm's step-down method (the
//! family-wise error rate) and Benjamini–Hochberg's step-up method (the
//! false discovery rate).
//!
//! The definitions are R's `p.adjust` (and statsmodels' `multipletests`),
//! with m the number of p-values present and p₍₁₎ ≤ … ≤ p₍ₘ₎ sorted:
//! - Holm: p̃₍ᵢ₎ = min(1, max_{j ≤ i} (m − j + 1) p₍ⱼ₎);
//! - BH: p̃₍ᵢ₎ = min(1, min_{j ≥ i} (m / j) p₍ⱼ₎).
//!
//! Both are monotone in the raw p-values (a smaller raw p never gets a
//! larger adjusted one), never below the raw p, capped at 1, and returned in
//! the input order. Tied raw p-values get equal adjusted values.

use serde::{Deserialize, Serialize};

use super::StatsError;

/// How the p-values of a family of comparisons are adjusted before a verdict
/// compares them with α. Written `holm`, `bh` or `none` in the YAML; the
/// default is `holm`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Correction {
    /// Holm's step-down method: controls the probability of any false
    /// rejection in the family (family-wise error rate) at α, under any
    /// dependence between the tests. Uniformly more powerful than Bonferroni.
    #[default]
    Holm,
    /// Benjamini–Hochberg: controls the expected fraction of false rejections
    /// among the rejections (false discovery rate) at α, for independent or
    /// positively dependent tests (PRDS; Benjamini & Yekutieli 2001).
    Bh,
    /// No adjustment: each p-value is compared with α on its own, and with m
    /// tests about α·m of the true null hypotheses are rejected by chance.
    None,
}

impl Correction {
    /// The name used in the YAML and in reports: `holm`, `bh` or `none`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Holm => "holm",
            Self::Bh => "bh",
            Self::None => "none",
        }
    }
}

/// Adjusted p-values of one family, from [`adjust_p_values`].
#[derive(Debug, Clone, PartialEq)]
pub struct AdjustedPValues {
    /// The method used.
    pub correction: Correction,
    /// m: the number of p-values present (the `Some`s), the family size a
    /// report states.
    pub family_size: usize,
    /// Adjusted p-values in the input order, in [0, 1]; `None` where the
    /// input was `None`.
    pub adjusted: Vec<Option<f64>>,
}

/// Adjusts the p-values of a family of tests with `correction`.
///
/// `None` stands for a comparison that has no p-value (e.g. too few pairs):
/// it stays `None` and is left out of the family, so m counts the `Some`s
/// only (as R's `p.adjust` does with `NA`, its default `n = length(p[!is.na(p)])`).
/// A NaN or a value outside [0, 1] is an error naming its position: a
/// missing p-value must be `None`, never NaN.
///
/// Holm's adjusted p-values control the family-wise error rate at α for
/// any dependence between the tests; BH's control the false discovery rate
/// for independent or positively dependent tests. With m tests, Holm's
/// smallest adjusted p is m · p₍₁₎: a rejection at α needs a raw p below
/// α/m (36 tests at α = 0.05: p < 0.00139, which a two-sided exact signed-rank
/// test reaches from n = 11 pairs, 2/2¹¹ = 0.00098).
///
/// ```
/// use neurointerface::stats::{Correction, adjust_p_values};
/// let adj = adjust_p_values(&[Some(0.01), None, Some(0.04)], Correction::Holm).unwrap();
/// assert_eq!(adj.family_size, 2);
/// assert_eq!(adj.adjusted, vec![Some(0.02), None, Some(0.04)]);
/// ```
pub fn adjust_p_values(
    p_values: &[Option<f64>],
    correction: Correction,
) -> Result<AdjustedPValues, StatsError> {
    if let Some((index, value)) = p_values
        .iter()
        .enumerate()
        .find_map(|(i, p)| p.filter(|p| !(0.0..=1.0).contains(p)).map(|p| (i, p)))
    {
        return Err(StatsError::PValue { index, value });
    }
    // (position in the input, raw p) of the p-values present, ascending in p;
    // the sort is stable, so ties keep their input order.
    let mut present: Vec<(usize, f64)> = p_values
        .iter()
        .enumerate()
        .filter_map(|(i, p)| p.map(|p| (i, p)))
        .collect();
    present.sort_by(|a, b| a.1.total_cmp(&b.1));
    let m = present.len();
    let mut adjusted = vec![None; p_values.len()];
    match correction {
        Correction::None => {
            for &(i, p) in &present {
                adjusted[i] = Some(p);
            }
        }
        Correction::Holm => {
            let mut running_max = 0.0f64;
            for (rank, &(i, p)) in present.iter().enumerate() {
                // rank is j − 1 (0-based): multiplier m − j + 1 = m − rank.
                running_max = running_max.max(((m - rank) as f64 * p).min(1.0));
                adjusted[i] = Some(running_max);
            }
        }
        Correction::Bh => {
            let mut running_min = 1.0f64;
            for (rank, &(i, p)) in present.iter().enumerate().rev() {
                // rank is j − 1: multiplier m / j, computed as R does (n / i * p).
                running_min = running_min.min(m as f64 / (rank + 1) as f64 * p);
                adjusted[i] = Some(running_min);
            }
        }
    }
    Ok(AdjustedPValues {
        correction,
        family_size: m,
        adjusted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn adjust(p: &[f64], correction: Correction) -> Vec<f64> {
        let some: Vec<Option<f64>> = p.iter().map(|&p| Some(p)).collect();
        adjust_p_values(&some, correction)
            .unwrap()
            .adjusted
            .into_iter()
            .map(Option::unwrap)
            .collect()
    }

    fn assert_close(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 1e-15, "got {got:?}, want {want:?}");
        }
    }

    /// Six p-values with a tie (0.04 twice), not sorted.
    const SIX: [f64; 6] = [0.01, 0.04, 0.03, 0.04, 0.20, 0.005];

    #[test]
    fn holm_by_hand_with_a_tie() {
        // Sorted: 0.005, 0.01, 0.03, 0.04, 0.04, 0.20 with multipliers
        // 6, 5, 4, 3, 2, 1: 0.03, 0.05, 0.12, 0.12, 0.08, 0.20; running
        // maximum 0.03, 0.05, 0.12, 0.12, 0.12, 0.20. Back in input order:
        // R 4.2.2 p.adjust(p, "holm") and statsmodels 0.15 multipletests(p,
        // method="holm") both give 0.05 0.12 0.12 0.12 0.2 0.03.
        assert_close(
            &adjust(&SIX, Correction::Holm),
            &[0.05, 0.12, 0.12, 0.12, 0.20, 0.03],
        );
    }

    #[test]
    fn bh_by_hand_with_a_tie() {
        // From the largest: 6/6·0.20 = 0.2, 6/5·0.04 = 0.048, 6/4·0.04 =
        // 0.06 → 0.048, 6/3·0.03 = 0.06 → 0.048, 6/2·0.01 = 0.03, 6/1·0.005 =
        // 0.03. R p.adjust(p, "BH") and multipletests(p, method="fdr_bh"):
        // 0.03 0.048 0.048 0.048 0.2 0.03.
        assert_close(
            &adjust(&SIX, Correction::Bh),
            &[0.03, 0.048, 0.048, 0.048, 0.20, 0.03],
        );
    }

    #[test]
    fn missing_p_values_are_left_out_of_the_family() {
        // m = 4, not 5. R: p.adjust(c(0.02, NA, 0.5, 0.001, 0.02), "holm") →
        // 0.06 NA 0.5 0.004 0.06; "BH" → 0.02666666666666666 NA 0.5 0.004
        // 0.02666666666666666. By hand (Holm): sorted 0.001, 0.02, 0.02, 0.5
        // × 4, 3, 2, 1 = 0.004, 0.06, 0.04, 0.5 → 0.004, 0.06, 0.06, 0.5.
        // (BH): 0.5; 4/3·0.02 = 0.02667; 4/2·0.02 = 0.04 → 0.02667; 4·0.001.
        let p = [Some(0.02), None, Some(0.5), Some(0.001), Some(0.02)];
        let holm = adjust_p_values(&p, Correction::Holm).unwrap();
        assert_eq!(holm.family_size, 4);
        assert_eq!(holm.adjusted[1], None);
        let got: Vec<f64> = holm.adjusted.iter().flatten().copied().collect();
        assert_close(&got, &[0.06, 0.5, 0.004, 0.06]);
        let bh = adjust_p_values(&p, Correction::Bh).unwrap();
        assert_eq!(bh.adjusted[1], None);
        let got: Vec<f64> = bh.adjusted.iter().flatten().copied().collect();
        let third = 0.026_666_666_666_666_665;
        assert_close(&got, &[third, 0.5, 0.004, third]);
        let none = adjust_p_values(&p, Correction::None).unwrap();
        assert_eq!(none.adjusted, p.to_vec());
    }

    #[test]
    fn capped_at_one_and_never_below_the_raw_p() {
        // R: p.adjust(c(0.9, 0.8, 0.7, 0.95), "holm") → 1 1 1 1 (4·0.7 = 2.8
        // capped); "BH" → 0.95 0.95 0.95 0.95.
        let p = [0.9, 0.8, 0.7, 0.95];
        assert_eq!(adjust(&p, Correction::Holm), vec![1.0; 4]);
        assert_close(&adjust(&p, Correction::Bh), &[0.95; 4]);
        // Five p-values of which m·p exceeds 1 only for some.
        let p = [0.3, 0.001, 0.02, 0.6, 0.01];
        for c in [Correction::Holm, Correction::Bh, Correction::None] {
            let adj = adjust(&p, c);
            for (a, raw) in adj.iter().zip(&p) {
                assert!(*a >= *raw && *a <= 1.0, "{c:?}: {adj:?}");
            }
        }
        // Holm: 5·0.001, 4·0.01, 3·0.02, 2·0.3, 1·0.6 = 0.005 0.04 0.06 0.6 0.6.
        assert_close(
            &adjust(&p, Correction::Holm),
            &[0.6, 0.005, 0.06, 0.6, 0.04],
        );
    }

    #[test]
    fn monotone_in_the_raw_p_values() {
        // Adjusted values keep the order of the raw ones, for a scrambled
        // family with repeated values.
        let p = [0.04, 0.0001, 0.5, 0.04, 0.012, 0.3, 0.0001, 0.049, 0.9, 0.2];
        for c in [Correction::Holm, Correction::Bh] {
            let adj = adjust(&p, c);
            for i in 0..p.len() {
                for j in 0..p.len() {
                    if p[i] < p[j] {
                        assert!(adj[i] <= adj[j], "{c:?}: {adj:?}");
                    }
                    if p[i] == p[j] {
                        assert_eq!(adj[i], adj[j], "{c:?}: {adj:?}");
                    }
                }
            }
        }
        // BH never exceeds Holm (m/j ≤ m − j + 1 for 1 ≤ j ≤ m).
        let (holm, bh) = (adjust(&p, Correction::Holm), adjust(&p, Correction::Bh));
        assert!(holm.iter().zip(&bh).all(|(h, b)| b <= h));
    }

    #[test]
    fn one_test_and_no_test() {
        assert_eq!(adjust(&[0.03], Correction::Holm), vec![0.03]);
        assert_eq!(adjust(&[0.03], Correction::Bh), vec![0.03]);
        let empty = adjust_p_values(&[], Correction::Holm).unwrap();
        assert_eq!((empty.family_size, empty.adjusted.len()), (0, 0));
        let all_missing = adjust_p_values(&[None, None], Correction::Bh).unwrap();
        assert_eq!(all_missing.family_size, 0);
        assert_eq!(all_missing.adjusted, vec![None, None]);
    }

    #[test]
    fn bad_p_values_are_refused_with_their_position() {
        assert_eq!(
            adjust_p_values(&[Some(0.1), Some(1.5)], Correction::Holm),
            Err(StatsError::PValue {
                index: 1,
                value: 1.5
            })
        );
        assert!(matches!(
            adjust_p_values(&[None, Some(f64::NAN)], Correction::None),
            Err(StatsError::PValue { index: 1, .. })
        ));
        assert!(matches!(
            adjust_p_values(&[Some(-0.0), Some(-1e-300)], Correction::Bh),
            Err(StatsError::PValue { index: 1, .. })
        ));
    }

    #[test]
    fn yaml_names() {
        let parse = |s: &str| serde_yaml_ng::from_str::<Correction>(s);
        assert_eq!(parse("holm").unwrap(), Correction::Holm);
        assert_eq!(parse("bh").unwrap(), Correction::Bh);
        assert_eq!(parse("none").unwrap(), Correction::None);
        assert!(parse("bonferroni").is_err());
        assert!(parse("Holm").is_err());
        assert_eq!(Correction::default(), Correction::Holm);
        for c in [Correction::Holm, Correction::Bh, Correction::None] {
            assert_eq!(serde_yaml_ng::to_string(&c).unwrap().trim(), c.name());
        }
    }
}
