"""examples/python/closed_loop.py as a user runs it: one closed-loop drop through fmpy's
low-level API, plotted headless with matplotlib (rho(t), T(t), the drive) to a PNG; its
trigger time equals `composer run`'s for the same seed, bit for bit.
"""

import os
import re
import subprocess
import sys

import pytest

from project_helpers import csv_dicts


@pytest.mark.parametrize("seed", [8, 2])
def test_the_example_plots_a_png_and_triggers_when_composer_does(
        project_root, composer_bin, tmp_path, seed):
    system = project_root / "examples" / "WaitCycle3D.mo"
    png = tmp_path / "drop.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    out = subprocess.run(
        [sys.executable, str(project_root / "examples" / "python" / "closed_loop.py"),
         str(system), "--set", f"seed={seed}", "--out", str(tmp_path / "fmpy.csv"),
         "--png", str(png), "--composer", str(composer_bin)],
        capture_output=True, text=True, env=env, check=True, cwd=project_root).stdout
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000, "a figure with three panels, not an empty canvas"
    m = re.search(r"triggered at t = (\S+) s", out)
    assert m, out
    ours = float(m.group(1))

    ref = tmp_path / "composer.csv"
    summary = subprocess.run(
        [str(composer_bin), "run", str(system), "--set", f"seed={seed}", "--out", str(ref)],
        capture_output=True, text=True, check=True).stdout
    last = csv_dicts(ref)[-1]
    assert last["controller.triggered"] == "1"
    assert float(last["controller.trigger_time"]) == ours
    # The summary reads `triggered at 206 µs` (six significant digits, in the unit that
    # suits the time).
    m = re.search(r"triggered at ([0-9.]+) (s|ms|µs|ns)\b", summary)
    assert m, summary
    shown = float(m.group(1)) * {"s": 1.0, "ms": 1e-3, "µs": 1e-6, "ns": 1e-9}[m.group(2)]
    assert abs(shown - ours) <= 1e-5 * ours, (summary, ours)
