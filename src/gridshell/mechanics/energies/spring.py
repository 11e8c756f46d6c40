"""Linear spring joining two nodes of different rods at a crossing (paper section 3.2).

For a pair of nodes x0, x1 with rest distance d̄ [m] and spring constant k_s [N]:

    E = 1/2 k |x1 - x0|^2,  k = k_s / max(d̄, ZERO_REST_LENGTH)     [J], k in N/m
    dE/dx0 = -k (x1 - x0),  dE/dx1 = k (x1 - x0)                    [N]
    d2E/dx2 = k [[I, -I], [-I, I]]                                   [N/m]

The paper prints E = 1/2 k_s |x - x'|^2 / |x̄ - x̄'| with k_s given as a multiple of EI and
d̄ replaced by 1e-6 m when the two nodes coincide at rest. Read literally the units do not
close (EI is N m^2); our reading: k_s is a force, k_s = c EI / (1 m)^2 for "k_s = c EI", i.e.
the numerical value of c EI in SI units taken in N, so that k is a stiffness in N/m and E is in
J. The spring pulls the nodes together (zero rest length) whatever d̄ is. Element DOF order is
[x0 (3), x1 (3)].
"""

import numpy as np

ZERO_REST_LENGTH = 1e-6
"""Denominator (m) used for a pair whose nodes coincide at rest."""


def spring_constants(k_s: float, rest_distances: np.ndarray) -> np.ndarray:
    """Stiffness k (N/m) of each pair: ``k_s`` (N) over its rest distance (m), floored at 1e-6 m."""
    return k_s / np.maximum(np.asarray(rest_distances, dtype=float), ZERO_REST_LENGTH)


def spring_batch(X: np.ndarray, pairs: np.ndarray, stiffness: np.ndarray, want_hessian: bool):
    """Springs of all pairs: (total energy [J], grads (c, 6) [N], hessians (c, 6, 6) [N/m]).

    X: (N, 3) node positions [m]; pairs: (c, 2) node indices; stiffness: (c,) [N/m]. Row k of
    grads/hessians is ordered [x_pairs[k,0], x_pairs[k,1]]; with ``want_hessian=False``
    hessians has shape (0, 6, 6).
    """
    k = np.asarray(stiffness, dtype=float)
    d = X[pairs[:, 1]] - X[pairs[:, 0]]
    energy = 0.5 * float(np.sum(k * np.einsum("ij,ij->i", d, d)))
    grads = np.concatenate([-k[:, None] * d, k[:, None] * d], axis=1)
    if not want_hessian:
        return energy, grads, np.zeros((0, 6, 6))
    unit = np.kron(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.eye(3))
    return energy, grads, k[:, None, None] * unit
