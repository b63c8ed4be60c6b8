//! Command line of `ema_twin` (clap). Option names are an interface other
//! tools are written against: keep them.

use crate::config::{ConfigError, ParamSources};
use clap::{Args, Parser, Subcommand, ValueEnum};
use ema_ros::ros_args::RosArgs;
use std::path::PathBuf;

/// EMA digital twin: the ROS 2 node (`run`) and the offline analyses.
#[derive(Debug, Parser)]
#[command(name = "ema_twin", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Options every offline command takes. Besides them, an offline command
/// takes the node's ROS arguments after `--ros-args` (`-r __ns:=/NS`, `-r
/// __node:=NAME`, `--params-file FILE`, `-p name:=value`; see
/// [`crate::config`]). As in `rcl`, files apply first (`--params`, then
/// each `--params-file`), then single values (`-p key=value`, then each
/// `--ros-args -p`).
#[derive(Debug, Clone, Args)]
#[command(after_help = "After --ros-args, the node's ROS arguments: \
    [-r __ns:=/NS] [-r __node:=NAME] [--params-file FILE] [-p name:=value], to the end or to --. \
    The files' sections that match the node's name apply (rcl rules), --params first, \
    then every -p, --ros-args -p last.")]
pub struct Common {
    /// Parameter file (ROS 2 layout; its sections that match the node,
    /// `/ema_twin` unless `--ros-args -r __ns:=`/`-r __node:=` say
    /// otherwise, apply over the defaults); default: none, the defaults
    /// that `config/default.yaml` documents.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Override one parameter, `key=value` with a dotted key (repeatable).
    #[arg(short = 'p', value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print one JSON object on stdout instead of the readable summary.
    #[arg(long)]
    pub json: bool,
    /// The node's ROS arguments, to the end of the line or to `--`:
    /// `-r __ns:=/NS`, `-r __node:=NAME`, `--params-file FILE`, `-p
    /// name:=value` (the rest are accepted and have no effect offline).
    #[arg(
        long = "ros-args",
        value_name = "ROS_ARGS",
        num_args = 0..,
        allow_hyphen_values = true,
        value_terminator = "--",
        action = clap::ArgAction::Append
    )]
    pub ros_args: Option<Vec<String>>,
}

impl Common {
    /// The `--ros-args` section, parsed as the node parses its own.
    pub fn ros(&self) -> Result<RosArgs, ConfigError> {
        let Some(tokens) = &self.ros_args else {
            return Ok(RosArgs::default());
        };
        let line = std::iter::once("--ros-args".to_owned()).chain(tokens.iter().cloned());
        let (ros, rest) = RosArgs::parse(line).map_err(|e| ConfigError::RosArgs(e.to_string()))?;
        debug_assert!(rest.is_empty(), "the section ends at `--`: {rest:?}");
        Ok(ros)
    }

    /// Where the parameters come from: `--params`, `-p`, then `--ros-args`.
    pub fn sources(&self) -> Result<ParamSources, ConfigError> {
        ParamSources::new(self.params.as_deref(), &self.set, &self.ros()?)
    }

    /// One line per `--ros-args` argument that has no effect offline (the
    /// node's ignored arguments, topic remaps, `--log-level`), for the
    /// command to print once.
    pub fn ros_args_warnings(&self) -> Result<Vec<String>, ConfigError> {
        let ros = self.ros()?;
        let mut out = ros.warnings();
        if !ros.remaps.is_empty() || !ros.log_levels.is_empty() {
            out.push(
                "topic remaps and --log-level have no effect on an offline command (it has no \
                 topics or logger)"
                    .to_owned(),
            );
        }
        Ok(out)
    }

    /// Whether any parameter source besides the defaults is given.
    pub fn gives_params(&self) -> bool {
        self.params.is_some() || !self.set.is_empty() || self.ros_args.is_some()
    }

    /// The parameter options as command-line arguments, `--ros-args`
    /// section last, for a command run as a subprocess.
    pub fn forwarded_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(p) = &self.params {
            out.push("--params".to_string());
            out.push(p.display().to_string());
        }
        for s in &self.set {
            out.push("-p".into());
            out.push(s.clone());
        }
        if let Some(tokens) = &self.ros_args {
            out.push("--ros-args".into());
            out.extend(tokens.iter().cloned());
        }
        out
    }
}

/// On or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    /// On.
    On,
    /// Off.
    Off,
}

/// Loads of a hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum HoldLoadsArg {
    /// The static load only.
    Static,
    /// The full Table 2 loads (static, harmonics, random part).
    Table2,
}

