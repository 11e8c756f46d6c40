"""Shared helpers of the full-model kernel tests: random bent stencils with frames, packing of
the 11 stencil DOFs [x0, theta0, x1, theta1, x2], and Richardson finite differences."""

import numpy as np

from gridshell.mechanics.energies.frames import edge_tangents, reference_twist

EDGES = np.array([[0, 1], [1, 2]])
PAIRS = np.array([[0, 1]])


def unit(v):
    return v / np.linalg.norm(v)


def random_stencil(rng, phi):
    """Bent stencil (turning angle phi) with random frames, twist angles and reference twist.

    The reference twist ``m`` is the measured one plus a random multiple of 2 pi, as it is
    after an incremental history.
    """
    t0 = unit(rng.normal(size=3))
    axis = unit(np.cross(t0, rng.normal(size=3)))
    t1 = np.cos(phi) * t0 + np.sin(phi) * np.cross(axis, t0)
    X = np.empty((3, 3))
    X[0] = rng.normal(size=3)
    X[1] = X[0] + rng.uniform(0.6, 1.4) * t0
    X[2] = X[1] + rng.uniform(0.6, 1.4) * t1
    T = edge_tangents(X, EDGES)
    A1 = np.array([unit(np.cross(t, rng.normal(size=3))) for t in T])
    A2 = np.cross(T, A1)
    m = reference_twist(A1, T, PAIRS, np.zeros(1))[0] + 2 * np.pi * rng.integers(-1, 2)
    return dict(X=X, theta=rng.uniform(-3.0, 3.0, 2), A1=A1, A2=A2, m=m)


def random_polyline(rng, n_nodes):
    """A random rod of ``n_nodes`` nodes: positions, edges, edge pairs and node triplets."""
    X = np.cumsum(rng.normal(size=(n_nodes, 3)), axis=0)
    nodes = np.arange(n_nodes)
    edges = np.stack([nodes[:-1], nodes[1:]], axis=1)
    pairs = np.stack([nodes[:-2], nodes[1:-1]], axis=1)
    triplets = np.stack([nodes[:-2], nodes[1:-1], nodes[2:]], axis=1)
    return X, edges, pairs, triplets


def pack(X, theta):
    return np.concatenate([X[0], theta[:1], X[1], theta[1:], X[2]])


def unpack(q):
    return np.stack([q[0:3], q[4:7], q[8:11]]), np.array([q[3], q[7]])


def fd_gradient_hessian(f, q, h=1e-3):
    """Richardson-extrapolated central differences (error O(h^4)) of a scalar f."""
    n = len(q)
    eye = np.eye(n)

    def grad(h):
        return np.array([(f(q + h * eye[i]) - f(q - h * eye[i])) / (2 * h) for i in range(n)])

    def hess(h):
        H = np.empty((n, n))
        for i in range(n):
            for j in range(i, n):
                di, dj = h * eye[i], h * eye[j]
                H[i, j] = H[j, i] = (
                    f(q + di + dj) - f(q + di - dj) - f(q - di + dj) + f(q - di - dj)
                ) / (4 * h * h)
        return H

    return (4 * grad(h) - grad(2 * h)) / 3, (4 * hess(h) - hess(2 * h)) / 3


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)
