//! Unit tests of [`super`] (kept apart to keep the parser file short).

use super::*;
use crate::params::ParameterValue as P;

fn parse(args: &[&str]) -> Result<(RosArgs, Vec<String>), RosArgsError> {
    RosArgs::parse(args.iter().copied())
}

#[test]
fn sections_split_ros_from_application_arguments() {
    let (ros, app) = parse(&[
        "prog",
        "run",
        "--ros-args",
        "-r",
        "__ns:=/left",
        "--",
        "--rate",
        "5",
        "--ros-args",
        "-p",
        "x:=1",
    ])
    .unwrap();
    assert_eq!(app, ["prog", "run", "--rate", "5"]);
    assert_eq!(ros.namespace("n", "/"), "/left");
    assert_eq!(ros.params.len(), 1);
    // `--` outside a section is the application's.
    let (_, app) = parse(&["prog", "--", "x"]).unwrap();
    assert_eq!(app, ["prog", "--", "x"]);
}

#[test]
fn node_name_and_namespace_rules() {
    let (ros, _) = parse(&[
        "--ros-args",
        "-r",
        "__node:=foo",
        "--remap",
        "other:__node:=bar",
        "-r",
        "__ns:=/a/b",
    ])
    .unwrap();
    assert_eq!(ros.node_name("twin"), "foo");
    assert_eq!(ros.node_name("other"), "bar");
    assert_eq!(ros.namespace("twin", "/"), "/a/b");
    let (ros, _) = parse(&["--ros-args", "-r", "__name:=n2"]).unwrap();
    assert_eq!(ros.node_name("twin"), "n2");
    assert_eq!(RosArgs::default().namespace("twin", "/x"), "/x");
}

#[test]
fn remaps_keep_order_and_node_prefix() {
    let (ros, _) = parse(&["--ros-args", "-r", "a:=b", "-r", "twin:~/c:=/d"]).unwrap();
    assert_eq!(
        ros.remaps,
        vec![
            RemapRule {
                node: None,
                from: "a".into(),
                to: "b".into()
            },
            RemapRule {
                node: Some("twin".into()),
                from: "~/c".into(),
                to: "/d".into()
            },
        ]
    );
    assert_eq!(ros.remaps_for("twin").count(), 2);
    assert_eq!(ros.remaps_for("other").count(), 1);
}

#[test]
fn params_are_typed_and_node_specific() {
    let (ros, _) = parse(&[
        "--ros-args",
        "-p",
        "rate:=500",
        "--param",
        "use_sim_time:=true",
        "-p",
        "name:=abc",
        "-p",
        "gain:=0.5",
        "-p",
        "other:x:=1",
        "-p",
        "motor.kt:=[1.0, 2.0]",
        "--params-file",
        "/tmp/p.yaml",
    ])
    .unwrap();
    let mine: Vec<(&str, &P)> = ros
        .params_for("twin")
        .map(|p| (p.name.as_str(), &p.value))
        .collect();
    assert_eq!(
        mine,
        vec![
            ("rate", &P::Integer(500)),
            ("use_sim_time", &P::Boolean(true)),
            ("name", &P::String("abc".into())),
            ("gain", &P::Double(0.5)),
            ("motor.kt", &P::DoubleArray(vec![1.0, 2.0])),
        ]
    );
    assert_eq!(ros.params_for("other").count(), 6);
    assert_eq!(ros.params_files, [PathBuf::from("/tmp/p.yaml")]);
}

#[test]
fn log_levels_and_ignored_flags() {
    let (ros, _) = parse(&[
        "--ros-args",
        "--log-level",
        "DEBUG",
        "--log-level",
        "rcl:=warn",
        "--enable-rosout-logs",
        "-e",
        "/enclave",
        "--disable-stdout-logs",
    ])
    .unwrap();
    assert_eq!(ros.default_log_level(), Some(LogLevel::Debug));
    assert_eq!(ros.log_levels[1].logger.as_deref(), Some("rcl"));
    assert_eq!(ros.log_levels[1].level, LogLevel::Warn);
    assert_eq!(ros.ignored.len(), 3);
    assert!(ros.warnings()[1].contains("-e /enclave"));
}

#[test]
fn errors_name_the_offending_argument() {
    let cases: &[(&[&str], &str)] = &[
        (&["--ros-args", "-r"], "-r"),
        (&["--ros-args", "--bogus"], "--bogus"),
        (&["--ros-args", "-r", "a=b"], "a=b"),
        (&["--ros-args", "-r", "__ns:=left"], "__ns:=left"),
        (&["--ros-args", "-r", "__node:=9x"], "__node:=9x"),
        (&["--ros-args", "-r", "a//b:=c"], "a//b:=c"),
        (&["--ros-args", "-p", "x:="], "x:="),
        (&["--ros-args", "-p", "x:=[1, a]"], "x:=[1, a]"),
        (&["--ros-args", "-p", "bad name:=1"], "bad name:=1"),
        (&["--ros-args", "--log-level", "loud"], "loud"),
        (&["--ros-args", "--params-file"], "--params-file"),
    ];
    for (args, needle) in cases {
        let e = parse(args).unwrap_err();
        assert!(e.to_string().contains(needle), "{args:?}: {e}");
    }
}
