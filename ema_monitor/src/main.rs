//! `ema_monitor [--ros-args ...]`: see [`ema_monitor::node`].

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    std::process::exit(ema_monitor::node::main(&args));
}
