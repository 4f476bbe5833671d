//! Axis scales and the text of numbers on plots: when an axis is
//! logarithmic, where its ticks go, and how a tick or value is printed
//! (`1e7`, not `10000000.0`; `0.05`, `150`, `2.5e-4`).

/// A grid axis is logarithmic when its positive values span at least this
/// ratio (max / min ≥ 10: η = 30, 150, 600).
pub(crate) const AXIS_LOG_RATIO: f64 = 10.0;

/// A metric axis is logarithmic when its positive values span more than
/// this ratio (max / min > 100: one variant's 1.1 m next to the others'
/// 0.003 m would flatten them on a linear axis).
pub(crate) const METRIC_LOG_RATIO: f64 = 100.0;

/// How values map to positions along an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Scale {
    /// Position ∝ value.
    #[default]
    Linear,
    /// Position ∝ log₁₀ value (only positive values can be drawn).
    Log,
}

impl Scale {
    /// The position of `v` on the axis: `v`, or log₁₀ v (NaN for v ≤ 0,
    /// which a log axis cannot show).
    pub(crate) fn to_axis(self, v: f64) -> f64 {
        match self {
            Scale::Linear => v,
            Scale::Log if v > 0.0 => v.log10(),
            Scale::Log => f64::NAN,
        }
    }
}

/// max / min of the finite values when every one is positive (None when
/// there is none, or one is zero or negative: no log axis can hold it).
fn positive_ratio(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut range: Option<(f64, f64)> = None;
    for v in values.into_iter().filter(|v| v.is_finite()) {
        if v <= 0.0 {
            return None;
        }
        let (lo, hi) = range.unwrap_or((v, v));
        range = Some((lo.min(v), hi.max(v)));
    }
    range.map(|(lo, hi)| hi / lo)
}

/// The scale of a grid axis (the x axis of a metric-vs-axis plot, a
/// heatmap axis) with these values: [`Scale::Log`] when all are positive
/// and span ≥ [`AXIS_LOG_RATIO`].
pub(crate) fn axis_scale(values: impl IntoIterator<Item = f64>) -> Scale {
    match positive_ratio(values) {
        Some(r) if r >= AXIS_LOG_RATIO => Scale::Log,
        _ => Scale::Linear,
    }
}

/// The scale of a metric axis with these plotted values: [`Scale::Log`]
/// when all are positive and span > [`METRIC_LOG_RATIO`].
pub(crate) fn metric_scale(values: impl IntoIterator<Item = f64>) -> Scale {
    match positive_ratio(values) {
        Some(r) if r > METRIC_LOG_RATIO => Scale::Log,
        _ => Scale::Linear,
    }
}

/// `v` rounded to `digits` significant digits (1 ≤ digits ≤ 17) and
/// printed as briefly as it reads back: without trailing zeros, in
/// positional notation for |v| in [10⁻³, 10⁵) and as `me±k` outside it
/// (`1e7`, `2.5e-4`, `0.05`, `150`, `1.235e5`). 0 (and −0) is `0`.
pub(crate) fn compact_digits(v: f64, digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let digits = digits.clamp(1, 17);
    // Rounding through decimal text gives the nearest double to the
    // rounded decimal, whose shortest text is that decimal.
    let rounded: f64 = format!("{v:.*e}", digits - 1).parse().unwrap_or(v);
    if (1e-3..1e5).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

/// A tick or value label: [`compact_digits`] with 4 significant digits.
pub(crate) fn compact(v: f64) -> String {
    compact_digits(v, 4)
}

/// The labels of `values` with the fewest significant digits (at least 4)
/// that tell every two different values apart (2.0001 and 2.0002 are
/// `2.0001` and `2.0002`, not `2` twice); equal values get equal labels.
pub(crate) fn distinct_labels(values: &[f64]) -> Vec<String> {
    let mut labels = Vec::new();
    for digits in 4..=17 {
        labels = values.iter().map(|&v| compact_digits(v, digits)).collect();
        let clash = values.iter().enumerate().any(|(i, a)| {
            values[i + 1..]
                .iter()
                .zip(&labels[i + 1..])
                .any(|(b, l)| a != b && *l == labels[i])
        });
        if !clash {
            break;
        }
    }
    labels
}

/// A tick: its position on the axis (the value, or its log₁₀) and its text.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    /// Position in axis coordinates ([`Scale::to_axis`] of the value).
    pub(crate) position: f64,
    /// Text under (or beside) the tick.
    pub(crate) label: String,
}

