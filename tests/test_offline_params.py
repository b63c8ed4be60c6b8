"""Offline commands take their parameters through the node's pipeline: a
parameter file's sections matched to the node's fully qualified name with the
rcl rules, and the node's ROS arguments after `--ros-args` (`-r __ns:=`,
`-r __node:=`, `--params-file`, `-p name:=value`), besides `--params` and `-p`.
Each case compares the command's JSON with the same parameters given as `-p`,
so a section that is skipped, or applied to the wrong node, shows."""

import json
from pathlib import Path

SUITE = """\
/**:
  ros__parameters:
    monitors:
      d_command_threshold: 6.0
/left/ema_twin:
  ros__parameters:
    scenario:
      vq_f: -20.0
right:
  ema_twin:
    ros__parameters:
      scenario:
        vq_f: 24.0
/left/ema_monitor:
  ros__parameters:
    node:
      input_timeout: 0.5
"""


def transient(processes, release_binary, name, *args, expect=0):
    p = processes.start(name, [release_binary("ema_twin"), "transient", "--json", "--t-end", "0.06", *args])
    code = p.wait(60.0)
    assert code == expect, f"{name}: exit {code}\n{p.tail()}"
    return json.loads(p.stdout()) if expect == 0 else p.stderr()


def test_a_namespaced_section_of_a_suite_file_applies_to_that_twin_only(processes, release_binary,
                                                                          tmp_path: Path):
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE)
    left = transient(processes, release_binary, "left",
                     "--ros-args", "--params-file", str(suite), "-r", "__ns:=/left")
    same = transient(processes, release_binary, "left_p",
                     "-p", "monitors.d_command_threshold=6.0", "-p", "scenario.vq_f=-20.0")
    assert left == same
    assert left["vq_f"] == -20.0
    right = transient(processes, release_binary, "right", "--params", str(suite),
                      "--ros-args", "-r", "__ns:=/right")
    assert right["vq_f"] == 24.0
    # No namespace: only `/**` matches `/ema_twin`.
    root = transient(processes, release_binary, "root", "--params", str(suite))
    assert root == transient(processes, release_binary, "root_p", "-p", "monitors.d_command_threshold=6.0")
    assert root != left
    # A renamed node in /left matches neither `/left/ema_twin` nor the others.
    renamed = transient(processes, release_binary, "renamed", "--params", str(suite),
                        "--ros-args", "-r", "__ns:=/left", "-r", "__node:=twin_b")
    assert renamed == root


def test_patterns_a_node_accepts_work_offline_files_first_then_values(processes, release_binary,
                                                                       tmp_path: Path):
    f = tmp_path / "wild.yaml"
    f.write_text("/**/ema_twin:\n  ros__parameters:\n    scenario:\n      vq_f: -22.0\n")
    got = transient(processes, release_binary, "wild", "--params", str(f))
    assert got["vq_f"] == -22.0
    # As in rcl, files come first, then single values: --params, --ros-args --params-file,
    # then -p, then --ros-args -p.
    got = transient(processes, release_binary, "order", "--params", str(f), "-p", "scenario.vq_f=-21.0",
                    "--ros-args", "-p", "scenario.vq_f:=-23.0")
    assert got["vq_f"] == -23.0
    got = transient(processes, release_binary, "order2", "-p", "scenario.vq_f=-21.0",
                    "--ros-args", "--params-file", str(f))
    assert got["vq_f"] == -21.0


def test_a_file_without_a_section_for_the_twin_is_refused_listing_its_sections(processes, release_binary,
                                                                                 tmp_path: Path):
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE.split("/left/ema_monitor")[0].replace("/**:\n  ros__parameters:\n    monitors:\n"
                                                                  "      d_command_threshold: 6.0\n", ""))
    err = transient(processes, release_binary, "nosection", "--params", str(suite), expect=2)
    assert "no section for the node /ema_twin" in err, err
    assert "/left/ema_twin, /right/ema_twin" in err, err
    err = transient(processes, release_binary, "badkey", "--ros-args", "-p", "motor.rr:=1.0", expect=2)
    assert "`motor.rr` is not a parameter" in err, err
    err = transient(processes, release_binary, "badarg", "--ros-args", "--bogus", expect=2)
    assert "--bogus" in err, err
