//! PNG plots (plotters, bitmap backend). Text uses a TrueType font from the
//! system (DejaVu Sans, Debian's `fonts-dejavu-core`), registered once.

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::OnceLock;
use thiserror::Error;

/// A plotting failure.
#[derive(Debug, Error)]
pub enum PlotError {
    /// No usable font.
    #[error("no TrueType font found (looked for {0}); install fonts-dejavu-core")]
    NoFont(String),
    /// Drawing or encoding failed.
    #[error("plot {path}: {msg}")]
    Draw {
        /// Output file.
        path: String,
        /// Cause.
        msg: String,
    },
}

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

fn ensure_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        for p in FONT_PATHS {
            if let Ok(bytes) = std::fs::read(p) {
                let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if register_font("sans-serif", FontStyle::Normal, leaked).is_ok() {
                    return true;
                }
            }
        }
        false
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::NoFont(FONT_PATHS.join(", ")))
    }
}

/// One curve.
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: &'a [f64],
    /// y values.
    pub y: Vec<f64>,
    /// Colour index into the palette.
    pub color: usize,
}

/// One panel (stacked vertically, common x axis).
pub struct Panel<'a> {
    /// y-axis label with unit.
    pub ylabel: String,
    /// Curves.
    pub series: Vec<Series<'a>>,
    /// Logarithmic x axis.
    pub log_x: bool,
}

/// A vertical marker on every panel.
pub struct Marker {
    /// x position.
    pub x: f64,
    /// Label.
    pub label: String,
}

fn color(i: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

/// An axis tick: at most 6 significant digits, no trailing zeros.
fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// Draws stacked panels sharing the x axis `xlabel` into a PNG.
pub fn stacked(
    path: &Path,
    title: &str,
    xlabel: &str,
    panels: &[Panel<'_>],
    markers: &[Marker],
) -> Result<(), PlotError> {
    ensure_font()?;
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        msg: e.to_string(),
    };
    let height = 60 + 260 * panels.len() as u32;
    let root = BitMapBackend::new(path, (1100, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 24))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (k, (panel, area)) in panels.iter().zip(areas.iter()).enumerate() {
        let (x0, x1) = range(panel.series.iter().flat_map(|s| s.x.iter().copied()));
        let (y0, y1) = range(panel.series.iter().flat_map(|s| s.y.iter().copied()));
        let xl = if k + 1 == panels.len() { xlabel } else { "" };
        // A log-x panel is drawn on a linear axis of log10(x), labelled
        // with x itself, so both kinds share one drawing path.
        let fx = |x: f64| {
            if panel.log_x {
                x.max(1e-300).log10()
            } else {
                x
            }
        };
        let (x0, x1) = if panel.log_x {
            (fx(x0.max(1e-9)), fx(x1.max(1e-9)))
        } else {
            (x0, x1)
        };
        let label_x = |v: &f64| tick_label(if panel.log_x { 10f64.powf(*v) } else { *v });
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(xl)
            .x_label_formatter(&label_x)
            .y_desc(panel.ylabel.as_str())
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        for s in &panel.series {
            let c = color(s.color);
            chart
                .draw_series(LineSeries::new(
                    s.x.iter().map(|&x| fx(x)).zip(s.y.iter().copied()),
                    c.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        for (i, m) in markers.iter().enumerate() {
            let c = if i % 2 == 0 {
                BLACK
            } else {
                RGBColor(120, 120, 120)
            };
            chart
                .draw_series(LineSeries::new(
                    [(fx(m.x), y0), (fx(m.x), y1)],
                    c.stroke_width(1),
                ))
                .map_err(|e| err(&e))?;
            if k == 0 {
                chart
                    .draw_series(std::iter::once(Text::new(
                        m.label.clone(),
                        (fx(m.x), y1),
                        ("sans-serif", 14).into_font().color(&c),
                    )))
                    .map_err(|e| err(&e))?;
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
