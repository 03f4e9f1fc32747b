"""Cross-tool check of the drive reference `probe` against QuTiP.

`--drive-reference probe` reads a level n as photons in the empty cavity driven at the
probe frequency, so the drive on resonance is n_res = n (kappa^2 + dcp^2)/kappa^2
(dcp = wc - wp). The CLI is run at the paper's four levels read that way (n_res = 1.56,
4.68, 9.35, 18.7) and compared with numbers QuTiP computes here, when the test runs, from
n_res converted here (nothing is taken from the Rust side):

- `trap`: resonant_drive against the conversion (1e-12 relative); the depth -U(g0),
  U(g0) = hbar int_0^g0 <X> dg by composite Gauss-Legendre quadrature (4 panels of 8
  nodes: within 6e-10 relative of 12 panels at n_res = 1.56, 2e-11 at 18.7) of
  qutip.steadystate;
  omega_axial^2 = -U'(g0) g0 k^2/m and omega_radial^2 = -2 U'(g0) g0/(m w0^2) with
  U'(g0) = hbar <X>(g0); the peak of T(rho) = |<a>|^2 at an antinode, g = g0
  exp(-rho^2/w0^2), over [0, 3 w0]: the largest of 31 steady states 0.1 w0 apart,
  refined by scipy's bounded minimize_scalar between its neighbours (T(rho) has a
  single maximum at these levels, so it lies there). Each printed column must agree to half a unit of its last
  printed digit plus a relative slack of 1e-8 (for the two sides' own errors and ties
  in the rounding). The CLI samples T every 1e-4 w0, rho_peak_w0's printed unit, so
  rho_peak_m is held to that same half unit;
- `coefficients --drive-reference probe`: <a>, |<a>|^2, <a+a>, <s+s>, <X> at four held
  points g/g0 per level against qutip.steadystate (1e-6 relative, as
  test_qutip_coefficients.py), U(g0) against the quadrature above (1e-6), and at the
  highest level D~ and beta~ at g = 0.9 g0 and g0 from qutip.correlation_2op_1t over
  0.5 us (the slowest decay of L is 8.8e7/s there), integrated with Simpson's rule
  (1e-5; see test_qutip_coefficients.py for the identities);
- the same level given on resonance (`--drive 9.351775441380683`) prints the same trap
  row as `--drive 0.3 --drive-reference probe`;
- a bad reference and a level beyond the converged range (20 photons on resonance,
  0.641589 at the probe) are usage errors: status 2, nothing on standard output, one
  line naming the flag and what is allowed.

Fock space: N = 20 states (photons 0..19) for every level. The most photons anywhere
are at the highest level with the atom at g0: <a+a> = 1.93 (1.75 at 0.9 g0). Measured
against N = 30 there, every steady-state quantity changes by 7.7e-12 relative at N = 20
(3e-8 at N = 16, 5e-10 at N = 18), four orders below the tightest tolerance here; lower
levels and smaller g converge faster. test_fock_space_is_converged repeats the check
against N = 24 at that point.
"""

from functools import lru_cache

import numpy as np
import pytest
import qutip as qt
from scipy.optimize import minimize_scalar

import project_helpers
from project_helpers import cavity_qed
from qutip_helpers import DELTA_CP, G0, HBAR, KAPPA, close, correlation_coefficients, system
from qutip_helpers import gauss_legendre_potential
from qutip_helpers import hamiltonian as qutip_hamiltonian

K_B = 1.380649e-23
MASS = 132.905 * 1.66053906660e-27
K = 2 * np.pi / 852.35e-9
WAIST = 14e-6
N_FOCK = 20

# Drive on resonance per photon at the probe frequency: (kappa^2 + dcp^2)/kappa^2.
PER_PROBE_PHOTON = (KAPPA**2 + DELTA_CP**2) / KAPPA**2
LEVELS = [0.05, 0.15, 0.3, 0.6]  # the paper's exlo, lo, hi, exhi read at the probe
HELD = [0.3, 0.7, 0.9, 1.0]  # g/g0 across the mode and near the lower dressed state
CORRELATION_POINTS = {0.6: [0.9, 1.0]}  # D~ and beta~ only here: each costs seconds
MAX_RESONANT_DRIVE = 20.0  # the converged range, photons on resonance

