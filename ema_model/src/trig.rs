//! Cheap, accurate trigonometry for the 10 kHz loop: one `sin_cos` per
//! control period, everything else by rotation of a known phasor; and the
//! two scalar helpers the loop uses with it (rounding, symmetric clamp).

use std::f64::consts::TAU;

/// A unit phasor `(cos θ, sin θ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phasor {
    /// cos θ.
    pub c: f64,
    /// sin θ.
    pub s: f64,
}

impl std::ops::Mul for Phasor {
    type Output = Phasor;

    /// Product `e^{ja} e^{jb} = e^{j(a+b)}`.
    #[inline]
    fn mul(self, o: Phasor) -> Phasor {
        Phasor {
            c: self.c * o.c - self.s * o.s,
            s: self.c * o.s + self.s * o.c,
        }
    }
}

impl Phasor {
    /// `e^{jθ}` by `sin_cos`.
    #[inline]
    pub fn new(theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self { c, s }
    }

    /// `e^{jnθ}` by binary exponentiation (error ~ n ε). The square after
    /// the highest set bit, which nothing uses, is not computed.
    #[inline]
    pub fn pow(self, mut n: u32) -> Phasor {
        let mut r = Phasor { c: 1.0, s: 0.0 };
        let mut b = self;
        while n > 0 {
            if n & 1 == 1 {
                r = r * b;
            }
            n >>= 1;
            if n > 0 {
                b = b * b;
            }
        }
        r
    }

    /// `e^{j(θ+δ)}` from this `e^{jθ}` for any `δ`, by the rotation
    /// [`small_rotation`]`(δ)` (a Taylor series when the reduced `|δ| < 0.05`).
    #[inline]
    pub fn rotated(self, delta: f64) -> Phasor {
        self * small_rotation(delta)
    }
}

/// Integer powers of one phasor from a shared table of repeated squares
/// `z^(2^k)`: each power is the product over its set bits, so several
/// harmonics of one angle cost one table (a few squarings) plus a product
/// per set bit.
#[derive(Debug, Clone, Copy)]
pub struct PowerTable {
    sq: [Phasor; 16],
}

impl PowerTable {
    /// Squares of `z` up to `z^(2^(bits−1))` (`bits ≤ 16`).
    #[inline]
    pub fn new(z: Phasor, bits: u32) -> Self {
        let mut sq = [Phasor { c: 1.0, s: 0.0 }; 16];
        sq[0] = z;
        for k in 1..bits.min(16) as usize {
            sq[k] = sq[k - 1] * sq[k - 1];
        }
        Self { sq }
    }

    /// Bits needed for exponents up to `n`.
    pub fn bits_for(n: u32) -> u32 {
        32 - n.leading_zeros()
    }

    /// `z^n` for `n < 2^bits` of the table: the product, from `1`, of the
    /// squares of the set bits of `n` in ascending order (the loop visits
    /// only the set bits, `trailing_zeros` of what is left).
    #[inline]
    pub fn pow(&self, n: u32) -> Phasor {
        let mut r = Phasor { c: 1.0, s: 0.0 };
        let mut m = n;
        while m != 0 {
            r = r * self.sq[m.trailing_zeros() as usize];
            m &= m - 1;
        }
        r
    }
}

/// `e^{jδ}` for any `δ`; fast for small reduced angles.
#[inline]
pub fn small_rotation(delta: f64) -> Phasor {
    let d = if delta.abs() > std::f64::consts::PI {
        delta - TAU * (delta / TAU).round()
    } else {
        delta
    };
    let d2 = d * d;
    if d2 < 1.6e-5 {
        // |d| < 4e-3 (sensor angle errors): truncation below 6e-18.
        let c = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0));
        let s = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0)));
        Phasor { c, s }
    } else if d2 < 2.5e-3 {
        // cos: 1 − d²/2 + d⁴/24 − d⁶/720 + d⁸/40320; sin: d − d³/6 + d⁵/120 − d⁷/5040
        let c = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 / 40320.0)));
        let s = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 / 5040.0)));
        Phasor { c, s }
    } else {
        Phasor::new(d)
    }
}

/// Round to nearest (ties to even) without a libm call, exact for
/// `|x| < 2^51`; larger values are returned by `f64::round`.
#[inline]
pub fn round_fast(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    if x.abs() < 2_251_799_813_685_248.0 {
        (x + MAGIC) - MAGIC
    } else {
        x.round()
    }
}

/// `x.clamp(-a, a)` for a bound `a >= 0`: the comparisons of `f64::clamp`
/// in the same order (so the same result for every `x`, NaN and signed
/// zeros included) without its `min <= max` assertion, which costs a
/// compare and a branch per call at ~15 clamps a control period. The
/// bounds are validated parameters, so the assertion never fired.
#[inline(always)]
pub fn clamp_sym(x: f64, a: f64) -> f64 {
    let mut y = x;
    if y < -a {
        y = -a;
    }
    if y > a {
        y = a;
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamp_sym_matches_clamp() {
        for a in [0.0, 0.5, 28.0] {
            for x in [-30.0, -28.0, -0.5, -0.0, 0.0, 1e-300, 0.5, 27.9, 28.0, 1e9] {
                assert_eq!(clamp_sym(x, a).to_bits(), x.clamp(-a, a).to_bits());
            }
            assert!(clamp_sym(f64::NAN, a).is_nan());
        }
    }

    #[test]
    fn rotation_matches_sin_cos() {
        for k in -2000..2000 {
            let theta = 0.731 * k as f64;
            let delta = 1e-5 * k as f64
                + if k % 7 == 0 {
                    20.0 * std::f64::consts::PI
                } else {
                    0.0
                };
            let a = Phasor::new(theta).rotated(delta);
            let b = Phasor::new(theta + delta);
            // The reference itself carries the rounding of θ + δ (≈ |θ| ε).
            let tol = 4.0 * (theta.abs() + delta.abs() + 1.0) * f64::EPSILON;
            assert!((a.c - b.c).abs() < tol && (a.s - b.s).abs() < tol, "{k}");
        }
    }

    #[test]
    fn pow_matches_sin_cos() {
        for k in 0..500 {
            let th = -40.0 + 0.1731 * k as f64;
            let a = Phasor::new(th).pow(24);
            let b = Phasor::new(24.0 * th);
            // 24 θ rounds by up to 24 |θ| ε/2; the power adds ~24 ε.
            let tol = 24.0 * (th.abs() + 2.0) * f64::EPSILON;
            assert!((a.c - b.c).abs() < tol && (a.s - b.s).abs() < tol);
        }
    }

    #[test]
    fn power_table_matches_pow() {
        let z = Phasor::new(0.9173);
        let bits = PowerTable::bits_for(40);
        assert_eq!(bits, 6);
        let t = PowerTable::new(z, bits);
        for n in 0..(1u32 << bits) {
            let (a, b) = (t.pow(n), z.pow(n));
            let tol = 4.0 * (n as f64 + 1.0) * f64::EPSILON;
            assert!((a.c - b.c).abs() < tol && (a.s - b.s).abs() < tol, "{n}");
        }
        assert_eq!(t.pow(0), Phasor { c: 1.0, s: 0.0 });
    }

    #[test]
    fn round_fast_matches_round_ties_even() {
        for x in [
            -2.5, -1.5, -0.5, 0.49999, 0.5, 1.5, 2.5, 1234.5678, -9.87e10,
        ] {
            assert_eq!(round_fast(x), x.round_ties_even());
        }
    }
}
