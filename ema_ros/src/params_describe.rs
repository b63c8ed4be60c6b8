//! Parameter descriptors for `describe_parameters` (`ros2 param describe`):
//! read-only, a one-line description with the unit, and the valid range.
//!
//! Nothing here is a second list of the parameters. The descriptions are the
//! parameters' own documentation, read from the sources that define them
//! ([`DocTable`]): the doc comment of each field of the parameter structs
//! (`/// Phase resistance R at 20 °C [Ω]. Default 1.53.` gives
//! `motor.r: "Phase resistance R at 20 °C [Ω]."`), and the rows
//! `` | `name` | type | ... | meaning | `` of the parameter tables in module
//! docs (for parameters that are no struct field, e.g. `use_sim_time`). The
//! ranges are the validation itself ([`probe_range`]): the bounds of the
//! interval of values the node's own checks accept for one parameter, the
//! others kept at their effective values, found exactly (to the last
//! floating-point value) by bisection over the ordered `f64` / `i64` values.
//! A range is therefore what a start-up with `-p name:=value` accepts.

use std::collections::BTreeMap;

use ros2_client::parameters::{NumericRange, ParameterDescriptor};

use crate::params::ParameterValue;

/// One-line descriptions by dotted parameter name.
#[derive(Debug, Clone, Default)]
pub struct DocTable {
    docs: BTreeMap<String, String>,
}

/// A `pub struct`'s fields: (name, type, doc).
type Fields = Vec<(String, String, String)>;

fn structs(sources: &[&str]) -> BTreeMap<String, Fields> {
    let mut out = BTreeMap::new();
    for source in sources {
        let mut current: Option<(String, Fields)> = None;
        let mut doc: Vec<String> = Vec::new();
        for line in source.lines() {
            let t = line.trim();
            if let Some(rest) = t.strip_prefix("pub struct ") {
                if let Some(name) = rest.strip_suffix('{').map(str::trim) {
                    current = Some((name.to_owned(), Vec::new()));
                }
                doc.clear();
                continue;
            }
            let Some((_, fields)) = current.as_mut() else {
                continue;
            };
            if line.starts_with('}') {
                let (name, fields) = current.take().unwrap_or_default();
                out.insert(name, fields);
            } else if let Some(d) = t.strip_prefix("///") {
                doc.push(d.trim().to_owned());
            } else if t.starts_with("#[") {
                continue;
            } else if let Some((name, ty)) = t
                .strip_prefix("pub ")
                .and_then(|f| f.strip_suffix(','))
                .and_then(|f| f.split_once(':'))
            {
                fields.push((name.trim().to_owned(), ty.trim().to_owned(), doc.join(" ")));
                doc.clear();
            } else {
                doc.clear();
            }
        }
    }
    out
}

/// The first sentence of `doc` (up to a `. ` that ends a sentence).
fn first_sentence(doc: &str) -> String {
    let doc = doc.trim();
    let mut from = 0;
    while let Some(i) = doc[from..].find(". ") {
        let end = from + i;
        let before = &doc[..end];
        if !["e.g", "i.e", "cf", "vs", "approx"]
            .iter()
            .any(|a| before.ends_with(a))
        {
            return doc[..=end].to_owned();
        }
        from = end + 2;
    }
    doc.to_owned()
}

/// The innermost type name of `Vec<Foo>`, `Option<a::Foo>`, ... .
fn type_name(ty: &str) -> &str {
    let inner = ty.rsplit('<').next().unwrap_or(ty);
    let inner = inner.trim_end_matches('>').trim();
    inner.rsplit("::").next().unwrap_or(inner)
}

impl DocTable {
    /// Descriptions of the fields of struct `root` and of the structs it
    /// holds (found in `sources`), under the dotted `prefix` (`""` or
    /// `"node"`). A field of a nested struct is described by its parent's
    /// doc up to the first `:` (or its first sentence) and its own.
    pub fn add_structs(&mut self, sources: &[&str], root: &str, prefix: &str) -> &mut Self {
        let all = structs(sources);
        self.walk(&all, root, prefix, "");
        self
    }

    fn walk(&mut self, all: &BTreeMap<String, Fields>, ty: &str, prefix: &str, context: &str) {
        let Some(fields) = all.get(ty) else { return };
        for (name, field_ty, doc) in fields {
            let key = if prefix.is_empty() {
                name.clone()
            } else {
                format!("{prefix}.{name}")
            };
            let inner = type_name(field_ty);
            if all.contains_key(inner) {
                let sentence = first_sentence(doc);
                let head = sentence
                    .split_once(':')
                    .map_or(sentence.trim_end_matches('.'), |(h, _)| h);
                let ctx = if context.is_empty() {
                    head.to_owned()
                } else {
                    format!("{context}: {head}")
                };
                self.walk(all, inner, &key, &ctx);
            } else {
                let own = first_sentence(doc);
                let text = if context.is_empty() {
                    own
                } else {
                    format!("{context}: {own}")
                };
                self.docs.insert(key, text);
            }
        }
    }

