"""`composer reproduce`'s statistics, recomputed independently from its data sets.

A partial reproduction (a small fraction of the paper's drops) runs every data set under
both readings of the drive levels (on resonance, at the probe frequency); then, for each
reading, from each set's drops.csv alone, scipy recomputes every Mann-Whitney test of
that reading's results.json, numpy every bootstrap interval (by its own resampling, so
within the interval's own spread) and every lifetime ratio with its p value, and the
per-set statistics (triggers, mean M, M', energy change).
"""

import json
import math
import subprocess

import numpy as np
import pytest
from scipy.stats import mannwhitneyu, norm

from project_helpers import csv_dicts

# One worker runs this file: its tests share one partial reproduction (a minute).
pytestmark = pytest.mark.xdist_group("reproduction")

K_B = 1.380649e-23


@pytest.fixture(scope="module")
def reproduction(project_root, composer_bin, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reproduction")
    subprocess.run(
        [str(composer_bin), "reproduce",
         "--fraction", "0.02", "--jobs", "2",
         "--examples", str(project_root / "examples"),
         "--data", str(tmp / "data"), "--out", str(tmp / "out")],
        check=True, capture_output=True, text=True,
    )
    with open(tmp / "out" / "results.json") as f:
        overview = json.load(f)
    readings = []
    for results in overview["readings"]:
        name = results["reading"]
        with open(tmp / "out" / name / "results.json") as f:
            assert json.load(f) == results, name
        rows = {}
        for s in results["sets"]:
            rows[s["id"]] = csv_dicts(tmp / "data" / name / s["id"] / "drops.csv")
        readings.append((results, rows))
    return tmp, readings


def late(group, r):
    return r["energy_late_prime"] if group in ("TwoD", "Scaled2D") else r["energy_late"]


def values(quantity, group, rows):
    out = []
    for r in rows:
        if r["triggered"] != "1":
            continue
        if quantity in ("m", "m_prime", "dwell"):
            key = "dwell_time" if quantity == "dwell" else quantity
            if r[key] != "":
                out.append(float(r[key]))
        elif quantity == "energy_change":
            if late(group, r) != "" and r["energy_early"] != "":
                out.append((float(late(group, r)) - float(r["energy_early"])) / K_B)
    return out


def pooled(results, rows, ids, quantity):
    groups = {s["id"]: s["group"] for s in results["sets"]}
    return [v for i in ids for v in values(quantity, groups[i], rows[i])]


def test_the_report_is_written_and_says_it_is_partial(reproduction):
    tmp, readings = reproduction
    overview = (tmp / "out" / "README.md").read_text()
    assert "A partial run: 0.02" in overview
    assert [r["reading"] for r, _ in readings] == ["resonance", "probe"]
    for results, _ in readings:
        name = results["reading"]
        assert f"]({name}/README.md)" in overview
        text = (tmp / "out" / name / "README.md").read_text()
        assert "A partial run: 0.02" in text
        for fig in ("fig9_m.svg", "fig10a_m_prime.svg", "fig10b_survival.svg", "fig3b_period.svg"):
            assert (tmp / "out" / name / fig).stat().st_size > 1000, fig
            assert f"]({fig})" in text
        assert results["fraction"] == 0.02
        assert len(results["sets"]) == 22
        # Every set runs with the reading's drive reference on both FMUs.
        for s in results["sets"]:
            with open(tmp / "data" / name / s["id"] / "summary.json") as f:
                applied = json.load(f)["overrides"]
            assert f"plant.drive_reference=DriveReference.{name}" in applied, s["id"]
            assert f"controller.drive_reference=DriveReference.{name}" in applied, s["id"]


def test_the_readings_differ_only_in_what_a_level_counts(reproduction):
    _, readings = reproduction
    (res, _), (probe, _) = readings
    fraction = probe["model"]["levels"][0]["resonant_drive"] / 0.05
    # n on resonance = n_probe (kappa^2 + dcp^2) / kappa^2 at (kappa, dcp)/2pi = (14.2, 78) MHz.
    assert fraction == pytest.approx((14.2**2 + 78**2) / 14.2**2, rel=1e-12)
    for a, b in zip(res["model"]["levels"], probe["model"]["levels"]):
        assert a["drive"] == b["drive"] and a["resonant_drive"] == a["drive"]
        assert b["resonant_drive"] == pytest.approx(b["drive"] * fraction, rel=1e-12)
        assert b["depth_uk"] > a["depth_uk"]
    # The same seeds under both readings.
    assert [(s["id"], s["seed"], s["drops"]) for s in res["sets"]] == \
        [(s["id"], s["seed"], s["drops"]) for s in probe["sets"]]


def each_reading(reproduction):
    _, readings = reproduction
    return readings


def test_set_statistics_from_the_rows(reproduction):
    for results, rows in each_reading(reproduction):
        check_set_statistics(results, rows)


def check_set_statistics(results, rows):
    for s in results["sets"]:
        r = rows[s["id"]]
        assert len(r) == s["drops"]
        assert [int(x["seed"]) for x in r] == [s["seed"] + i for i in range(s["drops"])]
        assert sum(x["triggered"] == "1" for x in r) == s["triggers"]
        for q, key in (("m", "m"), ("m_prime", "m_prime"), ("energy_change", "energy_change")):
            v = values(q, s["group"], r)
            assert s[key]["n"] == len(v), (s["id"], q)
            if v:
                assert math.isclose(s[key]["mean"], np.mean(v), rel_tol=1e-9), (s["id"], q)


def test_mann_whitney_against_scipy(reproduction):
    for results, rows in each_reading(reproduction):
        check_mann_whitney(results, rows)


def check_mann_whitney(results, rows):
    checked = 0
    for c in results["comparisons"]:
        a = pooled(results, rows, c["a"], c["quantity"])
        b = pooled(results, rows, c["b"], c["quantity"])
        assert (c["n_a"], c["n_b"]) == (len(a), len(b))
        mw = c["mann_whitney"]
        if not a or not b or len(set(a + b)) == 1:
            assert mw is None, c
            continue
        ref = mannwhitneyu(a, b, method="asymptotic", use_continuity=True)
        assert mw["u"] == pytest.approx(ref.statistic, rel=1e-12), c
        assert mw["p"] == pytest.approx(ref.pvalue, rel=1e-9, abs=1e-15), c
        checked += 1
    assert checked >= 5, "too few comparisons with data to check"


def test_bootstrap_intervals_against_numpy(reproduction):
    for results, rows in each_reading(reproduction):
        check_bootstrap(results, rows)


def check_bootstrap(results, rows):
    rng = np.random.default_rng(5)
    for c in results["comparisons"]:
        a = np.array(pooled(results, rows, c["a"], c["quantity"]))
        b = np.array(pooled(results, rows, c["b"], c["quantity"]))
        bs = c["bootstrap"]
        if len(a) == 0 or len(b) == 0:
            assert bs is None
            continue
        assert bs["estimate"] == pytest.approx(a.mean() - b.mean(), rel=1e-9, abs=1e-12)
        d = (rng.choice(a, (4000, len(a))).mean(axis=1)
             - rng.choice(b, (4000, len(b))).mean(axis=1))
        lo, hi = np.percentile(d, [2.5, 97.5])
        width = max(hi - lo, 1e-30)
        # Two independent resamplings: the bounds agree to a fraction of the width.
        assert abs(bs["lo"] - lo) <= 0.25 * width + 1e-12, (c, lo, hi)
        assert abs(bs["hi"] - hi) <= 0.25 * width + 1e-12, (c, lo, hi)


def test_lifetime_ratios(reproduction):
    for results, rows in each_reading(reproduction):
        check_lifetime_ratios(results, rows)


def check_lifetime_ratios(results, rows):
    by_id = {s["id"]: s for s in results["sets"]}
    for l in results["lifetimes"]:
        taus = []
        losses = []
        for i in (l["a"], l["b"]):
            d = [(float(r["dwell_time"]), r["escape_reason"] == "stop_time")
                 for r in rows[i] if r["triggered"] == "1"]
            k = sum(not c for _, c in d)
            taus.append(sum(t for t, _ in d) / k)
            losses.append(k)
            assert by_id[i]["lifetime"]["losses"] == k
        ratio = taus[0] / taus[1]
        assert l["ratio"] == pytest.approx(ratio, rel=1e-12)
        z = math.log(ratio) / math.sqrt(1 / losses[0] + 1 / losses[1])
        assert l["p"] == pytest.approx(2 * norm.sf(abs(z)), rel=1e-9, abs=1e-15)


def test_a_resumed_report_gives_each_set_the_time_that_made_it(reproduction, project_root, composer_bin):
    tmp, readings = reproduction
    out = tmp / "resumed"
    subprocess.run(
        [str(composer_bin), "reproduce",
         "--fraction", "0.02", "--jobs", "2", "--resume",
         "--examples", str(project_root / "examples"),
         "--data", str(tmp / "data"), "--out", str(out)],
        check=True, capture_output=True, text=True,
    )
    with open(out / "results.json") as f:
        again = json.load(f)["readings"]
    for (first, _), second in zip(readings, again):
        assert [s["id"] for s in first["sets"]] == [s["id"] for s in second["sets"]]
        for a, b in zip(first["sets"], second["sets"]):
            # Every set was complete: its time is the first run's, plus the resuming
            # run's reading of it (not that reading alone).
            assert a["wall_s"] > 0, a["id"]
            assert a["wall_s"] <= b["wall_s"] <= a["wall_s"] + 5.0, (a["id"], a["wall_s"], b["wall_s"])
            assert a["dwell_s"] == b["dwell_s"], a["id"]
