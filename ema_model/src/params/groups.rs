//! The parameter groups. Each field's doc comment gives unit, default and,
//! for an assumption, its `docs/model-spec.md` tag `[A#]`.

use serde::{Deserialize, Serialize};

/// Integration step and randomness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// Digital control sample time `Ts` of every lane [s]. Default 1e-4 (Table 4).
    pub ts: f64,
    /// Plant sub-steps per control period, `h = Ts / substeps` [-].
    /// Default 1, justified by `ema_twin converge` (docs/model.md).
    pub substeps: u32,
    /// Seed of every random stream (load noise, sensor errors, random
    /// hardover) [-]. Default 1.
    pub seed: u64,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            ts: 1e-4,
            substeps: 1,
            seed: 1,
        }
    }
}

/// Surface-magnet PMSM (Table 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorParams {
    /// Phase inductance `L = Ld = Lq` [H]. Default 15e-3.
    pub l: f64,
    /// Phase resistance `R` at 20 °C [Ω]. Default 1.53.
    pub r: f64,
    /// Magnet flux linkage `λm` [V·s/rad = N·m/A]. Default 0.014.
    pub lambda_m: f64,
    /// Pole pairs `nd` [-]. Default 10.
    pub pole_pairs: u32,
    /// Rotor inertia `Jm` [kg·m²]. Default 4e-5.
    pub j_m: f64,
    /// Sliding (Coulomb) friction torque `Tsfm` [N·m]. Default 0.015.
    pub t_sfm: f64,
    /// "Coulomb velocity" `ωsfm` of the saturated friction law `[A4]` [rad/s]. Default 0.1.
    pub omega_sfm: f64,
    /// Viscous friction `dvfm` [N·m·s/rad]. Default 1e-4.
    pub d_vfm: f64,
    /// Temperature coefficient `α` of `R(T) = R (1 + α (T − 20))` `[A9]` [1/K].
    /// Default 0 (constant R, as the paper); copper is 0.0039.
    pub r_temp_coeff: f64,
    /// Cogging / torque-disturbance amplitudes `Thd_i` [N·m]. Default [1e-3, 7e-3, 2e-3].
    pub cogging_amplitudes: Vec<f64>,
    /// Cogging period indices `nhd_i` (harmonic of θm) [-]. Default [10, 20, 24].
    pub cogging_indices: Vec<u32>,
    /// Cogging phases `[A3]` [rad]. Default 0.
    pub cogging_phases: Vec<f64>,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            l: 15e-3,
            r: 1.53,
            lambda_m: 0.014,
            pole_pairs: 10,
            j_m: 4e-5,
            t_sfm: 0.015,
            omega_sfm: 0.1,
            d_vfm: 1e-4,
            r_temp_coeff: 0.0,
            cogging_amplitudes: vec![1e-3, 7e-3, 2e-3],
            cogging_indices: vec![10, 20, 24],
            cogging_phases: vec![0.0, 0.0, 0.0],
        }
    }
}

/// Two-DOF drivetrain (Table 3) and the end stops `[A6]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrivetrainParams {
    /// Gear ratio `τg` (motor rad per output rad) [-]. Default 500.
    pub tau_g: f64,
    /// End of the working stroke `θomax`, where stiffness is minimum [rad]. Default 0.14.
    pub theta_o_max: f64,
    /// Stiffness at `|θo| = θomax`, `ksmin` [N·m/rad]. Default 1.15e4.
    pub k_s_min: f64,
    /// Stiffness-curve parameter `γk` [N·m/rad³]. Default 1.3e5.
    pub gamma_k: f64,
    /// Drivetrain damping `ds` (acts only in contact) [N·m·s/rad]. Default 2.6.
    pub d_s: f64,
    /// Output inertia incl. the flap `Jo` [kg·m²]. Default 0.06.
    pub j_o: f64,
    /// Output sliding friction `Tsfo` [N·m]. Default 0.5.
    pub t_sfo: f64,
    /// Output "Coulomb velocity" `ωsfo` `[A4]` [rad/s]. Default 1e-3.
    pub omega_sfo: f64,
    /// Output viscous friction `dvfo` [N·m·s/rad]. Default 0.1.
    pub d_vfo: f64,
    /// Total freeplay `εp` (dead zone ±εp/2 on δ) [rad]. Default 1.3e-3.
    pub freeplay: f64,
    /// Gear efficiency `η` `[A5]` [-]: the shaft torque reaching the motor is
    /// `Ts/(τg η)` when the motor drives the load and `η Ts/τg` when the load
    /// back-drives the motor. Default 1 (ideal gear).
    pub gear_efficiency: f64,
    /// Hard end stop position `θstop` `[A6]` [rad]. Default 0.157.
    pub theta_stop: f64,
    /// End-stop penalty stiffness `kstop` `[A6]` [N·m/rad]. Default 1e6.
    pub k_stop: f64,
    /// End-stop penalty damping `dstop` `[A6]` [N·m·s/rad]. Default 1e3.
    pub d_stop: f64,
}

