"""`ema_twin record`: rosbag2 MCAP bags of live topics, checked with the Python
`rosbags` library (types from the bag's own schemas) and the `mcap` reader.

Each test runs its own recorder in its own namespace (`-r __ns:=/...`), so a
recorder of an earlier test (whose DDS endpoints linger ~50 s) never meets it.
Counts are compared with what the test's own rclpy publisher sent.
"""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from conftest import default_qos, read_rosbags

RECORDING = r"ema_twin record: recording (\d+) topic"
READY = r"ema_twin: ready as (\S+)"
MONITOR_READY = r"ema_monitor: ready as (\S+)"
SUITE = ["/joint_states", "/ema/currents", "/ema/stator_temperature", "/ema/monitor_flags",
         "/diagnostics"]
CHUNK_MAX_S = 1.0  # ema_bag's chunk duration bound


def check_mcap_structure(mcap_file: Path) -> dict[str, int]:
    """The rosbag2 MCAP conventions; returns the message count per topic from the summary."""
    with open(mcap_file, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None, "no summary section"
        assert summary.chunk_indexes, "no chunk indexes"
        for ci in summary.chunk_indexes:
            assert ci.message_end_time - ci.message_start_time <= CHUNK_MAX_S * 1e9
        assert all(s.encoding == "ros2msg" for s in summary.schemas.values())
        counts = {}
        for ch_id, ch in summary.channels.items():
            assert ch.message_encoding == "cdr"
            assert "offered_qos_profiles" in ch.metadata and "reliability" in ch.metadata[
                "offered_qos_profiles"]
            counts[ch.topic] = summary.statistics.channel_message_counts.get(ch_id, 0)
        n = sum(1 for _ in reader.iter_messages())
        assert n == summary.statistics.message_count
    return counts


def start_recorder(processes, release_binary, out: Path, ns: str, *topics: str):
    argv = [release_binary("ema_twin"), "record", "-o", out, *topics, "--ros-args",
            "-r", f"__ns:={ns}"]
    return processes.start("record", argv, ready=RECORDING)


def publish_sequence(ros_node, rec, topic: str, count: int, period: float):
    """Publishes Float64 0..count-1 once the recorder says it matched this publisher
    (its own report, not a graph count); returns the send times."""
    from std_msgs.msg import Float64
    pub = ros_node.create_publisher(Float64, topic, default_qos(1000))
    # Both sides must know each other: the recorder reports its match, and this
    # (fresh, namespaced) publisher counts the recorder's reader.
    rec.wait_for_output(rf"{topic} matched [1-9]", timeout=15)
    deadline = time.monotonic() + 15.0
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < deadline, f"the recorder's reader never matched {topic}"
        time.sleep(0.02)
    sent = []
    t_next = time.monotonic()
    for i in range(count):
        pub.publish(Float64(data=float(i)))
        sent.append(time.monotonic())
        t_next += period
        time.sleep(max(0.0, t_next - time.monotonic()))
    return sent


def test_sigint_leaves_a_finished_bag_with_every_message(processes, release_binary, ros_node,
                                                         tmp_path):
    out = tmp_path / "cmds"
    rec = start_recorder(processes, release_binary, out, "/rec_int", "ema/flap_cmd")
    n = 400
    publish_sequence(ros_node, rec, "/rec_int/ema/flap_cmd", n, 0.002)
    time.sleep(0.3)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(10) == 0, rec.tail()
    msgs = read_rosbags(out)["/rec_int/ema/flap_cmd"]
    assert [m.data for _, m in msgs] == [float(i) for i in range(n)]
    counts = check_mcap_structure(out / "cmds_0.mcap")
    assert counts == {"/rec_int/ema/flap_cmd": n}
    meta = (out / "metadata.yaml").read_text()
    assert "rosbag2_bagfile_information" in meta and f"message_count: {n}" in meta
    assert "type_description_hash: RIHS01_" in meta


def test_sigkill_loses_at_most_the_open_chunk(processes, release_binary, ros_node, tmp_path):
    out = tmp_path / "killed"
    rec = start_recorder(processes, release_binary, out, "/rec_kill", "ema/flap_cmd")
    n, period = 1500, 0.002  # 3 s at 500 Hz: several chunks close before the kill
    sent = publish_sequence(ros_node, rec, "/rec_kill/ema/flap_cmd", n, period)
    t_kill = time.monotonic()
    rec.send_signal(signal.SIGKILL)
    rec.wait(5)
    assert not (out / "metadata.yaml").exists()  # never finished
    values = []
    with open(out / "killed_0.mcap", "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if type(record).__name__ == "Message":
                    values.append(record.data)
        except Exception:  # the unfinished tail: expected
            pass
    got = [int(__import__("struct").unpack("<d", d[4:12])[0]) for d in values]
    assert got == list(range(len(got))), "recovered messages are not a gap-free prefix"
    assert len(got) > 0
    lost = sent[len(got):]
    # Only messages of the open chunk (<= 1 s of log time) plus scheduling slack are lost.
    if lost:
        assert t_kill - lost[0] <= CHUNK_MAX_S + 0.5, (len(got), n, t_kill - lost[0])


def test_record_the_running_twin_on_every_suite_topic(processes, release_binary, tmp_path):
    ns = "/rec_twin"
    out = tmp_path / "twin"
    twin = processes.start("twin", [release_binary("ema_twin"), "run", "--ros-args",
                                    "-r", f"__ns:={ns}"], ready=READY)
    rec = start_recorder(processes, release_binary, out, ns)
    assert rec.wait(0.1) is None
    time.sleep(3.0)
    rec.send_signal(signal.SIGTERM)
    assert rec.wait(10) == 0, rec.tail()
    assert twin.is_running()
    data = read_rosbags(out)
    for t in SUITE:
        assert f"{ns}{t}" in data, f"{t} missing: {sorted(data)}"
    joints = data[f"{ns}/joint_states"]
    # Log-time order is receive order: samples repaired by the reliable protocol while
    # the reader was being matched may come after newer ones, so compare as a set.
    stamps = sorted(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in joints)
    assert all(b > a for a, b in zip(stamps, stamps[1:])), "a joint_states sample twice"
    span = stamps[-1] - stamps[0]
    # 1 kHz for the span recorded: every sample between the first and the last.
    assert len(joints) >= 0.98 * span * 1000.0, (len(joints), span)
    assert [j for j in joints[0][1].name] == ["ema_motor", "ema_output"]
    counts = check_mcap_structure(out / "twin_0.mcap")
    assert counts[f"{ns}/joint_states"] == len(joints)
    # the same samples on every state topic
    assert abs(len(data[f"{ns}/ema/currents"]) - len(joints)) <= 5


def test_record_twin_and_monitor_holds_the_monitors_flags(processes, release_binary, tmp_path):
    """The default topic set includes the monitor node's ``~/monitor_flags``
    (``/<ns>/ema_monitor/monitor_flags``) beside the twin's own MON-lane flags."""
    ns = "/rec_mon"
    out = tmp_path / "suite"
    processes.start("twin", [release_binary("ema_twin"), "run", "--ros-args",
                             "-r", f"__ns:={ns}"], ready=READY)
    monitor = processes.start("monitor", [release_binary("ema_monitor"), "--ros-args",
                                          "-r", f"__ns:={ns}"], ready=MONITOR_READY)
    rec = start_recorder(processes, release_binary, out, ns)
    rec.wait_for_output(rf"{ns}/ema_monitor/monitor_flags matched [1-9]", timeout=15)
    time.sleep(2.0)
    rec.send_signal(signal.SIGTERM)
    assert rec.wait(10) == 0, rec.tail()
    assert monitor.is_running()
    data = read_rosbags(out)
    flags = data.get(f"{ns}/ema_monitor/monitor_flags")
    assert flags, f"the monitor's flags are not in the bag: {sorted(data)}"
    assert f"{ns}/ema/monitor_flags" in data, sorted(data)
    # the monitor node's messages, not the twin's MON lane ("mon_lane")
    assert {m.source for _, m in flags} == {"ema_monitor"}, {m.source for _, m in flags}
    assert {m.source for _, m in data[f"{ns}/ema/monitor_flags"]} == {"mon_lane"}
    assert all(not m.fault_detected for _, m in flags)  # a healthy twin
    counts = check_mcap_structure(out / "suite_0.mcap")
    assert counts[f"{ns}/ema_monitor/monitor_flags"] == len(flags)
    meta = (out / "metadata.yaml").read_text()
    assert f"name: {ns}/ema_monitor/monitor_flags" in meta


def test_recorders_readers_announce_rosidls_type_hashes(processes, release_binary, ros_node,
                                                        tmp_path):
    """The recorder's raw readers announce their type's RIHS01 hash in discovery,
    as the nodes' endpoints do (rclpy shows ``INVALID`` otherwise), and it is rosidl's."""
    from test_interop_ros2client import rosidl_type_hash
    ns = "/rec_hash"
    rec = start_recorder(processes, release_binary, tmp_path / "hash", ns)
    topics = [f"{ns}{t}" for t in SUITE] + [f"{ns}/ema/flap_cmd", f"{ns}/ema/load_cmd",
                                            f"{ns}/ema_monitor/monitor_flags"]
    deadline = time.monotonic() + 15.0
    while True:
        infos = {t: ros_node.get_subscriptions_info_by_topic(t) for t in topics}
        if all(infos.values()):
            break
        assert time.monotonic() < deadline, f"recorder readers not in the graph: {infos}"
        time.sleep(0.1)
    wrong = [f"{t} [{i.topic_type}]: {i.topic_type_hash}"
             for t, lst in infos.items() for i in lst
             if str(i.topic_type_hash) != rosidl_type_hash(i.topic_type)]
    assert not wrong, "\n".join(wrong)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(10) == 0, rec.tail()


def test_bad_output_and_unknown_topic_are_refused(processes, release_binary, tmp_path):
    import subprocess
    exe = str(release_binary("ema_twin"))
    existing = tmp_path / "exists"
    existing.mkdir()
    r = subprocess.run([exe, "record", "-o", str(existing)], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 2 and "already exists" in r.stderr, r.stderr
    r = subprocess.run([exe, "record", "-o", str(tmp_path / "x"), "--discovery-timeout", "0.5",
                        "/no/such_topic"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "/no/such_topic" in r.stderr, r.stderr
    assert not (tmp_path / "x").exists()  # nothing written for a refused recording
