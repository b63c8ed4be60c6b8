//! Settling check (development aid).
use ema_model::{ModelParams, Twin};
fn main() {
    let mut p = ModelParams::embedded_default();
    p.sensors.profile = ema_model::params::SensorProfile::Ideal;
    p.load.harmonics_enabled = false;
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "nofric" => { p.motor.t_sfm = 0.0; p.drivetrain.t_sfo = 0.0; }
            "nocog" => { p.motor.cogging_amplitudes = vec![0.0;3]; }
            "noses" => { p.ses.enabled = false; }
            "nofp" => { p.drivetrain.freeplay = 0.0; }
            "noload" => { p.load.static_torque = 0.0; }
            "spdhalf" => { p.control.speed.kp *= 0.5; p.control.speed.ki *= 0.5; }
            "curx3" => { p.control.current.kp *= 3.0; p.control.current.ki *= 3.0; }
            "posx" => { p.control.position.kp *= 0.5; p.control.position.ki *= 0.25; }
            "noflt" => { p.sensors.speed_filter_fc = 4999.0; }
            _ => panic!("{a}"),
        }
    }
    let mut tw = Twin::at(p, 0.14).unwrap();
    tw.set_flap_cmd(0.137).unwrap();
    for k in 0..60000 {
        if k == 5000 { tw.set_flap_cmd(0.14).unwrap(); }
        let s = *tw.step();
        if k % 10000 == 0 { println!("t {:.2} dem {:.6} err {:.3e} wm {:.4} iq {:.4}", s.t, s.com.theta_dem, s.x.theta_o - s.com.theta_dem, s.x.omega_m, s.x.i.iq); }
    }
}