impl Default for DrivetrainParams {
    fn default() -> Self {
        Self {
            tau_g: 500.0,
            theta_o_max: 0.14,
            k_s_min: 1.15e4,
            gamma_k: 1.3e5,
            d_s: 2.6,
            j_o: 0.06,
            t_sfo: 0.5,
            omega_sfo: 1e-3,
            d_vfo: 0.1,
            freeplay: 1.3e-3,
            gear_efficiency: 1.0,
            theta_stop: 0.157,
            k_stop: 1e6,
            d_stop: 1e3,
        }
    }
}

/// Power-off brakes on the motor shaft.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BrakeParams {
    /// Brake stiffness `kb` [N·m/rad]. Default 150.
    pub k_b: f64,
    /// Brake damping `db` [N·m·s/rad]. Default 0.02.
    pub d_b: f64,
    /// Delay from the brake command (`t_FD`) to mechanical engagement
    /// (`t_FC`) [s]. Default 0.051 (Umbragroup figure in the paper).
    pub engage_delay: f64,
}

impl Default for BrakeParams {
    fn default() -> Self {
        Self {
            k_b: 150.0,
            d_b: 0.02,
            engage_delay: 0.051,
        }
    }
}

/// Voltage limit of the inverter and the COM-lane regulators `[A18]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VoltageLimit {
    /// `|vd|, |vq| ≤ Vdc` each (the paper's regulators and hardover).
    PerAxis,
    /// `|v| ≤ Vdc/√3` (amplitude-invariant dq, SVPWM linear range).
    Vector,
}

/// How the inverter holds the voltage between two COM updates `[A19]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VoltageHold {
    /// `(vd, vq)` constant in the rotor dq frame over `Ts` (an averaged dq
    /// model; the reference figures use it).
    Rotor,
    /// The stationary-frame vector `vαβ = e^{jθe(t_k)} (vd + j vq)` constant
    /// over `Ts` while the rotor turns (a PWM inverter's fixed duty cycles):
    /// in the rotor frame the applied vector is `e^{−j nd (θm(t) − θm(t_k))} (vd + j vq)`.
    Stationary,
}

/// What the phases do when the inverter is off and no damper is fitted `[A2]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisabledModel {
    /// Phases open, `id = iq = 0` (diode conduction neglected).
    OpenCircuit,
}

/// Inverter and BEMF damper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InverterParams {
    /// DC bus voltage `Vdc = Vmax` [V]. Default 28.
    pub v_dc: f64,
    /// Voltage limit `[A18]`. Default `per_axis`.
    pub voltage_limit: VoltageLimit,
    /// Voltage hold over `Ts` `[A19]`. Default `rotor`.
    pub voltage_hold: VoltageHold,
    /// Whether the BEMF damper is fitted. Default true.
    pub damper_fitted: bool,
    /// Damper resistance per phase `Rd` `[A1]` [Ω]. Default 15.
    pub r_d: f64,
    /// Phases when disabled without damper `[A2]`. Default `open_circuit`.
    pub disabled_model: DisabledModel,
}