    /// Rows of the markdown tables in `source`'s `//!` doc whose first cell
    /// is a backticked parameter name: the description is the last cell,
    /// with the unit of another cell (`double [s]`) appended when the last
    /// one has none. A name already described (by its struct field) keeps
    /// that description.
    pub fn add_doc_tables(&mut self, source: &str) -> &mut Self {
        for line in source.lines() {
            let Some(row) = line.trim().strip_prefix("//!") else {
                continue;
            };
            let row = row.trim();
            if !row.starts_with("| `") || !row.ends_with('|') {
                continue;
            }
            let cells: Vec<&str> = row[1..row.len() - 1].split(" | ").map(str::trim).collect();
            let (Some(first), Some(last)) = (cells.first(), cells.last()) else {
                continue;
            };
            if cells.len() < 2 {
                continue;
            }
            let name = first.trim_matches('`');
            if name.is_empty() || name.contains(['`', ' ', '*']) {
                continue;
            }
            let unit = cells[1..cells.len() - 1]
                .iter()
                .find_map(|c| c.find('[').map(|i| &c[i..]));
            let text = match unit {
                Some(u) if !last.contains('[') => format!("{last} {u}"),
                _ => (*last).to_owned(),
            };
            self.docs.entry(name.to_owned()).or_insert(text);
        }
        self
    }

    /// The description of `name`.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.docs.get(name).map(String::as_str)
    }
}

/// `f64` to an `i64` of the same order (`-0.0` just below `+0.0`).
fn f64_key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    if b < 0 {
        i64::MIN - b - 1
    } else {
        b
    }
}

fn key_f64(k: i64) -> f64 {
    if k < 0 {
        f64::from_bits((i64::MIN - k - 1) as u64)
    } else {
        f64::from_bits(k as u64)
    }
}

/// The last key accepted from `good` (accepted) towards `end` (inclusive),
/// the accepted keys forming an interval: the far end if accepted, else the
/// candidates `near` (keys that often bound a range, e.g. around 0) and then
/// a bisection.
fn boundary(good: i64, end: i64, near: &[i64], accepts: &dyn Fn(i64) -> bool) -> i64 {
    if good == end || accepts(end) {
        return end;
    }
    let (mut good, mut bad) = (good, end);
    let between = |k: i64, g: i64, b: i64| (g < k && k < b) || (b < k && k < g);
    let mut near: Vec<i64> = near.to_vec();
    near.sort_by_key(|k| (i128::from(*k) - i128::from(good)).abs());
    for k in near {
        if between(k, good, bad) {
            if accepts(k) {
                good = k;
            } else {
                bad = k;
            }
        }
    }
    while (i128::from(bad) - i128::from(good)).abs() > 1 {
        let mid = ((i128::from(good) + i128::from(bad)) / 2) as i64;
        if accepts(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    good
}

/// The valid range of the numeric parameter whose current value is
/// `value`, as `accepts` (the node's validation of one value) decides;
/// `NotSpecified` for other types, or when the current value itself is not
/// accepted. Bounds are inclusive, step 0, and finite (a non-finite value
/// is never in a ROS range).
pub fn probe_range(
    value: &ParameterValue,
    accepts: &dyn Fn(&ParameterValue) -> bool,
) -> NumericRange {
    match value {
        ParameterValue::Double(v) if v.is_finite() && accepts(value) => {
            let ok = |k: i64| accepts(&ParameterValue::Double(key_f64(k)));
            let near = [
                f64_key(f64::from_bits(1)),
                f64_key(0.0),
                f64_key(-f64::from_bits(1)),
            ];
            let cur = f64_key(*v);
            NumericRange::FloatingPointRange {
                from_value: key_f64(boundary(cur, f64_key(f64::MIN), &near, &ok)),
                to_value: key_f64(boundary(cur, f64_key(f64::MAX), &near, &ok)),
                step: 0.0,
            }
        }
        ParameterValue::Integer(v) if accepts(value) => {
            let ok = |k: i64| accepts(&ParameterValue::Integer(k));
            NumericRange::IntegerRange {
                from_value: boundary(*v, i64::MIN, &[1, 0, -1], &ok),
                to_value: boundary(*v, i64::MAX, &[1, 0, -1], &ok),
                step: 0,
            }
        }
        _ => NumericRange::NotSpecified,
    }
}

/// `accepts(name, value)` for parameters a node validates as YAML values:
/// `value` has a YAML form and `check(name, yaml)` (the node's
/// load-and-validate with that one parameter changed) passes.
pub fn yaml_accepts<'a>(
    check: impl Fn(&str, serde_yaml::Value) -> bool + 'a,
) -> impl Fn(&str, &ParameterValue) -> bool + 'a {
    move |name, value| crate::params::to_yaml(value).is_ok_and(|yaml| check(name, yaml))
}

