"""Stability certificate of an equilibrium: is the free-DOF Hessian positive definite?

An equilibrium is stable when the Hessian of the potential energy on the free DOFs is positive
definite. The test is a Cholesky factorisation (banded or dense LAPACK; it succeeds exactly when
H is positive definite) or, for a sparse matrix, an LDL^T factorisation without pivoting (all
pivots positive <=> positive definite; see :func:`gridshell.solvers.linalg.factor_symmetric`),
as cheap as one Newton iteration. The smallest eigenvalue (N/m) is computed on request: dense up to
``DENSE_LIMIT`` DOFs, ARPACK in shift-invert mode above.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import issparse
from scipy.sparse.linalg import ArpackNoConvergence, eigsh

from gridshell.solvers.banded import SymmetricBand
from gridshell.solvers.linalg import factor_symmetric

DENSE_LIMIT = 6000


@dataclass(frozen=True)
class StabilityCertificate:
    stable: bool
    method: str
    min_eigenvalue: float | None = None


#: The certificate of a run that did not converge: its last state is no equilibrium, so it is
#: never called stable.
NOT_AN_EQUILIBRIUM = StabilityCertificate(False, "not certified: the solve did not converge")


def _smallest_eigenvalue(hessian) -> float:
    n = hessian.shape[0]
    if n <= DENSE_LIMIT:
        dense = hessian.toarray() if hasattr(hessian, "toarray") else hessian
        return float(np.linalg.eigvalsh(dense)[0])
    if isinstance(hessian, SymmetricBand):
        hessian = hessian.tocsc()
    try:
        value = eigsh(
            hessian,
            k=1,
            sigma=-1e-8 * abs(hessian.diagonal()).max(),
            which="LM",
            return_eigenvectors=False,
        )
    except (ArpackNoConvergence, RuntimeError):
        return float("-inf")
    return float(value[0])


def certify(hessian, smallest_eigenvalue: bool = False) -> StabilityCertificate:
    """Stability of an equilibrium from its free-DOF Hessian (dense, banded or sparse)."""
    if hessian.shape[0] == 0:
        return StabilityCertificate(True, "no free DOFs", None)
    _, definite = factor_symmetric(hessian)
    if issparse(hessian):
        method = (
            "sparse LDL^T: all pivots positive"
            if definite
            else "sparse LDL^T: a pivot <= 0, Hessian not positive definite"
        )
    else:
        storage = "banded" if isinstance(hessian, SymmetricBand) else "dense"
        method = (
            f"{storage} Cholesky: succeeded, Hessian positive definite"
            if definite
            else f"{storage} Cholesky: failed, Hessian not positive definite"
        )
    lam = _smallest_eigenvalue(hessian) if smallest_eigenvalue else None
    return StabilityCertificate(definite, method, lam)