impl Default for InverterParams {
    fn default() -> Self {
        Self {
            v_dc: 28.0,
            voltage_limit: VoltageLimit::PerAxis,
            voltage_hold: VoltageHold::Rotor,
            damper_fitted: true,
            r_d: 15.0,
            disabled_model: DisabledModel::OpenCircuit,
        }
    }
}

/// Stator thermal model `[A9]`: `Cth dT/dt = 1.5 R |i|² − (T − Tamb)/Rth`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThermalParams {
    /// Thermal capacity `Cth` `[A9]` [J/K]. Default 200.
    pub c_th: f64,
    /// Thermal resistance to ambient `Rth` `[A9]` [K/W]. Default 1.5.
    pub r_th: f64,
    /// Ambient temperature `Tamb` `[A9]` [°C]. Default 20.
    pub t_amb: f64,
    /// Initial stator temperature [°C]. Default 20.
    pub t_init: f64,
}

impl Default for ThermalParams {
    fn default() -> Self {
        Self {
            c_th: 200.0,
            r_th: 1.5,
            t_amb: 20.0,
            t_init: 20.0,
        }
    }
}

/// External load on the output, Table 2:
/// `Text(t) = Tstatic + Σ A_j sin(2π f_j t + φ_j) + Trand(t)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadParams {
    /// Static load `Tstatic` [N·m]; positive pushes the output toward +θ
    /// `[A7]`. Default −100 (opposing a positive deflection, `[A16]`).
    pub static_torque: f64,
    /// Whether the deterministic harmonics act. Default true.
    pub harmonics_enabled: bool,
    /// Harmonic amplitudes `A_j` [N·m]. Default [2, 3, 15, 2, 2].
    pub harmonic_amplitudes: Vec<f64>,
    /// Harmonic frequencies `f_j` [Hz]. Default [15, 20, 23, 30, 46].
    pub harmonic_frequencies: Vec<f64>,
    /// Harmonic phases `φ_j` `[A3]` [rad]. Default 0.
    pub harmonic_phases: Vec<f64>,
    /// Whether the non-deterministic part acts. Default false (the §7.3
    /// transient uses static + harmonics; `hold --loads table2` turns it on).
    pub random_enabled: bool,
    /// RMS of the band-limited noise `[A8]` [N·m]: white Gaussian noise at
    /// `Ts`, band-pass filtered (2nd-order high-pass at `random_f_low` in
    /// series with a 2nd-order low-pass at `random_f_high`, Butterworth,
    /// Tustin) and scaled to this RMS. Default 1.5.
    pub random_rms: f64,
    /// Lower band edge of the noise `[A8]` [Hz]. Default 1.
    pub random_f_low: f64,
    /// Upper band edge of the noise `[A8]` [Hz]. Default 100.
    pub random_f_high: f64,
    /// Largest accepted extra load from `/ema/load_cmd` [N·m]. Default 1000.
    pub extra_max: f64,
}

impl Default for LoadParams {
    fn default() -> Self {
        Self {
            static_torque: -100.0,
            harmonics_enabled: true,
            harmonic_amplitudes: vec![2.0, 3.0, 15.0, 2.0, 2.0],
            harmonic_frequencies: vec![15.0, 20.0, 23.0, 30.0, 46.0],
            harmonic_phases: vec![0.0; 5],
            random_enabled: false,
            random_rms: 1.5,
            random_f_low: 1.0,
            random_f_high: 100.0,
            extra_max: 1000.0,
        }
    }
}

/// Sensor error profile `[A10]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorProfile {
    /// No error and no quantisation (verification).
    Ideal,
    /// Quantisation at the resolutions, plus the configured bias and noise
    /// (zero by default). The default.
    Quantised,
    /// Quantisation plus, per sensor, a constant bias drawn uniformly in
    /// ±accuracy and a once-per-turn nonlinearity of amplitude accuracy/2
    /// (seeded, one stream per sensor), plus the configured noise.
    Table1,
}

