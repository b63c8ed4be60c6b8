//! `ema_twin`: the EMA digital twin's ROS 2 node and offline analyses (see
//! the library, [`ema_twin::run`]).

fn main() {
    std::process::exit(ema_twin::run(std::env::args().collect()));
}
