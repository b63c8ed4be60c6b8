//! d-axis command monitor `[A24]` (beyond the paper, `osm_filter:
//! extended`): the COM/MON cross-check of the control law on the d axis.
//!
//! The COM lane's d-axis current loop is a known law: the PI of §4.1 on
//! `e = id,ref − id` with `id,ref = 0` (no field weakening,
//! docs/model-spec.md §4). Unsaturated, its output moves by
//!
//! ```text
//! y_k − y_{k−1} = Kp (e_k − e_{k−1}) + Ki Ts e_{k−1}
//! ```
//!
//! from one sample to the next. The MON lane replicates that law on its own
//! measurement `e = −id,MON` (the phase currents through Park with the MON
//! encoder's angle) and compares it with the d-axis command the COM lane
//! transmits to the inverter, `vd_c`. Over an interval `dt` (one `Ts` in
//! the twin, one topic period in `ema_monitor`), with the integral by the
//! trapezoidal rule:
//!
//! ```text
//! r = Δvd_c − Kp Δe − Ki dt (e + e_prev)/2                          [V]
//! z ← z e^{−dt/τ_d} + r        (the residual, accumulated over ≈ τ_d)
//! value |z|,  symptom |z| > V_d
//! ```
//!
//! persisting `d_command_count` samples. An interval in which the command
//! is on the voltage limit (at either end: `|vd_c| ≥ Umax − m` of the
//! current PI, or `|v_c| ≥ Vdc/√3 − m` with the vector limit, `m` =
//! `d_command_limit_margin`) adds nothing: the law is saturated there, and
//! the replica does not follow the anti-windup. Neither does an interval
//! with the inverter off (no command transmitted). The margin covers the
//! `ema_monitor` node, whose `vd`, `vq` are the applied voltages in the
//! rotor frame (the command rotated by the COM lane's small angle error).
//!
//! The replica holds no integrator of its own (it predicts the *change* of
//! the command, so the COM/MON sensor offsets do not accumulate); it reads
//! no COM-lane state, only the transmitted command, the design constants
//! `Kp`, `Ki`, `Umax`, and the MON sensors.
//!
//! *What it adds.* A control hardover holds `(vq_f, vd_f)` whatever the
//! currents do: `id` goes where the held voltage drives it (`vd_f/R` at a
//! standstill, `≈ (vq_f − ωe λm)/(ωe L)` through the dq cross-coupling when
//! the motor turns), while the law would move `vd_c` by `Ki Ts id` every
//! sample to bring it back. `|z|` grows by that amount per sample from the
//! first milliseconds of the fault, whether or not the output has moved
//! yet. The paper's monitors see a hardover only through its consequences
//! (speed, deviation, `|iq|`), which a motor stalled against the load, or
//! drifting at a few hundredths of a rad/s, may give late or never.

/// What the COM lane transmits to the inverter at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverterCommand {
    /// `vd_c` [V].
    pub vd: f64,
    /// `vq_c` [V].
    pub vq: f64,
    /// The inverter is on (the command is applied).
    pub enabled: bool,
}

/// One transmitted command and the MON lane's `id,MON` at the sample it was
/// computed for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DCommand {
    /// `id,MON` [A].
    pub id: f64,
    /// The transmitted command.
    pub v: InverterCommand,
}

/// The MON-lane replica of the d-axis current law and its residual.
#[derive(Debug, Clone, PartialEq)]
pub struct DAxisReplica {
    kp: f64,
    ki: f64,
    /// `Umax − m` of the current PI [V].
    u_max: f64,
    /// `(Vdc/√3 − m)²` when the vector limit applies [V²] (∞ otherwise).
    v_max_sq: f64,
    /// `1/τ_d` [1/s].
    inv_tau: f64,
    /// `e^{−dt/τ_d}` for the last `dt` (`dt` [s], decay).
    decay: (f64, f64),
    /// The previous command and whether the law was silent on it.
    prev: Option<(DCommand, bool)>,
    /// Accumulated residual `z` [V].
    z: f64,
}

impl DAxisReplica {
    /// With the current PI's `kp` [V/A], `ki` [V/(A·s)], output limit
    /// `u_max` [V], the vector limit `v_max` [V] (`f64::INFINITY` for the
    /// per-axis limit), the limit margin `margin` [V] and the accumulation
    /// time `tau` [s].
    pub fn new(kp: f64, ki: f64, u_max: f64, v_max: f64, margin: f64, tau: f64) -> Self {
        Self {
            kp,
            ki,
            u_max: u_max - margin,
            v_max_sq: (v_max - margin).max(0.0).powi(2),
            inv_tau: 1.0 / tau,
            decay: (f64::NAN, f64::NAN),
            prev: None,
            z: 0.0,
        }
    }