TRAP_HEADER = (
    "drive,drive_reference,resonant_drive,fock_states,depth_uK,axial_MHz,radial_kHz,"
    "rho_peak_m,rho_peak_w0,transmission_peak"
)
# The unit of each trap column's last printed digit.
PRINTED_UNIT = {
    "depth_uK": 0.1,
    "axial_MHz": 1e-3,
    "radial_kHz": 1e-2,
    "rho_peak_w0": 1e-4,
    "transmission_peak": 1e-6,
}
REL_SLACK = 1e-8


def resonant(level):
    return level * PER_PROBE_PHOTON


def hamiltonian(g, n_res, n_fock=N_FOCK):
    return qutip_hamiltonian(g, n_res, n_fock)


@lru_cache(maxsize=None)
def steady(g, n_res, n_fock=N_FOCK):
    """<a>, <a+a>, <s+s>, <X> of qutip.steadystate (cached: the searches share points)."""
    a, sm, x, c_ops = system(n_fock)
    rho = qt.steadystate(hamiltonian(g, n_res, n_fock), c_ops)
    return (
        complex(qt.expect(a, rho)),
        qt.expect(a.dag() * a, rho).real,
        qt.expect(sm.dag() * sm, rho).real,
        qt.expect(x, rho).real,
    )


def transmission(rho, n_res):
    return abs(steady(G0 * np.exp(-((rho / WAIST) ** 2)), n_res)[0]) ** 2


@lru_cache(maxsize=None)
def potential_at_g0(n_res):
    return gauss_legendre_potential(lambda g: steady(g, n_res)[3], panels=4)


