//! Parameter values from the command line (`-p name:=value`) and from YAML.
//!
//! Values use `ros2-client`'s [`ParameterValue`], so they can be declared on
//! a node directly. Typing follows `rcl`: a YAML scalar is a bool, an
//! integer, a double or a string; a flow sequence of one kind is an array.
//! On the command line, as in `rcl`, the YAML 1.1 words `yes`/`no`,
//! `on`/`off`, `y`/`n` (any of the usual capitalisations) are bools too.

pub use ros2_client::ParameterValue;
use serde_yaml::Value;

const TRUE_WORDS: &[&str] = &["y", "Y", "yes", "Yes", "YES", "on", "On", "ON"];
const FALSE_WORDS: &[&str] = &["n", "N", "no", "No", "NO", "off", "Off", "OFF"];

/// Alias used across this crate.
pub type ParamValue = ParameterValue;

/// Why a text or YAML value is not a ROS parameter value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValueError {
    /// Not YAML.
    #[error("not a YAML value: {0}")]
    Yaml(String),
    /// An integer beyond `int64`.
    #[error("integer {0} does not fit in int64")]
    IntegerRange(String),
    /// A number YAML parsed but no parameter type holds.
    #[error("bad number {0}")]
    Number(String),
    /// `~` / `null`: no value.
    #[error("no value given")]
    Missing,
    /// An array of arrays.
    #[error("arrays cannot be nested")]
    Nested,
    /// A mapping.
    #[error("a mapping is not a parameter value")]
    Mapping,
    /// A YAML tag.
    #[error("YAML tag {0} is not supported")]
    Tag(String),
    /// `[]`: no element type.
    #[error("an empty array has no element type; give at least one element")]
    EmptyArray,
    /// Elements of several types.
    #[error("array elements must all be of one type (bool, integer, double or string)")]
    MixedArray,
}

/// Parses a `-p` value. Errors say what is wrong with it.
pub fn parse_value(text: &str) -> Result<ParameterValue, ValueError> {
    let trimmed = text.trim();
    if TRUE_WORDS.contains(&trimmed) {
        return Ok(ParameterValue::Boolean(true));
    }
    if FALSE_WORDS.contains(&trimmed) {
        return Ok(ParameterValue::Boolean(false));
    }
    let yaml: Value = serde_yaml::from_str(text).map_err(|e| ValueError::Yaml(e.to_string()))?;
    from_yaml(&yaml)
}

fn scalar(value: &Value) -> Result<ParameterValue, ValueError> {
    match value {
        Value::Bool(b) => Ok(ParameterValue::Boolean(*b)),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                Ok(ParameterValue::Integer(i))
            } else if n.is_u64() {
                Err(ValueError::IntegerRange(n.to_string()))
            } else {
                n.as_f64()
                    .map(ParameterValue::Double)
                    .ok_or_else(|| ValueError::Number(n.to_string()))
            }
        }
        Value::String(s) => Ok(ParameterValue::String(s.clone())),
        Value::Null => Err(ValueError::Missing),
        Value::Sequence(_) => Err(ValueError::Nested),
        Value::Mapping(_) => Err(ValueError::Mapping),
        Value::Tagged(t) => Err(ValueError::Tag(t.tag.to_string())),
    }
}

