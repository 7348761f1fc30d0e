"""ncfsyn / ncfmargin against published values, the achieved norm, stability and bad input."""

import control
import numpy as np
import pytest

from hasctl import ncfmargin, ncfsyn
from hasctl.synthesis.loopshaping import loop_norm

# SLICOT SB10ID documentation example (n = 6, m = 2, p = 3, D != 0)
A = np.array([[-1, 0, 4, 5, -3, -2], [-2, 4, -7, -2, 0, 3], [-6, 9, -5, 0, 2, -1], [-8, 4, 7, -1, -3, 0],
              [2, 5, 8, -9, 1, -4], [3, -5, 8, 0, 2, -6]], float)
B = np.array([[-3, -4], [2, 0], [-5, -7], [4, -6], [-3, 9], [1, -2]], float)
C = np.array([[1, -1, 2, -4, 0, -3], [-3, 0, 5, -1, 1, 1], [-7, 5, 0, -8, 2, -2]], float)
D = np.array([[1, -2], [0, 4], [5, -3]], float)
# its documented optimal (FACTOR = 1) controller, order 5, to the 4 digits the documentation prints
AK = np.array([[-39.0671, 9.9293, 22.2322, -27.4113, 43.8655], [-6.6117, 3.0006, 11.0878, -11.4130, 15.4269],
               [33.6805, -6.6934, -23.9953, 14.1438, -33.4358], [-32.3191, 9.7316, 25.4033, -24.0473, 42.0517],
               [-44.1655, 18.7767, 34.8873, -42.4369, 50.8437]])
BK = np.array([[-10.2905, -16.5382, -10.9782], [-4.3598, -8.7525, -5.1447], [6.5962, 1.8975, 6.2316],
               [-9.8770, -14.7041, -11.8778], [-9.6726, -22.7309, -18.2692]])
CK = np.array([[-0.6647, -0.0599, -1.0376, 0.5619, 1.7297], [-8.4202, 3.9573, 7.3094, -7.6283, 10.6768]])
DK = np.array([[0.8466, 0.4979, -0.6993], [-1.2226, -4.8689, -4.5056]])


def sweep_norm(T, w=np.logspace(-3, 4, 4000)):
    H = np.atleast_3d(T(1j * w))
    return max(np.linalg.svd(H[:, :, k], compute_uv=False)[0] for k in range(H.shape[2]))


@pytest.fixture(scope="module")
def slicot_case():
    G = control.ss(A, B, C, D)
    return G, ncfsyn(G)


def test_sb10id_gamma_min(slicot_case):
    _, (_, _, _, info) = slicot_case
    assert info["gamma_min"] == pytest.approx(3.3209, abs=5e-4)
    assert info["emax"] == pytest.approx(1 / info["gamma_min"])


def test_sb10id_documented_controller_reaches_gamma_min(slicot_case):
    """Cross-check of the conventions: SLICOT's optimal controller gives ||.||_inf = gamma_min."""
    G, (_, _, _, info) = slicot_case
    T = loop_norm(G, control.ss(AK, BK, CK, DK))
    assert np.max(np.linalg.eigvals(T.A).real) < 0
    assert float(control.linfnorm(T)[0]) == pytest.approx(info["gamma_min"], rel=2e-3)   # 4-digit data


def test_achieved_norm_within_gamma(slicot_case):
    G, (K, CL, gamma, info) = slicot_case
    assert np.max(np.linalg.eigvals(CL.A).real) < 0                      # closed-loop stable
    assert gamma <= info["gamma_bound"] * (1 + 1e-6)
    assert gamma >= info["gamma_min"] * (1 - 1e-6)
    assert sweep_norm(CL) <= gamma * (1 + 1e-6)                           # frequency sweep
    assert sweep_norm(CL) == pytest.approx(gamma, rel=1e-2)
    assert ncfmargin(G, K) == pytest.approx(1 / gamma, rel=1e-9)


def test_skogestad_postlethwaite_example_9_3():
    """G = 200/((10s+1)(0.05s+1)^2), W1 = (s+2)/s: gamma_min ~ 2.34 (S&P, Multivariable Feedback
    Control, 2nd ed., Example 9.3); the weight's integrator ends up in K."""
    G = control.tf(200, [10, 1]) * control.tf(1, [0.05, 1]) ** 2
    W1 = control.tf([1, 2], [1, 0])
    K, CL, gamma, info = ncfsyn(G, W1)
    assert info["gamma_min"] == pytest.approx(2.34, abs=0.005)
    assert np.max(np.linalg.eigvals(CL.A).real) < 0
    assert np.any(np.abs(np.linalg.eigvals(control.ss(K).A)) < 1e-8)        # the integrator
    assert ncfmargin(info["Gs"], info["Ks"]) == pytest.approx(1 / gamma, rel=1e-9)
    # a larger factor: more margin lost, still stable and within its own bound
    K2, CL2, gamma2, info2 = ncfsyn(G, W1, factor=2.0)
    assert gamma2 <= 2.0 * info2["gamma_min"] * (1 + 1e-6) and gamma2 > gamma


def test_ncfmargin_closed_form():
    """G = 1/(s+1), unity negative feedback: b = 1/sqrt(2) (classical result for this loop)."""
    G = control.tf(1, [1, 1])
    assert ncfmargin(G, 1.0, sign=-1) == pytest.approx(1 / np.sqrt(2), rel=1e-6)
    assert ncfmargin(G, -1.0) == pytest.approx(1 / np.sqrt(2), rel=1e-6)
    assert ncfmargin(control.tf(1, [1, -1]), 0.5, sign=-1) == 0.0          # unstable loop


@pytest.mark.parametrize("kwargs,match", [
    ({"W1": np.ones((2, 3))}, "W1 must be square"),
    ({"W2": np.eye(2)}, "W2 must be square and 3x3"),
    ({"factor": 1.0}, "factor must be > 1"),
])
def test_bad_weights_and_factor(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ncfsyn(control.ss(A, B, C, D), **kwargs)


def test_discrete_plant_rejected():
    with pytest.raises(ValueError, match="discrete-time"):
        ncfsyn(control.ss(A * 0.01 + np.eye(6), B, C, D, 0.01))


def test_undetectable_plant_rejected():
    Au = np.diag([1.0, -2.0])
    with pytest.raises(ValueError, match="not detectable"):
        ncfsyn(control.ss(Au, [[1.0], [1.0]], [[0.0, 1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="not stabilisable"):
        ncfsyn(control.ss(Au, [[0.0], [1.0]], [[1.0, 1.0]], [[0.0]]))
