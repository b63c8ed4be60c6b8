"""Shared fixtures and helpers for every pytest test of the EMA twin suite.

Run the tests with the venv that ``scripts/setup.sh`` makes (real ROS 2 Jazzy
rclpy from PyPI, ``ema_msgs`` built into it)::

    scripts/setup.sh && cargo build --release --workspace && .venv/bin/pytest tests

What is here
------------
Environment (set for this process at start-up, and for every child):
    ``ROS_DOMAIN_ID``   one per pytest session: ``EMA_TEST_DOMAIN`` if set, else a
                        free id in 1..101 derived from the pid and claimed with a
                        lock file, so parallel sessions on one machine do not meet;
    ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``, ``ROS_DISTRO=jazzy``.

Fixtures:
    ``ros_domain_id`` (session)   the domain id;
    ``ros_env`` (session)         a copy of ``os.environ`` for child processes;
    ``repo_root`` (session)       the repository root;
    ``release_binary`` (session)  ``release_binary("ema_twin")`` -> Path of
                                  ``target/release/ema_twin``; fails with "run cargo
                                  build --release" if missing;
    ``cargo_example`` (session)   ``cargo_example("ema_ros", "echo_node")`` builds the
                                  example (release, incremental) and returns its path;
    ``processes`` / ``module_processes``   a :class:`ProcessGroup` torn down after
                                  the test / module, also on failure (logs printed);
    ``rclpy_context`` (module)    ``rclpy.init`` on a fresh context, shut down at the end;
    ``ros_node`` (module)         an rclpy node on that context;
    ``ros`` (module)              :class:`Ros`: the node plus the helpers below, bound.

Helpers (also importable: ``from conftest import wait_for_message``):
    ``wait_for_message(node, msg_type, topic, timeout, qos)`` -> first message;
    ``collect(node, msg_type, topic, duration, qos)`` -> messages over ``duration``
        seconds after the first one arrives;
    ``call_service(node, srv_type, name, request, timeout)`` -> the response;
    ``read_rosbags(path)`` -> every message of a bag, typed from its own schemas;
    ``assert_clean_stop(proc, sig, stopped, within)`` signals a node and checks
        it exits 0 within ``within`` s, saying ``stopped`` on stderr;
    ``assert_refused_at_start(proc, needle)`` checks a node refused to start
        (exit 2) with ``needle`` in its message.
    They read with a wait set and ``take`` (no executor: spinning costs ~10x more
    per message) and succeed only on real traffic, an answered call or a received
    message; never trust graph counts (a Rust node that exited stays in the graph
    of a running rclpy process for ~50 s). They raise ``TimeoutError`` with the
    topic or service name.
"""

from __future__ import annotations

import atexit
import fcntl
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Optional

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
RELEASE_DIR = REPO_ROOT / "target" / "release"
DOMAIN_RANGE = range(1, 102)  # ROS' portable range is 0..101; 0 is everybody's default
_domain_lock_file = None  # kept open for the whole session: holds the claim


# --------------------------------------------------------------------------- environment

