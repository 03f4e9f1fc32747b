"""`composer slurm` on a real single-node Slurm (Debian's slurm-wlm and munge).

`cargo xtask test` installs the packages before the tests when they are missing (as root
on Debian, the CI); tests/slurm/start.sh starts munged, slurmctld and slurmd on a minimal slurm.conf in a temporary folder, and
tests/slurm/stop.sh stops them by their pids at the end. Where Slurm cannot be installed
or started the tests skip, saying why.

Proven here: 80 of the paper's drops in 4 array tasks, merged by the dependent job, equal
the single-process ensemble and its report byte for byte; a task killed while it runs is
found by --resume, which reruns only the unfinished shards; a sweep of 2 points x 2 shards
(of the Ornstein-Uhlenbeck system composer-cli/tests/systems/Noise.mo) merges into the
right per-point folders. The overhead from submission to a task's first drop is printed.
"""

import json
import os
import subprocess
import time

import pytest

# One worker runs this file: its tests share the Slurm daemons the module starts.
pytestmark = pytest.mark.xdist_group("slurm")

FILES = ["ensemble.json", "drops.csv", "summary.json", "m.svg", "m_prime.svg", "dwell.svg",
         "survival.svg"]
"""The paper's report; an ensemble of another system has the first three."""


@pytest.fixture(scope="module")
def slurm(project_root, tmp_path_factory):
    folder = tmp_path_factory.mktemp("slurm")
    start = subprocess.run(["bash", str(project_root / "tests/slurm/start.sh"), str(folder)],
                           capture_output=True, text=True)
    if start.returncode == 3:
        pytest.skip(f"no Slurm here: {start.stderr.strip()}")
    assert start.returncode == 0, start.stderr
    env = dict(os.environ, SLURM_CONF=str(folder / "slurm.conf"))
    yield env
    subprocess.run(["bash", str(project_root / "tests/slurm/stop.sh"), str(folder)])


def composer(composer_bin, args, env, check=True):
    r = subprocess.run([str(composer_bin), *args], env=env, capture_output=True, text=True)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def wait_for_jobs(env, timeout=300):
    """Until the queue is empty (every task and the merge ended)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        q = subprocess.run(["squeue", "-h"], env=env, capture_output=True, text=True)
        if q.returncode == 0 and not q.stdout.strip():
            return
        time.sleep(0.5)
    raise AssertionError("Slurm jobs still queued after %d s" % timeout)


def same_files(a, b, files=FILES):
    for f in files:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f"{f} differs"


def test_array_of_four_shards_equals_one_process(project_root, slurm, composer_bin, tmp_path):
    system = str(project_root / "examples/WaitCycle3D.mo")
    one, out = tmp_path / "one", tmp_path / "array"
    composer(composer_bin, ["ensemble", system, "--drops", "80", "--seed", "21",
                            "--out", str(one)], slurm)
    r = composer(composer_bin, ["slurm", system, "--drops", "80", "--seed", "21",
                                "--shards", "4", "--out", str(out), "--submit"], slurm)
    assert "4 array task(s) of 4" in r.stdout
    wait_for_jobs(slurm)
    assert "merged 80 drops" in (out / "slurm/merge.out").read_text()
    same_files(one, out)
    # Submission to first drop, per task: the submission time against the moment each
    # shard's ensemble.json was written (just before its first drop starts).
    sub = json.loads((out / "slurm/submissions.jsonl").read_text().splitlines()[0])
    overheads = [os.path.getmtime(out / f"shard-{k}/ensemble.json") - sub["submitted_unix_s"]
                 for k in range(4)]
    print(f"submission to first drop per task: {[round(x, 2) for x in overheads]} s")
    assert all(x > 0 for x in overheads)


def test_a_killed_task_is_rerun_alone(project_root, slurm, composer_bin, tmp_path):
    # 2D drops are long enough (about 10 ms each) for a task to be caught running.
    system = str(project_root / "examples/WaitCycle2D.mo")
    out = tmp_path / "killed"
    args = ["slurm", system, "--drops", "400", "--seed", "3", "--shards", "4", "--out",
            str(out)]
    composer(composer_bin, [*args, "--submit"], slurm)
    sub = json.loads((out / "slurm/submissions.jsonl").read_text().splitlines()[0])
    array, merge = sub["array_job"], sub["merge_job"]
    # Kill task 1 once it has started and written some rows.
    deadline = time.time() + 120
    while time.time() < deadline:
        csv = out / "shard-1/drops.csv"
        if csv.exists() and len(csv.read_text().splitlines()) > 5:
            break
        time.sleep(0.05)
    subprocess.run(["scancel", f"{array}_1"], env=slurm, check=True)
    # The merge can never run now (afterok): cancel it, as a user would.
    time.sleep(1)
    subprocess.run(["scancel", merge], env=slurm, check=True)
    wait_for_jobs(slurm)
    assert not (out / "drops.csv").exists(), "no merge after a failed task"
    r = composer(composer_bin, ["merge", str(out)], slurm, check=False)
    assert r.returncode != 0 and "shard 1" in r.stderr and "incomplete" in r.stderr, r.stderr
    r = composer(composer_bin, [*args, "--resume", "--submit"], slurm)
    assert "1 array task(s) of 4 to run (the unfinished ones)" in r.stdout, r.stdout
    assert "#SBATCH --array=1\n" in (out / "slurm/array.sh").read_text()
    wait_for_jobs(slurm)
    one = tmp_path / "one"
    composer(composer_bin, ["ensemble", system, "--drops", "400", "--seed", "3", "--out",
                            str(one)], slurm)
    same_files(one, out)


def test_a_sweep_of_two_points_by_two_shards(project_root, slurm, composer_bin, tmp_path):
    system = str(project_root / "composer-cli/tests/systems/Noise.mo")
    out, whole = tmp_path / "sweep", tmp_path / "whole"
    sweep = ["--set", "sigma=1,3"]
    r = composer(composer_bin, ["slurm", system, "--drops", "60", "--shards", "2", "--out",
                                str(out), *sweep, "--submit"], slurm)
    assert "4 array task(s) of 4" in r.stdout
    wait_for_jobs(slurm)
    composer(composer_bin, ["ensemble", system, "--drops", "60", "--out", str(whole), *sweep],
             slurm)
    for point in ["0_sigma=1", "1_sigma=3"]:
        same_files(whole / point, out / point, FILES[:3])
    assert (whole / "sweep.csv").read_bytes() == (out / "sweep.csv").read_bytes()
