"""Fixtures of the bag tests: the example binaries of the ``ema_bag`` crate.

``write_demo OUT_DIR [...]`` writes a bag with the project's writer and prints what it
wrote as JSON; ``bag_dump PATH [--recover] [--topic T]`` reads a bag with the
project's reader and prints what it read as JSON (exit status 2 and the error on
stderr when the bag is bad); ``bag_repair SRC DST`` rewrites what recover mode finds
in an unfinished bag as a new, finished one.

The binaries come from ``$EMA_BAG_EXAMPLES`` (a directory holding all three) when set,
else from ``cargo build --release -p ema_bag --examples`` run once per session.
These tests need ``rosbags``, ``mcap`` and ``pytest``; not rclpy.
"""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]


@dataclass
class BagTools:
    """Runs the ``ema_bag`` example binaries."""

    write_demo: Path
    bag_dump: Path
    bag_repair: Path

    def write(self, out_dir: Path, *args: str) -> dict[str, Any]:
        """Writes a demo bag into ``out_dir``; returns the JSON it printed."""
        r = subprocess.run([str(self.write_demo), str(out_dir), *args],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, f"write_demo failed ({r.returncode}): {r.stderr}"
        return json.loads(r.stdout)

    def dump(self, path: Path, *args: str) -> subprocess.CompletedProcess[str]:
        """Runs ``bag_dump`` on ``path``; the caller checks the exit status."""
        return subprocess.run([str(self.bag_dump), str(path), *args],
                              capture_output=True, text=True, timeout=120)

    def read(self, path: Path, *args: str) -> dict[str, Any]:
        """Reads a bag that must be good; returns the JSON ``bag_dump`` printed."""
        r = self.dump(path, *args)
        assert r.returncode == 0, f"bag_dump {path} failed ({r.returncode}): {r.stderr}"
        return json.loads(r.stdout)


@pytest.fixture(scope="session")
def bag_tools() -> BagTools:
    given = os.environ.get("EMA_BAG_EXAMPLES", "").strip()
    if given:
        d = Path(given)
    else:
        cmd = ["cargo", "build", "--release", "--quiet", "-p", "ema_bag",
               "--example", "write_demo", "--example", "bag_dump", "--example", "bag_repair"]
        r = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            pytest.fail(f"`{' '.join(cmd)}` failed:\n{r.stderr[-4000:]}", pytrace=False)
        d = REPO_ROOT / "target" / "release" / "examples"
    tools = BagTools(d / "write_demo", d / "bag_dump", d / "bag_repair")
    for p in (tools.write_demo, tools.bag_dump, tools.bag_repair):
        if not p.is_file():
            pytest.fail(f"{p} is missing (EMA_BAG_EXAMPLES={given!r})", pytrace=False)
    return tools