def _claim_domain() -> int:
    """The session's ROS_DOMAIN_ID: EMA_TEST_DOMAIN, else a free one claimed by flock."""
    global _domain_lock_file
    forced = os.environ.get("EMA_TEST_DOMAIN", "").strip()
    if forced:
        try:
            domain = int(forced)
        except ValueError:
            raise pytest.UsageError(f"EMA_TEST_DOMAIN={forced!r} is not an integer") from None
        if not 0 <= domain <= 232:
            raise pytest.UsageError(f"EMA_TEST_DOMAIN={domain} is outside 0..232")
        return domain
    start = os.getpid() % len(DOMAIN_RANGE)
    for i in range(len(DOMAIN_RANGE)):
        domain = DOMAIN_RANGE[(start + i) % len(DOMAIN_RANGE)]
        handle = open(f"/tmp/ema_test_domain_{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _domain_lock_file = handle
        return domain
    raise pytest.UsageError("all test domains 1..101 are in use; set EMA_TEST_DOMAIN")


def pytest_configure(config: pytest.Config) -> None:
    domain = _claim_domain()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    os.environ["ROS_DISTRO"] = "jazzy"
    config.stash[_DOMAIN_KEY] = domain
    # rosidl's parser (lark) imports deprecated stdlib modules; not ours to fix.
    config.addinivalue_line("filterwarnings", "ignore::DeprecationWarning:lark.utils")


_DOMAIN_KEY = pytest.StashKey[int]()


def pytest_report_header(config: pytest.Config) -> str:
    return f"ROS_DOMAIN_ID={config.stash[_DOMAIN_KEY]} RMW_IMPLEMENTATION=rmw_fastrtps_cpp"


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """Remember each phase's report on the item, so teardown knows of failures."""
    report = yield
    setattr(item, f"rep_{report.when}", report)
    return report


def _failed(request: pytest.FixtureRequest) -> bool:
    node = request.node
    return any(getattr(getattr(node, f"rep_{w}", None), "failed", False) for w in ("setup", "call"))


@pytest.fixture(scope="session")
def ros_domain_id(pytestconfig: pytest.Config) -> int:
    """The ROS_DOMAIN_ID of this test session."""
    return pytestconfig.stash[_DOMAIN_KEY]


@pytest.fixture(scope="session")
def ros_env(ros_domain_id: int) -> dict[str, str]:
    """Environment for child processes: this one's, with the ROS variables set."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(ros_domain_id), RMW_IMPLEMENTATION="rmw_fastrtps_cpp", ROS_DISTRO="jazzy")
    return env


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def release_binary() -> Callable[[str], Path]:
    """``release_binary(name)``: path of ``target/release/<name>``; fails if not built."""

    def find(name: str) -> Path:
        path = RELEASE_DIR / name
        if not (path.is_file() and os.access(path, os.X_OK)):
            pytest.fail(
                f"{path} is missing: build it first with `cargo build --release --workspace`",
                pytrace=False,
            )
        return path

    return find


@pytest.fixture(scope="session")
def cargo_example() -> Callable[[str, str], Path]:
    """``cargo_example(package, name)``: builds a Cargo example (release) and returns its path."""
    built: dict[tuple[str, str], Path] = {}

    def build(package: str, name: str) -> Path:
        if (package, name) not in built:
            cmd = ["cargo", "build", "--release", "--quiet", "-p", package, "--example", name]
            result = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True)
            if result.returncode != 0:
                pytest.fail(f"`{' '.join(cmd)}` failed:\n{result.stderr[-4000:]}", pytrace=False)
            built[(package, name)] = RELEASE_DIR / "examples" / name
        return built[(package, name)]

    return build


# --------------------------------------------------------------------------- child processes

class ManagedProcess:
    """A child process in its own process group, its output going to files."""

    def __init__(self, name: str, argv: list[str], popen: subprocess.Popen, stdout: Path, stderr: Path):
        self.name, self.argv, self.popen = name, argv, popen
        self.stdout_path, self.stderr_path = stdout, stderr

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> Optional[int]:
        return self.popen.poll()

    def is_running(self) -> bool:
        return self.popen.poll() is None

    def stdout(self) -> str:
        return self.stdout_path.read_text(errors="replace")

    def stderr(self) -> str:
        return self.stderr_path.read_text(errors="replace")

    def wait_for_output(self, pattern: str, timeout: float = 10.0, stream: str = "stdout") -> re.Match:
        """Waits until ``pattern`` (a regex) appears in the process's stdout (or stderr)."""
        deadline = time.monotonic() + timeout
        read = self.stdout if stream == "stdout" else self.stderr
        while True:
            match = re.search(pattern, read())
            if match:
                return match
            if not self.is_running():
                raise RuntimeError(
                    f"{self.name} exited with {self.returncode} before printing {pattern!r}:\n"
                    f"{self.stderr()[-3000:]}"
                )
            if time.monotonic() > deadline:
                raise TimeoutError(f"{self.name} did not print {pattern!r} within {timeout} s")
            time.sleep(0.02)

    def send_signal(self, sig: int) -> None:
        """Sends ``sig`` to the process's whole group."""
        if self.is_running():
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                pass

    def wait(self, timeout: float) -> Optional[int]:
        """Waits up to ``timeout`` s; returns the exit status, or None if still running."""
        try:
            return self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, grace: float = 2.0) -> int:
        """SIGINT, then SIGTERM after ``grace`` s, then SIGKILL after ``grace`` s more."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if not self.is_running():
                break
            self.send_signal(sig)
            self.wait(grace)
        return self.popen.wait()

    def tail(self, lines: int = 40) -> str:
        def last(text: str) -> str:
            return "\n".join(text.splitlines()[-lines:])

        return (f"----- {self.name} (pid {self.pid}, exit {self.returncode}) {' '.join(self.argv)}\n"
                f"--- stdout:\n{last(self.stdout())}\n--- stderr:\n{last(self.stderr())}")


_live_groups: list["ProcessGroup"] = []


class ProcessGroup:
    """Starts child processes and guarantees they are all stopped at the end."""

    def __init__(self, log_dir: Path, env: dict[str, str]):
        self.log_dir, self.env = Path(log_dir), dict(env)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.processes: list[ManagedProcess] = []
        _live_groups.append(self)

    def start(self, name: str, argv: Iterable[Any], env: Optional[dict[str, str]] = None,
              cwd: Optional[Path] = None, ready: Optional[str] = None,
              ready_timeout: float = 15.0) -> ManagedProcess:
        """Starts ``argv`` as ``name``; with ``ready``, waits for that regex on stdout."""
        argv = [str(a) for a in argv]
        index = len(self.processes)
        stdout = self.log_dir / f"{index:02d}_{name}.out"
        stderr = self.log_dir / f"{index:02d}_{name}.err"
        with open(stdout, "wb") as out, open(stderr, "wb") as err:
            popen = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                     env=env if env is not None else self.env,
                                     cwd=cwd or REPO_ROOT, start_new_session=True)
        process = ManagedProcess(name, argv, popen, stdout, stderr)
        self.processes.append(process)
        if ready:
            process.wait_for_output(ready, timeout=ready_timeout)
        return process

    def stop_all(self) -> None:
        """Stops every process still running (SIGINT, SIGTERM after 2 s, SIGKILL after 4 s)."""
        running = [p for p in self.processes if p.is_running()]
        for sig, grace in ((signal.SIGINT, 2.0), (signal.SIGTERM, 2.0), (signal.SIGKILL, 5.0)):
            for p in running:
                p.send_signal(sig)
            deadline = time.monotonic() + grace
            for p in running:
                p.wait(max(0.0, deadline - time.monotonic()))
            running = [p for p in running if p.is_running()]
            if not running:
                break
        if self in _live_groups:
            _live_groups.remove(self)

    def report(self) -> str:
        return "\n".join(p.tail() for p in self.processes)


@atexit.register
def _kill_leftovers() -> None:
    for group in list(_live_groups):
        group.stop_all()


def _process_group(request: pytest.FixtureRequest, log_dir: Path, env: dict[str, str]):
    group = ProcessGroup(log_dir, env)
    try:
        yield group
    finally:
        group.stop_all()
        if _failed(request):
            print(f"\nchild process logs ({log_dir}):\n{group.report()}")


@pytest.fixture
def processes(request: pytest.FixtureRequest, tmp_path: Path, ros_env: dict[str, str]):
    """A :class:`ProcessGroup` for one test; logs under the test's tmp_path."""
    yield from _process_group(request, tmp_path / "processes", ros_env)


