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

import numpy as np
import pytest
import qutip as qt

from project_helpers import coefficient_rows
from qutip_helpers import G0, close, correlation_coefficients, gauss_legendre_potential, system
from qutip_helpers import hamiltonian as qutip_hamiltonian

N_FOCK = 10

# (drive, g/g0) points: 16 points over the four drive levels, spread over the mode and
# around the lower dressed-state resonance (g ~ 0.9 g0) where everything varies fastest.
POINTS = {
    0.05: [0.3, 0.75, 0.9, 1.0],
    0.15: [0.5, 0.85, 0.92, 0.97],
    0.3: [0.2, 0.6, 0.85, 0.95],
    0.6: [0.4, 0.8, 0.9, 1.0],
}

a, sm, X, C_OPS = system(N_FOCK)


def hamiltonian(g, drive):
    return qutip_hamiltonian(g, drive, N_FOCK)


def qutip_point(g, drive):
    h = hamiltonian(g, drive)
    rho = qt.steadystate(h, C_OPS)
    am = qt.expect(a, rho)
    return {
        "re_a": am.real,
        "im_a": am.imag,
        "abs_a_sq": abs(am) ** 2,
        "photons": qt.expect(a.dag() * a, rho).real,
        "excited": qt.expect(sm.dag() * sm, rho).real,
        "x_mean": qt.expect(X, rho).real,
        **correlation_coefficients(h, rho, X, C_OPS, np.linspace(0.0, 3e-6, 60001)),
    }


@pytest.mark.parametrize("drive", sorted(POINTS))
def test_every_column_agrees_with_qutip(drive):
    rows = coefficient_rows(drive, POINTS[drive])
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
    u_ref = gauss_legendre_potential(
        lambda g: qt.expect(X, qt.steadystate(hamiltonian(g, drive), C_OPS)).real, panels=12)
    u_ours = coefficient_rows(drive, [1.0])[0]["potential_J"]
    assert abs(u_ours - u_ref) <= 1e-4 * abs(u_ref), f"U(g0): ours {u_ours:e}, QuTiP {u_ref:e}"
