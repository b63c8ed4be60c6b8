"""DDS-level interoperability of the nodes with stock ROS 2 Jazzy (rclpy on Fast DDS).

Each test here guards one of the project's patches to its DDS crates
(``patches/``) and fails without it; the upstream bug reports are in
``docs/upstream/``. The rustdds tests are named ``test_rustdds_*``.

Every twin and monitor is the release binary (``cargo build --release``) on the
session's ROS_DOMAIN_ID, in a namespace of its own. Checks wait for real
traffic (an answered call, a value the twin reports), except the graph test,
whose subject is the graph itself.
"""

from __future__ import annotations

import math
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

TWIN_READY = r"ema_twin: ready as (\S+)"
MONITOR_READY = r"ema_monitor: ready as (\S+)"
NS = "/interop"
# rustdds sends a sample as DATA_FRAG once it exceeds its datagram budget
# (1452 B for a 1500 B MTU, less the DATA and HEARTBEAT overhead).
FRAGMENTED_SIZE = 1452


def _status_values(array: DiagnosticArray, suffix: str) -> dict[str, str] | None:
    for status in array.status:
        if status.name.endswith(suffix):
            return {kv.key: kv.value for kv in status.values}
    return None


@pytest.fixture(scope="module")
def twin_and_monitor(release_binary, module_processes):
    """A twin (diagnostics at 20 Hz, load harmonics off) and a monitor in ``NS``."""
    twin = module_processes.start(
        "ema_twin", [release_binary("ema_twin"), "run", "--ros-args", "-r", f"__ns:={NS}",
                     "-p", "node.diagnostics_period:=0.05", "-p", "load.harmonics_enabled:=false"],
        ready=TWIN_READY)
    monitor = module_processes.start(
        "ema_monitor", [release_binary("ema_monitor"), "--ros-args", "-r", f"__ns:={NS}"],
        ready=MONITOR_READY)
    return twin, monitor


# --------------------------------------------------------------------------- rustdds: DATA_FRAG

def test_rustdds_large_service_replies_arrive(twin_and_monitor, ros):
    """Replies larger than one datagram go out as DATA_FRAG with inline QoS (the
    related sample identity); Fast DDS must be able to read them: ``ros2 param
    list`` is ``list_parameters`` with no prefixes (patch 0001)."""
    from rclpy.serialization import serialize_message
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters

    node = f"{NS}/ema_twin"
    # Real traffic first: a short reply (one DATA) proves the service path.
    short = ros.call_service(ListParameters, f"{node}/list_parameters",
                             ListParameters.Request(prefixes=["node"], depth=0), resend_every=1.0)
    assert "node.publish_rate" in short.result.names, short.result.names

    start = time.monotonic()
    listed = ros.call_service(ListParameters, f"{node}/list_parameters",
                              ListParameters.Request(prefixes=[], depth=0), timeout=1.0, settle=0.0)
    list_s = time.monotonic() - start
    names = list(listed.result.names)
    assert {"motor.r", "node.publish_rate", "node.time_mode", "use_sim_time"} <= set(names), names
    assert len(serialize_message(listed)) > FRAGMENTED_SIZE, "reply too small to be fragmented"

    described_names = names[:max(20, min(len(names), 40))]
    assert len(described_names) >= 20, names
    start = time.monotonic()
    described = ros.call_service(DescribeParameters, f"{node}/describe_parameters",
                                 DescribeParameters.Request(names=described_names), timeout=1.0, settle=0.0)
    describe_s = time.monotonic() - start
    assert [d.name for d in described.descriptors] == described_names
    assert len(serialize_message(described)) > FRAGMENTED_SIZE

    got = ros.call_service(GetParameters, f"{node}/get_parameters",
                           GetParameters.Request(names=names), timeout=1.0, settle=0.0)
    assert len(got.values) == len(names)
    assert got.values[names.index("motor.r")].double_value == 1.53
    print(f"\nlist_parameters: {len(names)} names, {len(serialize_message(listed))} B in {list_s * 1e3:.1f} ms; "
          f"describe_parameters: {len(described_names)} names, {len(serialize_message(described))} B "
          f"in {describe_s * 1e3:.1f} ms")


# --------------------------------------------------------------------------- rustdds: dispose

def _endpoint_prefixes(ros_node, topic: str, node_name: str, namespace: str) -> set[bytes]:
    """GUID prefixes (first 12 bytes of the GID) of ``node_name``'s endpoints on ``topic``."""
    infos = ros_node.get_publishers_info_by_topic(topic) + ros_node.get_subscriptions_info_by_topic(topic)
    return {bytes(i.endpoint_gid[:12]) for i in infos
            if i.node_name == node_name and i.node_namespace == namespace}


def _endpoints_with_prefix(ros_node, prefix: bytes) -> list[str]:
    """Every endpoint in the graph whose GID starts with ``prefix``, as ``topic (kind)``."""
    left = []
    for topic, _types in ros_node.get_topic_names_and_types():
        for kind, infos in (("publisher", ros_node.get_publishers_info_by_topic(topic)),
                            ("subscription", ros_node.get_subscriptions_info_by_topic(topic))):
            left += [f"{topic} ({kind} of {i.node_namespace}/{i.node_name})" for i in infos
                     if bytes(i.endpoint_gid[:12]) == prefix]
    return left


