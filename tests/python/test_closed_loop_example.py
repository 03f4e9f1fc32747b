"""examples/python/closed_loop.py as a user runs it: one closed-loop drop through fmpy's
low-level API, plotted headless with matplotlib (rho(t), T(t), the drive) to a PNG; its
trigger time equals `composer run`'s for the same seed, bit for bit.
"""

import csv
import os
import re
import subprocess
import sys

import pytest


@pytest.mark.parametrize("seed", [8, 2])
def test_the_example_plots_a_png_and_triggers_when_composer_does(project_root, tmp_path, seed):
    composer = project_root / "target" / "release" / "composer"
    if not composer.exists():
        pytest.fail(f"{composer} is missing: cargo build --release -p composer")
    system = project_root / "examples" / "WaitCycle3D.mo"
    png = tmp_path / "drop.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    out = subprocess.run(
        [sys.executable, str(project_root / "examples" / "python" / "closed_loop.py"),
         str(system), "--set", f"seed={seed}", "--out", str(tmp_path / "fmpy.csv"),
         "--png", str(png), "--composer", str(composer)],
        capture_output=True, text=True, env=env, check=True, cwd=project_root).stdout
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000, "a figure with three panels, not an empty canvas"
    m = re.search(r"triggered at t = (\S+) s", out)
    assert m, out
    ours = float(m.group(1))

    ref = tmp_path / "composer.csv"
    summary = subprocess.run(
        [str(composer), "run", str(system), "--set", f"seed={seed}", "--out", str(ref)],
        capture_output=True, text=True, check=True).stdout
    with open(ref) as f:
        last = list(csv.DictReader(f))[-1]
    assert last["controller.triggered"] == "1"
    assert float(last["controller.trigger_time"]) == ours
    us = float(re.search(r"triggered at ([0-9.]+) us", summary).group(1))
    assert abs(us - ours * 1e6) < 0.05, (summary, ours)
