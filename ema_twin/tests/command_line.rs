//! The command line through the library: the offline commands' `--ros-args`
//! section is captured as rcl delimits it (to `--` or the end), resolved to
//! the node's name, and bad input ends with status 2 and a message, never a
//! panic.

use clap::Parser;
use ema_twin::cli::{Cli, Command, Common};
use ema_twin::config;

fn common_of(line: &[&str]) -> Common {
    let cli = Cli::try_parse_from(line.iter().copied()).expect("parses");
    match cli.command {
        Command::Transient { common, .. } | Command::Bench { common, .. } => common,
        other => panic!("not a transient or bench: {other:?}"),
    }
}

#[test]
fn the_ros_args_section_runs_to_the_double_dash_and_names_the_node() {
    let c = common_of(&[
        "ema_twin",
        "transient",
        "-p",
        "motor.r=1.6",
        "--ros-args",
        "-r",
        "__ns:=/left",
        "-r",
        "__node:=twin_b",
        "-p",
        "motor.l:=0.02",
        "--",
        "--json",
    ]);
    assert!(c.json, "--json after `--` is the command's own");
    let s = c.sources().unwrap();
    assert_eq!(s.node_fqn, "/left/twin_b");
    let cfg = config::load(&s).unwrap();
    assert_eq!((cfg.model.motor.r, cfg.model.motor.l), (1.6, 0.02));
    assert_eq!(
        c.forwarded_args(),
        [
            "-p",
            "motor.r=1.6",
            "--ros-args",
            "-r",
            "__ns:=/left",
            "-r",
            "__node:=twin_b",
            "-p",
            "motor.l:=0.02"
        ]
    );
}

#[test]
fn without_ros_args_the_node_is_the_root_ema_twin() {
    let c = common_of(&["ema_twin", "bench", "--repeat", "1"]);
    assert!(!c.gives_params());
    assert_eq!(c.sources().unwrap().node_fqn, "/ema_twin");
    assert_eq!(
        config::load(&c.sources().unwrap()).unwrap().model,
        ema_model::ModelParams::default()
    );
}

#[test]
fn bad_input_exits_with_status_2() {
    for line in [
        &["ema_twin", "transient", "--ros-args", "--bogus"][..],
        &["ema_twin", "transient", "--ros-args", "-p", "motor.r:=-1.0"],
        &["ema_twin", "transient", "-p", "motor.rr=1"],
        &["ema_twin", "transient", "--params", "/nonexistent/p.yaml"],
        &["ema_twin", "transient", "--no-such-option"],
    ] {
        let argv: Vec<String> = line.iter().map(|s| s.to_string()).collect();
        assert_eq!(ema_twin::run(argv), 2, "{line:?}");
    }
}

#[test]
fn ros_arguments_without_an_offline_effect_are_named_once() {
    let quiet = common_of(&["ema_twin", "transient", "--ros-args", "-r", "__ns:=/left"]);
    assert!(quiet.ros_args_warnings().unwrap().is_empty());
    let c = common_of(&[
        "ema_twin",
        "transient",
        "--ros-args",
        "-r",
        "joint_states:=/js",
        "--enclave",
        "/e",
    ]);
    let w = c.ros_args_warnings().unwrap();
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w[0].contains("--enclave"), "{w:?}");
    assert!(w[1].contains("topic remaps"), "{w:?}");
}