def test_rustdds_clean_stop_leaves_no_ghost_endpoints(release_binary, processes, ros):
    """After a clean stop the twin's dispose messages remove its participant and
    every endpoint from a running rclpy process's graph at once, not after the
    50 s lease (patch 0002). ``ros`` (its participant) exists before the twin."""
    ns = "/ghost"
    graph = ros.node
    twin = processes.start("ghost_twin", [release_binary("ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}"],
                           ready=TWIN_READY)
    ros.wait_for_message(JointState, f"{ns}/joint_states", timeout=15.0)  # real traffic first
    # The graph must have seen the twin's endpoints, or their absence proves nothing.
    deadline = time.monotonic() + 10.0
    while True:
        prefixes = (_endpoint_prefixes(graph, f"{ns}/joint_states", "ema_twin", ns)
                    | _endpoint_prefixes(graph, f"{ns}/ema/flap_cmd", "ema_twin", ns))
        services = [s for s, _ in graph.get_service_names_and_types() if s.startswith(f"{ns}/")]
        if len(prefixes) == 1 and services:
            break
        assert time.monotonic() < deadline, f"twin endpoints not in the graph: {prefixes} {services}"
        time.sleep(0.05)
    (prefix,) = prefixes
    seen = _endpoints_with_prefix(graph, prefix)
    assert any(t.startswith("/rosout") for t in seen) and len(seen) >= 8, seen

    twin.send_signal(signal.SIGINT)
    assert twin.wait(timeout=5.0) == 0, twin.stderr()
    stopped = time.monotonic()
    while True:
        left = _endpoints_with_prefix(graph, prefix)
        left += [f"service {s}" for s, _ in graph.get_service_names_and_types() if s.startswith(f"{ns}/")]
        left += [f"topic {t}" for t, _ in graph.get_topic_names_and_types() if t.startswith(f"{ns}/")]
        if ("ema_twin", ns) in graph.get_node_names_and_namespaces():
            left.append(f"node {ns}/ema_twin")
        if not left:
            break
        assert time.monotonic() - stopped < 3.0, (
            f"3 s after a clean stop the graph still holds {len(left)} of the twin's entries: {left}")
        time.sleep(0.02)
    print(f"\n{len(seen)} endpoints of the stopped twin left the graph "
          f"{(time.monotonic() - stopped) * 1e3:.0f} ms after its exit")


# --------------------------------------------------------------------------- rustdds: late-matched writer

def test_rustdds_one_shot_commands_from_fresh_publishers_all_arrive(twin_and_monitor, ros):
    """200 one-shot commands, each from a fresh rclpy publisher that publishes as
    soon as it has matched both subscribers (twin and monitor) and lives at most
    ``keep_alive`` s after that, like ``ros2 topic pub --once`` (whose default
    keep-alive is 0.1 s). The twin's volatile reliable reader often learns of the
    writer only after the writer's DATA arrived; it must keep what the writer sent
    it until it matches the writer (patch 0004), and get back anything else from
    the writer at once (patch 0003). Each value differs from the previous one, and
    the twin's accepted-command counter must step by exactly one per command, so a
    single lost sample is caught. Meant to pass with the cores loaded as well."""
    count, keep_alive, grace = 200, 1.0, 0.5
    topic = f"{NS}/ema/flap_cmd"

    def inputs(array):
        return _status_values(array, "command inputs")

    def report_after(reader, accepted: int, until: float):
        """The first ``command inputs`` report with more than ``accepted`` commands."""
        while (remaining := until - time.monotonic()) > 0:
            array = reader.take(remaining)
            v = inputs(array) if array is not None else None
            if v is not None and int(v["flap_cmd_accepted"]) > accepted:
                return v
        return None

    lost, anomalies, waits = [], [], []
    with ros.reader(DiagnosticArray, f"{NS}/diagnostics") as reader:
        first = reader.take(15.0)
        while first is not None and inputs(first) is None:
            first = reader.take(5.0)
        assert first is not None, "no twin diagnostics"
        accepted = base = int(inputs(first)["flap_cmd_accepted"])
        for i in range(count):
            value = 0.001 * (i % 100 + 1)  # rad; within ±theta_stop, never equal to the last one
            pub = ros.node.create_publisher(Float64, topic, 10)
            try:
                deadline = time.monotonic() + 10.0
                while pub.get_subscription_count() < 2:
                    assert time.monotonic() < deadline, f"command {i}: publisher never matched twin and monitor"
                    time.sleep(0.001)
                pub.publish(Float64(data=value))
                sent = time.monotonic()
                arrived = report_after(reader, accepted, sent + keep_alive)
            finally:
                ros.node.destroy_publisher(pub)
            if arrived is None:  # the writer is gone; only a sample already in flight can still come
                arrived = report_after(reader, accepted, time.monotonic() + grace)
            if arrived is None:
                lost.append((i, value))
                continue
            waits.append(time.monotonic() - sent)
            n = int(arrived["flap_cmd_accepted"])
            if n != accepted + 1 or not math.isclose(float(arrived["flap_cmd [rad]"]), value, abs_tol=1e-12):
                anomalies.append((i, value, accepted, n, arrived["flap_cmd [rad]"]))
            accepted = n
    assert not lost, (f"{len(lost)} of {count} one-shot commands never reached the twin "
                      f"(publisher alive {keep_alive} s after publishing): {lost[:10]}")
    assert not anomalies, f"(command, value, count before, count after, value in force): {anomalies[:10]}"
    assert accepted == base + count
    waits.sort()
    print(f"\n{count}/{count} one-shot commands arrived; publish -> twin report: "
          f"median {waits[len(waits) // 2] * 1e3:.0f} ms, max {waits[-1] * 1e3:.0f} ms")
