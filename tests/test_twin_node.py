"""`ema_twin run`, the twin node, seen from real rclpy (docs/interface.md).

Every twin is the release binary (`cargo build --release`) on the session's
ROS_DOMAIN_ID, in its own namespace where tests would otherwise meet. Every
check waits for real traffic (a sample, an answered call), never for graph
counts. Rates and latencies come from the twin's own stamps.
"""

from __future__ import annotations

import json
import math
import random
import re
import signal
import statistics
import subprocess
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ema_msgs.msg import MonitorFlags, MotorCurrents
from ema_msgs.srv import InjectFault
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Temperature
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from conftest import assert_clean_stop, assert_refused_at_start

READY = r"ema_twin: ready as (\S+)"
MONITORS = ["over_speed", "over_current", "currents_consistency", "mechanical_consistency",
            "position_deviation", "over_temperature",
            # added by the project's default set (docs/model.md §4, [A20])
            "runaway", "current_magnitude", "sustained_deviation",
            "d_axis_command"]
TAU_G = 500.0
THETA_RATE = 0.015  # control.theta_rate_max [rad/s]


# --------------------------------------------------------------------------- helpers

def secs(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def start_twin(processes, release_binary, name: str, *ros_args: str, ns: str | None = None):
    argv = [release_binary("ema_twin"), "run", "--ros-args"]
    if ns:
        argv += ["-r", f"__ns:={ns}"]
    argv += list(ros_args)
    return processes.start(name, argv, ready=READY)


def first_matching(reader, predicate, timeout: float, what: str):
    """The first message from ``reader`` for which ``predicate`` holds."""
    deadline = time.monotonic() + timeout
    last = None
    while (remaining := deadline - time.monotonic()) > 0:
        msg = reader.take(remaining)
        if msg is None:
            break
        last = msg
        if predicate(msg):
            return msg
    raise TimeoutError(f"{what} not seen within {timeout} s; last message: {last}")


def status_of(array, suffix: str):
    found = [s for s in array.status if s.name.endswith(suffix)]
    assert found, f"no status ending in {suffix!r} in {[s.name for s in array.status]}"
    return found[0]


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def level(status) -> int:
    return status.level[0] if isinstance(status.level, bytes) else int(status.level)


def offline_t_fd(release_binary, *overrides: str) -> dict:
    argv = [str(release_binary("ema_twin")), "transient", "--json"]
    for o in overrides:
        argv += ["-p", o]
    out = subprocess.run(argv, capture_output=True, text=True, check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


def publish_until(ros, topic: str, value: float, reader, predicate, timeout: float, what: str):
    """Publishes ``value`` every 50 ms until ``predicate`` holds for a message of ``reader``."""
    pub = ros.node.create_publisher(Float64, topic, 10)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            pub.publish(Float64(data=value))
            msg = reader.take(0.05)
            while msg is not None:
                if predicate(msg):
                    return msg
                msg = reader.take(0.0)
        raise TimeoutError(f"{what} not seen within {timeout} s after publishing {value} on {topic}")
    finally:
        ros.node.destroy_publisher(pub)


# Refused by the twin (non-finite vq), so it changes nothing: proves the reply path first.
PROBE = dict(kind=InjectFault.Request.HARDOVER, vq=math.nan, vd=0.0, delay=0.0)


def inject(ros, service: str, **fields):
    """One InjectFault call, sent once the twin's replies are known to reach this client."""
    request = InjectFault.Request(**fields)
    return ros.call_service(InjectFault, service, request, timeout=15.0, probe=InjectFault.Request(**PROBE))


# --------------------------------------------------------------------------- the default twin

@pytest.fixture(scope="module")
def twin(release_binary, module_processes):
    """One twin at the interface's default names, started at θo = 0, with the
    Table 2 load harmonics off: they move the output by up to ±3.2 mrad
    (`ema_twin hold`: pos_err_max) whatever the command, which would hide the
    1 mrad command-following check. The fault twins below keep them on."""
    return module_processes.start(
        "ema_twin", [release_binary("ema_twin"), "run", "--ros-args", "-p", "load.harmonics_enabled:=false"],
        ready=READY)


def test_discovery_names_and_types(twin, ros):
    assert twin.wait_for_output(READY).group(1) == "/ema_twin"
    ros.wait_for_message(JointState, "/joint_states", timeout=15.0)  # real traffic first
    deadline = time.monotonic() + 5.0
    while ("ema_twin", "/") not in ros.node.get_node_names_and_namespaces():
        assert time.monotonic() < deadline, ros.node.get_node_names_and_namespaces()
        time.sleep(0.05)
    expected = {
        "/joint_states": "sensor_msgs/msg/JointState",
        "/ema/currents": "ema_msgs/msg/MotorCurrents",
        "/ema/stator_temperature": "sensor_msgs/msg/Temperature",
        "/ema/monitor_flags": "ema_msgs/msg/MonitorFlags",
        "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
        "/ema/flap_cmd": "std_msgs/msg/Float64",
        "/ema/load_cmd": "std_msgs/msg/Float64",
    }
    expected_services = {
        "/ema/inject_fault": ["ema_msgs/srv/InjectFault"],
        "/ema/reset": ["std_srvs/srv/Trigger"],
    }

    def graph():
        return (dict(ros.node.get_publisher_names_and_types_by_node("ema_twin", "/")),
                dict(ros.node.get_subscriber_names_and_types_by_node("ema_twin", "/")),
                dict(ros.node.get_service_names_and_types_by_node("ema_twin", "/")))

    def missing(by_node_pub, by_node_sub, services):
        gone = [(topic, typ) for topic, typ in expected.items()
                if typ not in (by_node_sub if topic.endswith("_cmd") else by_node_pub).get(topic, [])]
        gone += [(name, typ) for name, typ in expected_services.items() if services.get(name) != typ]
        return gone

    # Endpoints are announced one by one (SEDP); on a loaded machine the
    # last ones can follow the first sample by a while, as for any rmw.
    deadline = time.monotonic() + 10.0
    seen = graph()
    while missing(*seen) and time.monotonic() < deadline:
        time.sleep(0.05)
        seen = graph()
    by_node_pub, by_node_sub, services = seen
    assert not missing(*seen), (missing(*seen), seen)
    assert "/clock" not in by_node_pub, "realtime mode must not publish /clock"
    for name, typ in expected_services.items():
        assert services.get(name) == typ, services
    # The QoS rclpy sees: reliable, volatile.
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    infos = [i for i in ros.node.get_publishers_info_by_topic("/joint_states") if i.node_name == "ema_twin"]
    assert infos and infos[0].qos_profile.reliability == ReliabilityPolicy.RELIABLE
    assert infos[0].qos_profile.durability == DurabilityPolicy.VOLATILE


def test_joint_states_rate_content_and_latency(twin, ros):
    received = []
    with ros.reader(JointState, "/joint_states") as reader:
        assert reader.take(15.0) is not None
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            msg = reader.take(0.1)
            if msg is not None:
                received.append((time.time(), msg))
    msgs = [m for _, m in received]
    stamps = [secs(m.header.stamp) for m in msgs]
    assert stamps == sorted(stamps), "stamps out of order"
    rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    span = (stamps[-1] - stamps[0]) * 1000.0 + 1
    assert 950 <= rate <= 1050, f"{rate:.0f} Hz"
    assert len(msgs) >= 0.95 * span, f"received {len(msgs)} of {span:.0f}"
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert statistics.median(gaps) == pytest.approx(1e-3, abs=1e-6)
    last = msgs[-1]
    assert list(last.name) == ["ema_motor", "ema_output"]
    assert len(last.position) == len(last.velocity) == len(last.effort) == 2
    theta_m, theta_o = last.position
    assert abs(theta_o - 0.0) < 1e-3, theta_o  # initial.theta_o = 0
    # Motor angle: output angle geared up, plus the deformation under load.
    assert abs(theta_m / TAU_G - theta_o) < 0.015, (theta_m, theta_o)
    assert abs(last.velocity[1]) < 0.01
    assert abs(last.effort[1]) == pytest.approx(100.0, abs=20.0), "shaft torque holds the -100 N m load"
    latency = sorted(rx - secs(m.header.stamp) for rx, m in received)
    median = latency[len(latency) // 2]
    print(f"\n/joint_states: {rate:.1f} Hz from stamps, {len(msgs)} msgs, "
          f"latency median {median * 1e3:.2f} ms, p99 {latency[int(0.99 * len(latency))] * 1e3:.2f} ms")
    assert -0.005 < median < 0.05, f"median latency {median * 1e3:.1f} ms"


def test_other_state_topics(twin, ros):
    currents = ros.wait_for_message(MotorCurrents, "/ema/currents", timeout=15.0)
    assert currents.inverter_enabled and not currents.damper_active
    assert abs(currents.ia + currents.ib + currents.ic) < 0.1
    assert abs(currents.vq) <= 28.0 and abs(currents.iq_ref) <= 4.0
    temperature = ros.wait_for_message(Temperature, "/ema/stator_temperature")
    assert 15.0 < temperature.temperature < 30.0
    flags = ros.wait_for_message(MonitorFlags, "/ema/monitor_flags")
    assert flags.source == "mon_lane"
    assert [m.name for m in flags.monitors] == MONITORS
    assert not flags.fault_detected and flags.first_monitor == ""
    assert flags.inverter_enabled and not flags.brake_commanded and not flags.brake_engaged
    assert all(not m.confirmed and not m.stale and m.counter_limit > 0 for m in flags.monitors)
    array = ros.wait_for_message(DiagnosticArray, "/diagnostics", timeout=5.0)
    names = [s.name for s in array.status]
    assert names[:len(MONITORS)] == [f"ema_twin: {m}" for m in MONITORS], names
    assert "ema_twin: command inputs" in names and "ema_twin: twin" in names
    for s in array.status[:6]:
        assert s.hardware_id == "ema_twin"
        assert level(s) == 0, s
        v = values(s)
        assert {"value", "limit", "symptom", "counter", "counter_limit", "confirmed"} <= v.keys()


def test_flap_command_follows_the_rate_limited_trajectory(twin, ros):
    target = 0.01
    with ros.reader(JointState, "/joint_states") as reader:
        # Publish until the output starts moving, then record the ramp.
        start = publish_until(ros, "/ema/flap_cmd", target, reader,
                              lambda m: m.position[1] > 2e-4, 10.0, "motion toward the command")
        samples = [start]
        end = time.monotonic() + target / THETA_RATE + 1.0
        while time.monotonic() < end:
            msg = reader.take(0.1)
            if msg is not None:
                samples.append(msg)
    t = [secs(m.header.stamp) for m in samples]
    theta = [m.position[1] for m in samples]
    # Time the shaped demand started moving, from the ramp's middle part.
    ramp = [(ti, th) for ti, th in zip(t, theta) if 0.002 < th < 0.008]
    assert len(ramp) > 100, "too few samples on the ramp"
    slope = (ramp[-1][1] - ramp[0][1]) / (ramp[-1][0] - ramp[0][0])
    assert slope == pytest.approx(THETA_RATE, rel=0.05), f"ramp at {slope:.5f} rad/s"
    t0 = statistics.mean(ti - th / THETA_RATE for ti, th in ramp)
    worst = max(abs(th - min(target, max(0.0, THETA_RATE * (ti - t0)))) for ti, th in zip(t, theta))
    assert worst < 1e-3, f"largest deviation from the rate-limited trajectory {worst:.2e} rad"
    assert abs(theta[-1] - target) < 1e-3, theta[-1]
    print(f"\nflap 0 -> {target} rad: slope {slope:.5f} rad/s, worst deviation {worst * 1e3:.3f} mrad")


def _diagnostics_until(ros, predicate, timeout: float, what: str):
    with ros.reader(DiagnosticArray, "/diagnostics") as reader:
        return first_matching(reader, predicate, timeout, what)


def test_bad_inputs_are_refused_and_change_nothing(twin, ros):
    inputs = lambda a: values(status_of(a, "command inputs"))  # noqa: E731
    # Real traffic first: a valid value (the one in force) is counted as accepted.
    with ros.reader(DiagnosticArray, "/diagnostics") as reader:
        base = publish_until(ros, "/ema/flap_cmd", 0.01, reader,
                             lambda a: int(inputs(a)["flap_cmd_accepted"]) > 0, 10.0, "an accepted flap_cmd")
    base_flap = int(inputs(base)["flap_cmd_refused"])
    before = ros.wait_for_message(JointState, "/joint_states").position[1]
    flap_pub = ros.node.create_publisher(Float64, "/ema/flap_cmd", 10)
    load_pub = ros.node.create_publisher(Float64, "/ema/load_cmd", 10)
    try:
        with ros.reader(DiagnosticArray, "/diagnostics") as reader:
            # Match the load publisher with a valid value first (0 N m is in force).
            deadline = time.monotonic() + 10.0
            while True:
                load_pub.publish(Float64(data=0.0))
                a = reader.take(0.05)
                if a is not None and int(inputs(a)["load_cmd_accepted"]) > 0:
                    break
                assert time.monotonic() < deadline, "load_cmd never accepted"
            bad_flaps = [math.nan, math.inf, -math.inf, 0.2, -0.5]
            bad_loads = [math.nan, math.inf, 2000.0]
            for v in bad_flaps:
                flap_pub.publish(Float64(data=v))
            for v in bad_loads:
                load_pub.publish(Float64(data=v))
            array = first_matching(
                reader,
                lambda a: int(inputs(a)["flap_cmd_refused"]) >= base_flap + len(bad_flaps)
                and int(inputs(a)["load_cmd_refused"]) >= len(bad_loads),
                10.0, "the refusal counters")
    finally:
        ros.node.destroy_publisher(flap_pub)
        ros.node.destroy_publisher(load_pub)
    status = status_of(array, "command inputs")
    v = values(status)
    assert int(v["flap_cmd_refused"]) == base_flap + len(bad_flaps)
    assert int(v["load_cmd_refused"]) == len(bad_loads)
    assert level(status) == 1, status  # WARN: the last values were refused
    assert "outside" in v["flap_cmd_last_refusal"] and "outside" in v["load_cmd_last_refusal"]
    assert float(v["flap_cmd [rad]"]) == 0.01 and float(v["load_cmd [N·m]"]) == 0.0
    assert "refused" in status.message and "keeping" in status.message
    after = ros.wait_for_message(JointState, "/joint_states").position[1]
    assert abs(after - before) < 2e-4, (before, after)
    flags = ros.wait_for_message(MonitorFlags, "/ema/monitor_flags")
    assert not flags.fault_detected
    # One warning per burst in the log, not one per message.
    time.sleep(0.2)
    log = twin.stderr()
    assert len(re.findall(r"ema/flap_cmd: refused NaN: flap_cmd = NaN is not finite", log)) == 1, log
    assert len(re.findall(r"ema/flap_cmd: refused", log)) == 1, log
    assert len(re.findall(r"ema/load_cmd: refused", log)) == 1, log


@pytest.mark.parametrize("fields, needle", [
    (dict(kind=7, vq=-28.0), "unknown fault kind 7"),
    (dict(kind=0, vq=math.nan), "vq is not finite"),
    (dict(kind=0, vq=0.0, vd=math.inf), "vd is not finite"),
    (dict(kind=0, vq=-28.5), "outside ±Vmax"),
    (dict(kind=0, vq=0.0, vd=29.0), "vd = 29 V is outside"),
    (dict(kind=0, vq=-28.0, delay=-1.0), "delay = -1 s is negative"),
    (dict(kind=0, vq=-28.0, delay=math.nan), "delay is not finite"),
], ids=["kind", "vq-nan", "vd-inf", "vq-range", "vd-range", "delay-negative", "delay-nan"])
def test_bad_fault_requests_are_refused_and_change_nothing(fields, needle, twin, ros):
    response = inject(ros, "/ema/inject_fault", **fields)
    assert not response.accepted
    assert needle in response.message, response.message
    assert (response.fault_stamp.sec, response.fault_stamp.nanosec) == (0, 0)
    array = ros.wait_for_message(DiagnosticArray, "/diagnostics", timeout=5.0)
    twin_status = status_of(array, ": twin")
    assert twin_status.message.startswith("running"), twin_status.message
    assert values(twin_status)["fault_stamp [s]"] == ""


def test_parameters_are_served_read_only(twin, ros):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    got = ros.call_service(GetParameters, "/ema_twin/get_parameters",
                           GetParameters.Request(names=["motor.r", "node.publish_rate", "node.time_mode"]),
                           resend_every=1.0)
    assert [got.values[0].double_value, got.values[1].double_value] == [1.53, 1000.0]
    assert got.values[2].string_value == "realtime"
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2.0)
    result = ros.call_service(SetParameters, "/ema_twin/set_parameters",
                              SetParameters.Request(parameters=[Parameter(name="motor.r", value=value)]))
    assert not result.results[0].successful
    assert "read-only" in result.results[0].reason, result.results[0].reason


# --------------------------------------------------------------------------- faults

def test_hardover_at_start_matches_the_offline_transient(release_binary, processes, ros):
    """`node.fault_at_start` arms the scenario's hardover at model time 0, so the
    node runs the very samples of `ema_twin transient` (harmonics start at t = 0
    with the fault in both)."""
    offline = offline_t_fd(release_binary, "initial.theta_o=0.14")
    ns = "/fault0"
    start_twin(processes, release_binary, "twin_fault0", "-p", "initial.theta_o:=0.14",
               "-p", "node.fault_at_start:=true", ns=ns)
    flags = ros.wait_for_message(MonitorFlags, f"{ns}/ema/monitor_flags", timeout=15.0)
    with ros.reader(MonitorFlags, f"{ns}/ema/monitor_flags") as reader:
        flags = first_matching(reader, lambda f: f.fault_detected and f.brake_engaged, 10.0,
                               "fault detected and brakes engaged")
    twin_status = status_of(ros.wait_for_message(DiagnosticArray, f"{ns}/diagnostics", timeout=5.0), ": twin")
    fault_stamp = float(values(twin_status)["fault_stamp [s]"])
    t_fd = secs(flags.fault_detected_stamp) - fault_stamp
    print(f"\nfault at start: t_FD node {t_fd * 1e3:.3f} ms, offline {offline['t_fd'] * 1e3:.3f} ms")
    assert flags.first_monitor == offline["first_monitor"]
    assert abs(t_fd - offline["t_fd"]) < 1e-3
    assert not flags.inverter_enabled and flags.damper_active and flags.brake_commanded


@pytest.fixture(scope="module")
def fault_twin(release_binary, module_processes):
    """A twin settled at +0.14 rad under the default -100 N m load."""
    return module_processes.start(
        "twin_hardover",
        [release_binary("ema_twin"), "run", "--ros-args", "-r", "__ns:=/hv", "-p", "initial.theta_o:=0.14"],
        ready=READY)


def test_hardover_by_service_is_detected_then_reset(fault_twin, release_binary, ros):
    ns = "/hv"
    # The live twin injects at whatever phase its Table 2 harmonics (and random
    # part) have then, from a hold it has kept for a while: the offline twin gives
    # the range of t_FD over settled holds (0.5 s) at random harmonic phases.
    rng = random.Random(9)
    offline_runs = [
        offline_t_fd(release_binary, "initial.theta_o=0.14", "scenario.settle=0.5",
                     "load.harmonic_phases=[" + ",".join(f"{rng.uniform(0.0, 2.0 * math.pi):.4f}"
                                                          for _ in range(5)) + "]")
        for _ in range(12)
    ]
    offline = offline_runs[0]
    t_fd_range = (min(r["t_fd"] for r in offline_runs), max(r["t_fd"] for r in offline_runs))
    assert len({r["first_monitor"] for r in offline_runs}) == 1, offline_runs
    start = ros.wait_for_message(JointState, f"{ns}/joint_states", timeout=15.0)
    # The Table 2 harmonics move the held output by up to 3.2 mrad (`ema_twin hold`: pos_err_max).
    assert abs(start.position[1] - 0.14) < 4e-3
    time.sleep(0.5)  # let it settle a little more under the harmonics
    response = inject(ros, f"{ns}/ema/inject_fault", kind=InjectFault.Request.HARDOVER, vq=-28.0, vd=0.0, delay=0.0)
    assert response.accepted, response.message
    again = inject(ros, f"{ns}/ema/inject_fault", kind=0, vq=-28.0, delay=0.0)
    assert not again.accepted and "already armed" in again.message
    with ros.reader(MonitorFlags, f"{ns}/ema/monitor_flags") as reader:
        flags = first_matching(reader, lambda f: f.fault_detected and f.brake_engaged, 10.0,
                               "fault detected and brakes engaged")
    t_fd = secs(flags.fault_detected_stamp) - secs(response.fault_stamp)
    print(f"\nhardover by service: t_FD {t_fd * 1e3:.3f} ms (offline, settled holds at 12 random "
          f"harmonic phases: {t_fd_range[0] * 1e3:.3f} .. {t_fd_range[1] * 1e3:.3f} ms)")
    assert flags.first_monitor == offline["first_monitor"]
    # 1 ms beyond the offline range: 12 draws do not reach its extremes, and the
    # live random load part is at another point of its sequence.
    assert t_fd_range[0] - 1e-3 <= t_fd <= t_fd_range[1] + 1e-3
    assert not flags.inverter_enabled and flags.damper_active and flags.brake_commanded
    currents = ros.wait_for_message(MotorCurrents, f"{ns}/ema/currents")
    assert not currents.inverter_enabled and currents.vd == 0.0 and currents.vq == 0.0
    array = ros.wait_for_message(DiagnosticArray, f"{ns}/diagnostics", timeout=5.0)
    assert level(status_of(array, f": {flags.first_monitor}")) == 2
    assert level(status_of(array, ": twin")) == 2

    reset = ros.call_service(Trigger, f"{ns}/ema/reset", Trigger.Request())
    assert reset.success, reset.message
    with ros.reader(MonitorFlags, f"{ns}/ema/monitor_flags") as reader:
        clean = first_matching(reader, lambda f: not f.fault_detected, 5.0, "flags after the reset")
    assert clean.inverter_enabled and not clean.brake_commanded and not clean.brake_engaged
    assert not any(m.confirmed for m in clean.monitors)
    assert secs(clean.header.stamp) > secs(flags.header.stamp), "node time must not go back"
    js = ros.wait_for_message(JointState, f"{ns}/joint_states")
    # Harmonics on: the hold moves the output by up to 3.2 mrad (`ema_twin hold`: pos_err_max),
    # at frequencies up to 46 Hz, so |velocity| <= 2*pi*46 Hz * 4 mrad (a sinusoid's bound).
    assert abs(js.position[1] - 0.14) < 4e-3
    assert abs(js.velocity[1]) < 2.0 * math.pi * 46.0 * 4e-3
    assert inject(ros, f"{ns}/ema/inject_fault", kind=0, vq=0.0, delay=100.0).accepted
    assert ros.call_service(Trigger, f"{ns}/ema/reset", Trigger.Request()).success


# --------------------------------------------------------------------------- time, namespaces, start-up, stop

def test_fast_mode_publishes_clock_and_sim_time_follows(release_binary, processes, ros_domain_id):
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions

    start_twin(processes, release_binary, "twin_fast", "-p", "node.time_mode:=fast", ns="/sim")
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=ros_domain_id, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("sim_follower", context=context,
                                 parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        from conftest import wait_for_message
        clock = wait_for_message(node, Clock, "/clock", timeout=15.0)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        seen = []
        wall0 = time.monotonic()
        while time.monotonic() - wall0 < 3.0:
            executor.spin_once(timeout_sec=0.05)
            now = node.get_clock().now().nanoseconds * 1e-9
            if now > 0:
                seen.append((time.monotonic(), now))
        assert seen, "the use_sim_time node never left time 0"
        assert node.get_clock().ros_time_is_active
        sim_span = seen[-1][1] - seen[0][1]
        wall_span = seen[-1][0] - seen[0][0]
        later = wait_for_message(node, Clock, "/clock", timeout=5.0)
        js = wait_for_message(node, JointState, "/sim/joint_states", timeout=5.0)
        print(f"\nfast mode: sim time {sim_span:.2f} s over {wall_span:.2f} s of wall time")
        assert sim_span > 0.5, f"sim time advanced only {sim_span:.3f} s in {wall_span:.2f} s"
        assert secs(later.clock) > secs(clock.clock)
        assert secs(js.header.stamp) < 1e6, "stamps are sim time, not wall time"
        # The follower's time came from /clock: never ahead of a /clock sample taken after it.
        # (Comparing it with `now()` later would race the twin, which runs ~300x real time.)
        assert seen[-1][1] <= secs(later.clock) + 1e-9
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_two_namespaced_twins_side_by_side(release_binary, processes, ros):
    left = start_twin(processes, release_binary, "twin_left", ns="/left")
    right = start_twin(processes, release_binary, "twin_right", ns="/right")
    assert left.wait_for_output(READY).group(1) == "/left/ema_twin"
    assert right.wait_for_output(READY).group(1) == "/right/ema_twin"
    for ns in ("/left", "/right"):
        assert list(ros.wait_for_message(JointState, f"{ns}/joint_states", timeout=15.0).name) == \
            ["ema_motor", "ema_output"]
    assert inject(ros, "/left/ema/inject_fault", kind=0, vq=1.0, delay=50.0).accepted
    # The fault went to /left only: /right still accepts one.
    assert inject(ros, "/right/ema/inject_fault", kind=0, vq=1.0, delay=50.0).accepted
    assert not inject(ros, "/left/ema/inject_fault", kind=0, vq=1.0, delay=50.0).accepted
    for ns in ("/left", "/right"):
        assert ros.call_service(Trigger, f"{ns}/ema/reset", Trigger.Request()).success


def test_params_file_remaps_and_node_name(release_binary, processes, ros, tmp_path):
    params = tmp_path / "twin.yaml"
    params.write_text("/**:\n  ros__parameters:\n    node:\n      publish_rate: 200.0\n"
                      "/pf/twin_b:\n  ros__parameters:\n    node:\n      joint_prefix: b_\n"
                      "      hardware_id: ema_b\n")
    start_twin(processes, release_binary, "twin_pf", "--params-file", str(params), "-r", "__node:=twin_b",
               "-r", "joint_states:=js", "--log-level", "warn", ns="/pf")
    msgs = ros.collect(JointState, "/pf/js", duration=1.0, first_timeout=15.0)
    stamps = [secs(m.header.stamp) for m in msgs]
    rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    assert 190 <= rate <= 210, f"{rate:.0f} Hz"
    assert list(msgs[0].name) == ["b_ema_motor", "b_ema_output"]
    array = ros.wait_for_message(DiagnosticArray, "/pf/diagnostics", timeout=5.0)
    assert array.status[0].name == "twin_b: over_speed" and array.status[0].hardware_id == "ema_b"


@pytest.mark.parametrize("args, needle", [
    (["-p", "monitors.no_such:=1"], "no_such"),
    (["-p", "node.publish_rate:=-5.0"], "node.publish_rate"),
    (["-p", "monitors.osm_count:=many"], "monitors.osm_count"),
    (["-p", "node.time_mode:=warp"], "node.time_mode"),
    (["-p", "node.fault_at_start:=3"], "node.fault_at_start"),
    (["-p", "initial.theta_o:=0.5"], "initial.theta_o"),
    (["--bogus"], "--bogus"),
    (["-r", "__ns:=left"], "__ns:=left"),
], ids=["unknown", "range", "type", "enum", "bool", "theta0", "flag", "relative-ns"])
def test_bad_start_up_is_refused_naming_it(args, needle, release_binary, processes):
    proc = processes.start("twin_bad", [release_binary("ema_twin"), "run", "--ros-args", *args])
    assert_refused_at_start(proc, needle)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_clean_shutdown_within_one_second(sig, release_binary, processes, ros):
    ns = f"/{sig.name.lower()}"
    proc = start_twin(processes, release_binary, f"twin_{sig.name}", ns=ns)
    ros.wait_for_message(JointState, f"{ns}/joint_states", timeout=15.0)
    assert_clean_stop(proc, sig, "ema_twin: stopped", within=1.0)