/// A missing description (a parameter no source documents).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("parameter `{0}` has no description: document its field (or add it to its module's parameter table)")]
pub struct Undocumented(pub String);

/// Read-only descriptors of the `declared` parameters: the description from
/// `docs`, the range from `accepts(name, value)` (the node's validation).
pub fn descriptors(
    declared: &[(String, ParameterValue)],
    docs: &DocTable,
    accepts: &dyn Fn(&str, &ParameterValue) -> bool,
) -> Result<Vec<ParameterDescriptor>, Undocumented> {
    declared
        .iter()
        .map(|(name, value)| {
            let text = docs.get(name).ok_or_else(|| Undocumented(name.clone()))?;
            let mut d = ParameterDescriptor::new(name, text);
            d.param_type = value.to_parameter_type();
            d.read_only = true;
            d.range = probe_range(value, &|v| accepts(name, v));
            if matches!(d.range, NumericRange::NotSpecified)
                && matches!(
                    value,
                    ParameterValue::Double(_) | ParameterValue::Integer(_)
                )
            {
                d.additional_constraints = "see the description".to_owned();
            }
            Ok(d)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ParameterValue as P;

    const SRC: &str = r#"
//! | name | type | meaning |
//! |---|---|---|
//! | `use_sim_time` | bool | accepted, no effect |
//! | `node.timeout` | double [s] | input timeout |

/// Top.
pub struct Top {
    /// Gains [rad → A]: the speed loop.
    pub speed: Pi,
    /// Rate [Hz]. Default 1000, e.g. 1 kHz. More text.
    #[serde(default)]
    pub rate: f64,
}

pub struct Pi {
    /// Proportional gain `Kp` [out/in].
    pub kp: f64,
}
"#;

    #[test]
    fn docs_come_from_fields_and_tables() {
        let mut t = DocTable::default();
        t.add_structs(&[SRC], "Top", "").add_doc_tables(SRC);
        assert_eq!(t.get("rate"), Some("Rate [Hz]."));
        assert_eq!(
            t.get("speed.kp"),
            Some("Gains [rad → A]: Proportional gain `Kp` [out/in].")
        );
        assert_eq!(t.get("use_sim_time"), Some("accepted, no effect"));
        assert_eq!(t.get("node.timeout"), Some("input timeout [s]"));
        assert_eq!(t.get("name"), None);
    }

    #[test]
    fn ranges_are_found_exactly() {
        let positive = |v: &P| matches!(v, P::Double(x) if *x > 0.0 && *x <= 10.0);
        let r = probe_range(&P::Double(1.0), &positive);
        assert_eq!(
            r,
            NumericRange::FloatingPointRange {
                from_value: f64::from_bits(1),
                to_value: 10.0,
                step: 0.0
            }
        );
        let below = |v: &P| matches!(v, P::Double(x) if *x >= -0.157 && *x < 5000.0);
        let NumericRange::FloatingPointRange {
            from_value,
            to_value,
            ..
        } = probe_range(&P::Double(0.0), &below)
        else {
            panic!()
        };
        assert_eq!(from_value, -0.157);
        assert_eq!(to_value, 5000f64.next_down());
        let count = |v: &P| matches!(v, P::Integer(n) if (1..=u32::MAX as i64).contains(n));
        assert_eq!(
            probe_range(&P::Integer(5), &count),
            NumericRange::IntegerRange {
                from_value: 1,
                to_value: u32::MAX as i64,
                step: 0
            }
        );
        let any = |_: &P| true;
        assert_eq!(
            probe_range(&P::Double(-3.0), &any),
            NumericRange::FloatingPointRange {
                from_value: f64::MIN,
                to_value: f64::MAX,
                step: 0.0
            }
        );
        assert_eq!(
            probe_range(&P::String("x".into()), &any),
            NumericRange::NotSpecified
        );
    }

    #[test]
    fn descriptors_are_read_only_and_documented() {
        let mut t = DocTable::default();
        t.add_structs(&[SRC], "Top", "");
        let declared = vec![("rate".to_owned(), P::Double(1000.0))];
        let d = descriptors(&declared, &t, &|_, v| matches!(v, P::Double(x) if *x > 0.0)).unwrap();
        assert!(d[0].read_only);
        assert_eq!(d[0].description, "Rate [Hz].");
        let missing = vec![("nope".to_owned(), P::Boolean(true))];
        assert_eq!(
            descriptors(&missing, &t, &|_, _| true).unwrap_err(),
            Undocumented("nope".into())
        );
    }
}
