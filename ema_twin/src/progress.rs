//! Progress bar on stderr for anything longer than ~2 s (hidden when
//! stderr is not a terminal).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::{Duration, Instant};

/// A progress reporter that shows a bar once the work has run 2 s.
pub struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    label: String,
}

impl Progress {
    /// A reporter labelled `label`.
    pub fn new(label: &str) -> Self {
        Self {
            bar: None,
            start: Instant::now(),
            label: label.to_string(),
        }
    }

    /// Fraction done in [0, 1].
    pub fn set(&mut self, frac: f64) {
        if self.bar.is_none() && self.start.elapsed() > Duration::from_secs(2) {
            let b = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b.set_message(self.label.clone());
            self.bar = Some(b);
        }
        if let Some(b) = &self.bar {
            b.set_position((frac.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    }

    /// A closure for the model's progress callbacks.
    pub fn callback(&mut self) -> impl FnMut(f64) + '_ {
        move |f| self.set(f)
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
