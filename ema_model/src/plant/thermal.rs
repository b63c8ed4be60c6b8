//! Stator thermal model `[A9]`: `Cth dT/dt = 1.5 R |i|² − (T − Tamb)/Rth`.

/// Exact update of the first-order thermal model over `dt` with the copper
/// loss `p_cu` [W] held constant: `T₁ = T∞ + (T₀ − T∞) e^{−dt/(Rth Cth)}`,
/// `T∞ = Tamb + Rth p_cu`. `decay = e^{−dt/(Rth Cth)}` is precomputed.
#[inline]
pub fn step(t0: f64, p_cu: f64, t_amb: f64, r_th: f64, decay: f64) -> f64 {
    let t_inf = t_amb + r_th * p_cu;
    t_inf + (t0 - t_inf) * decay
}

#[cfg(test)]
mod tests {
    #[test]
    fn reaches_steady_state() {
        let decay = (-1e-2f64 / 300.0).exp();
        let mut t = 20.0;
        for _ in 0..1_000_000 {
            t = super::step(t, 10.0, 20.0, 1.5, decay);
        }
        assert!((t - 35.0).abs() < 1e-9);
    }
}