/// `m × 10^e` as the double nearest that decimal.
fn decimal(m: i64, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

/// Ticks at the given values (those inside `[lo, hi]`, in axis
/// coordinates), labelled by [`distinct_labels`].
pub(crate) fn ticks_at(values: &[f64], scale: Scale, (lo, hi): (f64, f64)) -> Vec<Tick> {
    let kept: Vec<f64> = values
        .iter()
        .copied()
        .filter(|&v| {
            let p = scale.to_axis(v);
            p.is_finite() && lo <= p && p <= hi
        })
        .collect();
    distinct_labels(&kept)
        .into_iter()
        .zip(&kept)
        .map(|(label, &v)| Tick {
            position: scale.to_axis(v),
            label,
        })
        .collect()
}

/// Round ticks over `[lo, hi]` (axis coordinates): on a linear axis 4 to
/// 10 multiples of 1, 2 or 5 × 10ᵏ; on a log axis the powers of ten inside
/// (every second or third one when there are more than 8), and with fewer
/// than 3 of them 1, 2 and 5 × 10ᵏ (or every 1 … 9 × 10ᵏ).
pub(crate) fn round_ticks(scale: Scale, (lo, hi): (f64, f64)) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let values: Vec<f64> = match scale {
        Scale::Linear => {
            let raw = (hi - lo) / 6.0;
            let e = raw.log10().floor() as i32;
            let m = raw / 10f64.powi(e);
            let (s, e) = match m {
                m if m <= 1.0 => (1, e),
                m if m <= 2.0 => (2, e),
                m if m <= 5.0 => (5, e),
                _ => (1, e + 1),
            };
            let step = decimal(s, e);
            let (k0, k1) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
            (k0..=k1).map(|k| decimal(k * s, e)).collect()
        }
        Scale::Log => {
            let (d0, d1) = (lo.ceil() as i32, hi.floor() as i32);
            let decades: Vec<i32> = (d0..=d1).collect();
            let within = |mantissas: &[i64]| -> Vec<f64> {
                (d0 - 1..=d1)
                    .flat_map(|e| mantissas.iter().map(move |&m| decimal(m, e)))
                    .filter(|v| (lo..=hi).contains(&v.log10()))
                    .collect()
            };
            if decades.len() > 8 {
                let every = decades.len().div_ceil(8);
                decades
                    .iter()
                    .filter(|&&e| e.rem_euclid(every as i32) == 0)
                    .map(|&e| decimal(1, e))
                    .collect()
            } else if decades.len() >= 3 {
                decades.iter().map(|&e| decimal(1, e)).collect()
            } else {
                let coarse = within(&[1, 2, 5]);
                if coarse.len() >= 3 {
                    coarse
                } else {
                    within(&[1, 2, 3, 4, 5, 6, 7, 8, 9])
                }
            }
        }
    };
    ticks_at(&values, scale, (lo, hi))
}

/// A linear range in axis coordinates whose tick marks (and grid lines)
/// are exactly the given positions: plotters' f64 range with its own key
/// points replaced, and labels left to the chart's formatter.
pub(crate) struct TickedRange {
    inner: plotters::coord::types::RangedCoordf64,
    ticks: Vec<f64>,
}

impl TickedRange {
    /// `[lo, hi]` with ticks at `ticks`.
    pub(crate) fn new(range: (f64, f64), ticks: &[Tick]) -> Self {
        let positions: Vec<f64> = ticks.iter().map(|t| t.position).collect();
        Self::at(range, &positions)
    }

    /// `[lo, hi]` with ticks at these positions.
    pub(crate) fn at((lo, hi): (f64, f64), positions: &[f64]) -> Self {
        Self {
            inner: (lo..hi).into(),
            ticks: positions.to_vec(),
        }
    }
}

impl plotters::coord::ranged1d::Ranged for TickedRange {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Light (minor) lines: none.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_printed_compactly() {
        assert_eq!(compact(1e7), "1e7");
        assert_eq!(compact(10_000_000.0), "1e7");
        assert_eq!(compact(0.05), "0.05");
        assert_eq!(compact(150.0), "150");
        assert_eq!(compact(2.5e-4), "2.5e-4");
        assert_eq!(compact(0.001), "0.001");
        assert_eq!(compact(99_999.0), "1e5");
        assert_eq!(compact(12_346.0), "12350");
        assert_eq!(compact(1234.0), "1234");
        assert_eq!(compact(-0.0), "0");
        assert_eq!(compact(-3.0), "-3");
        // 0.1 + 0.2 = 0.30000000000000004 reads 0.3.
        assert_eq!(compact(0.1 + 0.2), "0.3");
        assert_eq!(compact(0.012_345_6), "0.01235");
        assert_eq!(compact(1.1), "1.1");
        assert_eq!(compact_digits(123_456.0, 17), "1.23456e5");
        assert_eq!(compact(f64::NAN), "NaN");
    }

