"""`ema_monitor`, the monitor node, seen from real rclpy (docs/interface.md).

Two set-ups, both with the release binaries (`cargo build --release`):

* the monitor alone, fed by synthetic topics that this test publishes with
  its own stamps (a 200 Hz "actuator"), so the persistence in time and the
  staleness can be checked against exact stamps;
* the monitor on a live twin in the same namespace during a hardover: both
  must name the same first monitor, and the monitor's detection stamp must
  be within one publish period plus that monitor's persistence of the
  twin's `fault_detected_stamp` (docs/model-spec.md §6: persistence in time).

Every check waits for real traffic, never for graph counts.
"""

from __future__ import annotations

import math
import signal
import sys
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ema_msgs.msg import MonitorFlags, MotorCurrents
from ema_msgs.srv import InjectFault
from sensor_msgs.msg import JointState, Temperature
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from conftest import assert_clean_stop, assert_refused_at_start, default_qos

READY = r"ema_monitor: ready as (\S+)"
TWIN_READY = r"ema_twin: ready as (\S+)"
MONITORS = ["over_speed", "over_current", "currents_consistency", "mechanical_consistency",
            "position_deviation", "over_temperature",
            # added by the project's default set (docs/model.md §4, [A20])
            "runaway", "current_magnitude", "sustained_deviation",
            "d_axis_command"]
TS = 1e-4                 # sim.ts [s]: the unit of the persistence counts
PERIOD_NS = 5_000_000     # synthetic topics: 200 Hz of their own stamps
PERIOD = PERIOD_NS * 1e-9
OVER_CURRENT_COUNT = 500  # 50 ms of symptom time = 10 synthetic periods
TIMEOUT = 0.3             # node.input_timeout [s] of the synthetic monitor
NS = "/synth"
OK, WARN, ERROR, STALE = 0, 1, 2, 3


