//! Range checks of [`ModelParams`], each failure naming the dotted key.

use super::ModelParams;
use thiserror::Error;

/// A parameter problem. Every variant names what is wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// The text is not YAML.
    #[error("parameter file is not valid YAML: {0}")]
    Yaml(String),
    /// The YAML is not in the ROS 2 parameter-file layout.
    #[error("parameter file layout: {0}")]
    Layout(String),
    /// A `-p key=value` key that cannot be a parameter name.
    #[error("bad parameter name `{0}`")]
    BadKey(String),
    /// A name that is not a parameter (or is a group of them).
    #[error("parameter `{key}` {reason}")]
    Unknown {
        /// Dotted key.
        key: String,
        /// Why it is not a parameter.
        reason: String,
    },
    /// Unknown key or wrong type (from deserialisation).
    #[error("parameter `{key}`: {reason}")]
    Invalid {
        /// Dotted key.
        key: String,
        /// What serde said.
        reason: String,
    },
    /// A value outside its valid range.
    #[error("parameter `{key}` = {value}: {expected}")]
    OutOfRange {
        /// Dotted key.
        key: String,
        /// The offending value, as text.
        value: String,
        /// The valid range.
        expected: String,
    },
}

impl ParamError {
    /// The dotted name of the parameter at fault, when one is.
    pub fn key(&self) -> Option<&str> {
        match self {
            ParamError::Unknown { key, .. }
            | ParamError::Invalid { key, .. }
            | ParamError::OutOfRange { key, .. } => Some(key),
            ParamError::BadKey(key) => Some(key),
            ParamError::Yaml(_) | ParamError::Layout(_) => None,
        }
    }
}

