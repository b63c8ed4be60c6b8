//! Cogging / torque disturbance `Tcog(θm) = Σ_i Thd_i sin(nhd_i θm + φ_i)`
//! [N·m] as a Fourier series in the motor angle.
//!
//! The fit carries `sin(n θm)` and `cos(n θm)` columns for every index
//! `n = 1..=N_MAX`; a harmonic's amplitude is `Thd = √(s² + c²)` and its
//! phase `φ = atan2(c, s)`. The harmonics kept (`M`, `nhd_i`) are those
//! resolved by the data, amplitude at least [`KEEP_SIGMAS`] standard errors
//! (a high index seen only at speed through the smoothing is not), and of
//! amplitude at least [`KEEP_FRACTION`] of the largest resolved one; the fit
//! is then repeated with those columns only.

/// Highest harmonic index tried.
pub const N_MAX: u32 = 48;
/// A harmonic is kept when its amplitude is at least this fraction of the largest.
pub const KEEP_FRACTION: f64 = 0.05;
/// A harmonic is kept when its amplitude is at least this many standard errors.
pub const KEEP_SIGMAS: f64 = 4.0;

/// One identified harmonic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Period index `nhd` (cycles per mechanical turn).
    pub index: u32,
    /// Amplitude `Thd` [N·m].
    pub amplitude: f64,
    /// Phase `φ` [rad].
    pub phase: f64,
    /// Standard error of the amplitude [N·m] (0 when not estimated).
    pub std_err: f64,
}

impl Harmonic {
    /// From the sine and cosine coefficients [N·m].
    pub fn from_coefficients(index: u32, s: f64, c: f64) -> Self {
        Self {
            index,
            amplitude: s.hypot(c),
            phase: c.atan2(s),
            std_err: 0.0,
        }
    }

    /// Torque at motor angle `theta` [N·m].
    pub fn torque(&self, theta: f64) -> f64 {
        self.amplitude * (self.index as f64 * theta + self.phase).sin()
    }
}

/// `Tcog(θ)` of a set of harmonics [N·m].
pub fn torque(h: &[Harmonic], theta: f64) -> f64 {
    h.iter().map(|x| x.torque(theta)).sum()
}

/// Appends `sin(nθ), cos(nθ)` for each index to `row`.
pub fn push_columns(row: &mut Vec<f64>, theta: f64, indices: &[u32]) {
    for &n in indices {
        let (s, c) = (n as f64 * theta).sin_cos();
        row.push(s);
        row.push(c);
    }
}

/// Harmonics from the coefficients laid out by [`push_columns`] and their
/// standard errors `se` (same layout; the larger of the pair is taken).
pub fn from_coefficients(indices: &[u32], x: &[f64], se: &[f64]) -> Vec<Harmonic> {
    indices
        .iter()
        .enumerate()
        .map(|(i, &n)| Harmonic {
            std_err: se[2 * i].max(se[2 * i + 1]),
            ..Harmonic::from_coefficients(n, x[2 * i], x[2 * i + 1])
        })
        .collect()
}

/// Indices of the harmonics to keep (see the module doc), ascending.
pub fn select(all: &[Harmonic]) -> Vec<u32> {
    let resolved: Vec<&Harmonic> = all
        .iter()
        .filter(|h| h.amplitude >= KEEP_SIGMAS * h.std_err)
        .collect();
    let max = resolved.iter().map(|h| h.amplitude).fold(0.0, f64::max);
    let mut v: Vec<u32> = resolved
        .iter()
        .filter(|h| max > 0.0 && h.amplitude >= KEEP_FRACTION * max)
        .map(|h| h.index)
        .collect();
    v.sort_unstable();
    v
}