def secs(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_of(t: float | int):
    """A builtin_interfaces/Time of ``t``: int nanoseconds (exact), or float seconds."""
    from builtin_interfaces.msg import Time
    ns = t if isinstance(t, int) else int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def level(status) -> int:
    return status.level[0] if isinstance(status.level, bytes) else int(status.level)


def statuses(array, prefix: str) -> dict:
    return {s.name[len(prefix):]: s for s in array.status if s.name.startswith(prefix)}


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def by_name(flags) -> dict:
    return {m.name: m for m in flags.monitors}


def start_monitor(processes, release_binary, name: str, *ros_args: str, ns: str | None = None):
    argv = [release_binary("ema_monitor"), "--ros-args"]
    if ns:
        argv += ["-r", f"__ns:={ns}"]
    argv += list(ros_args)
    return processes.start(name, argv, ready=READY)


class Actuator:
    """Synthetic actuator topics in ``ns`` with exact stamps ``t0 + k PERIOD``:
    a hold at θo = 0.1 rad, θm = τg θo, at rest, iq = 1 A, 40 °C."""

    def __init__(self, node, ns: str):
        q = default_qos(100)
        self.node = node
        self.joints = node.create_publisher(JointState, f"{ns}/joint_states", q)
        self.currents = node.create_publisher(MotorCurrents, f"{ns}/ema/currents", q)
        self.temperature = node.create_publisher(Temperature, f"{ns}/ema/stator_temperature", q)
        self.cmd = node.create_publisher(Float64, f"{ns}/ema/flap_cmd", 10)
        self.t0_ns = time.time_ns() // 1_000_000_000 * 1_000_000_000
        self.k = 0
        self.theta_m, self.omega_m, self.theta_o = 50.0, 0.0, 0.1
        self.iq, self.temp = 1.0, 40.0
        self.send = {"joints": True, "currents": True, "temperature": True}
        self.next_wall = time.monotonic()

    def stamp_ns(self, k: int | None = None) -> int:
        return self.t0_ns + (self.k if k is None else k) * PERIOD_NS

    def stamp(self, k: int | None = None) -> float:
        return self.stamp_ns(k) * 1e-9

    def period(self) -> float:
        """Publishes one period (the enabled topics) and paces to PERIOD; its stamp."""
        self.k += 1
        stamp = stamp_of(self.stamp_ns())
        if self.send["joints"]:
            js = JointState(name=["ema_motor", "ema_output"], position=[self.theta_m, self.theta_o],
                            velocity=[self.omega_m, self.omega_m / 500.0], effort=[0.0, 0.0])
            js.header.stamp = stamp
            self.joints.publish(js)
        if self.send["currents"]:
            # Balanced phases (sum 0) at some electrical angle; iq as the drive reports it.
            mc = MotorCurrents(ia=0.5, ib=-0.25, ic=-0.25, iq=self.iq, inverter_enabled=True)
            mc.header.stamp = stamp
            self.currents.publish(mc)
        if self.send["temperature"]:
            tm = Temperature(temperature=self.temp)
            tm.header.stamp = stamp
            self.temperature.publish(tm)
        self.next_wall += PERIOD
        delay = self.next_wall - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        else:
            self.next_wall = time.monotonic()  # behind: do not burst
        return self.stamp()

    def run_until(self, reader, predicate, timeout: float, what: str):
        """Publishes periods until a message of ``reader`` satisfies ``predicate``."""
        deadline = time.monotonic() + timeout
        last = None
        while time.monotonic() < deadline:
            self.period()
            while (msg := reader.take(0.0)) is not None:
                last = msg
                if predicate(msg):
                    return msg
        raise TimeoutError(f"{what} not seen within {timeout} s; last: {last}")


@pytest.fixture(scope="module")
def synth_monitor(release_binary, module_processes):
    return module_processes.start(
        "ema_monitor_synth",
        [release_binary("ema_monitor"), "--ros-args", "-r", f"__ns:={NS}",
         "-p", f"node.input_timeout:={TIMEOUT}", "-p", f"monitors.over_current_count:={OVER_CURRENT_COUNT}",
         "-p", "node.diagnostics_period:=0.2", "-p", "node.hardware_id:=synthetic_ema"],
        ready=READY)


@pytest.fixture
def actuator(synth_monitor, ros):
    act = Actuator(ros.node, NS)
    yield act
    for pub in (act.joints, act.currents, act.temperature, act.cmd):
        ros.node.destroy_publisher(pub)


def healthy(flags) -> bool:
    return all(not m.stale and not m.symptom and not m.confirmed for m in flags.monitors)


def settle_healthy(actuator, ros, reader):
    """Publishes the command and a healthy hold until the monitor reports all six OK."""
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        actuator.cmd.publish(Float64(data=0.1))
        try:
            return actuator.run_until(reader, healthy, 0.5, "six healthy monitors")
        except TimeoutError:
            continue
    raise TimeoutError("the monitor never reported six healthy monitors")


def test_ok_symptom_then_confirmation_after_its_persistence(actuator, ros):
    with ros.reader(MonitorFlags, f"{NS}/ema_monitor/monitor_flags") as reader, \
            ros.reader(DiagnosticArray, f"{NS}/diagnostics") as diag:
        flags = settle_healthy(actuator, ros, reader)
        assert flags.source == "ema_monitor" and [m.name for m in flags.monitors] == MONITORS
        assert not flags.fault_detected and flags.first_monitor == ""
        assert flags.inverter_enabled, "drive state as ema/currents reports it"
        assert not flags.brake_commanded and not flags.brake_engaged, "the monitor has no brake output"
        array = actuator.run_until(
            diag, lambda a: all(level(s) == OK for s in statuses(a, "ema_monitor: ").values()), 5.0,
            "all-OK diagnostics")
        entries = statuses(array, "ema_monitor: ")
        assert set(MONITORS) | {"inputs", "detection"} <= set(entries)
        assert all(s.hardware_id == "synthetic_ema" for s in entries.values())
        assert values(entries["over_current"])["counter_limit"] == str(OVER_CURRENT_COUNT)

        # Over-current symptom from stamp t1 on: WARN first, confirmed once the
        # symptom time reaches count x Ts. An interval longer than Ts counts the
        # symptom time of the value taken as linear between its two samples
        # (docs/ros.md, "Time"): the interval ending at t1 (iq 1 -> 6 A across
        # the 4.4 A limit) counts (6 - 4.4)/(6 - 1) of a period, every later
        # one a whole period.
        persistence = OVER_CURRENT_COUNT * TS
        actuator.iq = 6.0
        t1_ns = actuator.stamp_ns(actuator.k + 1)
        warn = actuator.run_until(reader, lambda f: by_name(f)["over_current"].symptom, 5.0, "over_current symptom")
        oc = by_name(warn)["over_current"]
        assert not oc.confirmed and 0 < oc.counter < oc.counter_limit == OVER_CURRENT_COUNT
        assert oc.value == pytest.approx(6.0) and oc.limit == pytest.approx(4.4)
        assert not warn.fault_detected
        confirmed = actuator.run_until(reader, lambda f: f.fault_detected, 5.0, "over_current confirmed")
        assert confirmed.first_monitor == "over_current"
        assert by_name(confirmed)["over_current"].confirmed
        s = confirmed.fault_detected_stamp
        after = (s.sec * 1_000_000_000 + s.nanosec - t1_ns) * 1e-9
        print(f"\nconfirmed {after * 1e3:.3f} ms after the first symptom sample "
              f"(persistence {persistence * 1e3:.1f} ms, period {PERIOD * 1e3:.1f} ms)")
        first_part = (6.0 - 4.4) / (6.0 - 1.0) * PERIOD
        expected = math.ceil((persistence - first_part) / PERIOD - 1e-9) * PERIOD
        assert after == pytest.approx(expected, abs=1e-9)
        array = actuator.run_until(
            diag, lambda a: level(statuses(a, "ema_monitor: ")["over_current"]) == ERROR, 5.0, "ERROR diagnostics")
        entries = statuses(array, "ema_monitor: ")
        assert level(entries["detection"]) == ERROR and "over_current" in entries["detection"].message
        assert values(entries["over_current"])["first"] == "true"

        # Latched after the symptom goes; ~/reset clears it.
        actuator.iq = 1.0
        for _ in range(5):
            actuator.period()
        reset = ros.call_service(Trigger, f"{NS}/ema_monitor/reset", Trigger.Request())
        assert reset.success, reset.message
        clean = actuator.run_until(reader, lambda f: not f.fault_detected and healthy(f), 5.0, "flags after reset")
        assert clean.first_monitor == ""


def test_stale_when_an_input_stops(actuator, ros):
    with ros.reader(MonitorFlags, f"{NS}/ema_monitor/monitor_flags") as reader, \
            ros.reader(DiagnosticArray, f"{NS}/diagnostics") as diag:
        settle_healthy(actuator, ros, reader)
        actuator.send["currents"] = False
        stopped = time.monotonic()
        others = ("over_speed", "mechanical_consistency", "position_deviation", "over_temperature")
        first_stale = []

        def currents_only_stale(f) -> bool:
            # A stall of this (Python) publisher on a loaded machine can make every
            # input stale for a moment: wait for the state where only ema/currents is.
            m = by_name(f)
            if m["over_current"].stale and not first_stale:
                first_stale.append(time.monotonic())
            return m["over_current"].stale and not any(m[n].stale for n in others)

        flags = actuator.run_until(reader, currents_only_stale, TIMEOUT + 5.0, "currents monitors stale")
        waited = first_stale[0] - stopped
        m = by_name(flags)
        assert m["currents_consistency"].stale and math.isnan(m["over_current"].value)
        assert not flags.inverter_enabled, "drive state unknown once ema/currents is stale"
        assert waited >= TIMEOUT * 0.9, f"stale after {waited:.3f} s, before the {TIMEOUT} s timeout"
        array = actuator.run_until(
            diag, lambda a: (level(statuses(a, "ema_monitor: ")["over_current"]) == STALE
                             and level(statuses(a, "ema_monitor: ")["over_speed"]) == OK),
            5.0, "STALE diagnostics")
        entries = statuses(array, "ema_monitor: ")
        assert level(entries["currents_consistency"]) == STALE
        assert level(entries["inputs"]) == STALE and "ema/currents" in entries["inputs"].message

        # Everything stops: the watchdog reports all six stale, never OK.
        actuator.send.update(joints=False, temperature=False)
        deadline = time.monotonic() + TIMEOUT + 5.0
        while True:
            msg = reader.take(0.1)
            if msg is not None and all(x.stale for x in msg.monitors):
                break
            assert time.monotonic() < deadline, f"not all stale; last {msg}"
        array = diag.take(5.0)
        while array is not None and not all(
                level(statuses(array, "ema_monitor: ")[n]) == STALE for n in MONITORS):
            array = diag.take(5.0)
        assert array is not None, "no all-STALE diagnostics"
    actuator.send.update(joints=True, currents=True, temperature=True)


def test_bad_and_non_finite_inputs(actuator, synth_monitor, ros):
    with ros.reader(MonitorFlags, f"{NS}/ema_monitor/monitor_flags") as reader, \
            ros.reader(DiagnosticArray, f"{NS}/diagnostics") as diag:
        settle_healthy(actuator, ros, reader)
        actuator.theta_m = math.nan
        actuator.iq = math.inf
        flags = actuator.run_until(reader, lambda f: by_name(f)["mechanical_consistency"].stale
                                   and by_name(f)["over_current"].stale, 5.0, "non-finite inputs stale")
        m = by_name(flags)
        assert not m["over_speed"].stale and not m["currents_consistency"].stale
        assert not flags.fault_detected
        array = actuator.run_until(
            diag, lambda a: level(statuses(a, "ema_monitor: ")["inputs"]) == WARN, 5.0, "inputs WARN")
        inputs = statuses(array, "ema_monitor: ")["inputs"]
        assert "joint_states" in inputs.message and int(values(inputs)["joint_states bad"]) > 0
        # A non-finite command is refused; the last valid one is kept.
        actuator.theta_m, actuator.iq = 50.0, 1.0
        actuator.cmd.publish(Float64(data=math.nan))
        array = actuator.run_until(diag, lambda a: values(statuses(a, "ema_monitor: ")["inputs"]).get(
            "ema/flap_cmd bad") == "1", 5.0, "the refused command counted")
        assert float(values(statuses(array, "ema_monitor: ")["inputs"])["flap_cmd [rad]"]) == 0.1
        actuator.run_until(reader, healthy, 5.0, "healthy again")
    assert synth_monitor.is_running()
    assert "refused non-finite" in synth_monitor.stderr()


# --------------------------------------------------------------------------- on a live twin

def test_agrees_with_the_twins_mon_lane_during_a_hardover(release_binary, processes, ros):
    ns = "/live"
    processes.start("twin_live", [release_binary("ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}",
                                  "-p", "initial.theta_o:=0.14"], ready=TWIN_READY)
    start_monitor(processes, release_binary, "monitor_live", ns=ns)
    cmd = ros.node.create_publisher(Float64, f"{ns}/ema/flap_cmd", 10)
    try:
        with ros.reader(MonitorFlags, f"{ns}/ema_monitor/monitor_flags") as mon, \
                ros.reader(MonitorFlags, f"{ns}/ema/monitor_flags") as lane:
            deadline = time.monotonic() + 20.0
            flags = None
            while flags is None or not all(not m.stale for m in flags.monitors):
                assert time.monotonic() < deadline, f"monitor not fed by the twin: {flags}"
                cmd.publish(Float64(data=0.14))  # the command in force, for position_deviation
                flags = mon.take(0.2) or flags
            assert not flags.fault_detected, f"false alarm on the twin's hold: {flags}"
            time.sleep(0.3)
            request = InjectFault.Request(kind=InjectFault.Request.HARDOVER, vq=-28.0, vd=0.0, delay=0.0)
            # A reply can be lost while the twin's reply writer has not yet
            # matched this fresh client: a refused probe (non-finite vq, changes
            # nothing) is answered first, then the request is sent once.
            probe = InjectFault.Request(kind=InjectFault.Request.HARDOVER, vq=math.nan, vd=0.0, delay=0.0)
            response = ros.call_service(InjectFault, f"{ns}/ema/inject_fault", request, timeout=15.0,
                                        probe=probe)
            assert response.accepted, response.message
            found = {}
            deadline = time.monotonic() + 10.0
            while len(found) < 2:
                assert time.monotonic() < deadline, f"detections seen: {found}"
                for key, reader in (("monitor", mon), ("twin", lane)):
                    msg = reader.take(0.01)
                    while msg is not None:
                        if msg.fault_detected and key not in found:
                            found[key] = msg
                        msg = reader.take(0.0)
    finally:
        ros.node.destroy_publisher(cmd)
    twin, monitor = found["twin"], found["monitor"]
    first = twin.first_monitor
    persistence = by_name(twin)[first].counter_limit * TS
    period = 1e-3  # node.publish_rate 1 kHz
    t_twin, t_mon = secs(twin.fault_detected_stamp), secs(monitor.fault_detected_stamp)
    print(f"\nhardover: twin detected by {first}, monitor by {monitor.first_monitor}, "
          f"{(t_mon - t_twin) * 1e3:+.3f} ms after the twin (bound {(period + persistence) * 1e3:.1f} ms)")
    assert monitor.first_monitor == first
    assert abs(t_mon - t_twin) <= period + persistence
    assert monitor.source == "ema_monitor" and twin.source == "mon_lane"


def test_a_command_the_twin_refuses_is_refused_by_the_monitor_too(release_binary, processes, ros):
    """issue 9 item 7: 1e9 rad on ema/flap_cmd is beyond the end stops; the twin refuses it
    and keeps its command, and so must the monitor (one acceptance rule, `ema_model::command`),
    or its shaped demand ramps away and `position_deviation` false-alarms on a healthy twin."""
    ns = "/refuse"
    processes.start("twin_refuse", [release_binary("ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}",
                                    "-p", "initial.theta_o:=0.1"], ready=TWIN_READY)
    start_monitor(processes, release_binary, "monitor_refuse", ns=ns)
    cmd = ros.node.create_publisher(Float64, f"{ns}/ema/flap_cmd", 10)
    try:
        with ros.reader(MonitorFlags, f"{ns}/ema_monitor/monitor_flags") as mon:
            deadline = time.monotonic() + 20.0
            flags = None
            while flags is None or any(m.stale for m in flags.monitors):
                assert time.monotonic() < deadline, f"monitor not fed by the twin: {flags}"
                cmd.publish(Float64(data=0.1))
                flags = mon.take(0.2) or flags
            assert not flags.fault_detected, f"false alarm on the twin's hold: {flags}"
            cmd.publish(Float64(data=1e9))
            # The rate limit (0.015 rad/s) would take the monitor's demand 10 mrad away in
            # 0.7 s; watch four times that long.
            end = time.monotonic() + 3.0
            seen = 0
            while time.monotonic() < end:
                msg = mon.take(0.1)
                if msg is None:
                    continue
                seen += 1
                latched = [m.name for m in msg.monitors if m.confirmed]
                assert not msg.fault_detected and not latched, f"monitor latched {latched} on a healthy twin"
            assert seen > 10, f"only {seen} monitor flags in 3 s"
        # Both nodes publish on <ns>/diagnostics, each its own arrays: keep the latest of each.
        seen_status = {}
        with ros.reader(DiagnosticArray, f"{ns}/diagnostics") as diag:
            deadline = time.monotonic() + 10.0
            while True:
                array = diag.take(0.2)
                if array is not None:
                    seen_status.update({s.name: s for s in array.status})
                mon_inputs = seen_status.get("ema_monitor: inputs")
                twin_status = seen_status.get("ema_twin: twin")
                twin_inputs = seen_status.get("ema_twin: command inputs")
                if mon_inputs is not None and twin_status is not None and twin_inputs is not None \
                        and int(values(mon_inputs)["ema/flap_cmd bad"]) >= 1 \
                        and int(values(twin_inputs)["flap_cmd_refused"]) >= 1:
                    break
                assert time.monotonic() < deadline, f"refusals not reported by both nodes: {list(seen_status)}"
        assert float(values(mon_inputs)["flap_cmd [rad]"]) == 0.1
        assert float(values(twin_status)["flap_cmd [rad]"]) == 0.1
    finally:
        ros.node.destroy_publisher(cmd)


# --------------------------------------------------------------------------- start-up, parameters, stop

def test_params_file_remaps_and_parameters_served(release_binary, processes, ros, tmp_path):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    params = tmp_path / "suite.yaml"
    params.write_text("/**:\n  ros__parameters:\n    monitors:\n      over_current_count: 70\n"
                      "/pf/mon_b:\n  ros__parameters:\n    node:\n      hardware_id: ema_b\n"
                      "      input_timeout: 0.5\n")
    start_monitor(processes, release_binary, "monitor_pf", "--params-file", str(params), "-r", "__node:=mon_b",
                  "-r", "ema/currents:=drive/currents", "--log-level", "warn", ns="/pf")
    array = ros.wait_for_message(DiagnosticArray, "/pf/diagnostics", timeout=15.0)
    entries = statuses(array, "mon_b: ")
    assert entries["over_current"].hardware_id == "ema_b"
    assert values(entries["over_current"])["counter_limit"] == "70"
    assert level(entries["over_current"]) == STALE, "nothing published: stale, never OK"
    flags = ros.wait_for_message(MonitorFlags, "/pf/mon_b/monitor_flags", timeout=5.0)
    assert flags.source == "mon_b" and all(m.stale for m in flags.monitors)
    # The remapped input is the one it listens to.
    pub = ros.node.create_publisher(MotorCurrents, "/pf/drive/currents", default_qos(100))
    try:
        with ros.reader(MonitorFlags, "/pf/mon_b/monitor_flags") as reader:
            deadline = time.monotonic() + 10.0
            while True:
                mc = MotorCurrents(ia=0.1, ib=-0.05, ic=-0.05, iq=1.0, inverter_enabled=True)
                mc.header.stamp = stamp_of(time.time())
                pub.publish(mc)
                msg = reader.take(0.05)
                if msg is not None and not by_name(msg)["over_current"].stale:
                    break
                assert time.monotonic() < deadline, "remapped ema/currents not used"
    finally:
        ros.node.destroy_publisher(pub)
    got = ros.call_service(GetParameters, "/pf/mon_b/get_parameters",
                           GetParameters.Request(names=["monitors.over_current_count", "node.input_timeout",
                                                        "node.hardware_id"]), resend_every=1.0)
    assert got.values[0].integer_value == 70 and got.values[1].double_value == 0.5
    assert got.values[2].string_value == "ema_b"
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2.0)
    result = ros.call_service(SetParameters, "/pf/mon_b/set_parameters",
                              SetParameters.Request(parameters=[Parameter(name="node.input_timeout", value=value)]))
    assert not result.results[0].successful and "read-only" in result.results[0].reason


@pytest.mark.parametrize("args, needle", [
    (["-p", "monitors.no_such:=1"], "no_such"),
    (["-p", "monitors.osm_count:=many"], "monitors.osm_count"),
    (["-p", "node.input_timeout:=0.0"], "node.input_timeout"),
    (["-p", "node.input_timeout:=nan"], "node.input_timeout"),
    (["-p", "node.publish_rate:=100.0"], "node.publish_rate"),
    (["--bogus"], "--bogus"),
    (["-r", "__ns:=left"], "__ns:=left"),
], ids=["unknown", "type", "timeout-zero", "timeout-nan", "unknown-node", "flag", "relative-ns"])
def test_bad_start_up_is_refused_naming_it(args, needle, release_binary, processes):
    proc = processes.start("monitor_bad", [release_binary("ema_monitor"), "--ros-args", *args])
    assert_refused_at_start(proc, needle)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_clean_shutdown_within_one_second(sig, release_binary, processes, ros):
    ns = f"/mon_{sig.name.lower()}"
    proc = start_monitor(processes, release_binary, f"monitor_{sig.name}", ns=ns)
    ros.wait_for_message(MonitorFlags, f"{ns}/ema_monitor/monitor_flags", timeout=15.0)
    assert_clean_stop(proc, sig, "ema_monitor: stopped", within=1.0)


GONE_READER = """
import sys, time
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ema_msgs.msg import MonitorFlags
rclpy.init()
node = rclpy.create_node("gone_reader")
got = []
node.create_subscription(MonitorFlags, sys.argv[1], got.append,
                         QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
while not got:
    rclpy.spin_once(node, timeout_sec=0.1)
print("gone_reader: got flags", flush=True)
time.sleep(3600)
"""


def test_a_reader_gone_without_goodbye_does_not_stall_the_checks(release_binary, processes, ros):
    """A reliable flags reader SIGKILLed (no goodbye: it stays matched until its lease
    expires) stops acknowledging; once the writer's send window is full (8192 samples,
    ~8 s at 1 kHz) a publish must wait. The monitor must keep consuming its inputs
    meanwhile (issue 9, defect 8): before the fix every input update waited up to
    100 ms for the flags publish, i.e. at most ~10 updates/s for 3 kHz of inputs."""
    ns = "/gone"
    processes.start("twin_gone", [release_binary("ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}"],
                    ready=TWIN_READY)
    start_monitor(processes, release_binary, "monitor_gone", ns=ns)
    gone = processes.start("gone_reader", [sys.executable, "-c", GONE_READER, f"{ns}/ema_monitor/monitor_flags"])
    gone.wait_for_output(r"gone_reader: got flags", timeout=20.0)
    gone.send_signal(signal.SIGKILL)
    gone.wait(5.0)
    time.sleep(12.0)  # the send window fills with samples the gone reader never acknowledges
    arrays = [a for a in ros.collect(DiagnosticArray, f"{ns}/diagnostics", duration=3.0)
              if "inputs" in statuses(a, "ema_monitor: ")]
    assert len(arrays) >= 2, f"{len(arrays)} monitor diagnostics in 3 s"
    first, last = arrays[0], arrays[-1]

    def received(a) -> int:
        return int(values(statuses(a, "ema_monitor: ")["inputs"])["joint_states received"])

    dt = secs(last.header.stamp) - secs(first.header.stamp)
    assert dt > 0.5, f"diagnostics {dt:.2f} s apart"
    rate = (received(last) - received(first)) / dt
    assert rate >= 200.0, f"the monitor consumed {rate:.0f} joint states/s of the twin's 1000/s"
