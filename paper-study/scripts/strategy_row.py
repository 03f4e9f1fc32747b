"""One row of the README's strategy comparison, from an ensemble's drops.csv.

    .venv/bin/python paper-study/scripts/strategy_row.py DIR/drops.csv [DIR2/drops.csv ...]

Per file, over the triggered drops: the number that stayed >= 415 us and >= 615 us, the
mean dwell with its standard error, mean M and M' with their standard errors and counts,
the energy change between the early window (15-215 us) and the late ones (415-615 us,
1015-1215 us) over the atoms present in both, in uK, with the one-sided t-test's p for
"energy removed" (scipy.stats.ttest_1samp), and the switches per ms of trapped time.
"""

import csv
import math
import sys

from scipy import stats

K_B = 1.380649e-23


def mean_se(xs):
    n = len(xs)
    if n == 0:
        return float("nan"), float("nan"), 0
    m = sum(xs) / n
    if n == 1:
        return m, float("nan"), 1
    var = sum((x - m) ** 2 for x in xs) / (n - 1)
    return m, math.sqrt(var / n), n


def energy_change(rows, late):
    d = [(float(r[late]) - float(r["energy_early"])) / K_B * 1e6
         for r in rows if r[late] and r["energy_early"]]
    m, se, n = mean_se(d)
    p = stats.ttest_1samp(d, 0.0, alternative="less").pvalue if n > 1 else float("nan")
    return m, se, n, p


def row(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["triggered"] == "1"]
    dwell = [float(r["dwell_time"]) for r in rows]
    m = [float(r["m"]) for r in rows if r["m"]]
    mp = [float(r["m_prime"]) for r in rows if r["m_prime"]]
    switches = sum(int(r["switches"]) for r in rows)
    d, d_se, n = mean_se(dwell)
    mm, mm_se, mn = mean_se(m)
    pm, pm_se, pn = mean_se(mp)
    e1 = energy_change(rows, "energy_late")
    e2 = energy_change(rows, "energy_late_prime")
    print(f"{path}: {n} triggered")
    print(f"  dwell >= 415 us: {sum(x >= 415e-6 for x in dwell)}, "
          f">= 615 us: {sum(x >= 615e-6 for x in dwell)}")
    print(f"  mean dwell {d * 1e6:.0f} +- {d_se * 1e6:.0f} us")
    print(f"  M {mm:.2f} +- {mm_se:.2f} ({mn}), M' {pm:.2f} +- {pm_se:.2f} ({pn})")
    for name, (e, se, k, p) in [("415-615 us", e1), ("1015-1215 us", e2)]:
        print(f"  dE 15-215 -> {name}: {e:+.1f} +- {se:.1f} uK over {k} atoms, "
              f"p(removed) = {p:.1e}")
    print(f"  switches per ms trapped: {switches / (sum(dwell) * 1e3):.1f}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for p in sys.argv[1:]:
        row(p)