@pytest.fixture(scope="module")
def module_processes(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory,
                     ros_env: dict[str, str]):
    """A :class:`ProcessGroup` shared by a test module."""
    yield from _process_group(request, tmp_path_factory.mktemp("module_processes"), ros_env)


# --------------------------------------------------------------------------- rclpy

def _rclpy():
    try:
        import rclpy  # noqa: PLC0415
    except ImportError as e:
        pytest.fail(f"rclpy does not import ({e}): run scripts/setup.sh and use .venv/bin/pytest",
                    pytrace=False)
    return rclpy


def _wait_set_api():
    from rclpy.impl.implementation_singleton import rclpy_implementation  # noqa: PLC0415
    return rclpy_implementation


def default_qos(depth: int = 1000):
    """Reliable, volatile, keep-last ``depth``: matches the suite's publishers; deep
    enough that a 1 kHz stream survives the test process being descheduled."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: PLC0415
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


@pytest.fixture(scope="module")
def rclpy_context(ros_domain_id: int):
    """A fresh rclpy context for the module (a new DDS participant: it sees no stale peers)."""
    rclpy = _rclpy()
    from rclpy.signals import SignalHandlerOptions  # noqa: PLC0415
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=ros_domain_id, signal_handler_options=SignalHandlerOptions.NO)
    yield context
    try:
        rclpy.shutdown(context=context)
    except Exception:  # already shut down
        pass


@pytest.fixture(scope="module")
def ros_node(request: pytest.FixtureRequest, rclpy_context):
    """An rclpy node on the module's context."""
    rclpy = _rclpy()
    module = re.sub(r"[^A-Za-z0-9_]", "_", request.module.__name__.rsplit(".", 1)[-1])
    node = rclpy.create_node(f"pytest_{module}_{os.getpid()}", context=rclpy_context)
    yield node
    node.destroy_node()


