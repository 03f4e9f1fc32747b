"""Cross-tool check of the feedback controller's estimators against scipy and numpy.

The Rust example `feedback/examples/reference_run.rs` runs the controller on 200 000
samples of random transmission and writes inputs and outputs; this test recomputes

- transmission_filtered with scipy.signal.lfilter([alpha], [1, -(1 - alpha)], T), filter at
  rest (zi=None), alpha = -expm1(-2 pi fc dt);
- transmission_trigger the same way with fc = trigger_cutoff, and the trigger sample k0 as
  the first sample where it exceeds trigger_threshold;
- rho_dot_est with numpy.polyfit over the last min(k - k0 + 1, N) samples of rho_est (the
  window fills from the trigger sample k0; 0 with fewer than 2 samples),

and requires agreement to 1e-12 relative. 200 000 samples is long enough that any drift of
the O(1) running sums would show.
"""

import subprocess

import numpy as np
import pytest

from project_helpers import (check_lfilter, polyfit_floor, rc, release_binary, slope_tolerance,
                             window_slopes)


@pytest.fixture(scope="module")
def run(project_root, tmp_path_factory):
    # The example as the test tiers' one workspace build made it (`cargo run -p feedback`
    # would resolve other features and rebuild the physics).
    example = release_binary("examples/reference_run",
                             "cargo build --release -p feedback --example reference_run",
                             project_root)
    out = tmp_path_factory.mktemp("feedback") / "run.bin"
    subprocess.run([str(example), str(out)], check=True)
    raw = np.fromfile(out, dtype="<f8")
    dt, fc, fc_trig, threshold, n, k0 = raw[:6]
    rows = raw[6:].reshape(-1, 6)
    return dict(dt=dt, fc=fc, fc_trig=fc_trig, threshold=threshold, n=int(n), k0=int(k0),
                T=rows[:, 0], Tf=rows[:, 1], Ttrig=rows[:, 2], rho_est=rows[:, 3],
                rho_dot_est=rows[:, 4], ready=rows[:, 5] == 1.0)


def test_lowpass_is_lfilter_at_rest(run):
    check_lfilter(run["Tf"], rc(run["fc"], run["dt"], run["T"]))


def test_trigger_lowpass_is_lfilter_at_rest_and_fires_the_trigger(run):
    assert run["fc_trig"] != run["fc"]
    expected = rc(run["fc_trig"], run["dt"], run["T"])
    check_lfilter(run["Ttrig"], expected)
    above = expected > run["threshold"]
    assert above.any() and int(np.argmax(above)) == run["k0"]


def test_slope_is_polyfit_over_the_window(run):
    dt, n, k0 = run["dt"], run["n"], run["k0"]
    y, got = run["rho_est"], run["rho_dot_est"]
    assert np.all(got[: k0 + 1] == 0.0), "no slope before two samples since the trigger"
    # Filling window: polyfit over the samples since the trigger.
    for k in range(k0 + 1, k0 + n):
        m = k - k0 + 1
        want = np.polyfit(dt * np.arange(m), y[k - m + 1 : k + 1], 1)[0]
        assert abs(got[k] - want) <= 1e-12 * abs(want), k
        assert run["ready"][k] == (m >= n)
    # Full window: all windows at once (polyfit fits each column of a 2-D y).
    windows, want = window_slopes(y, k0, n, dt)  # windows[i] ends at k0+n-1+i
    have = got[k0 + n - 1 :]
    assert run["ready"][k0 + n - 1 :].all()
    assert len(have) > 150_000
    # numpy.polyfit's own rounding floor (project_helpers.polyfit_floor): 1e-12 relative,
    # plus 1e-14 of that floor.
    windows_max = np.abs(windows).max(axis=1)
    floor = polyfit_floor(windows_max, n, dt)
    err = np.abs(have - want)
    assert np.all(err <= slope_tolerance(want, windows_max, n, dt)), \
        np.max(err / (np.abs(want) + floor))
    typical = np.abs(want) > 1e-2 * np.sqrt(np.mean(want**2))
    assert np.max(err[typical] / np.abs(want[typical])) <= 1e-12
    # No drift: the last 10 000 windows agree as well as the first.
    late, early = slice(-10_000, None), slice(0, 10_000)
    assert np.max(err[late] / floor[late]) <= 10 * max(np.max(err[early] / floor[early]), 1e-17)


def test_slope_is_the_exact_least_squares_slope(run):
    """Exact rational arithmetic on 1500 windows spread over the run: the controller's slope is
    the exact slope of its f64 samples rounded to within 2 ulps (polyfit is only within ~1e-12
    of it on small slopes, which is why the polyfit test needs its floor)."""
    from fractions import Fraction

    dt, n, k0 = run["dt"], run["n"], run["k0"]
    y, got = run["rho_est"], run["rho_dot_est"]
    c = Fraction(n - 1, 2)
    den = sum((j - c) ** 2 for j in range(n)) * Fraction(dt)
    ks = np.linspace(k0 + n - 1, len(y) - 1, 1500).astype(int)
    for k in ks:
        num = sum((j - c) * Fraction(v) for j, v in enumerate(y[k - n + 1 : k + 1]))
        exact = float(num / den)
        assert abs(got[k] - exact) <= 4.5e-16 * abs(exact), (k, got[k], exact)
