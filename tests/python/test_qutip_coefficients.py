"""Cross-tool check of the physics core against QuTiP.

The `cavity-qed coefficients` CLI is run for the four drive levels of the paper; every
CSV column is compared with numbers QuTiP computes here, when the test runs:

- <a>, |<a>|^2, <a+a>, <s+s>, <X>: qutip.steadystate (converged Fock space, N = 10);
- D~ = Re int_0^inf <dX(t) dX(0)> dt and beta~ = -2 int_0^inf t Im<X(t) X(0)> dt, from
  qutip.correlation_2op_1t (quantum regression) integrated with Simpson's rule. The
  second identity follows from beta~ = Tr[X L^-1 d_g rho] with d_g rho = i L^-1 [X, rho]:
  beta~ = i Tr[X L^-2 [X, rho]] = i int t (C(t) - C(t)*) dt;
- U(g0) = hbar int_0^g0 <X> dg by composite Gauss-Legendre quadrature of QuTiP steady
  states.
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import qutip as qt
from scipy.integrate import simpson

ROOT = Path(os.environ.get("PROJECT_ROOT", Path(__file__).resolve().parents[2]))
CLI = ROOT / "target" / "release" / "cavity-qed"

HBAR = 1.054571817e-34
TWO_PI_MHZ = 2 * np.pi * 1e6
G0, KAPPA, GAMMA = 110 * TWO_PI_MHZ, 14.2 * TWO_PI_MHZ, 2.6 * TWO_PI_MHZ
DELTA_CP = (-47 - -125) * TWO_PI_MHZ  # wc - wp
DELTA_AP = 125 * TWO_PI_MHZ  # wa - wp
N_FOCK = 10

# (drive, g/g0) points: 16 points over the four drive levels, spread over the mode and
# around the lower dressed-state resonance (g ~ 0.9 g0) where everything varies fastest.
POINTS = {
    0.05: [0.3, 0.75, 0.9, 1.0],
    0.15: [0.5, 0.85, 0.92, 0.97],
    0.3: [0.2, 0.6, 0.85, 0.95],
    0.6: [0.4, 0.8, 0.9, 1.0],
}

a = qt.tensor(qt.destroy(N_FOCK), qt.qeye(2))
sm = qt.tensor(qt.qeye(N_FOCK), qt.destroy(2))
X = a.dag() * sm + sm.dag() * a
C_OPS = [np.sqrt(2 * KAPPA) * a, np.sqrt(2 * GAMMA) * sm]


def hamiltonian(g, drive):
    eps = KAPPA * np.sqrt(drive)
    return DELTA_CP * a.dag() * a + DELTA_AP * sm.dag() * sm + g * X + eps * (a + a.dag())


def cli_rows(drive, gs):
    assert CLI.exists(), f"{CLI} is missing: build it with `cargo build --release -p cavity-qed`"
    out = subprocess.run(
        [str(CLI), "coefficients", "--drive", str(drive), "--g", ",".join(map(str, gs))],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    lines = out.strip().splitlines()
    assert lines[0] == (
        "g_over_g0,re_a,im_a,abs_a_sq,photons,excited,x_mean,diffusion_s,friction_s2,potential_J"
    )
    return [dict(zip(lines[0].split(","), map(float, l.split(",")))) for l in lines[1:]]


def qutip_point(g, drive):
    h = hamiltonian(g, drive)
    rho = qt.steadystate(h, C_OPS)
    am = qt.expect(a, rho)
    xm = qt.expect(X, rho).real
    tau = np.linspace(0.0, 3e-6, 60001)
    corr = qt.correlation_2op_1t(
        h, rho, tau, C_OPS, X, X, options={"atol": 1e-13, "rtol": 1e-11, "nsteps": 10**7}
    )
    assert abs(corr[-1] - xm**2) < 1e-9 * abs(xm**2) + 1e-12, "correlation has not decayed"
    return {
        "re_a": am.real,
        "im_a": am.imag,
        "abs_a_sq": abs(am) ** 2,
        "photons": qt.expect(a.dag() * a, rho).real,
        "excited": qt.expect(sm.dag() * sm, rho).real,
        "x_mean": xm,
        "diffusion_s": simpson((corr - xm**2).real, x=tau),
        "friction_s2": -2.0 * simpson(tau * corr.imag, x=tau),
    }


def close(ours, ref, rel, scale):
    """|ours - ref| within rel of |ref|, or of the column's scale where ref is ~0."""
    return abs(ours - ref) <= rel * max(abs(ref), 1e-6 * scale)


@pytest.mark.parametrize("drive", sorted(POINTS))
def test_every_column_agrees_with_qutip(drive):
    rows = cli_rows(drive, POINTS[drive])
    refs = [qutip_point(f * G0, drive) for f in POINTS[drive]]
    for col in ["re_a", "im_a", "abs_a_sq", "photons", "excited", "x_mean", "diffusion_s", "friction_s2"]:
        rel = 1e-5 if col in ("diffusion_s", "friction_s2") else 1e-6
        scale = max(abs(r[col]) for r in refs)
        for f, row, ref in zip(POINTS[drive], rows, refs):
            assert close(row[col], ref[col], rel, scale), (
                f"drive {drive}, g/g0 {f}, {col}: ours {row[col]:.12e}, QuTiP {ref[col]:.12e}"
            )


@pytest.mark.parametrize("drive", sorted(POINTS))
def test_potential_at_g0_agrees_with_a_qutip_quadrature(drive):
    nodes, weights = np.polynomial.legendre.leggauss(8)
    panels = 12
    h = G0 / panels
    total = 0.0
    for k in range(panels):
        mid = (k + 0.5) * h
        for x, w in zip(nodes, weights):
            rho = qt.steadystate(hamiltonian(mid + 0.5 * h * x, drive), C_OPS)
            total += 0.5 * h * w * qt.expect(X, rho).real
    u_ref = HBAR * total
    u_ours = cli_rows(drive, [1.0])[0]["potential_J"]
    assert abs(u_ours - u_ref) <= 1e-4 * abs(u_ref), f"U(g0): ours {u_ours:e}, QuTiP {u_ref:e}"
