"""Bags written by the project's writer (``ema_bag`` via ``write_demo``), read by
the Python ``rosbags`` library and by the ``mcap`` reader; and what is left of a
bag cut short (truncated file, SIGKILLed recorder)."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

T0 = 1_700_000_000_000_000_000
FLAP = "/ema/flap_cmd"
JOINTS = "/joint_states"


def by_time(messages: list[dict]) -> list[dict]:
    return sorted(messages, key=lambda m: m["log_time"])  # stable: ties keep write order


def mcap_file(bag_dir: Path) -> Path:
    return bag_dir / f"{bag_dir.name}_0.mcap"


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_rosbags_reads_project_bag(bag_tools, tmp_path, compression):
    bag = tmp_path / "demo"
    written = bag_tools.write(bag, "--messages", "150", "--compression", compression)["messages"]
    assert len(written) == 300
    with Reader(bag) as reader:
        # A typestore made only from the schemas stored in the bag itself.
        store = get_typestore(Stores.EMPTY)
        for c in reader.connections:
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgtype for t, c in conns.items()} == {
            FLAP: "std_msgs/msg/Float64", JOINTS: "sensor_msgs/msg/JointState"}
        assert reader.message_count == 300
        assert conns[FLAP].msgcount == conns[JOINTS].msgcount == 150
        assert reader.start_time == T0
        # The type hashes in the bag match the schemas in the bag and ROS 2 Jazzy's.
        jazzy = get_typestore(Stores.ROS2_JAZZY)
        for c in conns.values():
            assert c.digest == store.hash_rihs01(c.msgtype) == jazzy.hash_rihs01(c.msgtype)
        flap_qos = conns[FLAP].ext.offered_qos_profiles
        assert len(flap_qos) == 1
        assert flap_qos[0].history == QosHistory.KEEP_LAST and flap_qos[0].depth == 10
        assert flap_qos[0].reliability == QosReliability.RELIABLE
        assert flap_qos[0].durability == QosDurability.VOLATILE
        joint_qos = conns[JOINTS].ext.offered_qos_profiles[0]
        assert (joint_qos.reliability, joint_qos.depth) == (QosReliability.BEST_EFFORT, 5)

        got = []
        for conn, timestamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            got.append((conn.topic, timestamp, msg))
    expected = by_time(written)
    assert [(t, ts) for t, ts, _ in got] == [(m["topic"], m["log_time"]) for m in expected]
    for (topic, _, msg), want in zip(got, expected):
        v = want["value"]
        if topic == FLAP:
            assert msg.data == v["data"]
        else:
            assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (v["stamp_sec"], v["stamp_nanosec"])
            assert msg.header.frame_id == v["frame_id"]
            assert list(msg.name) == v["name"] == ["ema_motor", "ema_output"]
            for field in ("position", "velocity", "effort"):
                np.testing.assert_array_equal(getattr(msg, field), v[field])


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_mcap_reader_reads_project_bag(bag_tools, tmp_path, compression):
    bag = tmp_path / "demo"
    out = bag_tools.write(bag, "--messages", "400", "--compression", compression)
    written = by_time(out["messages"])
    with mcap_file(bag).open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        header = reader.get_header()
        assert header.profile == "ros2"
        assert header.library.startswith("ema_bag ")
        summary = reader.get_summary()
        assert summary is not None, "a finished bag has a summary section"
        assert summary.statistics.message_count == 800
        assert summary.statistics.channel_count == 2
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {s.name for s in summary.schemas.values()} == {
            "std_msgs/msg/Float64", "sensor_msgs/msg/JointState"}
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert ch.metadata["offered_qos_profiles"].startswith("- history: keep_last\n")
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        # 4 s of log time: at least 4 chunks, each spanning under 1 s.
        chunks = summary.chunk_indexes
        assert len(chunks) >= 4
        want_compression = "zstd" if compression == "zstd" else ""
        for c in chunks:
            assert c.compression == want_compression
            assert c.message_end_time - c.message_start_time < 1_000_000_000
            assert c.message_index_offsets, "each chunk has message indexes"
        assert [m.name for m in reader.iter_metadata()] == ["rosbag2"]
        got = [(ch.topic, m.log_time, m.publish_time) for _, ch, m in reader.iter_messages(log_time_order=True)]
    assert got == [(m["topic"], m["log_time"], m["publish_time"]) for m in written]


def test_project_reader_round_trip(bag_tools, tmp_path):
    bag = tmp_path / "rt"
    written = by_time(bag_tools.write(bag, "--messages", "120")["messages"])
    dump = bag_tools.read(bag)
    assert [(m["topic"], m["log_time"], m["publish_time"], m["value"]) for m in dump["messages"]] == [
        (m["topic"], m["log_time"], m["publish_time"], m["value"]) for m in written]
    assert dump["message_count"] == 240
    only_flap = bag_tools.read(bag, "--topic", FLAP)["messages"]
    assert [m["log_time"] for m in only_flap] == [m["log_time"] for m in written if m["topic"] == FLAP]
    missing = bag_tools.dump(bag, "--topic", "/nope")
    assert missing.returncode == 2 and "/nope" in missing.stderr and "not in the bag" in missing.stderr


def test_truncated_bag_is_an_error_and_recover_reads_complete_chunks(bag_tools, tmp_path):
    bag = tmp_path / "cut"
    written = by_time(bag_tools.write(bag, "--messages", "300")["messages"])
    path = mcap_file(bag)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])

    r = bag_tools.dump(bag)
    assert r.returncode == 2, r.stdout
    assert "truncated" in r.stderr and path.name in r.stderr and "recover" in r.stderr, r.stderr

    rec = bag_tools.read(bag, "--recover")
    got = [(m["topic"], m["log_time"], m["value"]) for m in rec["messages"]]
    assert 0 < len(got) < len(written)
    # Whole chunks only: exactly the first messages of the recording, nothing else.
    assert got == [(m["topic"], m["log_time"], m["value"]) for m in written[: len(got)]]
    report = rec["recovery"]["files"][0]
    assert report["finished"] is False
    assert report["file_len"] == len(data) // 2
    assert report["tail_bytes"] == report["file_len"] - report["valid_until"] > 0


def test_sigkilled_recording_keeps_every_closed_chunk(bag_tools, tmp_path):
    bag = tmp_path / "killed"
    # 10 ms per message pair: after 500 messages the writer is 2.5 s into the recording,
    # with the chunks [0 s, 1 s) and [1 s, 2 s) closed and [2 s, 2.5 s) open.
    proc = subprocess.Popen([str(bag_tools.write_demo), str(bag), "--messages", "1000",
                             "--stall-after", "500"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert ready, "write_demo printed nothing"
        written = by_time(json.loads(proc.stdout.readline())["messages"])
        assert proc.poll() is None, "write_demo must still be running"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()

    r = bag_tools.dump(bag)
    assert r.returncode == 2 and "truncated" in r.stderr, r.stderr
    rec = bag_tools.read(bag, "--recover")
    cut = T0 + 2_000_000_000
    want = [m for m in written if m["log_time"] < cut]
    assert len(want) == 400
    assert [(m["topic"], m["log_time"], m["value"]) for m in rec["messages"]] == [
        (m["topic"], m["log_time"], m["value"]) for m in want]
    assert rec["recovery"]["files"][0]["complete_chunks"] == 2
    assert {t["name"]: t["message_count"] for t in rec["topics"]} == {FLAP: 200, JOINTS: 200}

    # Repaired into a finished bag, it is a normal rosbag2 bag again.
    fixed = tmp_path / "fixed"
    r = subprocess.run([str(bag_tools.bag_repair), str(bag), str(fixed)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "400 messages" in r.stdout
    with Reader(fixed) as reader:
        assert reader.message_count == 400
        assert [(c.topic, t) for c, t, _ in reader.messages()] == [
            (m["topic"], m["log_time"]) for m in want]