/// Motor-angle homing at start `[A10]`/§3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Homing {
    /// Turn nearest `τg (θo + δexpected)`, with δexpected from the static
    /// load (correct under preload).
    ExpectedDeformation,
    /// Turn nearest `τg θo` (wrong by one turn above ~65 N·m preload; kept
    /// to show the error).
    Unloaded,
}

/// One sensor channel (Table 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorChannelParams {
    /// Measurement range: ±range (clipped for currents and the output
    /// encoder, wrapped for the single-turn motor sensors) [unit].
    pub range: f64,
    /// Quantisation step `[A10]` [unit].
    pub resolution: f64,
    /// Static accuracy bound (Table 1), used by the `table1` profile [unit].
    pub accuracy: f64,
    /// Constant bias added in every non-ideal profile [unit]. Default 0.
    #[serde(default)]
    pub bias: f64,
    /// White-noise standard deviation, non-ideal profiles [unit]. Default 0.
    #[serde(default)]
    pub noise_sigma: f64,
}

/// The sensors (Table 1, resolutions `[A10]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Error profile `[A10]`. Default `quantised`.
    pub profile: SensorProfile,
    /// Phase-current sensors ACS723 [A]: ±10, 20/4096, accuracy 0.1.
    pub current: SensorChannelParams,
    /// COM motor angle, resolver + AD2S1210 [rad]: ±π, 2π/65536, 6e-4.
    pub resolver: SensorChannelParams,
    /// MON motor angle, ADA4571 [rad]: ±π, 2π/16384, 4e-4.
    pub mon_encoder: SensorChannelParams,
    /// Output angle, AksIM-2 (COM and MON channels) [rad]: ±0.157, 2π/2²⁰, 1.7e-3.
    pub output_encoder: SensorChannelParams,
    /// Stator temperature (COM and MON) `[A9]` [°C]: range ±1000, 0.5.
    pub temperature: SensorChannelParams,
    /// Cut-off of the first-order low-pass after the backward-difference
    /// speed estimate `[A11]` [Hz]. Default 1000.
    pub speed_filter_fc: f64,
    /// Homing of the unwrapped motor angles. Default `expected_deformation`.
    pub homing: Homing,
}

impl Default for SensorParams {
    fn default() -> Self {
        use std::f64::consts::PI;
        let ch = |range: f64, resolution: f64, accuracy: f64| SensorChannelParams {
            range,
            resolution,
            accuracy,
            bias: 0.0,
            noise_sigma: 0.0,
        };
        Self {
            profile: SensorProfile::Quantised,
            current: ch(10.0, 20.0 / 4096.0, 0.1),
            resolver: ch(PI, 2.0 * PI / 65536.0, 6e-4),
            mon_encoder: ch(PI, 2.0 * PI / 16384.0, 4e-4),
            output_encoder: ch(0.157, 2.0 * PI / 1_048_576.0, 1.7e-3),
            temperature: ch(1000.0, 0.5, 1.0),
            speed_filter_fc: 1000.0,
            homing: Homing::ExpectedDeformation,
        }
    }
}

/// One PI regulator in the §4.1 form `u = Kp e + Ki z`, `y = sat(u)`,
/// `dz/dt = e + Kaw (y − u)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PiParams {
    /// Proportional gain `Kp` [out/in].
    pub kp: f64,
    /// Integral gain `Ki` [out/(in·s)].
    pub ki: f64,
    /// Anti-windup gain `Kaw` [in/(out·s)·s].
    pub kaw: f64,
    /// Output saturation `±Umax` [out].
    pub limit: f64,
}

/// COM lane: command shaping and the nested loops (Table 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlParams {
    /// Command saturation `±θcmd_max` `[A12]` [rad]. Default 0.14 (= θomax).
    pub theta_cmd_max: f64,
    /// Command rate limit `±θ̇cmd_max` `[A12]` [rad/s]. Default 0.015.
    pub theta_rate_max: f64,
    /// Position regulator [rad → rad/s]: Kp 1.58e4 1/s, Ki 1.1e5 1/s², Kaw 0.69 s, ±100 rad/s.
    pub position: PiParams,
    /// Speed regulator [rad/s → A]: Kp 0.07 A·s/rad, Ki 2 A/rad, Kaw 0.28 rad/(A·s), ±4 A.
    pub speed: PiParams,
    /// Current regulators (d and q) [A → V]: Kp 2.78 V/A, Ki 4.1e3 V/(A·s), Kaw 150 A/V, ±28 V.
    pub current: PiParams,
    /// Quadrature-current demand limit `Iqmax` [A]. Default 4.
    pub iq_max: f64,
}