class TopicReader:
    """A subscription read directly with a wait set and ``take`` (no executor)."""

    def __init__(self, node, msg_type, topic: str, qos=None):
        self.node, self.topic, self.msg_type = node, topic, msg_type
        self._sub = node.create_subscription(msg_type, topic, lambda _msg: None, qos or default_qos())
        self._wait_set = _wait_set_api().WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)

    def take(self, timeout: float):
        """The next message, or None after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        while True:
            with self._sub.handle:
                taken = self._sub.handle.take_message(self._sub.msg_type, self._sub.raw)
            if taken is not None:
                return taken[0]
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self._wait_set.clear_entities()
            self._wait_set.add_subscription(self._sub.handle)
            # Short slices keep Ctrl-C responsive.
            self._wait_set.wait(int(min(remaining, 0.1) * 1e9))

    def close(self) -> None:
        self.node.destroy_subscription(self._sub)

    def __enter__(self) -> "TopicReader":
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


def wait_for_message(node, msg_type, topic: str, timeout: float = 10.0, qos=None):
    """The first message of ``msg_type`` on ``topic``; TimeoutError after ``timeout`` s."""
    with TopicReader(node, msg_type, topic, qos) as reader:
        msg = reader.take(timeout)
    if msg is None:
        raise TimeoutError(f"no {msg_type.__name__} on {topic} within {timeout} s")
    return msg


def collect(node, msg_type, topic: str, duration: float, qos=None, first_timeout: float = 10.0) -> list:
    """Messages on ``topic`` during ``duration`` s after the first one (included) arrives."""
    with TopicReader(node, msg_type, topic, qos) as reader:
        first = reader.take(first_timeout)
        if first is None:
            raise TimeoutError(f"no {msg_type.__name__} on {topic} within {first_timeout} s")
        messages = [first]
        end = time.monotonic() + duration
        while (remaining := end - time.monotonic()) > 0:
            msg = reader.take(remaining)
            if msg is not None:
                messages.append(msg)
        while (msg := reader.take(0.0)) is not None:  # what had arrived by the end
            messages.append(msg)
    return messages


def call_service(node, srv_type, name: str, request, timeout: float = 10.0,
                 settle: float = 0.2, resend_every: Optional[float] = None, probe=None):
    """Calls service ``name`` and returns the response; TimeoutError if none comes.

    Waits for the server to be matched, then ``settle`` s more (the server's
    reply writer may learn of this client a little later than the client of it),
    sends once, and waits for the answer. For idempotent services,
    ``resend_every`` re-sends the request at that interval until answered.
    For a service that acts (``inject_fault``), give ``probe``: a request the
    server answers without acting (one it refuses); it is sent every 0.5 s until
    one is answered, which proves the server's replies reach this client, and
    only then is ``request`` sent, once.
    """
    client = node.create_client(srv_type, name)
    try:
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise TimeoutError(f"no server for {name} ({srv_type.__name__}) within {timeout} s")
            time.sleep(0.02)
        time.sleep(settle)
        wait_set = _wait_set_api().WaitSet(0, 0, 0, 1, 0, 0, node.context.handle)

        def answer(requests: set, again, every: Optional[float]):
            last_sent = time.monotonic()
            while True:
                with client.handle:
                    header, response = client.handle.take_response(srv_type.Response)
                if header is not None and header.request_id.sequence_number in requests:
                    return response
                now = time.monotonic()
                if now > deadline:
                    raise TimeoutError(f"{name} ({srv_type.__name__}) did not answer within {timeout} s")
                if every is not None and now - last_sent >= every:
                    requests.add(again())
                    last_sent = now
                wait_set.clear_entities()
                wait_set.add_client(client.handle)
                wait_set.wait(int(min(deadline - now, 0.1) * 1e9))

        def send(what) -> int:
            with client.handle:
                return client.handle.send_request(what)

        if probe is not None:
            answer({send(probe)}, lambda: send(probe), 0.5)
        return answer({send(request)}, lambda: send(request), resend_every)
    finally:
        node.destroy_client(client)


class Ros:
    """The module's rclpy node with the helpers bound to it (the ``ros`` fixture)."""

    def __init__(self, node):
        self.node = node

    def wait_for_message(self, msg_type, topic: str, timeout: float = 10.0, qos=None):
        return wait_for_message(self.node, msg_type, topic, timeout, qos)

    def collect(self, msg_type, topic: str, duration: float, qos=None, first_timeout: float = 10.0):
        return collect(self.node, msg_type, topic, duration, qos, first_timeout)

    def call_service(self, srv_type, name: str, request, timeout: float = 10.0, **kwargs):
        return call_service(self.node, srv_type, name, request, timeout, **kwargs)

    def reader(self, msg_type, topic: str, qos=None) -> TopicReader:
        return TopicReader(self.node, msg_type, topic, qos)


