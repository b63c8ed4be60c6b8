//! Setting one model parameter by name: the sweep's short aliases
//! (`rd`, `tstatic`, `vq`, …), the OSM-filter shorthand and any dotted key of
//! the parameter file (`monitors.osm_threshold`), checked against the real
//! parameter tree so that an unknown name is refused before anything runs.

use ema_model::params::{apply_override, parse_scalar, OsmFilterChoice, OsmFilterChoiceError};
use ema_model::{ModelParams, ParamError};
use serde_yaml::{Mapping, Value};
use thiserror::Error;

/// Why a parameter or a value is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KeyError {
    /// Neither an alias nor a dotted key of the parameter file.
    #[error(
        "unknown parameter `{0}`: use one of rd, tstatic, vq, vd, brake_delay, damper, \
         osm_filter, osm_filter_hz, t_end, or a dotted key of the parameter file \
         (e.g. monitors.osm_threshold, inverter.voltage_limit)"
    )]
    Unknown(String),
    /// The key names a group, not a value.
    #[error("parameter `{0}` is a group of parameters, not a value")]
    Group(String),
    /// A value that cannot be used for this parameter.
    #[error("parameter `{key}`: value `{value}` refused: {reason}")]
    BadValue {
        /// Dotted key (or alias).
        key: String,
        /// The value as given.
        value: String,
        /// Why.
        reason: String,
    },
    /// The value parses but the parameters are then invalid.
    #[error("parameter `{key}` = `{value}`: {source}")]
    Invalid {
        /// Dotted key.
        key: String,
        /// The value as given.
        value: String,
        /// The model's refusal.
        source: ParamError,
    },
}

/// A resolved sweep parameter.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParamKey {
    /// The OSM speed filter `[A17]`: `none`, `default` or a cut-off in Hz.
    OsmFilter,
    /// A dotted key of the parameter file.
    Dotted(String),
}

impl ParamKey {
    /// The dotted key (or `monitors.osm_filter` for the shorthand).
    pub fn key(&self) -> &str {
        match self {
            ParamKey::OsmFilter => "monitors.osm_filter",
            ParamKey::Dotted(k) => k,
        }
    }
}

/// The short names the sweep accepts and the dotted keys they stand for.
pub const ALIASES: [(&str, &str); 8] = [
    ("rd", "inverter.r_d"),
    ("tstatic", "load.static_torque"),
    ("vq", "scenario.vq_f"),
    ("vd", "scenario.vd_f"),
    ("brake_delay", "brakes.engage_delay"),
    ("damper", "inverter.damper_fitted"),
    ("osm_filter_hz", "monitors.osm_filter_hz"),
    ("t_end", "scenario.t_end"),
];

fn tree(p: &ModelParams) -> Mapping {
    match serde_yaml::to_value(p) {
        Ok(Value::Mapping(m)) => m,
        _ => Mapping::new(),
    }
}

fn lookup<'a>(m: &'a Mapping, key: &str) -> Option<&'a Value> {
    let mut cur: &Value = m.get(Value::String(key.split('.').next()?.to_string()))?;
    for part in key.split('.').skip(1) {
        cur = cur.as_mapping()?.get(Value::String(part.to_string()))?;
    }
    Some(cur)
}

/// Resolves an alias or dotted key against the parameter tree of `p`.
pub fn resolve(p: &ModelParams, name: &str) -> Result<ParamKey, KeyError> {
    let name = name.trim();
    if name == "osm_filter" || name == "monitors.osm_filter" {
        return Ok(ParamKey::OsmFilter);
    }
    let key = ALIASES
        .iter()
        .find(|(a, _)| *a == name)
        .map(|(_, k)| (*k).to_string())
        .unwrap_or_else(|| name.to_string());
    match lookup(&tree(p), &key) {
        None => Err(KeyError::Unknown(name.to_string())),
        Some(Value::Mapping(_)) => Err(KeyError::Group(key)),
        Some(_) => Ok(ParamKey::Dotted(key)),
    }
}

