//! The names a scenario result holds, as named types.
//!
//! A result names monitors (`first_monitor`, `confirmed`) and figures
//! (`worst_figure`) by the model's own `&'static str` names. Read back from
//! JSON (the report reads the commands' output into the result structs),
//! each name is looked up in the model's tables, so the struct is the same
//! and an unknown name is refused, not carried along. The aliases are named
//! types on purpose: serde's derive would borrow a field spelled
//! `&'static str` from its input, which JSON read at run time cannot give.

use crate::mon::MonitorId;
use serde::{Deserialize, Deserializer};

/// A monitor's name (`over_speed`, …), as [`MonitorId::name`] gives it.
pub type MonitorName = &'static str;

/// A figure's name of the convergence study (`t_fd`, …; see
/// [`super::converge::FIGURE_NAMES`]).
pub type FigureName = &'static str;

/// `name` as the entry of `table` that equals it, or the error
/// "unknown {what} `name`": how every name of a result is read back.
pub fn static_name<E: serde::de::Error>(
    what: &str,
    name: &str,
    table: impl IntoIterator<Item = &'static str>,
) -> Result<&'static str, E> {
    table
        .into_iter()
        .find(|n| *n == name)
        .ok_or_else(|| E::custom(format!("unknown {what} `{name}`")))
}

fn monitor<E: serde::de::Error>(name: &str) -> Result<MonitorName, E> {
    MonitorId::from_name(name)
        .map(MonitorId::name)
        .ok_or_else(|| E::custom(format!("unknown monitor `{name}`")))
}

/// Reads an optional monitor name.
pub fn monitor_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<MonitorName>, D::Error> {
    Option::<String>::deserialize(d)?
        .map(|n| monitor(&n))
        .transpose()
}

/// Reads a list of monitor names.
pub fn monitor_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<MonitorName>, D::Error> {
    Vec::<String>::deserialize(d)?
        .iter()
        .map(|n| monitor(n))
        .collect()
}

/// Reads an optional figure name.
pub fn figure_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<FigureName>, D::Error> {
    let Some(name) = Option::<String>::deserialize(d)? else {
        return Ok(None);
    };
    let table = super::converge::FIGURE_NAMES
        .iter()
        .copied()
        .chain(["none"]);
    static_name("figure", &name, table).map(Some)
}

#[cfg(test)]
mod tests {
    use crate::scenarios::{no_progress, run_transient, TransientResult};
    use crate::ModelParams;

    #[test]
    fn a_result_reads_back_to_the_same_struct_and_unknown_names_are_refused() {
        let mut p = ModelParams::default();
        p.scenario.t_end = 0.03;
        let r = run_transient(&p, false, &mut no_progress).unwrap();
        assert!(r.first_monitor.is_some(), "{r:?}");
        let text = serde_yaml::to_string(&r).unwrap();
        let back: TransientResult = serde_yaml::from_str(&text).unwrap();
        assert_eq!(back, r);
        let renamed = text.replace(r.first_monitor.unwrap(), "no_such_monitor");
        let e = serde_yaml::from_str::<TransientResult>(&renamed).unwrap_err();
        assert!(
            e.to_string().contains("unknown monitor `no_such_monitor`"),
            "{e}"
        );
        let extra = format!("{text}surprise: 1\n");
        assert!(serde_yaml::from_str::<TransientResult>(&extra).is_err());
    }
}
