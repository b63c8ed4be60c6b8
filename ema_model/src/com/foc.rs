//! Clarke–Park transform: the exact inverse of the amplitude-invariant
//! inverse Park of [`crate::sensors::inverse_park`]:
//! `id = ⅔ (ia cos θ + ib cos(θ − 2π/3) + ic cos(θ + 2π/3))`,
//! `iq = −⅔ (ia sin θ + ib sin(θ − 2π/3) + ic sin(θ + 2π/3))`.

const C120: f64 = -0.5;
const S120: f64 = 0.866_025_403_784_438_6;

/// `(id, iq)` [A] from phase currents at the angle with `(cos θ, sin θ) = (c, s)`.
#[inline]
pub fn park(i_abc: &[f64; 3], c: f64, s: f64) -> (f64, f64) {
    let cm = c * C120 + s * S120;
    let sm = s * C120 - c * S120;
    let cp = c * C120 - s * S120;
    let sp = s * C120 + c * S120;
    let [ia, ib, ic] = *i_abc;
    let k = 2.0 / 3.0;
    (
        k * (ia * c + ib * cm + ic * cp),
        -k * (ia * s + ib * sm + ic * sp),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::inverse_park;

    #[test]
    fn park_inverts_inverse_park() {
        for k in 0..50 {
            let th = -3.0 + 0.41 * k as f64;
            let (c, s) = (th.cos(), th.sin());
            let abc = inverse_park(1.25, -0.4, c, s);
            let (d, q) = park(&abc, c, s);
            assert!((d - 1.25).abs() < 1e-14 && (q + 0.4).abs() < 1e-14);
        }
    }
}
