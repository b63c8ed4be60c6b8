//! Surface-magnet PMSM in the rotor (dq) frame, `Ld = Lq = L`:
//!
//! ```text
//! L diq/dt = vq − R iq − nd ωm (L id + λm)
//! L did/dt = vd − R id + nd ωm L iq
//! Tm       = 1.5 nd λm iq
//! ```

/// Torque constant `kt = 1.5 nd λm` [N·m/A] of `Tm = kt iq`, with `nd`
/// pole pairs and the magnet flux linkage `λm` [Wb] (amplitude-invariant
/// dq transform).
#[inline]
pub fn torque_constant(pole_pairs: f64, lambda_m: f64) -> f64 {
    1.5 * pole_pairs * lambda_m
}

/// dq currents [A].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Currents {
    /// Direct-axis current `id` [A].
    pub id: f64,
    /// Quadrature-axis current `iq` [A].
    pub iq: f64,
}

impl Currents {
    /// Vector magnitude `|i| = sqrt(id² + iq²)` [A].
    pub fn magnitude(&self) -> f64 {
        (self.id * self.id + self.iq * self.iq).sqrt()
    }
}

/// One trapezoidal (Cayley) step of the dq current equations over `dt` with
/// the motor speed frozen at `omega_m`.
///
/// With `i = id + j iq`, `Z = R' + j nd ωm L` and `u = vd + j (vq − nd ωm λm)`,
/// the equation is `L di/dt = u − Z i`; the trapezoid gives
/// `i₁ = ((L/dt − Z/2) i₀ + u) / (L/dt + Z/2)`: A-stable, second order,
/// exact for the rotation's modulus (no growth of the free oscillation).
/// `r_eff` is `R` (inverter on) or `R + Rd` (damper, `vd = vq = 0`);
/// `l_dt` is `L/dt` [Ω] (the plant's step is fixed, so it divides once).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn cayley_step(
    i: Currents,
    vd: f64,
    vq: f64,
    omega_m: f64,
    r_eff: f64,
    l: f64,
    pole_pairs: f64,
    lambda_m: f64,
    l_dt: f64,
) -> Currents {
    let we = pole_pairs * omega_m;
    let x = 0.5 * we * l; // imaginary half of Z
    let (ar, ai) = (l_dt + 0.5 * r_eff, x);
    let (br, bi) = (l_dt - 0.5 * r_eff, -x);
    // numerator = B i0 + u
    let nr = br * i.id - bi * i.iq + vd;
    let ni = br * i.iq + bi * i.id + vq - we * lambda_m;
    let inv = 1.0 / (ar * ar + ai * ai);
    Currents {
        id: (nr * ar + ni * ai) * inv,
        iq: (ni * ar - nr * ai) * inv,
    }
}

/// Back-EMF-free magnetic energy of the dq model, `1.5 · ½ L (id² + iq²)` [J]
/// (amplitude-invariant transform: power = 1.5 (vd id + vq iq)).
pub fn magnetic_energy(i: Currents, l: f64) -> f64 {
    0.75 * l * (i.id * i.id + i.iq * i.iq)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locked_rotor_step_approaches_v_over_r() {
        let (l, r) = (15e-3, 1.53);
        let mut i = Currents::default();
        for _ in 0..200_000 {
            i = cayley_step(i, 0.0, 10.0, 0.0, r, l, 10.0, 0.014, l / 5e-6);
        }
        assert!((i.iq - 10.0 / r).abs() < 1e-9, "{i:?}");
        assert!(i.id.abs() < 1e-12);
    }
}