fn bad(key: &str, value: &str, reason: impl Into<String>) -> KeyError {
    KeyError::BadValue {
        key: key.to_string(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// Parses `value` for the existing value `old` of `key`: numbers must be
/// finite numbers, booleans accept `true/false/on/off`, lists are YAML flow
/// sequences of finite numbers, strings (enumerations) pass through and are
/// checked by deserialisation.
fn parse_for(key: &str, old: &Value, value: &str) -> Result<Value, KeyError> {
    let v = value.trim();
    if v.is_empty() {
        return Err(bad(key, value, "empty value"));
    }
    match old {
        Value::Number(_) => {
            let x: f64 = v.parse().map_err(|_| bad(key, value, "not a number"))?;
            if !x.is_finite() {
                return Err(bad(key, value, "not finite"));
            }
            Ok(parse_scalar(v))
        }
        Value::Bool(_) => match v {
            "true" | "on" => Ok(Value::Bool(true)),
            "false" | "off" => Ok(Value::Bool(false)),
            _ => Err(bad(key, value, "expected true/false (or on/off)")),
        },
        Value::Sequence(_) => {
            let parsed = parse_scalar(v);
            let Value::Sequence(items) = &parsed else {
                return Err(bad(key, value, "expected a list such as [1, 2, 3]"));
            };
            for it in items {
                match it.as_f64() {
                    Some(x) if x.is_finite() => {}
                    _ => return Err(bad(key, value, "list items must be finite numbers")),
                }
            }
            Ok(parsed)
        }
        _ => Ok(Value::String(v.to_string())),
    }
}

/// A copy of `p` with `key` set to `value`, validated. Nothing else changes.
pub fn apply(p: &ModelParams, key: &ParamKey, value: &str) -> Result<ModelParams, KeyError> {
    match key {
        ParamKey::OsmFilter => apply_osm_filter(p, value),
        ParamKey::Dotted(k) => {
            let mut m = tree(p);
            let old = lookup(&m, k)
                .cloned()
                .ok_or_else(|| KeyError::Unknown(k.clone()))?;
            let v = parse_for(k, &old, value)?;
            let inv = |source| KeyError::Invalid {
                key: k.clone(),
                value: value.to_string(),
                source,
            };
            apply_override(&mut m, k, v).map_err(inv)?;
            ModelParams::from_mapping(&m, &[]).map_err(inv)
        }
    }
}

/// `none` (the literal OSM), `default` (the project's set at the built-in
/// default cut-off), a cut-off in Hz (finite, > 0) — these three are an
/// [`OsmFilterChoice`] — or a sweep variant of the default set:
/// `default:W` (the runaway speed `ω_r = W` rad/s), `sustained:E` (the
/// sustained-deviation threshold `e_s = E` rad `[A23]`) or `dcommand:V`
/// (the d-axis command threshold `V_d = V` volts `[A24]`).
pub fn apply_osm_filter(p: &ModelParams, value: &str) -> Result<ModelParams, KeyError> {
    const KEY: &str = "monitors.osm_filter";
    const EXPECTED: &str = "expected none, default, a cut-off in Hz, default:W (W in rad/s), \
                            sustained:E (E in rad) or dcommand:V (V in volts)";
    let mut q = p.clone();
    let d = ModelParams::default().monitors;
    let positive = |s: &str, what: &str| -> Result<f64, KeyError> {
        let f: f64 = s.parse().map_err(|_| bad(KEY, value, EXPECTED))?;
        if !(f.is_finite() && f > 0.0) {
            return Err(bad(
                KEY,
                value,
                format!("the {what} must be finite and > 0"),
            ));
        }
        Ok(f)
    };
    let v = value.trim();
    if let Some(w) = v.strip_prefix("default:") {
        OsmFilterChoice::Default.apply(&mut q.monitors, &d);
        q.monitors.runaway_speed = positive(w, "runaway speed")?;
    } else if let Some(x) = v.strip_prefix("dcommand:") {
        OsmFilterChoice::Default.apply(&mut q.monitors, &d);
        q.monitors.d_command_threshold = positive(x, "d-axis command threshold")?;
    } else if let Some(e) = v.strip_prefix("sustained:") {
        OsmFilterChoice::Default.apply(&mut q.monitors, &d);
        q.monitors.sustained_threshold = positive(e, "sustained-deviation threshold")?;
    } else {
        let choice: OsmFilterChoice = v.parse().map_err(|e| match e {
            OsmFilterChoiceError::Unknown => bad(KEY, value, EXPECTED),
            OsmFilterChoiceError::CutOff => bad(KEY, value, e.to_string()),
        })?;
        choice.apply(&mut q.monitors, &d);
    }
    q.validate().map_err(|source| KeyError::Invalid {
        key: KEY.into(),
        value: value.to_string(),
        source,
    })?;
    Ok(q)
}

/// The numeric value of `value`, if it is one (for plotting a sweep
/// against its parameter).
pub fn numeric(value: &str) -> Option<f64> {
    value.trim().parse::<f64>().ok().filter(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_model::params::OsmFilter;

    #[test]
    fn aliases_and_dotted_keys_resolve() {
        let p = ModelParams::default();
        assert_eq!(resolve(&p, "rd").unwrap().key(), "inverter.r_d");
        assert_eq!(
            resolve(&p, "monitors.osm_threshold").unwrap().key(),
            "monitors.osm_threshold"
        );
        assert!(matches!(
            resolve(&p, "monitors.osm_limit"),
            Err(KeyError::Unknown(_))
        ));
        assert!(matches!(resolve(&p, "monitors"), Err(KeyError::Group(_))));
        assert_eq!(resolve(&p, "osm_filter").unwrap(), ParamKey::OsmFilter);
    }

    #[test]
    fn values_are_checked() {
        let p = ModelParams::default();
        let rd = resolve(&p, "rd").unwrap();
        assert_eq!(apply(&p, &rd, "30").unwrap().inverter.r_d, 30.0);
        assert!(apply(&p, &rd, "nan").is_err());
        assert!(apply(&p, &rd, "inf").is_err());
        assert!(apply(&p, &rd, "abc").is_err());
        let dmp = resolve(&p, "damper").unwrap();
        assert!(!apply(&p, &dmp, "off").unwrap().inverter.damper_fitted);
        let vl = resolve(&p, "inverter.voltage_limit").unwrap();
        assert!(apply(&p, &vl, "vector").is_ok());
        assert!(apply(&p, &vl, "bogus").is_err());
        let osm = resolve(&p, "osm_filter").unwrap();
        assert_eq!(
            apply(&p, &osm, "none").unwrap().monitors.osm_filter,
            OsmFilter::None
        );
        assert_eq!(apply(&p, &osm, "2").unwrap().monitors.osm_filter_hz, 2.0);
        assert!(apply(&p, &osm, "-1").is_err());
    }

    #[test]
    fn osm_filter_spellings_and_messages() {
        let p = ModelParams::default();
        let d = &p.monitors;
        let ok = |v: &str| apply_osm_filter(&p, v).unwrap().monitors;
        assert_eq!(ok("default").osm_filter, OsmFilter::Extended);
        assert_eq!(ok("default").osm_filter_hz, d.osm_filter_hz);
        assert_eq!(ok(" 0.5 ").osm_filter, OsmFilter::Lowpass);
        assert_eq!(ok("default:40").runaway_speed, 40.0);
        assert_eq!(ok("sustained:0.02").sustained_threshold, 0.02);
        assert_eq!(ok("dcommand:12").d_command_threshold, 12.0);
        let msg = |v: &str| apply_osm_filter(&p, v).unwrap_err().to_string();
        let expected = "expected none, default, a cut-off in Hz, default:W (W in rad/s), \
                        sustained:E (E in rad) or dcommand:V (V in volts)";
        assert_eq!(
            msg("lowpass"),
            format!("parameter `monitors.osm_filter`: value `lowpass` refused: {expected}")
        );
        assert!(msg("default:x").ends_with(expected));
        assert!(msg("-1").ends_with("refused: the cut-off must be finite and > 0"));
        assert!(msg("nan").ends_with("the cut-off must be finite and > 0"));
        assert!(msg("default:0").ends_with("the runaway speed must be finite and > 0"));
        assert!(msg("sustained:-1")
            .ends_with("the sustained-deviation threshold must be finite and > 0"));
        assert!(
            msg("dcommand:inf").ends_with("the d-axis command threshold must be finite and > 0")
        );
    }
}
