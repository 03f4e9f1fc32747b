"""`composer ensemble`'s summary.json, recomputed independently from its drops.csv.

The ensemble runs a system through the FMI master and reduces the drops in Rust; here the
same statistics are computed from the CSV rows with numpy and the standard csv module:
trigger count and fraction, drops that stay >= 615 us, the mean dwell and its standard
error, the exponential lifetime with censoring and its interval, and the means of M and M'.
"""

import json
import math
import subprocess

import numpy as np
import pytest

from project_helpers import csv_dicts, num

# One worker runs this file: its tests share one ensemble.
pytestmark = pytest.mark.xdist_group("ensemble_summary")


@pytest.fixture(scope="module")
def ensemble(project_root, composer_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("ensemble") / "wait_cycle_2d"
    # The 2D closed loop: some atoms stay through the late window of M' (1015-1215 us).
    subprocess.run(
        [str(composer_bin), "ensemble",
         str(project_root / "examples" / "WaitCycle2D.mo"), "--drops", "80", "--seed", "100",
         "--jobs", "2", "--out", str(out)],
        check=True, capture_output=True, text=True,
    )
    rows = csv_dicts(out / "drops.csv")
    with open(out / "summary.json") as f:
        summary = json.load(f)
    return rows, summary


def close(a, b):
    return (a is None and b is None) or math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)


def test_rows_are_the_drops_in_order(ensemble):
    rows, summary = ensemble
    assert [int(r["drop"]) for r in rows] == list(range(80))
    assert [int(r["seed"]) for r in rows] == [100 + i for i in range(80)]
    assert summary["drops"] == 80 and summary["seed"] == 100
    for r in rows:
        assert (r["triggered"] == "1") == (r["trigger_time"] != "")
        assert r["escape_reason"] in ("escaped", "stop_time")


def test_summary_equals_an_independent_reduction(ensemble):
    rows, summary = ensemble
    trig = [r for r in rows if r["triggered"] == "1"]
    assert summary["triggers"] == len(trig) > 0
    assert close(summary["trigger_fraction"]["mean"], len(trig) / len(rows))
    dwell = np.array([num(r["dwell_time"]) for r in trig])
    assert summary["dwell_ge_615us"] == int(np.sum(dwell >= 615e-6))
    assert close(summary["mean_dwell_s"]["mean"], float(dwell.mean()))
    assert close(summary["mean_dwell_s"]["standard_error"],
                 float(dwell.std(ddof=1) / math.sqrt(len(dwell))))
    losses = sum(r["escape_reason"] == "escaped" for r in trig)
    tau = float(dwell.sum()) / losses
    life = summary["lifetime_s"]
    assert life["losses"] == losses
    assert close(life["estimate"]["mean"], tau)
    assert close(life["estimate"]["standard_error"], tau / math.sqrt(losses))
    k = 1.96 / math.sqrt(losses)
    assert close(life["ci95"][0], tau * math.exp(-k)) and close(life["ci95"][1], tau * math.exp(k))
    for key, col in (("mean_m", "m"), ("mean_m_prime", "m_prime")):
        values = np.array([num(r[col]) for r in trig if r[col] != ""])
        assert summary[key]["n"] == len(values)
        if len(values):
            assert close(summary[key]["mean"], float(values.mean()))
    assert summary["mean_m_prime"]["n"] >= 1, "no atom stayed through M' late window"