@lru_cache(maxsize=None)
def qutip_trap(n_res):
    slope = HBAR * steady(G0, n_res)[3]  # U'(g0)
    grid = np.linspace(0.0, 3 * WAIST, 31)
    values = [transmission(r, n_res) for r in grid]
    i = int(np.argmax(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = minimize_scalar(
        lambda r: -transmission(r, n_res),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-5 * WAIST},
    )
    rho_peak, t_peak = (best.x, -best.fun) if -best.fun >= values[i] else (grid[i], values[i])
    return {
        "depth_uK": -potential_at_g0(n_res) / K_B * 1e6,
        "axial_MHz": np.sqrt(-slope * G0 * K**2 / MASS) / (2 * np.pi) / 1e6,
        "radial_kHz": np.sqrt(-2 * slope * G0 / (MASS * WAIST**2)) / (2 * np.pi) / 1e3,
        "rho_peak_m": rho_peak,
        "rho_peak_w0": rho_peak / WAIST,
        "transmission_peak": t_peak,
    }


def trap_rows(drives, *extra):
    out = cavity_qed("trap", "--drive", ",".join(map(str, drives)), *extra)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[0] == TRAP_HEADER
    return [dict(zip(lines[0].split(","), l.split(","))) for l in lines[1:]]


@lru_cache(maxsize=None)
def coefficient_rows(level, gs):
    """The CSV rows of `coefficients` at a probe level and a tuple of g/g0 (cached)."""
    return project_helpers.coefficient_rows(level, gs, "--drive-reference", "probe")


@pytest.fixture(scope="module")
def probe_trap():
    rows = trap_rows(LEVELS, "--drive-reference", "probe")
    assert [float(r["drive"]) for r in rows] == LEVELS
    return dict(zip(LEVELS, rows))


def test_fock_space_is_converged():
    n_res, g = resonant(max(LEVELS)), G0  # the most photons anywhere (1.93)
    ours, more = steady(g, n_res), steady(g, n_res, N_FOCK + 4)
    assert ours[1] > 1.9
    for q, r in zip(ours, more):
        assert abs(q - r) <= 1e-9 * abs(r), f"N = {N_FOCK}: {q} against N = {N_FOCK + 4}: {r}"


def test_trap_resonant_drive_is_the_probe_level_converted(probe_trap):
    for level, row in probe_trap.items():
        assert row["drive_reference"] == "probe"
        n_res = float(row["resonant_drive"])
        assert abs(n_res - resonant(level)) <= 1e-12 * resonant(level), (
            f"level {level}: resonant_drive {n_res!r}, expected {resonant(level)!r}"
        )


@pytest.mark.parametrize("level", LEVELS)
def test_trap_agrees_with_qutip(probe_trap, level):
    row = probe_trap[level]
    ref = qutip_trap(resonant(level))
    for col, unit in PRINTED_UNIT.items():
        ours = float(row[col])
        tol = 0.5 * unit + REL_SLACK * abs(ref[col])
        assert abs(ours - ref[col]) <= tol, (
            f"level {level} (probe), {col}: CLI {row[col]}, QuTiP {ref[col]:.10g}"
        )
    # rho_peak_m is printed in full, but the CLI's peak is a sample 1e-4 w0 apart.
    tol = 0.5 * PRINTED_UNIT["rho_peak_w0"] * WAIST + REL_SLACK * ref["rho_peak_m"]
    assert abs(float(row["rho_peak_m"]) - ref["rho_peak_m"]) <= tol, (
        f"level {level} (probe), rho_peak_m: CLI {row['rho_peak_m']}, "
        f"QuTiP {ref['rho_peak_m']:.10g}"
    )


@pytest.mark.parametrize("level", LEVELS)
def test_coefficients_agree_with_qutip(level):
    n_res = resonant(level)
    rows = coefficient_rows(level, tuple(HELD))
    refs = []
    for f in HELD:
        am, photons, excited, xm = steady(f * G0, n_res)
        refs.append({
            "re_a": am.real, "im_a": am.imag, "abs_a_sq": abs(am) ** 2,
            "photons": photons, "excited": excited, "x_mean": xm,
        })
    for col in refs[0]:
        scale = max(abs(r[col]) for r in refs)
        for f, row, ref in zip(HELD, rows, refs):
            assert close(row[col], ref[col], 1e-6, scale), (
                f"level {level} (probe), g/g0 {f}, {col}: "
                f"ours {row[col]:.12e}, QuTiP {ref[col]:.12e}"
            )
    u_ref = potential_at_g0(n_res)
    u_ours = rows[HELD.index(1.0)]["potential_J"]
    assert abs(u_ours - u_ref) <= 1e-6 * abs(u_ref), f"U(g0): ours {u_ours:e}, QuTiP {u_ref:e}"


@pytest.mark.parametrize(
    "level,f", [(level, f) for level, fs in CORRELATION_POINTS.items() for f in fs]
)
def test_diffusion_and_friction_agree_with_qutip_correlations(level, f):
    n_res, g = resonant(level), f * G0
    _, _, x, c_ops = system(N_FOCK)
    h = hamiltonian(g, n_res)
    rho = qt.steadystate(h, c_ops)
    # The slowest decay rate of L here is 8.8e7/s (e^-44 by 0.5 us): what is left of
    # C(t) - <X>^2 at the end is the integrator's tolerance, ~1e-15 relative.
    ref = correlation_coefficients(h, rho, x, c_ops, np.linspace(0.0, 0.5e-6, 10001))
    row = coefficient_rows(level, tuple(HELD))[HELD.index(f)]
    for col, value in ref.items():
        assert abs(row[col] - value) <= 1e-5 * abs(value), (
            f"level {level} (probe), g/g0 {f}, {col}: ours {row[col]:.12e}, QuTiP {value:.12e}"
        )


def test_the_same_drive_on_resonance_gives_the_same_trap(probe_trap):
    probe = probe_trap[0.3]
    on_resonance = trap_rows([9.351775441380683])[0]
    assert on_resonance["drive_reference"] == "resonance"
    assert abs(float(on_resonance["resonant_drive"]) / float(probe["resonant_drive"]) - 1) <= 1e-12
    columns = TRAP_HEADER.split(",")
    tail = columns[columns.index("fock_states"):]
    assert [on_resonance[c] for c in tail] == [probe[c] for c in tail]


def usage_error(*args):
    out = cavity_qed(*args)
    assert out.returncode == 2, f"status {out.returncode}: {out.stderr}"
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    return lines[0]


@pytest.mark.parametrize("command", ["trap", "coefficients"])
def test_a_bad_reference_is_a_usage_error(command):
    err = usage_error(command, "--drive", "0.3", "--drive-reference", "detuned")
    assert "--drive-reference" in err and "detuned" in err, err
    assert "resonance" in err and "probe" in err, err


@pytest.mark.parametrize("command", ["trap", "coefficients"])
def test_a_level_beyond_the_converged_range_is_a_usage_error(command):
    err = usage_error(command, "--drive", "0.7", "--drive-reference", "probe")
    top = MAX_RESONANT_DRIVE / PER_PROBE_PHOTON  # 0.641589 at the probe
    assert "--drive" in err and "0.7" in err, err
    assert f"{top:.6f}" in err and f"{MAX_RESONANT_DRIVE:g} photons on resonance" in err, err
