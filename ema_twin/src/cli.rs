//! Command line of `ema_twin` (clap). Option names are an interface other
//! tools are written against: keep them.

use crate::config::{ConfigError, ParamSources};
use clap::{Args, Parser, Subcommand, ValueEnum};
use ema_ros::ros_args::{RosArgs, RosArgsError};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The `--ros-args` section of an offline command's command line: parsed,
/// and as given (to pass on to the commands a report runs).
#[derive(Debug, Clone, Default)]
pub struct OfflineRosArgs {
    /// Parsed.
    pub parsed: RosArgs,
    /// The tokens of the section(s), each section from `--ros-args` on.
    pub tokens: Vec<String>,
}

static OFFLINE_ROS_ARGS: OnceLock<OfflineRosArgs> = OnceLock::new();

/// Splits an offline command line (`argv[0]` included) into the
/// application's arguments (for clap) and its `--ros-args` section(s), which
/// end at `--` or at the end of the line.
pub fn split_ros_args(argv: Vec<String>) -> Result<(Vec<String>, OfflineRosArgs), RosArgsError> {
    let mut tokens = Vec::new();
    let mut in_section = false;
    for arg in &argv {
        match (in_section, arg.as_str()) {
            (false, "--ros-args") => {
                in_section = true;
                tokens.push(arg.clone());
            }
            (true, "--") => in_section = false,
            (true, _) => tokens.push(arg.clone()),
            (false, _) => {}
        }
    }
    let (parsed, app) = RosArgs::parse(argv)?;
    Ok((app, OfflineRosArgs { parsed, tokens }))
}

/// Records the offline command's `--ros-args` (once, from `main`).
pub fn set_offline_ros_args(args: OfflineRosArgs) {
    // Set once by main before any command runs; a second set is ignored.
    let _ = OFFLINE_ROS_ARGS.set(args);
}

/// The offline command's `--ros-args` (none if not given).
pub fn offline_ros_args() -> &'static OfflineRosArgs {
    OFFLINE_ROS_ARGS.get_or_init(OfflineRosArgs::default)
}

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
#[command(after_help = "ROS arguments, as the node takes them, may follow: \
    --ros-args [-r __ns:=/NS] [-r __node:=NAME] [--params-file FILE] [-p name:=value]; \
    the files' sections that match the node's name apply (rcl rules), --params first, \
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
}

impl Common {
    /// Where the parameters come from: `--params`, `-p`, then `--ros-args`.
    pub fn sources(&self) -> Result<ParamSources, ConfigError> {
        ParamSources::new(
            self.params.as_deref(),
            &self.set,
            &offline_ros_args().parsed,
        )
    }

    /// Whether any parameter source besides the defaults is given.
    pub fn gives_params(&self) -> bool {
        let ros = &offline_ros_args().parsed;
        self.params.is_some()
            || !self.set.is_empty()
            || !ros.params.is_empty()
            || !ros.params_files.is_empty()
            || !ros.node_name_rules.is_empty()
            || !ros.namespace_rules.is_empty()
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
        out.extend(offline_ros_args().tokens.iter().cloned());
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
