//! The figures the report's prose quotes, typed from the JSON of the runs
//! the report already makes (never typed by hand): the failure transients
//! of §1, the holds of §2, the compliance curves and the `stability`
//! figures of §5, the OSM-filter sweep of §6.2 for the footer.

use serde::Deserialize;
use serde_json::Value;

/// Parses the part of a run's JSON that a prose sentence needs.
pub fn parse<T: for<'de> Deserialize<'de>>(v: &Value) -> Option<T> {
    T::deserialize(v).ok()
}

/// `{:.2}` of `x · scale`, `—` when absent.
pub fn fmt(x: Option<f64>, scale: f64, dec: usize) -> String {
    x.map_or_else(|| "—".into(), |x| format!("{:.*}", dec, x * scale))
}

/// The headline figures of one `transient --json`.
#[derive(Debug, Clone, Deserialize)]
pub struct TransientFig {
    /// Detection time `t_FD` [s] (`null`: nothing confirmed).
    pub t_fd: Option<f64>,
    /// The monitor confirmed first.
    pub first_monitor: Option<String>,
    /// Largest `|θo − θo(t_FI)|` [rad].
    pub dev_max: Option<f64>,
    /// Peak `|i|` of the dq vector [A].
    pub peak_i: Option<f64>,
}

impl TransientFig {
    /// "26.50 ms (first `over_speed`), 27.03 mrad at most".
    pub fn summary(&self) -> String {
        format!(
            "`t_FD` {} ms (first `{}`), {} mrad at most",
            fmt(self.t_fd, 1e3, 2),
            self.first_monitor.as_deref().unwrap_or("none"),
            fmt(self.dev_max, 1e3, 2)
        )
    }
}

/// The figures of one `hold --json` the prose quotes.
#[derive(Debug, Clone, Deserialize)]
pub struct HoldFig {
    /// Monitors confirmed during the hold.
    pub confirmed: Vec<String>,
    /// First confirmation [s] (`null`: none).
    pub t_fd: Option<f64>,
}

impl HoldFig {
    /// "confirms `over_speed` at 0.1389 s" or "confirms nothing".
    pub fn summary(&self) -> String {
        if self.confirmed.is_empty() {
            "confirms nothing".into()
        } else {
            format!(
                "confirms `{}` (first at {} s)",
                self.confirmed.join("`, `"),
                fmt(self.t_fd, 1.0, 4)
            )
        }
    }
}

/// One point of a compliance curve.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct BodePt {
    /// Frequency [Hz].
    pub f: f64,
    /// `|C|` [rad/(N·m)].
    pub mag: f64,
}

/// One compliance curve.
#[derive(Debug, Clone, Deserialize)]
pub struct Curve {
    /// SES on.
    pub ses: bool,
    /// Points, ascending in frequency.
    pub points: Vec<BodePt>,
    /// Largest `|C|` [rad/(N·m)].
    pub resonance_mag: f64,
}

/// The SES change of `|C|` over a band: `|C_on|/|C_off| − 1` at its
/// extremes, on the frequencies both curves share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SesChange {
    /// Smallest ratio − 1, and its frequency [Hz].
    pub min: (f64, f64),
    /// Largest ratio − 1, and its frequency [Hz].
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

/// One `compliance --json`.
#[derive(Debug, Clone, Deserialize)]
pub struct ComplianceRun {
    /// `ks(θo)` [N·m/rad].
    pub k_s: f64,
    /// SES on, then off.
    pub curves: Vec<Curve>,
}

impl ComplianceRun {
    fn on_off(&self) -> Option<(&Curve, &Curve)> {
        let on = self.curves.iter().find(|c| c.ses)?;
        let off = self.curves.iter().find(|c| !c.ses)?;
        Some((on, off))
    }