fn bad(key: &str, value: impl std::fmt::Display, expected: &str) -> ParamError {
    ParamError::OutOfRange {
        key: key.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

fn positive(key: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(key, v, "must be finite and > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(key, v, "must be finite and >= 0"))
    }
}

fn finite(key: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(bad(key, v, "must be finite"))
    }
}

/// A monitor filter's cut-off `fc` [Hz]: finite, > 0 and below the Nyquist
/// frequency `1/(2 Ts)` of the sample time `ts` [s].
fn cutoff_below_nyquist(key: &str, fc: f64, ts: f64) -> Result<(), ParamError> {
    positive(key, fc)?;
    if fc >= 0.5 / ts {
        return Err(bad(key, fc, "must be below the Nyquist frequency 1/(2 Ts)"));
    }
    Ok(())
}

fn count(key: &str, v: u32) -> Result<(), ParamError> {
    if v >= 1 {
        Ok(())
    } else {
        Err(bad(key, v, "must be >= 1"))
    }
}

impl ModelParams {
    /// Checks every range; the first failure names its dotted key. The
    /// groups are checked in file order, each by its own function.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_sim()?;
        self.validate_motor()?;
        self.validate_drivetrain()?;
        self.validate_brakes_inverter_thermal()?;
        self.validate_load()?;
        self.validate_sensors()?;
        self.validate_control_ses()?;
        self.validate_monitors()?;
        self.validate_initial_scenario()?;
        Ok(())
    }

    /// `sim.*`: the sample time and the sub-steps.
    fn validate_sim(&self) -> Result<(), ParamError> {
        let s = &self.sim;
        positive("sim.ts", s.ts)?;
        if s.ts > 1e-2 {
            return Err(bad("sim.ts", s.ts, "must be <= 1e-2 s"));
        }
        if !(1..=1000).contains(&s.substeps) {
            return Err(bad("sim.substeps", s.substeps, "must be in 1..=1000"));
        }
        Ok(())
    }

    /// `motor.*`: Table 3, the losses and the cogging harmonics.
    fn validate_motor(&self) -> Result<(), ParamError> {
        let m = &self.motor;
        positive("motor.l", m.l)?;
        positive("motor.r", m.r)?;
        positive("motor.lambda_m", m.lambda_m)?;
        if !(1..=100).contains(&m.pole_pairs) {
            return Err(bad("motor.pole_pairs", m.pole_pairs, "must be in 1..=100"));
        }
        positive("motor.j_m", m.j_m)?;
        non_negative("motor.t_sfm", m.t_sfm)?;
        positive("motor.omega_sfm", m.omega_sfm)?;
        non_negative("motor.d_vfm", m.d_vfm)?;
        finite("motor.r_temp_coeff", m.r_temp_coeff)?;
        if m.r_temp_coeff.abs() > 0.1 {
            return Err(bad(
                "motor.r_temp_coeff",
                m.r_temp_coeff,
                "must be in [-0.1, 0.1] 1/K",
            ));
        }
        let n = m.cogging_amplitudes.len();
        if m.cogging_indices.len() != n || m.cogging_phases.len() != n {
            return Err(bad(
                "motor.cogging_indices",
                format!(
                    "{} / {} / {}",
                    n,
                    m.cogging_indices.len(),
                    m.cogging_phases.len()
                ),
                "cogging_amplitudes, cogging_indices and cogging_phases must have the same length",
            ));
        }
        for (i, a) in m.cogging_amplitudes.iter().enumerate() {
            non_negative(&format!("motor.cogging_amplitudes[{i}]"), *a)?;
        }
        for (i, p) in m.cogging_phases.iter().enumerate() {
            finite(&format!("motor.cogging_phases[{i}]"), *p)?;
        }
        for (i, k) in m.cogging_indices.iter().enumerate() {
            if *k == 0 || *k > 1000 {
                return Err(bad(
                    &format!("motor.cogging_indices[{i}]"),
                    k,
                    "must be in 1..=1000",
                ));
            }
        }
        Ok(())
    }

    /// `drivetrain.*`: Table 3, the freeplay and the end stops.
    fn validate_drivetrain(&self) -> Result<(), ParamError> {
        let d = &self.drivetrain;
        positive("drivetrain.tau_g", d.tau_g)?;
        positive("drivetrain.theta_o_max", d.theta_o_max)?;
        positive("drivetrain.k_s_min", d.k_s_min)?;
        non_negative("drivetrain.gamma_k", d.gamma_k)?;
        non_negative("drivetrain.d_s", d.d_s)?;
        positive("drivetrain.j_o", d.j_o)?;
        non_negative("drivetrain.t_sfo", d.t_sfo)?;
        positive("drivetrain.omega_sfo", d.omega_sfo)?;
        non_negative("drivetrain.d_vfo", d.d_vfo)?;
        non_negative("drivetrain.freeplay", d.freeplay)?;
        if !(d.gear_efficiency > 0.0 && d.gear_efficiency <= 1.0) {
            return Err(bad(
                "drivetrain.gear_efficiency",
                d.gear_efficiency,
                "must be in (0, 1]",
            ));
        }
        positive("drivetrain.theta_stop", d.theta_stop)?;
        if d.theta_stop < d.theta_o_max {
            return Err(bad(
                "drivetrain.theta_stop",
                d.theta_stop,
                "must be >= drivetrain.theta_o_max",
            ));
        }
        non_negative("drivetrain.k_stop", d.k_stop)?;
        non_negative("drivetrain.d_stop", d.d_stop)?;
        Ok(())
    }

    /// `brakes.*`, `inverter.*` and `thermal.*`.
    fn validate_brakes_inverter_thermal(&self) -> Result<(), ParamError> {
        let b = &self.brakes;
        non_negative("brakes.k_b", b.k_b)?;
        non_negative("brakes.d_b", b.d_b)?;
        non_negative("brakes.engage_delay", b.engage_delay)?;

        let i = &self.inverter;
        positive("inverter.v_dc", i.v_dc)?;
        non_negative("inverter.r_d", i.r_d)?;

        let t = &self.thermal;
        positive("thermal.c_th", t.c_th)?;
        positive("thermal.r_th", t.r_th)?;
        finite("thermal.t_amb", t.t_amb)?;
        finite("thermal.t_init", t.t_init)?;
        Ok(())
    }

    /// `load.*`: Table 2, each harmonic below the plant step's Nyquist frequency.
    fn validate_load(&self) -> Result<(), ParamError> {
        let s = &self.sim;
        let l = &self.load;
        finite("load.static_torque", l.static_torque)?;
        let n = l.harmonic_amplitudes.len();
        if l.harmonic_frequencies.len() != n || l.harmonic_phases.len() != n {
            return Err(bad(
                "load.harmonic_frequencies",
                format!("{} / {} / {}", n, l.harmonic_frequencies.len(), l.harmonic_phases.len()),
                "harmonic_amplitudes, harmonic_frequencies and harmonic_phases must have the same length",
            ));
        }
        for j in 0..n {
            finite(
                &format!("load.harmonic_amplitudes[{j}]"),
                l.harmonic_amplitudes[j],
            )?;
            non_negative(
                &format!("load.harmonic_frequencies[{j}]"),
                l.harmonic_frequencies[j],
            )?;
            finite(&format!("load.harmonic_phases[{j}]"), l.harmonic_phases[j])?;
            if l.harmonic_frequencies[j] >= 0.5 / self.h() {
                return Err(bad(
                    &format!("load.harmonic_frequencies[{j}]"),
                    l.harmonic_frequencies[j],
                    "must be below the plant step's Nyquist frequency",
                ));
            }
        }
        non_negative("load.random_rms", l.random_rms)?;
        positive("load.random_f_low", l.random_f_low)?;
        positive("load.random_f_high", l.random_f_high)?;
        if l.random_f_low >= l.random_f_high || l.random_f_high >= 0.25 / s.ts {
            return Err(bad(
                "load.random_f_high",
                l.random_f_high,
                "need random_f_low < random_f_high < 1/(4 Ts)",
            ));
        }

        non_negative("load.extra_max", l.extra_max)?;
        Ok(())
    }

    /// `sensors.*`: the Table 1 channels and the speed filter.
    fn validate_sensors(&self) -> Result<(), ParamError> {
        let s = &self.sim;
        let se = &self.sensors;
        for (name, ch) in [
            ("current", &se.current),
            ("resolver", &se.resolver),
            ("mon_encoder", &se.mon_encoder),
            ("output_encoder", &se.output_encoder),
            ("temperature", &se.temperature),
        ] {
            positive(&format!("sensors.{name}.range"), ch.range)?;
            positive(&format!("sensors.{name}.resolution"), ch.resolution)?;
            non_negative(&format!("sensors.{name}.accuracy"), ch.accuracy)?;
            finite(&format!("sensors.{name}.bias"), ch.bias)?;
            non_negative(&format!("sensors.{name}.noise_sigma"), ch.noise_sigma)?;
        }
        positive("sensors.speed_filter_fc", se.speed_filter_fc)?;
        if se.speed_filter_fc >= 0.5 / s.ts {
            return Err(bad(
                "sensors.speed_filter_fc",
                se.speed_filter_fc,
                "must be below the Nyquist frequency 1/(2 Ts)",
            ));
        }
        Ok(())
    }

    /// `control.*` (Table 4) and `ses.*`.
    fn validate_control_ses(&self) -> Result<(), ParamError> {
        let c = &self.control;
        positive("control.theta_cmd_max", c.theta_cmd_max)?;
        positive("control.theta_rate_max", c.theta_rate_max)?;
        for (name, pi) in [
            ("position", &c.position),
            ("speed", &c.speed),
            ("current", &c.current),
        ] {
            non_negative(&format!("control.{name}.kp"), pi.kp)?;
            non_negative(&format!("control.{name}.ki"), pi.ki)?;
            non_negative(&format!("control.{name}.kaw"), pi.kaw)?;
            positive(&format!("control.{name}.limit"), pi.limit)?;
        }
        positive("control.iq_max", c.iq_max)?;

        let e = &self.ses;
        non_negative("ses.k_ses", e.k_ses)?;
        positive("ses.a_ses", e.a_ses)?;
        positive("ses.b_ses", e.b_ses)?;
        Ok(())
    }

    /// `monitors.*`: the thresholds, counts and cut-offs of §6.
    fn validate_monitors(&self) -> Result<(), ParamError> {
        let s = &self.sim;
        let mo = &self.monitors;
        positive("monitors.osm_threshold", mo.osm_threshold)?;
        count("monitors.osm_count", mo.osm_count)?;
        cutoff_below_nyquist("monitors.osm_filter_hz", mo.osm_filter_hz, s.ts)?;
        positive("monitors.over_current_threshold", mo.over_current_threshold)?;
        count("monitors.over_current_count", mo.over_current_count)?;
        positive("monitors.currents_sum_threshold", mo.currents_sum_threshold)?;
        count("monitors.currents_sum_count", mo.currents_sum_count)?;
        positive("monitors.mechanical_threshold", mo.mechanical_threshold)?;
        count("monitors.mechanical_count", mo.mechanical_count)?;
        positive("monitors.position_threshold", mo.position_threshold)?;
        count("monitors.position_count", mo.position_count)?;
        finite("monitors.temperature_threshold", mo.temperature_threshold)?;
        count("monitors.temperature_count", mo.temperature_count)?;
        positive("monitors.runaway_speed", mo.runaway_speed)?;
        positive("monitors.runaway_deviation", mo.runaway_deviation)?;
        cutoff_below_nyquist("monitors.runaway_filter_hz", mo.runaway_filter_hz, s.ts)?;
        count("monitors.runaway_count", mo.runaway_count)?;
        positive(
            "monitors.current_magnitude_threshold",
            mo.current_magnitude_threshold,
        )?;
        count(
            "monitors.current_magnitude_count",
            mo.current_magnitude_count,
        )?;
        positive("monitors.sustained_threshold", mo.sustained_threshold)?;
        cutoff_below_nyquist("monitors.sustained_filter_hz", mo.sustained_filter_hz, s.ts)?;
        count("monitors.sustained_count", mo.sustained_count)?;
        positive("monitors.d_command_threshold", mo.d_command_threshold)?;
        positive("monitors.d_command_tau", mo.d_command_tau)?;
        positive("monitors.d_command_limit_margin", mo.d_command_limit_margin)?;
        count("monitors.d_command_count", mo.d_command_count)?;
        Ok(())
    }

    /// `initial.*` and `scenario.*`: within the stroke, the command range and the inverter voltage.
    fn validate_initial_scenario(&self) -> Result<(), ParamError> {
        let d = &self.drivetrain;
        let c = &self.control;
        let i = &self.inverter;
        let th = self.initial.theta_o;
        if !(th.is_finite() && th.abs() <= d.theta_stop) {
            return Err(bad(
                "initial.theta_o",
                th,
                "must be finite with |θo| <= theta_stop",
            ));
        }
        let sc = &self.scenario;
        if !(sc.theta_o.is_finite() && sc.theta_o.abs() <= c.theta_cmd_max) {
            return Err(bad(
                "scenario.theta_o",
                sc.theta_o,
                "must be finite with |θo| <= control.theta_cmd_max",
            ));
        }
        let vmax = i.v_dc;
        if !(sc.vq_f.is_finite() && sc.vq_f.abs() <= vmax) {
            return Err(bad(
                "scenario.vq_f",
                sc.vq_f,
                "must be finite with |vq_f| <= v_dc",
            ));
        }
        if !(sc.vd_f.is_finite() && sc.vd_f.abs() <= vmax) {
            return Err(bad(
                "scenario.vd_f",
                sc.vd_f,
                "must be finite with |vd_f| <= v_dc",
            ));
        }
        positive("scenario.t_end", sc.t_end)?;
        if !(sc.settle.is_finite() && (0.0..=3600.0).contains(&sc.settle)) {
            return Err(bad("scenario.settle", sc.settle, "must be in [0, 3600] s"));
        }
        if sc.t_end > 3600.0 {
            return Err(bad("scenario.t_end", sc.t_end, "must be <= 3600 s"));
        }
        Ok(())
    }
}
