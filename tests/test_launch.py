"""`launch-scripts/ema_suite.sh`: twin and monitor with one command, one
parameter file and one namespace, and a clean stop on SIGINT / SIGTERM.

The script is started through the conftest process group (torn down also on
failure); it prints the nodes' pids, which are checked to be gone after the
signal. Traffic is real: samples from both nodes in the namespace.
"""

from __future__ import annotations

import re
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ema_msgs.msg import MonitorFlags
from sensor_msgs.msg import JointState

SCRIPT = "launch-scripts/ema_suite.sh"
STARTED = r"ema_suite: started ema_twin ema_monitor \(pids (\d+) (\d+)\)"


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def start_suite(processes, repo_root, name: str, *args: str):
    proc = processes.start(name, ["bash", repo_root / SCRIPT, *args])
    match = proc.wait_for_output(STARTED, timeout=15.0, stream="stderr")
    return proc, [int(match.group(1)), int(match.group(2))]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_suite_runs_both_nodes_in_the_namespace_and_stops_cleanly(
        sig, release_binary, processes, repo_root, ros, ros_domain_id, tmp_path):
    release_binary("ema_twin"), release_binary("ema_monitor")
    ns = f"/suite_{sig.name.lower()}"
    params = tmp_path / "suite.yaml"
    params.write_text("/**:\n  ros__parameters:\n    monitors:\n      over_current_count: 60\n"
                      f"{ns}/ema_twin:\n  ros__parameters:\n    node:\n      hardware_id: suite_twin\n"
                      f"{ns}/ema_monitor:\n  ros__parameters:\n    node:\n      hardware_id: suite_monitor\n")
    proc, pids = start_suite(processes, repo_root, f"suite_{sig.name}", "--params", str(params), "--ns", ns,
                             "--domain", str(ros_domain_id), "--", "--log-level", "warn")
    js = ros.wait_for_message(JointState, f"{ns}/joint_states", timeout=20.0)
    assert list(js.name) == ["ema_motor", "ema_output"]
    # The monitor is fed by the twin: its joint-state monitors are not stale.
    with ros.reader(MonitorFlags, f"{ns}/ema_monitor/monitor_flags") as reader:
        deadline = time.monotonic() + 15.0
        while True:
            flags = reader.take(1.0)
            if flags is not None and not {m.name: m for m in flags.monitors}["over_speed"].stale:
                break
            assert time.monotonic() < deadline, f"monitor not fed by the twin: {flags}"
    assert flags.source == "ema_monitor"
    # One parameter file configured both: the shared monitors group, each node's own hardware_id.
    seen = {}
    with ros.reader(DiagnosticArray, f"{ns}/diagnostics") as reader:
        deadline = time.monotonic() + 15.0
        while len(seen) < 2:
            array = reader.take(1.0)
            assert time.monotonic() < deadline, f"diagnostics seen from {sorted(seen)} only"
            for s in array.status if array else []:
                node, _, what = s.name.partition(": ")
                if what == "over_current":
                    seen[node] = s
    for node, hardware_id in (("ema_twin", "suite_twin"), ("ema_monitor", "suite_monitor")):
        assert seen[node].hardware_id == hardware_id
        assert {kv.key: kv.value for kv in seen[node].values}["counter_limit"] == "60"

    assert all(alive(p) for p in pids)
    start = time.monotonic()
    proc.send_signal(sig)
    status = proc.wait(timeout=10.0)
    elapsed = time.monotonic() - start
    assert status == 0, f"exit status {status}\n{proc.stderr()}"
    gone = time.monotonic() + 3.0
    while any(alive(p) for p in pids) and time.monotonic() < gone:
        time.sleep(0.05)
    assert not any(alive(p) for p in pids), "a node outlived the script"
    assert elapsed < 3.0, f"took {elapsed:.2f} s"
    err = proc.stderr()
    assert "ema_twin: stopped" in err and "ema_monitor: stopped" in err, err
    assert "second termination signal" not in err, "a node got the signal twice"


def test_a_node_refusing_to_start_stops_the_suite(release_binary, processes, repo_root, ros_domain_id):
    release_binary("ema_twin"), release_binary("ema_monitor")
    proc, pids = start_suite(processes, repo_root, "suite_bad", "--ns", "/suite_bad", "--domain",
                             str(ros_domain_id), "--monitor-arg", "-p", "--monitor-arg", "node.input_timeout:=-1.0")
    status = proc.wait(timeout=15.0)
    assert status == 2, f"exit status {status}\n{proc.stderr()}"
    assert "node.input_timeout" in proc.stderr()
    assert not any(alive(p) for p in pids)


@pytest.mark.parametrize("args, needle", [
    (["--bogus"], "unknown option"),
    (["--ns", "left"], "must be absolute"),
    (["--domain", "x"], "not a number"),
    (["--params", "/no/such/file.yaml"], "cannot read"),
], ids=["option", "ns", "domain", "params"])
def test_usage_errors(args, needle, processes, repo_root):
    proc = processes.start("suite_usage", ["bash", repo_root / SCRIPT, *args])
    assert proc.wait(timeout=10.0) == 2
    assert needle in proc.stderr(), proc.stderr()
    assert not re.search(r"ema_suite: started", proc.stderr())