    /// Whether the law says nothing about this command: the inverter is
    /// off, or the command is on the voltage limit.
    fn silent(&self, c: &DCommand) -> bool {
        let v = &c.v;
        !v.enabled || v.vd.abs() >= self.u_max || v.vd * v.vd + v.vq * v.vq >= self.v_max_sq
    }

    /// One interval of `dt` [s] ending with the command `cmd`. Returns
    /// `|z|` [V].
    #[inline]
    pub fn step(&mut self, cmd: DCommand, dt: f64) -> f64 {
        if dt != self.decay.0 {
            self.decay = (dt, (-dt * self.inv_tau).exp());
        }
        let silent = self.silent(&cmd);
        let r = match self.prev {
            Some((a, false)) if !silent => {
                let b = cmd;
                let (e0, e1) = (-a.id, -b.id);
                (b.v.vd - a.v.vd) - self.kp * (e1 - e0) - self.ki * dt * 0.5 * (e0 + e1)
            }
            _ => 0.0,
        };
        self.z = self.z * self.decay.1 + r;
        self.prev = Some((cmd, silent));
        self.z.abs()
    }

    /// Forgets the previous command and the residual.
    pub fn reset(&mut self) {
        self.prev = None;
        self.z = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KP: f64 = 2.78;
    const KI: f64 = 4.1e3;
    const TS: f64 = 1e-4;

    fn cmd(id: f64, vd: f64, vq: f64) -> DCommand {
        DCommand {
            id,
            v: InverterCommand {
                vd,
                vq,
                enabled: true,
            },
        }
    }

    fn replica() -> DAxisReplica {
        DAxisReplica::new(KP, KI, 28.0, f64::INFINITY, 1.0, 5e-3)
    }

    /// The COM law itself (forward Euler, as `com::pi`), written out.
    fn com_law(ids: &[f64]) -> Vec<f64> {
        let mut z = 0.0;
        ids.iter()
            .map(|&id| {
                let e = -id;
                let y = KP * e + KI * z;
                z += TS * e;
                y
            })
            .collect()
    }

    #[test]
    fn the_law_itself_gives_only_the_trapezoid_error() {
        // A 77 Hz, 3 A ripple of id (the drivetrain mode in a loaded hold).
        let ids: Vec<f64> = (0..2000)
            .map(|k| 3.0 * (484.0 * k as f64 * TS).sin())
            .collect();
        let vd = com_law(&ids);
        let mut r = replica();
        let peak = ids
            .iter()
            .zip(&vd)
            .map(|(&id, &vd)| r.step(cmd(id, vd, 0.0), TS))
            .fold(0.0, f64::max);
        // The replica's trapezoid differs from the COM law's forward Euler
        // by Ki Ts Δe/2 per sample, which telescopes: |z| ≤ Ki Ts/2 times
        // the swing of e (6 A), 1.23 V, a quarter of the 5 V threshold.
        assert!(peak > 0.0 && peak <= 0.5 * KI * TS * 6.0, "{peak}");
    }

    #[test]
    fn a_held_command_builds_the_residual_at_ki_ts_id_per_sample() {
        let mut r = replica();
        let mut v = 0.0;
        for _ in 0..20 {
            v = r.step(cmd(2.0, -7.0, 10.0), TS);
        }
        // 19 intervals of Ki Ts · 2 A = 0.82 V each, decayed by
        // e^{−Ts/τd} per sample: z = 0.82 (1 − d^19)/(1 − d).
        let d = (-TS / 5e-3_f64).exp();
        let expected = KI * TS * 2.0 * (1.0 - d.powi(19)) / (1.0 - d);
        assert!(
            (v - expected).abs() < 1e-9 * expected,
            "{v} against {expected}"
        );
    }

    #[test]
    fn saturated_or_missing_commands_add_nothing() {
        let mut r = replica();
        r.step(cmd(2.0, 28.0, 0.0), TS);
        assert_eq!(r.step(cmd(2.0, 28.0, 0.0), TS), 0.0);
        let mut off = cmd(2.0, 1.0, 0.0);
        off.v.enabled = false;
        assert_eq!(r.step(off, TS), 0.0);
        assert_eq!(r.step(cmd(2.0, 1.0, 0.0), TS), 0.0);
        r.step(cmd(2.0, 27.5, 0.0), TS);
        assert_eq!(r.step(cmd(2.0, 27.5, 0.0), TS), 0.0, "within the margin");
        let mut v = DAxisReplica::new(KP, KI, 28.0, 28.0, 1.0, 5e-3);
        v.step(cmd(2.0, 1.0, 28.0), TS);
        assert_eq!(v.step(cmd(2.0, 1.0, 28.0), TS), 0.0);
    }
}
