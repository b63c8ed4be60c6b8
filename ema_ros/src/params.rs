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

/// Parses a `-p` value. Errors say what is wrong with it.
pub fn parse_value(text: &str) -> Result<ParameterValue, String> {
    let trimmed = text.trim();
    if TRUE_WORDS.contains(&trimmed) {
        return Ok(ParameterValue::Boolean(true));
    }
    if FALSE_WORDS.contains(&trimmed) {
        return Ok(ParameterValue::Boolean(false));
    }
    let yaml: Value = serde_yaml::from_str(text).map_err(|e| format!("not a YAML value: {e}"))?;
    from_yaml(&yaml)
}

fn scalar(value: &Value) -> Result<ParameterValue, String> {
    match value {
        Value::Bool(b) => Ok(ParameterValue::Boolean(*b)),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                Ok(ParameterValue::Integer(i))
            } else if n.is_u64() {
                Err(format!("integer {n} does not fit in int64"))
            } else {
                n.as_f64()
                    .map(ParameterValue::Double)
                    .ok_or_else(|| format!("bad number {n}"))
            }
        }
        Value::String(s) => Ok(ParameterValue::String(s.clone())),
        Value::Null => Err("no value given".to_owned()),
        Value::Sequence(_) => Err("arrays cannot be nested".to_owned()),
        Value::Mapping(_) => Err("a mapping is not a parameter value".to_owned()),
        Value::Tagged(t) => Err(format!("YAML tag {} is not supported", t.tag)),
    }
}

/// Converts a YAML value (scalar or sequence of one scalar kind).
pub fn from_yaml(value: &Value) -> Result<ParameterValue, String> {
    let Value::Sequence(items) = value else {
        return scalar(value);
    };
    let values = items.iter().map(scalar).collect::<Result<Vec<_>, _>>()?;
    let Some(first) = values.first() else {
        return Err("an empty array has no element type; give at least one element".to_owned());
    };
    let mixed =
        || "array elements must all be of one type (bool, integer, double or string)".to_owned();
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
        assert!(parse_value("[1, 2.0]").is_err());
        assert!(parse_value("[]").is_err());
        assert!(parse_value("[[1]]").is_err());
    }

    #[test]
    fn bad_values_are_errors() {
        assert!(parse_value("").is_err());
        assert!(parse_value("{a: 1}").is_err());
        assert!(parse_value("99999999999999999999").is_err());
        assert!(parse_value("[1, 2").is_err());
    }
}
