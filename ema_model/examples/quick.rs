//! Quick look at the reference figures (development aid).
use ema_model::scenarios::*;
use ema_model::ModelParams;
fn main() {
    let mut p = ModelParams::embedded_default();
    for a in std::env::args().skip(1) {
        let (k, v) = a.split_once('=').unwrap();
        let mut m = serde_yaml::to_value(&p).unwrap().as_mapping().unwrap().clone();
        ema_model::params::apply_override(&mut m, k, ema_model::params::parse_scalar(v)).unwrap();
        p = ModelParams::from_mapping(&m, &[]).unwrap();
    }
    let t0 = std::time::Instant::now();
    let r = run_transient(&p, false, &mut no_progress).unwrap();
    let el = t0.elapsed().as_secs_f64();
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
    println!("transient {:.3} s sim in {:.3} s wall: rtf {:.0}", r.t_end, el, r.t_end / el);
}
