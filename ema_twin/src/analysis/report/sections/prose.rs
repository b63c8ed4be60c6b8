//! The figures the report's prose quotes, from the result structs of the
//! runs the report already makes (never typed by hand): the failure
//! transients of §1, the holds of §2, the compliance curves and the
//! `stability` figures of §5, the OSM-filter sweep of §6.2 for the footer;
//! and the cell formatters the tables share.

use ema_analysis::compliance::{ComplianceCurve, ComplianceResult};
use ema_analysis::sweep::SweepResult;
use ema_model::scenarios::{HoldResult, TransientResult};
use std::collections::BTreeMap;

/// `x · scale` with `dec` decimals, `—` when absent.
pub fn fmt(x: Option<f64>, scale: f64, dec: usize) -> String {
    x.map_or_else(|| "—".into(), |x| format!("{:.*}", dec, x * scale))
}

/// A `{name: count}` map as "name count, …", largest count first (ties by
/// name), `none` when empty.
pub fn counts(m: &BTreeMap<String, u64>) -> String {
    let mut c: Vec<(&str, u64)> = m.iter().map(|(k, n)| (k.as_str(), *n)).collect();
    c.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    if c.is_empty() {
        return "none".into();
    }
    c.iter()
        .map(|(k, n)| format!("{k} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// "`t_FD` 26.50 ms (first `over_speed`), 27.03 mrad at most".
pub fn transient_summary(t: &TransientResult) -> String {
    format!(
        "`t_FD` {} ms (first `{}`), {} mrad at most",
        fmt(t.t_fd, 1e3, 2),
        t.first_monitor.unwrap_or("none"),
        fmt(Some(t.dev_max), 1e3, 2)
    )
}

/// "confirms `over_speed` (first at 0.1389 s)" or "confirms nothing".
pub fn hold_summary(h: &HoldResult) -> String {
    if h.confirmed.is_empty() {
        "confirms nothing".into()
    } else {
        format!(
            "confirms `{}` (first at {} s)",
            h.confirmed.join("`, `"),
            fmt(h.t_fd, 1.0, 4)
        )
    }
}

/// The SES change of `|C|` over a band: `|C_on|/|C_off| − 1` [-] at its
/// extremes, on the frequencies both curves share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SesChange {
    /// Smallest ratio − 1 [-], and its frequency [Hz].
    pub min: (f64, f64),
    /// Largest ratio − 1 [-], and its frequency [Hz].
    pub max: (f64, f64),
}

impl SesChange {
    /// "−9.8 % (62.1 Hz) to +12.9 % (76.3 Hz)".
    pub fn summary(&self) -> String {
        if self.min == self.max {
            return format!("{:+.1} % (at {:.1} Hz)", self.min.0 * 100.0, self.min.1);
        }
        format!(
            "{:+.1} % ({:.1} Hz) to {:+.1} % ({:.1} Hz)",
            self.min.0 * 100.0,
            self.min.1,
            self.max.0 * 100.0,
            self.max.1
        )
    }
}

/// The SES-on and the SES-off curves of a compliance run.
fn on_off(r: &ComplianceResult) -> Option<(&ComplianceCurve, &ComplianceCurve)> {
    let on = r.curves.iter().find(|c| c.ses)?;
    let off = r.curves.iter().find(|c| !c.ses)?;
    Some((on, off))
}

/// SES's change of `|C|` at the shared frequencies in `[lo, hi]` [Hz].
pub fn ses_change(r: &ComplianceResult, lo: f64, hi: f64) -> Option<SesChange> {
    let (on, off) = on_off(r)?;
    let mut out: Option<SesChange> = None;
    for a in on.points.iter().filter(|a| a.f >= lo && a.f <= hi) {
        let Some(b) = off.points.iter().find(|b| b.f == a.f) else {
            continue;
        };
        let r = a.mag / b.mag - 1.0;
        let c = out.get_or_insert(SesChange {
            min: (r, a.f),
            max: (r, a.f),
        });
        if r < c.min.0 {
            c.min = (r, a.f);
        }
        if r > c.max.0 {
            c.max = (r, a.f);
        }
    }
    out
}

/// `peak_on / peak_off − 1` [-] of a compliance run.
pub fn peak_change(r: &ComplianceResult) -> Option<f64> {
    let (on, off) = on_off(r)?;
    Some(on.resonance_mag / off.resonance_mag - 1.0)
}

/// The shortest and the longest `t_FD` [s] over a sweep's rows, with their
/// values.
pub fn t_fd_span(s: &SweepResult) -> Option<((f64, String), (f64, String))> {
    let mut it = s
        .rows
        .iter()
        .filter_map(|r| r.t_fd.map(|t| (t, r.value.clone())));
    let first = it.next()?;
    Some(it.fold((first.clone(), first), |(lo, hi), x| {
        (
            if x.0 < lo.0 { x.clone() } else { lo },
            if x.0 > hi.0 { x } else { hi },
        )
    }))
}

/// Figures carried from a section to the footer.
#[derive(Debug, Clone, Default)]
pub struct Facts {
    /// The §6.2 OSM-filter sweep.
    pub osm_sweep: Option<SweepResult>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_analysis::compliance::{BodePoint, ComplianceConfig};
    use ema_analysis::sweep::SweepRow;

    fn curve(ses: bool, resonance_mag: f64, points: &[(f64, f64)]) -> ComplianceCurve {
        ComplianceCurve {
            ses,
            points: points
                .iter()
                .map(|&(f, mag)| BodePoint {
                    f,
                    mag,
                    phase_deg: 0.0,
                    re: mag,
                    im: 0.0,
                    theta_amplitude: 0.0,
                })
                .collect(),
            resonance_hz: 70.0,
            resonance_mag,
            low_freq_mag: 0.0,
        }
    }

    #[test]
    fn ses_change_uses_shared_frequencies_only() {
        let r = ComplianceResult {
            config: ComplianceConfig::default(),
            theta_o: 0.14,
            t_static: -100.0,
            k_s: 1.0,
            drivetrain_compliance: 1.0,
            drivetrain_mode_hz: 70.0,
            curves: vec![
                curve(true, 2.2, &[(60.0, 0.9), (70.0, 1.2), (71.0, 9.0)]),
                curve(false, 2.0, &[(60.0, 1.0), (70.0, 1.0), (72.0, 0.1)]),
            ],
            rejection: vec![],
        };
        let c = ses_change(&r, 50.0, 90.0).unwrap();
        assert!((c.min.0 + 0.1).abs() < 1e-12 && c.min.1 == 60.0, "{c:?}");
        assert!((c.max.0 - 0.2).abs() < 1e-12 && c.max.1 == 70.0, "{c:?}");
        assert!((peak_change(&r).unwrap() - 0.1).abs() < 1e-12);
        assert!(ses_change(&r, 80.0, 90.0).is_none());
    }

    fn row(value: &str, t_fd: Option<f64>) -> SweepRow {
        SweepRow {
            value: value.into(),
            x: None,
            t_fd,
            t_fc: None,
            first_monitor: None,
            dev_at_fd: None,
            dev_at_fc: None,
            dev_max: 0.0,
            peak_omega_m: 0.0,
            peak_iq: 0.0,
            peak_id: 0.0,
            peak_i: 0.0,
            vq_f: 0.0,
            vd_f: 0.0,
        }
    }

    #[test]
    fn t_fd_span_skips_undetected_rows() {
        let s = SweepResult {
            param: "osm_filter".into(),
            key: "monitors.osm_filter".into(),
            rows: vec![
                row("none", Some(0.0265)),
                row("0.5", None),
                row("default", Some(0.0648)),
                row("2", Some(0.04)),
            ],
        };
        let (lo, hi) = t_fd_span(&s).unwrap();
        assert_eq!((lo.0, lo.1.as_str()), (0.0265, "none"));
        assert_eq!((hi.0, hi.1.as_str()), (0.0648, "default"));
    }

    #[test]
    fn counts_are_largest_first_then_by_name() {
        let m: BTreeMap<String, u64> = [("b", 2), ("a", 2), ("c", 5)]
            .into_iter()
            .map(|(k, n)| (k.to_string(), n))
            .collect();
        assert_eq!(counts(&m), "c 5, a 2, b 2");
        assert_eq!(counts(&BTreeMap::new()), "none");
    }
}