impl Default for ControlParams {
    fn default() -> Self {
        Self {
            theta_cmd_max: 0.14,
            theta_rate_max: 0.015,
            position: PiParams {
                kp: 1.58e4,
                ki: 1.1e5,
                kaw: 0.69,
                limit: 100.0,
            },
            speed: PiParams {
                kp: 0.07,
                ki: 2.0,
                kaw: 0.28,
                limit: 4.0,
            },
            current: PiParams {
                kp: 2.78,
                ki: 4.1e3,
                kaw: 150.0,
                limit: 28.0,
            },
            iq_max: 4.0,
        }
    }
}

/// Which deformation the SES filters `[A13]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SesDeltaUnits {
    /// `Δ = θm,COM/τg − θo,COM` in output radians (default).
    OutputRad,
    /// `Δ = θm,COM − τg θo,COM` in motor radians.
    MotorRad,
}

/// Stiffness-enhancement system: `iq,SES = −kSES s/(s² + aSES s + bSES) Δ`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SesParams {
    /// SES on or off. Default true.
    pub enabled: bool,
    /// Gain `kSES` `[A13]` [A/(rad·s)]. Default 1e3 (the table's "103").
    pub k_ses: f64,
    /// `aSES` [rad/s]. Default 1.02e3.
    pub a_ses: f64,
    /// `bSES` [rad²/s²]. Default 2.37e5.
    pub b_ses: f64,
    /// Units of Δ `[A13]`. Default `output_rad`.
    pub delta_units: SesDeltaUnits,
}

impl Default for SesParams {
    fn default() -> Self {
        Self {
            enabled: true,
            k_ses: 1e3,
            a_ses: 1.02e3,
            b_ses: 2.37e5,
            delta_units: SesDeltaUnits::OutputRad,
        }
    }
}

/// Initial condition: the static equilibrium at a commanded output angle
/// under the static load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialParams {
    /// Output angle at start, also the initial flap command [rad]. Default 0.
    pub theta_o: f64,
}

impl Default for InitialParams {
    fn default() -> Self {
        Self { theta_o: 0.0 }
    }
}

/// How the hardover voltages are chosen (§5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HardoverMode {
    /// `(vq_f, vd_f)` as given.
    Given,
    /// Both drawn uniformly in ±Vmax from the seed.
    Random,
}

/// The §7.3 failure-transient scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioParams {
    /// Commanded (and initial) output angle [rad]. Default 0.14 (+θomax).
    pub theta_o: f64,
    /// Hardover mode. Default `given`.
    pub hardover: HardoverMode,
    /// Held quadrature voltage `vq_f` `[A16]` [V]. Default −28 (−Vmax).
    pub vq_f: f64,
    /// Held direct voltage `vd_f` [V]. Default 0.
    pub vd_f: f64,
    /// Seed of the random hardover [-]. Default 1.
    pub hardover_seed: u64,
    /// Simulated time after `t_FI = 0` [s]. Default 0.2.
    pub t_end: f64,
    /// Settling hold before the fault [s]: the nominal loaded hold runs this
    /// long with the monitors running and their reaction inhibited, then
    /// latches and counters are cleared and the fault injected (`0`: the
    /// static equilibrium start of §7.3). Default 0.
    pub settle: f64,
}

impl Default for ScenarioParams {
    fn default() -> Self {
        Self {
            theta_o: 0.14,
            hardover: HardoverMode::Given,
            vq_f: -28.0,
            vd_f: 0.0,
            hardover_seed: 1,
            t_end: 0.2,
            settle: 0.0,
        }
    }
}
