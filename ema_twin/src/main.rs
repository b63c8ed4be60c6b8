//! `ema_twin`: the EMA digital twin's ROS 2 node and offline analyses.

mod analysis;
mod bag;
mod cli;
mod config;
mod node;
mod offline;
mod plots;
mod progress;

use clap::Parser;
use cli::{Cli, Command};
use ema_model::scenarios::LoadStep;

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    // `run` hands its whole tail to the node; offline commands take the
    // node's ROS arguments after `--ros-args` (see `cli::Common`).
    let cli = if argv.get(1).map(String::as_str) == Some("run") {
        Cli::parse_from(argv)
    } else {
        match cli::split_ros_args(argv) {
            Ok((app, ros)) => {
                for w in ros.parsed.warnings() {
                    eprintln!("ema_twin: warning: {w}");
                }
                if !ros.parsed.remaps.is_empty() || !ros.parsed.log_levels.is_empty() {
                    eprintln!(
                        "ema_twin: warning: topic remaps and --log-level have no effect on \
                         an offline command (it has no topics or logger)"
                    );
                }
                cli::set_offline_ros_args(ros);
                Cli::parse_from(app)
            }
            Err(e) => {
                eprintln!("ema_twin: error: --ros-args: {e}");
                std::process::exit(2);
            }
        }
    };
    if let Command::Run { ros_args } = &cli.command {
        std::process::exit(node::main(ros_args));
    }
    let res = match &cli.command {
        Command::Transient { common, args } => offline::transient::run(common, args),
        Command::Hold {
            common,
            t_end,
            loads,
            load_step,
            step_at,
            cmd_bag,
            record,
        } => offline::hold::run(
            common,
            *t_end,
            *loads,
            load_step.map(|torque| LoadStep {
                at: *step_at,
                torque,
            }),
            offline::hold::BagIo {
                cmd_bag: cmd_bag.as_deref(),
                record: record.as_deref(),
            },
        ),
        Command::Converge {
            common,
            max_substeps,
            tolerance,
        } => offline::converge::run(common, *max_substeps, *tolerance),
        Command::Bench { common, repeat } => offline::bench::run(common, *repeat),
        Command::Bag(cmd) => bag::run(cmd),
        Command::Analysis(cmd) => analysis::run(cmd),
        Command::Run { .. } => Ok(()), // handled above
    };
    if let Err(e) = res {
        eprintln!("ema_twin: error: {e}");
        std::process::exit(2);
    }
}
