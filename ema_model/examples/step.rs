//! Load-step check (development aid).
use ema_model::{ModelParams, Twin};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let hz: f64 = args[1].parse().unwrap();
    let step: f64 = args[2].parse().unwrap();
    let t0: f64 = args[3].parse().unwrap();
    let mut p = ModelParams::embedded_default();
    if hz > 0.0 { p.monitors.osm_filter_hz = hz; } else { p.monitors.osm_filter = ema_model::params::OsmFilter::None; }
    p.load.static_torque = t0;
    if std::env::var("NOMON").is_ok() { p.monitors.osm_threshold = 1e9; p.monitors.position_threshold = 1e9; p.monitors.mechanical_threshold = 1e9; }
    if std::env::var("OSMONLY").is_ok() { p.monitors.position_threshold = 1e9; p.monitors.mechanical_threshold = 1e9; p.monitors.over_current_threshold = 1e9; }
    if let Ok(v) = std::env::var("SES") { p.ses.enabled = v == "1"; }
    p.load.harmonics_enabled = false;
    let mut tw = Twin::at(p, 0.14).unwrap();
    let mut vmax: f64 = 0.0; let mut wmax: f64 = 0.0; let mut cmax = 0;
    for k in 0..20000 {
        if k == 5000 { tw.set_load_extra(step).unwrap(); }
        let s = *tw.step();
        vmax = vmax.max(tw.monitors().states()[0].value);
        wmax = wmax.max(s.x.omega_m.abs());
        cmax = cmax.max(tw.monitors().states()[0].counter);
        let every: u64 = std::env::var("EVERY").ok().and_then(|v| v.parse().ok()).unwrap_or(50);
        let from: u64 = std::env::var("FROM").ok().and_then(|v| v.parse().ok()).unwrap_or(5000);
        if std::env::var("TRACE").is_ok() && k >= from && k < from + 3000 && k % every == 0 {
            let m = tw.monitors().states();
            println!("t {:.4} err {:.5} wm {:8.2} wo {:8.4} iq {:6.3} id {:6.3} iqref {:6.3} vq {:6.2} dlt {:.5} wmcom {:8.2} pos_cnt {} osm {:.4}", s.t, s.x.theta_o - 0.14, s.x.omega_m, s.x.omega_o, s.x.i.iq, s.x.i.id, s.com.iq_ref, s.vq, s.x.theta_m/500.0 - s.x.theta_o, s.sensors.omega_m_com, m[4].counter, m[0].value);
        }
    }
    println!("hz {hz} step {step}: osm max {vmax:.4} counter max {cmax} wm max {wmax:.1} confirmed {:?}", tw.monitors().confirmed_names());
}
