"""The twin's timing as its diagnostics report it, on a loaded machine.

Two busy loops load the two cores while the twin runs at 1 kHz with a live
reliable `/joint_states` reader (so it really publishes). Without a fault,
its `twin` status must stay OK: a slow machine on which the twin keeps up is
not a warning; the status carries lateness percentiles. After a hardover is
detected (ERROR) and `/ema/reset` answered, the status must be OK again
within a bounded time.
"""

from __future__ import annotations

import subprocess
import sys
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ema_msgs.srv import InjectFault
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

READY = r"ema_twin: ready as (\S+)"
OK, WARN, ERROR = 0, 1, 2
#: From the reset's answer to the first OK `twin` status, on a loaded machine [s].
RESET_TO_OK = 2.5


def level(status) -> int:
    return status.level[0] if isinstance(status.level, bytes) else int(status.level)


def twin_status(array):
    found = [s for s in array.status if s.name.endswith(": twin")]
    return found[0] if found else None


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


@pytest.fixture
def busy_loops():
    """Two busy loops (normal priority), one per core, for the test's duration."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"], stdin=subprocess.DEVNULL,
                              start_new_session=True) for _ in range(2)]
    time.sleep(0.5)
    yield procs
    for p in procs:
        p.kill()
        p.wait()


def drain_joints(reader) -> int:
    n = 0
    while reader.take(0.0) is not None:
        n += 1
    return n


def test_diagnostics_ok_under_load_and_after_a_reset(release_binary, processes, ros, busy_loops):
    ns = "/timing_load"
    processes.start("twin_timing", [release_binary("ema_twin"), "run", "--ros-args", "-r", f"__ns:={ns}",
                                    "-p", "initial.theta_o:=0.14", "-p", "node.diagnostics_period:=0.25"],
                    ready=READY)
    with ros.reader(JointState, f"{ns}/joint_states") as joints, \
            ros.reader(DiagnosticArray, f"{ns}/diagnostics") as diags:
        assert joints.take(15.0) is not None, "no joint_states"
        # 1. Six seconds of load, no fault: every twin status OK.
        statuses = []
        received = 0
        end = time.monotonic() + 6.0
        while time.monotonic() < end:
            received += drain_joints(joints)
            array = diags.take(0.05)
            if array is not None and (s := twin_status(array)) is not None:
                statuses.append(s)
        assert len(statuses) >= 6, f"{len(statuses)} twin statuses in 6 s"
        assert received > 1000, f"{received} joint_states in 6 s"
        bad = [(level(s), s.message) for s in statuses if level(s) != OK]
        assert not bad, f"no fault, yet: {bad}"
        last = values(statuses[-1])
        assert last["snapshots_dropped"] == "0", last
        # Percentiles, not only counts: p50 <= p99 <= p99.9, over a window of publishes.
        assert int(last["lateness_window_publishes"]) > 100, last
        p50, p99, p999 = (float(last[f"lateness_{q} [ms]"]) for q in ("p50", "p99", "p999"))
        assert 0.0 < p50 <= p99 <= p999, last
        assert float(last["lateness_p99_total [ms]"]) > 0.0, last
        print(f"\nunder load: {len(statuses)} twin statuses all OK; lateness p50 / p99 / p99.9 "
              f"{p50:.3f} / {p99:.3f} / {p999:.3f} ms, late {last['late_publishes']}, "
              f"max {last['max_lateness [ms]']} ms")

        # 2. A hardover: ERROR once detected.
        response = ros.call_service(InjectFault, f"{ns}/ema/inject_fault",
                                    InjectFault.Request(kind=InjectFault.Request.HARDOVER, vq=-28.0, vd=0.0,
                                                        delay=0.0), timeout=15.0)
        assert response.accepted, response.message
        deadline = time.monotonic() + 10.0
        while True:
            drain_joints(joints)
            array = diags.take(0.05)
            s = twin_status(array) if array is not None else None
            if s is not None and level(s) == ERROR:
                break
            assert time.monotonic() < deadline, "no ERROR twin status within 10 s of the hardover"

        # 3. Reset: OK again within RESET_TO_OK of the answer.
        reset = ros.call_service(Trigger, f"{ns}/ema/reset", Trigger.Request(), timeout=15.0)
        answered = time.monotonic()
        assert reset.success, reset.message
        seen = []
        while True:
            drain_joints(joints)
            array = diags.take(0.05)
            s = twin_status(array) if array is not None else None
            if s is not None:
                seen.append((round(time.monotonic() - answered, 3), level(s), s.message))
                if level(s) == OK:
                    break
            assert time.monotonic() - answered < RESET_TO_OK, \
                f"twin status not OK within {RESET_TO_OK} s of the reset: {seen}"
        print(f"OK again {time.monotonic() - answered:.3f} s after the reset's answer")