    #[test]
    fn labels_have_the_digits_to_tell_values_apart() {
        assert_eq!(distinct_labels(&[2.0001, 2.0002]), ["2.0001", "2.0002"]);
        assert_eq!(distinct_labels(&[30.0, 150.0, 600.0]), ["30", "150", "600"]);
        assert_eq!(distinct_labels(&[1.0, 1.0, 2.0]), ["1", "1", "2"]);
        // Six digits: 1.23456 and 1.23457 differ in the sixth.
        assert_eq!(distinct_labels(&[1.23456, 1.23457]), ["1.23456", "1.23457"]);
        assert!(distinct_labels(&[]).is_empty());
    }

    #[test]
    fn a_grid_axis_is_log_from_ten_times_and_a_metric_axis_above_a_hundred() {
        assert_eq!(axis_scale([30.0, 150.0, 600.0]), Scale::Log);
        assert_eq!(axis_scale([1.0, 10.0]), Scale::Log);
        assert_eq!(axis_scale([1.0, 9.99]), Scale::Linear);
        assert_eq!(axis_scale([1.0, 2.0, 3.0]), Scale::Linear);
        // Zero or a negative value: no log axis can hold it.
        assert_eq!(axis_scale([0.0, 10.0, 100.0]), Scale::Linear);
        assert_eq!(axis_scale([-1.0, 100.0]), Scale::Linear);
        assert_eq!(axis_scale([f64::NAN, 1.0, 50.0]), Scale::Log);
        assert_eq!(axis_scale([]), Scale::Linear);
        // ff's 1.1 m against 0.003 m: 367×.
        assert_eq!(metric_scale([1.1, 0.003, 0.0035]), Scale::Log);
        assert_eq!(metric_scale([1.0, 100.0]), Scale::Linear);
        assert_eq!(metric_scale([1.0, 100.1]), Scale::Log);
        assert_eq!(metric_scale([0.01, 0.5]), Scale::Linear);
        assert_eq!(Scale::Log.to_axis(100.0), 2.0);
        assert!(Scale::Log.to_axis(0.0).is_nan());
        assert_eq!(Scale::Linear.to_axis(-2.0), -2.0);
    }

    fn labels(ticks: &[Tick]) -> Vec<&str> {
        ticks.iter().map(|t| t.label.as_str()).collect()
    }

    #[test]
    fn round_ticks_are_one_two_five_steps_or_decades() {
        // [0, 1]: raw step 1/6 → 0.2.
        let t = round_ticks(Scale::Linear, (0.0, 1.0));
        assert_eq!(labels(&t), ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
        assert_eq!(t[3].position, 0.6);
        // [-0.05, 2.05]: step 0.5.
        let t = round_ticks(Scale::Linear, (-0.05, 2.05));
        assert_eq!(labels(&t), ["0", "0.5", "1", "1.5", "2"]);
        // 10⁻³ … 10¹ on a log axis: five decades.
        let t = round_ticks(Scale::Log, (-3.1, 1.2));
        assert_eq!(labels(&t), ["0.001", "0.01", "0.1", "1", "10"]);
        assert_eq!(t[0].position, -3.0);
        // 30 … 600: one decade inside, so 1, 2 and 5 × 10ᵏ.
        let t = round_ticks(Scale::Log, (30f64.log10(), 600f64.log10()));
        assert_eq!(labels(&t), ["50", "100", "200", "500"]);
        // 12 decades: every second one.
        let t = round_ticks(Scale::Log, (-6.0, 6.0));
        assert_eq!(
            labels(&t),
            ["1e-6", "1e-4", "0.01", "1", "100", "10000", "1e6"]
        );
        assert!(round_ticks(Scale::Linear, (1.0, 1.0)).is_empty());
    }

    #[test]
    fn ticks_at_grid_values_keep_those_in_range() {
        let t = ticks_at(&[30.0, 150.0, 600.0, 1e7], Scale::Log, (1.0, 3.0));
        assert_eq!(labels(&t), ["30", "150", "600"]);
        assert_eq!(t[1].position, 150f64.log10());
    }
}