    /// SES's change of `|C|` at the shared frequencies in `[lo, hi]` Hz.
    pub fn ses_change(&self, lo: f64, hi: f64) -> Option<SesChange> {
        let (on, off) = self.on_off()?;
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

    /// `peak_on / peak_off − 1` [-].
    pub fn peak_change(&self) -> Option<f64> {
        let (on, off) = self.on_off()?;
        Some(on.resonance_mag / off.resonance_mag - 1.0)
    }
}

/// The closed q-current loop of `stability --json`.
#[derive(Debug, Clone, Deserialize)]
pub struct CurrentLoopFig {
    /// Natural frequency of the pole pair [Hz].
    pub natural_hz: f64,
    /// Damping ratio.
    pub damping: f64,
    /// Frequency of the gain and phase [Hz].
    pub at_hz: f64,
    /// `|iq/iq,ref|` there.
    pub gain: f64,
    /// Its phase [deg].
    pub phase_deg: f64,
}

/// The SES figures of `stability --json`.
#[derive(Debug, Clone, Deserialize)]
pub struct SesFig {
    /// Centre of the section [Hz].
    pub centre_hz: f64,
    /// Phase of the section at the centre [deg].
    pub phase_at_centre_deg: f64,
    /// Phase of `Δ → iq` through the closed current loop [deg].
    pub phase_with_current_loop_deg: f64,
    /// Output-referred stiffness added at the centre [N·m/rad].
    pub stiffness_at_centre: f64,
}

/// `stability --json`: the parts the compliance prose quotes.
#[derive(Debug, Clone, Deserialize)]
pub struct StabilityFig {
    /// The current loop.
    pub current_loop: CurrentLoopFig,
    /// The SES section.
    pub ses: SesFig,
}

/// One row of `sweep --json`.
#[derive(Debug, Clone, Deserialize)]
pub struct SweepRow {
    /// The swept value as given.
    pub value: String,
    /// `t_FD` [s].
    pub t_fd: Option<f64>,
}

/// `sweep --json`: its rows.
#[derive(Debug, Clone, Deserialize)]
pub struct SweepFig {
    /// One row per value.
    pub rows: Vec<SweepRow>,
}

impl SweepFig {
    /// The shortest and the longest `t_FD` over the rows, with their values.
    pub fn t_fd_span(&self) -> Option<((f64, String), (f64, String))> {
        let mut it = self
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
}

/// Figures carried from a section to the footer.
#[derive(Debug, Clone, Default)]
pub struct Facts {
    /// The §6.2 OSM-filter sweep.
    pub osm_sweep: Option<SweepFig>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn ses_change_uses_shared_frequencies_only() {
        let v = json!({"k_s": 1.0, "curves": [
            {"ses": true, "resonance_mag": 2.2, "points": [
                {"f": 60.0, "mag": 0.9}, {"f": 70.0, "mag": 1.2}, {"f": 71.0, "mag": 9.0}]},
            {"ses": false, "resonance_mag": 2.0, "points": [
                {"f": 60.0, "mag": 1.0}, {"f": 70.0, "mag": 1.0}, {"f": 72.0, "mag": 0.1}]}]});
        let r: ComplianceRun = parse(&v).unwrap();
        let c = r.ses_change(50.0, 90.0).unwrap();
        assert!((c.min.0 + 0.1).abs() < 1e-12 && c.min.1 == 60.0, "{c:?}");
        assert!((c.max.0 - 0.2).abs() < 1e-12 && c.max.1 == 70.0, "{c:?}");
        assert!((r.peak_change().unwrap() - 0.1).abs() < 1e-12);
        assert!(r.ses_change(80.0, 90.0).is_none());
    }

    #[test]
    fn t_fd_span_skips_undetected_rows() {
        let v = json!({"rows": [
            {"value": "none", "t_fd": 0.0265}, {"value": "0.5", "t_fd": null},
            {"value": "default", "t_fd": 0.0648}, {"value": "2", "t_fd": 0.04}]});
        let s: SweepFig = parse(&v).unwrap();
        let (lo, hi) = s.t_fd_span().unwrap();
        assert_eq!((lo.0, lo.1.as_str()), (0.0265, "none"));
        assert_eq!((hi.0, hi.1.as_str()), (0.0648, "default"));
    }
}
