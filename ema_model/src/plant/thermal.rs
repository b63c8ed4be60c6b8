//! Stator thermal model `[A9]`: `Cth dT/dt = 1.5 R(T) |i|² − (T − Tamb)/Rth`,
//! with the phase resistance `R(T) = R20 (1 + α (T − 20 °C))`.

/// Reference temperature of the phase resistance `R20` [°C].
pub const R_REFERENCE_TEMPERATURE: f64 = 20.0;

/// Phase resistance `R(T) = R20 (1 + α (T − 20 °C))` [Ω] at the stator
/// temperature `temperature` [°C], from `R20` [Ω] (`motor.r`) and the
/// temperature coefficient `α` [1/K] (`motor.r_temp_coeff`) `[A9]`.
#[inline]
pub fn resistance(r_20: f64, alpha: f64, temperature: f64) -> f64 {
    r_20 * (1.0 + alpha * (temperature - R_REFERENCE_TEMPERATURE))
}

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
