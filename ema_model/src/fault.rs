//! Control hardover (§5): from `t_FI` the COM lane's voltage demands are
//! replaced and held at `(vq_f, vd_f)`; worst case `vq_f = ±Vmax`, `vd_f = 0`,
//! or both drawn uniformly in ±Vmax from a seed.

use crate::rng::{stream, Rng};
use thiserror::Error;

/// Kind of hardover (`ema_msgs/srv/InjectFault.kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HardoverKind {
    /// `vq`, `vd` as given (`HARDOVER = 0`).
    Given,
    /// `vq`, `vd` uniform in ±Vmax from the seed (`HARDOVER_RANDOM = 1`).
    Random,
}

impl HardoverKind {
    /// From the service's `kind` byte.
    pub fn from_code(code: u8) -> Result<Self, FaultError> {
        match code {
            0 => Ok(Self::Given),
            1 => Ok(Self::Random),
            k => Err(FaultError::UnknownKind(k)),
        }
    }
}

/// A hardover request, as the fault service receives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardoverRequest {
    /// Kind.
    pub kind: HardoverKind,
    /// Held quadrature voltage [V] (kind `Given`).
    pub vq: f64,
    /// Held direct voltage [V] (kind `Given`).
    pub vd: f64,
    /// Seed (kind `Random`).
    pub seed: u64,
    /// Delay from now [s] of twin time.
    pub delay: f64,
}

/// The resolved voltages of a hardover [V].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hardover {
    /// `vq_f` [V].
    pub vq: f64,
    /// `vd_f` [V].
    pub vd: f64,
}

/// Why a hardover request is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FaultError {
    /// Unknown `kind` code.
    #[error("unknown fault kind {0} (0 = HARDOVER, 1 = HARDOVER_RANDOM)")]
    UnknownKind(u8),
    /// A non-finite number.
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    /// A voltage beyond ±Vmax.
    #[error("{field} = {value} V is outside ±Vmax = ±{vmax} V")]
    VoltageOutOfRange {
        /// Field name.
        field: &'static str,
        /// Value [V].
        value: f64,
        /// Vmax [V].
        vmax: f64,
    },
    /// Negative delay.
    #[error("delay = {0} s is negative")]
    NegativeDelay(f64),
    /// Too long a delay.
    #[error("delay = {0} s is longer than the maximum {1} s")]
    DelayTooLong(f64, f64),
    /// A hardover is already armed or acting.
    #[error("a hardover is already armed or active; call reset first")]
    AlreadyArmed,
}

/// Longest accepted delay [s] (one day of twin time).
pub const MAX_DELAY: f64 = 86_400.0;

impl HardoverRequest {
    /// Validates the request against `vmax` [V] and resolves the voltages.
    /// Nothing is changed on error.
    pub fn resolve(&self, vmax: f64) -> Result<Hardover, FaultError> {
        if !self.delay.is_finite() {
            return Err(FaultError::NonFinite("delay"));
        }
        if self.delay < 0.0 {
            return Err(FaultError::NegativeDelay(self.delay));
        }
        if self.delay > MAX_DELAY {
            return Err(FaultError::DelayTooLong(self.delay, MAX_DELAY));
        }
        match self.kind {
            HardoverKind::Given => {
                for (field, v) in [("vq", self.vq), ("vd", self.vd)] {
                    if !v.is_finite() {
                        return Err(FaultError::NonFinite(field));
                    }
                    if v.abs() > vmax {
                        return Err(FaultError::VoltageOutOfRange {
                            field,
                            value: v,
                            vmax,
                        });
                    }
                }
                Ok(Hardover {
                    vq: self.vq,
                    vd: self.vd,
                })
            }
            HardoverKind::Random => Ok(random_hardover(self.seed, vmax)),
        }
    }
}

/// `(vq, vd)` drawn uniformly in ±`vmax` from `seed` (hardover stream).
pub fn random_hardover(seed: u64, vmax: f64) -> Hardover {
    let mut r = Rng::new(seed, stream::HARDOVER);
    let vq = r.symmetric(vmax);
    let vd = r.symmetric(vmax);
    Hardover { vq, vd }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(vq: f64, vd: f64, delay: f64) -> HardoverRequest {
        HardoverRequest {
            kind: HardoverKind::Given,
            vq,
            vd,
            seed: 0,
            delay,
        }
    }

    #[test]
    fn refuses_bad_requests() {
        assert!(matches!(
            req(f64::NAN, 0.0, 0.0).resolve(28.0),
            Err(FaultError::NonFinite("vq"))
        ));
        assert!(matches!(
            req(0.0, 30.0, 0.0).resolve(28.0),
            Err(FaultError::VoltageOutOfRange { field: "vd", .. })
        ));
        assert!(matches!(
            req(1.0, 0.0, -1.0).resolve(28.0),
            Err(FaultError::NegativeDelay(_))
        ));
        assert!(HardoverKind::from_code(7).is_err());
        assert_eq!(req(-28.0, 0.0, 0.5).resolve(28.0).unwrap().vq, -28.0);
    }

    #[test]
    fn random_is_seeded_and_in_range() {
        let a = random_hardover(5, 28.0);
        assert_eq!(a, random_hardover(5, 28.0));
        assert_ne!(a, random_hardover(6, 28.0));
        assert!(a.vq.abs() <= 28.0 && a.vd.abs() <= 28.0);
    }
}
