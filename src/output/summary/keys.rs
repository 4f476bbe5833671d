//! The value of a grouping axis in a group, typed as its column is (a
//! Float64 axis stays f64 in every table), and printed with as many
//! significant digits as tell the groups apart (issue 20 §4, F4: factors
//! 2.0001 and 2.0002 print as `2.0001` and `2.0002`, not both `2.000`).

use polars::prelude::*;

use crate::output::text::{distinguishing_digits, format_significant, value_text};

/// One axis value of a group; a group where the axis does not apply has
/// `None` instead (printed `-`).
#[derive(Debug, Clone, PartialEq)]
pub enum KeyValue {
    /// A Boolean axis.
    Bool(bool),
    /// An Int64 axis.
    Int(i64),
    /// A Float64 axis.
    Float(f64),
    /// A String axis (and a list or mapping value, as its JSON text).
    Text(String),
}

impl KeyValue {
    /// The value of a cell; None for null.
    pub(crate) fn of(value: AnyValue<'_>) -> Option<Self> {
        Some(match value {
            AnyValue::Null => return None,
            AnyValue::Boolean(b) => Self::Bool(b),
            AnyValue::Int64(i) => Self::Int(i),
            AnyValue::Int32(i) => Self::Int(i.into()),
            AnyValue::UInt32(u) => Self::Int(u.into()),
            AnyValue::UInt64(u) => match i64::try_from(u) {
                Ok(i) => Self::Int(i),
                Err(_) => Self::Text(u.to_string()),
            },
            AnyValue::Float64(v) => Self::Float(v),
            AnyValue::Float32(v) => Self::Float(v.into()),
            AnyValue::String(s) => Self::Text(s.to_string()),
            AnyValue::StringOwned(s) => Self::Text(s.to_string()),
            other => Self::Text(other.to_string()),
        })
    }

    /// An exact key: equal keys for equal values (floats by their shortest
    /// round-trip text, so 2.0001 and 2.0002 differ).
    pub(crate) fn exact(&self) -> String {
        match self {
            Self::Bool(b) => format!("b{b}"),
            Self::Int(i) => format!("i{i}"),
            Self::Float(v) => format!("f{v:?}"),
            Self::Text(s) => format!("s{s}"),
        }
    }

    /// The value as text with floats to `sig` significant digits.
    pub fn text(&self, sig: usize) -> String {
        match self {
            Self::Bool(b) => b.to_string(),
            Self::Int(i) => i.to_string(),
            Self::Float(v) => format_significant(*v, sig),
            Self::Text(s) => value_text(&serde_json::Value::String(s.clone())).unwrap_or_default(),
        }
    }
}

/// The significant digits that tell apart the float values among `values`
/// (see [`distinguishing_digits`]).
pub(crate) fn digits_of<'a>(values: impl IntoIterator<Item = &'a Option<KeyValue>>) -> usize {
    let floats: Vec<f64> = values
        .into_iter()
        .filter_map(|v| match v {
            Some(KeyValue::Float(x)) => Some(*x),
            _ => None,
        })
        .collect();
    distinguishing_digits(&floats)
}

/// A column of key values named `name`, typed by its values: Boolean,
/// Int64 or Float64 when every present value is of that type, else String
/// (the values' text); null where the axis does not apply.
pub(crate) fn key_column(name: &str, values: &[Option<KeyValue>]) -> Column {
    let present = || values.iter().flatten();
    let all = |f: fn(&KeyValue) -> bool| present().all(f) && present().next().is_some();
    if all(|v| matches!(v, KeyValue::Float(_))) {
        let out: Vec<Option<f64>> = values
            .iter()
            .map(|v| match v {
                Some(KeyValue::Float(x)) => Some(*x),
                _ => None,
            })
            .collect();
        return Column::new(name.into(), out);
    }
    if all(|v| matches!(v, KeyValue::Int(_))) {
        let out: Vec<Option<i64>> = values
            .iter()
            .map(|v| match v {
                Some(KeyValue::Int(x)) => Some(*x),
                _ => None,
            })
            .collect();
        return Column::new(name.into(), out);
    }
    if all(|v| matches!(v, KeyValue::Bool(_))) {
        let out: Vec<Option<bool>> = values
            .iter()
            .map(|v| match v {
                Some(KeyValue::Bool(x)) => Some(*x),
                _ => None,
            })
            .collect();
        return Column::new(name.into(), out);
    }
    let out: Vec<Option<String>> = values
        .iter()
        .map(|v| v.as_ref().map(|v| v.text(17)))
        .collect();
    Column::new(name.into(), out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_floats_stay_floats_and_print_apart() {
        let values = [
            Some(KeyValue::Float(2.0001)),
            None,
            Some(KeyValue::Float(2.0002)),
        ];
        let c = key_column("f", &values);
        assert_eq!(c.dtype(), &DataType::Float64);
        let got: Vec<Option<f64>> = c.f64().unwrap().iter().collect();
        assert_eq!(got, [Some(2.0001), None, Some(2.0002)]);
        let sig = digits_of(&values);
        assert_eq!(sig, 5);
        assert_eq!(values[0].as_ref().unwrap().text(sig), "2.0001");
        assert_ne!(
            values[0].as_ref().unwrap().exact(),
            values[2].as_ref().unwrap().exact()
        );
        let ints = [Some(KeyValue::Int(3)), Some(KeyValue::Int(4))];
        assert_eq!(key_column("i", &ints).dtype(), &DataType::Int64);
        let mixed = [Some(KeyValue::Int(3)), Some(KeyValue::Text("x".into()))];
        assert_eq!(key_column("m", &mixed).dtype(), &DataType::String);
        assert_eq!(key_column("n", &[None, None]).dtype(), &DataType::String);
    }
}