/// Converts a YAML value (scalar or sequence of one scalar kind).
pub fn from_yaml(value: &Value) -> Result<ParameterValue, ValueError> {
    let Value::Sequence(items) = value else {
        return scalar(value);
    };
    let values = items.iter().map(scalar).collect::<Result<Vec<_>, _>>()?;
    let Some(first) = values.first() else {
        return Err(ValueError::EmptyArray);
    };
    let mixed = || ValueError::MixedArray;
    macro_rules! collect_as {
        ($variant:ident, $array:ident) => {
            values
                .iter()
                .map(|v| match v {
                    ParameterValue::$variant(x) => Ok(x.clone()),
                    _ => Err(mixed()),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(ParameterValue::$array)
        };
    }
    match first {
        ParameterValue::Boolean(_) => collect_as!(Boolean, BooleanArray),
        ParameterValue::Integer(_) => collect_as!(Integer, IntegerArray),
        ParameterValue::Double(_) => collect_as!(Double, DoubleArray),
        ParameterValue::String(_) => collect_as!(String, StringArray),
        _ => Err(mixed()),
    }
}

/// The text of a parameter value, for messages.
pub fn value_text(v: &ParameterValue) -> String {
    match v {
        ParameterValue::NotSet => "<not set>".to_owned(),
        ParameterValue::Boolean(b) => b.to_string(),
        ParameterValue::Integer(i) => i.to_string(),
        ParameterValue::Double(d) => d.to_string(),
        ParameterValue::String(s) => format!("{s:?}"),
        ParameterValue::ByteArray(a) => format!("{a:?}"),
        ParameterValue::BooleanArray(a) => format!("{a:?}"),
        ParameterValue::IntegerArray(a) => format!("{a:?}"),
        ParameterValue::DoubleArray(a) => format!("{a:?}"),
        ParameterValue::StringArray(a) => format!("{a:?}"),
    }
}

/// A ROS parameter value as the YAML value a parameter file would hold
/// (the inverse of [`from_yaml`]).
pub fn to_yaml(v: &ParameterValue) -> Result<Value, ValueError> {
    fn seq<T: Clone + Into<Value>>(items: &[T]) -> Value {
        Value::Sequence(items.iter().cloned().map(Into::into).collect())
    }
    Ok(match v {
        ParameterValue::NotSet => return Err(ValueError::Missing),
        ParameterValue::Boolean(b) => Value::Bool(*b),
        ParameterValue::Integer(i) => Value::Number((*i).into()),
        ParameterValue::Double(d) => Value::Number((*d).into()),
        ParameterValue::String(s) => Value::String(s.clone()),
        ParameterValue::ByteArray(a) => seq(a),
        ParameterValue::BooleanArray(a) => seq(a),
        ParameterValue::IntegerArray(a) => seq(a),
        ParameterValue::DoubleArray(a) => seq(a),
        ParameterValue::StringArray(a) => seq(a),
    })
}

/// Dotted `(name, value)` pairs of a nested mapping (`motor: {r: 1.53}` →
/// `motor.r`), appended to `out`. Values with no ROS parameter type (an
/// empty array, a mapping in a sequence) are left out.
pub fn flatten(prefix: &str, map: &serde_yaml::Mapping, out: &mut Vec<(String, ParameterValue)>) {
    for (key, value) in map {
        let Some(key) = key.as_str() else { continue };
        let name = if prefix.is_empty() {
            key.to_owned()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            Value::Mapping(inner) => flatten(&name, inner, out),
            other => {
                if let Ok(v) = from_yaml(other) {
                    out.push((name, v));
                }
            }
        }
    }
}

/// A parameter validator as `ros2-client` takes it.
pub type Validator = dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync;

/// The validator of a node whose parameters are read-only: accepts the
/// declarations made while the node is created, then (once `frozen` is set)
/// refuses every set, saying why (`why`, e.g. "ema_twin does not change its
/// physics while it runs") and how to set it instead (restart with `-p`).
pub fn read_only_validator(
    frozen: std::sync::Arc<std::sync::atomic::AtomicBool>,
    why: &'static str,
) -> Box<Validator> {
    Box::new(move |name, value| {
        if !frozen.load(std::sync::atomic::Ordering::SeqCst) {
            return Ok(());
        }
        Err(format!(
            "parameter '{name}' is read-only: {why}; restart it with `--ros-args -p {name}:={}`",
            value_text(value)
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ParameterValue as P;

    #[test]
    fn scalars_are_typed_like_rcl() {
        assert_eq!(parse_value("true"), Ok(P::Boolean(true)));
        assert_eq!(parse_value("False"), Ok(P::Boolean(false)));
        assert_eq!(parse_value("yes"), Ok(P::Boolean(true)));
        assert_eq!(parse_value("off"), Ok(P::Boolean(false)));
        assert_eq!(parse_value("42"), Ok(P::Integer(42)));
        assert_eq!(parse_value("-7"), Ok(P::Integer(-7)));
        assert_eq!(parse_value("2.5"), Ok(P::Double(2.5)));
        assert_eq!(parse_value("1e3"), Ok(P::Double(1000.0)));
        assert_eq!(parse_value("abc"), Ok(P::String("abc".into())));
        assert_eq!(parse_value("'42'"), Ok(P::String("42".into())));
        assert_eq!(
            parse_value("hello world"),
            Ok(P::String("hello world".into()))
        );
    }

    #[test]
    fn arrays_have_one_element_type() {
        assert_eq!(parse_value("[1, 2]"), Ok(P::IntegerArray(vec![1, 2])));
        assert_eq!(
            parse_value("[0.5, 2.0]"),
            Ok(P::DoubleArray(vec![0.5, 2.0]))
        );
        assert_eq!(
            parse_value("[a, b]"),
            Ok(P::StringArray(vec!["a".into(), "b".into()]))
        );
        assert_eq!(parse_value("[true]"), Ok(P::BooleanArray(vec![true])));
        assert_eq!(parse_value("[1, 2.0]"), Err(ValueError::MixedArray));
        assert_eq!(parse_value("[]"), Err(ValueError::EmptyArray));
        assert_eq!(parse_value("[[1]]"), Err(ValueError::Nested));
    }

    #[test]
    fn bad_values_are_errors() {
        assert_eq!(parse_value(""), Err(ValueError::Missing));
        assert_eq!(parse_value("{a: 1}"), Err(ValueError::Mapping));
        assert!(parse_value("99999999999999999999").is_err());
        assert!(matches!(parse_value("[1, 2"), Err(ValueError::Yaml(_))));
    }
}

/// A refused start-up parameter set, as both nodes report it.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// One parameter is at fault.
    #[error("parameter `{name}` (= {value}) refused: {reason}")]
    Parameter {
        /// Dotted name.
        name: String,
        /// The value given, as text.
        value: String,
        /// Why.
        reason: String,
    },
    /// The combination is refused (no single given parameter is at fault).
    #[error("parameters refused: {0}")]
    Combination(String),
    /// A parameter without a description (a defect of the build).
    #[error(transparent)]
    Undocumented(#[from] crate::params_describe::Undocumented),
}

impl ParamsError {
    /// Parameter `name` with `value` is refused for `reason`.
    pub fn refuse(name: &str, value: &ParameterValue, reason: impl Into<String>) -> Self {
        ParamsError::Parameter {
            name: name.to_owned(),
            value: value_text(value),
            reason: reason.into(),
        }
    }

    /// The refusal of a validation error about the parameter `key` (if the
    /// error names one): the last of the `given` parameters with that name,
    /// with its value, else the combination.
    pub fn of_key(
        key: Option<&str>,
        reason: impl Into<String>,
        given: &[(String, ParameterValue)],
    ) -> Self {
        let reason = reason.into();
        match key.and_then(|k| given.iter().rev().find(|(n, _)| n == k)) {
            Some((name, value)) => ParamsError::refuse(name, value, reason),
            None => ParamsError::Combination(reason),
        }
    }
}
