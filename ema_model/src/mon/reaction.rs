//! Fault reaction timeline (§6): at the first confirmed fault (`t_FD`), in
//! the same sample, the inverter is disabled, the BEMF damper switched on
//! (if fitted) and the brakes commanded; they engage mechanically at
//! `t_FC = t_FD + engage_delay`.

use super::monitors::MonitorId;

/// The reaction state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reaction {
    /// Sample index of the first confirmation, if any.
    pub k_fd: Option<u64>,
    /// Monitor that confirmed first.
    pub first: Option<MonitorId>,
    /// Fault detection time `t_FD` [s].
    pub t_fd: Option<f64>,
    /// Planned brake engagement time `t_FC` [s].
    pub t_fc: Option<f64>,
}

impl Reaction {
    /// Records detection at sample `k`, time `t` [s], brakes after `delay` [s].
    pub fn detect(&mut self, k: u64, t: f64, delay: f64, first: MonitorId) {
        if self.k_fd.is_none() {
            self.k_fd = Some(k);
            self.first = Some(first);
            self.t_fd = Some(t);
            self.t_fc = Some(t + delay);
        }
    }

    /// Whether a fault has been detected (inverter off, brakes commanded).
    pub fn detected(&self) -> bool {
        self.k_fd.is_some()
    }
}
