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
    let cli = Cli::parse();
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
