"""A sharded Monte Carlo campaign on a real Slurm scheduler: a single-node
cluster on localhost (scripts/slurm/local-cluster.sh: Debian's slurm-wlm and
munge, slurmctld + slurmd), a job array of `montecarlo --shard K/N` tasks and
a dependent `montecarlo-merge` job. The merged JSON must be byte-identical to
the unsharded run's. Skipped only where Slurm cannot be installed or started
(no root, no apt); the script's exit code 3 says so."""

import os
import shutil
from pathlib import Path

import pytest

MC = ["12", "--seed", "5", "--holds", "2", "--hold-time", "0.3", "--t-end", "0.1"]
SHARDS = 3


def _slurm_installable() -> str | None:
    have = all(shutil.which(b) or Path("/usr/sbin", b).exists() for b in ("munged", "slurmctld", "slurmd", "sbatch"))
    if os.geteuid() != 0:
        return "the single-node Slurm runs its daemons as root; this test runs as a normal user"
    if not have and shutil.which("apt-get") is None:
        return "Slurm is not installed and there is no apt-get to install slurm-wlm and munge"
    return None


def test_slurm_array_and_merge_match_the_unsharded_run(processes, release_binary, repo_root: Path,
                                                        tmp_path: Path):
    reason = _slurm_installable()
    if reason:
        pytest.skip(reason)
    ema_twin = release_binary("ema_twin")
    whole = processes.start("whole", [ema_twin, "montecarlo", *MC, "--json"])
    assert whole.wait(120.0) == 0, whole.tail()

    out = tmp_path / "campaign"
    cluster = processes.start("slurm", [repo_root / "scripts/slurm/local-cluster.sh", "-n", str(SHARDS),
                                        "-o", out, "-b", ema_twin, "--", *MC])
    code = cluster.wait(300.0)
    assert code is not None, f"local-cluster.sh did not finish\n{cluster.tail()}"
    if code == 3:
        pytest.skip(f"Slurm cannot run here: {cluster.stderr().strip().splitlines()[-1]}")
    assert code == 0, cluster.tail()
    merged = out / "merged.json"
    assert cluster.stdout().strip() == str(merged)
    # One shard file per array task, each the task's own part of the campaign.
    for k in range(SHARDS):
        assert (out / f"shard-{k}.json").is_file(), k
    assert "single-node Slurm up" in cluster.stderr(), "the campaign ran on the scheduler"
    assert merged.read_bytes() == whole.stdout().encode()