/// Options of `transient` (also used by sweeps).
#[derive(Debug, Clone, Args)]
pub struct TransientArgs {
    /// BEMF damper fitted.
    #[arg(long, value_enum)]
    pub damper: Option<OnOff>,
    /// Damper resistance Rd [ohm].
    #[arg(long, value_name = "OHM")]
    pub rd: Option<f64>,
    /// Static load Tstatic [N m] (positive pushes toward +theta).
    #[arg(long, value_name = "NM", allow_negative_numbers = true)]
    pub tstatic: Option<f64>,
    /// Held hardover quadrature voltage [V].
    #[arg(long, value_name = "V", allow_negative_numbers = true)]
    pub vq: Option<f64>,
    /// Held hardover direct voltage [V].
    #[arg(long, value_name = "V", allow_negative_numbers = true)]
    pub vd: Option<f64>,
    /// Random hardover (vq, vd uniform in ±Vmax) from this seed.
    #[arg(long, value_name = "SEED")]
    pub fault_random: Option<u64>,
    /// Monitor set: none (the paper's literal six), default (the project's
    /// set [A20]), a cut-off in Hz (the six, OSM low-passed), default:W
    /// (the default set with the runaway speed W rad/s), sustained:E (the
    /// default set with the sustained-deviation threshold E rad [A23]) or
    /// dcommand:V (the default set with the d-axis command threshold V volts
    /// [A24]).
    #[arg(long, value_name = "none|default|HZ|default:W|sustained:E|dcommand:V")]
    pub osm_filter: Option<String>,
    /// Simulated time after the fault [s].
    #[arg(long, value_name = "S")]
    pub t_end: Option<f64>,
    /// Settled-hold pre-roll [s] before the fault: monitors running, their
    /// reaction inhibited, latches and counters cleared at t_FI.
    #[arg(long, value_name = "S")]
    pub settle: Option<f64>,
    /// Write the time history as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write a PNG plot of θo, ωm, iq and the monitor flags.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// Drive the model from a bag's /ema/flap_cmd and /ema/load_cmd at their
    /// recorded times (the bag's first command at t = 0).
    #[arg(long, value_name = "BAG")]
    pub cmd_bag: Option<PathBuf>,
    /// Write the simulated topics (as the node publishes them at
    /// node.publish_rate, sim-time stamps) as a rosbag2 bag directory.
    #[arg(long, value_name = "BAG")]
    pub record: Option<PathBuf>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The §7.3 failure transient from the equilibrium at +θomax.
    Transient {
        #[command(flatten)]
        common: Common,
        #[command(flatten)]
        args: TransientArgs,
    },
    /// A nominal hold at +θomax under load.
    Hold {
        #[command(flatten)]
        common: Common,
        /// Simulated time [s].
        #[arg(long, value_name = "S", default_value_t = 10.0)]
        t_end: f64,
        /// Which loads act.
        #[arg(long, value_enum, default_value_t = HoldLoadsArg::Table2)]
        loads: HoldLoadsArg,
        /// Add a load step of this torque [N m] during the hold.
        #[arg(long, value_name = "NM", allow_negative_numbers = true)]
        load_step: Option<f64>,
        /// Time of the load step [s].
        #[arg(long, value_name = "S", default_value_t = 0.5)]
        step_at: f64,
        /// Drive the model from a bag's /ema/flap_cmd and /ema/load_cmd at
        /// their recorded times (the bag's first command at t = 0).
        #[arg(long, value_name = "BAG")]
        cmd_bag: Option<PathBuf>,
        /// Write the simulated topics (as the node publishes them at
        /// node.publish_rate, sim-time stamps) as a rosbag2 bag directory.
        #[arg(long, value_name = "BAG")]
        record: Option<PathBuf>,
    },
    /// Step-size convergence study of the transient figures, h = Ts/N.
    Converge {
        #[command(flatten)]
        common: Common,
        /// Largest N (powers of two from 1).
        #[arg(long, default_value_t = 32)]
        max_substeps: u32,
        /// Relative-change tolerance on halving h.
        #[arg(long, default_value_t = 1e-3)]
        tolerance: f64,
    },
    /// The ROS 2 node: steps the twin in real time (or fast / scaled) and
    /// publishes its state (see docs/interface.md).
    Run {
        /// ROS arguments: `--ros-args [-r __node:=NAME] [-r __ns:=/NS]
        /// [-r from:=to] [--params-file FILE] [-p name:=value]
        /// [--log-level LEVEL]`.
        #[arg(
            value_name = "ROS_ARGS",
            trailing_var_arg = true,
            allow_hyphen_values = true
        )]
        ros_args: Vec<String>,
    },
    /// Bag commands (`record`, `play`).
    #[command(flatten)]
    Bag(crate::bag::BagCommand),
    /// Analyses (`identify`, `compliance`, `sweep`, `montecarlo`, ...).
    #[command(flatten)]
    Analysis(crate::analysis::AnalysisCommand),
    /// Speed of the model: real-time factor and ns per control step.
    Bench {
        #[command(flatten)]
        common: Common,
        /// Repetitions of each case (the best is reported).
        #[arg(long, default_value_t = 5)]
        repeat: u32,
    },
}