@pytest.fixture(scope="module")
def ros(ros_node) -> Ros:
    """:class:`Ros` on the module's node."""
    return Ros(ros_node)


def assert_clean_stop(proc: ManagedProcess, sig: int, stopped: str, within: float = 1.0) -> float:
    """Sends ``sig`` to a running node, checks it exits with status 0 within ``within`` s
    and printed ``stopped`` (e.g. "ema_twin: stopped") on stderr; returns the time taken."""
    assert proc.is_running(), f"{proc.name} is not running:\n{proc.stderr()[-2000:]}"
    start = time.monotonic()
    proc.send_signal(sig)
    status = proc.wait(timeout=max(5.0, 5 * within))
    elapsed = time.monotonic() - start
    assert status == 0, f"exit status {status}\n{proc.stderr()[-3000:]}"
    assert elapsed <= within, f"took {elapsed:.2f} s"
    assert stopped in proc.stderr(), proc.stderr()[-3000:]
    return elapsed


def assert_refused_at_start(proc: ManagedProcess, needle: str, timeout: float = 10.0) -> None:
    """Checks that ``proc`` exits with status 2 (refused start-up) naming ``needle``."""
    status = proc.wait(timeout=timeout)
    assert status == 2, f"exit status {status}\n{proc.stderr()[-3000:]}"
    assert needle in proc.stderr(), proc.stderr()[-3000:]


def read_rosbags(path: Path) -> dict[str, list]:
    """Every message of a rosbag2 bag as ``{topic: [(log_time_ns, msg), ...]}``, read with
    the ``rosbags`` library and decoded with types built from the bag's own schemas only."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    out: dict[str, list] = {}
    with Reader(path) as r:
        types = {}
        for c in r.connections:
            types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        for c, t, raw in r.messages():
            out.setdefault(c.topic, []).append((t, store.deserialize_cdr(raw, c.msgtype)))
    return out
