//! `ema_twin`: the EMA digital twin's ROS 2 node and offline analyses, as a
//! library behind the thin `ema_twin` binary.
//!
//! * [`cli`]: the command line (clap) and the offline commands' `--ros-args`;
//! * [`config`]: the one parameter pipeline of the node and the offline
//!   commands (defaults, rcl-matched file sections, `-p` overrides);
//! * [`output`]: what the twin publishes, computed from the model without
//!   DDS (snapshots, messages, diagnostics, publish schedule), shared by
//!   the node and `--record` bags;
//! * [`node`]: the ROS 2 node (`ema_twin run`): the model thread, topics,
//!   commands, services, scheduling;
//! * [`offline`]: `transient`, `hold`, `converge`, `bench`;
//! * [`analysis`]: `identify`, `compliance`, `stability`, `sweep`,
//!   `montecarlo`, `report`;
//! * [`bag`]: `record`, `play`, `plot` of rosbag2 bags;
//! * [`plots`], [`progress`]: figures and the progress line.

pub mod analysis;
pub mod bag;
pub mod cli;
pub mod config;
pub mod node;
pub mod offline;
pub mod output;
pub mod plots;
pub mod progress;

use clap::Parser;
use cli::{Cli, Command};
use ema_model::scenarios::LoadStep;

/// Runs the `ema_twin` command line `argv` (`argv[0]` included) and
/// returns the process exit status: 0 on success, 2 on refused input.
pub fn run(argv: Vec<String>) -> i32 {
    let cli = match Cli::try_parse_from(argv) {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with status 0, usage errors to
            // stderr with status 2 (clap's convention).
            let _ = e.print();
            return e.exit_code();
        }
    };
    if let Command::Run { ros_args } = &cli.command {
        return node::main(ros_args);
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
    match res {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("ema_twin: error: {e}");
            2
        }
    }
}
