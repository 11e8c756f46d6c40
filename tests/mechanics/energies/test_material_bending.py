"""Material bending energy: exact gradient/Hessian (finite differences), invariances, isotropy.

Finite-difference convention: the energy at a perturbed stencil uses the reference frames
time-parallel-transported from the base configuration onto the perturbed tangents, exactly as
the implicit solver evaluates it within a step.
"""

import numpy as np
import pytest
from stencils import (
    EDGES,
    PAIRS,
    fd_gradient_hessian,
    pack,
    random_polyline,
    random_stencil,
    rel,
    unit,
    unpack,
)

from gridshell.mechanics.energies.frames import (
    curvature_binormal,
    edge_tangents,
    initial_frames,
    transport_frames,
)
from gridshell.mechanics.energies.material_bending import material_bend_batch, material_bend_element

TRIPLETS = np.array([[0, 1, 2]])


def transported_frames(base, q):
    """Stencil of q with the base frames time-transported onto its tangents."""
    X, theta = unpack(q)
    A1, A2 = transport_frames(
        base["A1"], base["A2"], edge_tangents(base["X"], EDGES), edge_tangents(X, EDGES)
    )
    return X, theta, A1, A2


def bend_energy(base, q, p):
    X, theta, A1, A2 = transported_frames(base, q)
    return material_bend_element(
        X[0],
        X[1],
        X[2],
        theta[0],
        theta[1],
        A1[0],
        A2[0],
        A1[1],
        A2[1],
        p["lv"],
        p["EI1"],
        p["EI2"],
        p["k1"],
        p["k2"],
    )[0]


CASES = [  # turning angle, EI1, EI2, rest curvatures
    (0.05, 1.0, 1.0, 0.0, 0.0),
    (0.05, 1.0, 3.0, 0.02, -0.03),
    (0.5, 2.0, 0.7, 0.3, -0.2),
    (1.0, 1.0, 2.5, -0.5, 0.4),
    (1.5, 0.4, 1.1, 1.0, 0.6),
    (2.0, 1.3, 0.5, -0.8, -1.2),
]


@pytest.mark.parametrize("case", CASES)
def test_gradient_and_hessian_match_finite_differences(case):
    phi, EI1, EI2, k1, k2 = case
    rng = np.random.default_rng(int(phi * 1000) + 17)
    base = random_stencil(rng, phi)
    p = dict(lv=rng.uniform(0.5, 1.5), EI1=EI1, EI2=EI2, k1=k1, k2=k2)
    X, theta = base["X"], base["theta"]
    A1, A2 = base["A1"], base["A2"]
    _, g, H = material_bend_element(
        X[0], X[1], X[2], theta[0], theta[1], A1[0], A2[0], A1[1], A2[1], p["lv"], EI1, EI2, k1, k2
    )
    g_fd, H_fd = fd_gradient_hessian(lambda q: bend_energy(base, q, p), pack(X, theta))
    assert rel(g_fd, g) < 1e-6
    assert rel(H_fd, H) < 1e-6
    np.testing.assert_array_equal(H, H.T)


def test_finite_difference_check_detects_a_wrong_frame_convention():
    """Re-projecting the old frames instead of transporting them agrees to first order only:
    the Hessian check must fail."""
    rng = np.random.default_rng(3)
    base = random_stencil(rng, 1.0)
    p = dict(lv=1.0, EI1=1.0, EI2=2.0, k1=0.1, k2=0.2)
    X, theta, A1, A2 = base["X"], base["theta"], base["A1"], base["A2"]
    _, g, H = material_bend_element(
        X[0],
        X[1],
        X[2],
        theta[0],
        theta[1],
        A1[0],
        A2[0],
        A1[1],
        A2[1],
        p["lv"],
        1.0,
        2.0,
        0.1,
        0.2,
    )

    def frozen_frames(q):  # frames re-projected instead of transported
        Xq, th = unpack(q)
        T = edge_tangents(Xq, EDGES)
        B1 = np.array([unit(a - (a @ t) * t) for a, t in zip(A1, T, strict=True)])
        B2 = np.cross(T, B1)
        return material_bend_element(
            Xq[0],
            Xq[1],
            Xq[2],
            th[0],
            th[1],
            B1[0],
            B2[0],
            B1[1],
            B2[1],
            p["lv"],
            1.0,
            2.0,
            0.1,
            0.2,
        )[0]

    g_fd, H_fd = fd_gradient_hessian(frozen_frames, pack(X, theta))
    assert rel(g_fd, g) < 1e-6
    assert rel(H_fd, H) > 1e-3


def test_isotropic_untwisted_rod_reduces_to_centreline_bending():
    """EI1 = EI2, space-parallel frames, theta = 0: E = 1/2 EI |kb|^2 / lv, dE/dtheta = 0 and the
    position gradient equals that of the centreline-only energy."""
    rng = np.random.default_rng(11)
    EI, lv = 1.7, 0.9
    for phi in (0.05, 0.7, 2.0):
        X = random_stencil(rng, phi)["X"]
        A1, A2 = initial_frames(X, EDGES, PAIRS, rng.normal(size=3))
        E, g, _ = material_bend_element(
            X[0], X[1], X[2], 0.0, 0.0, A1[0], A2[0], A1[1], A2[1], lv, EI, EI, 0.0, 0.0
        )

        def centreline(q):
            Xq, _ = unpack(q)
            kb = curvature_binormal(Xq[1] - Xq[0], Xq[2] - Xq[1])
            return 0.5 * EI * (kb @ kb) / lv

        q = pack(X, np.zeros(2))
        assert pytest.approx(centreline(q), rel=1e-13) == E
        assert abs(g[3]) < 1e-12 * np.abs(g).max() and abs(g[7]) < 1e-12 * np.abs(g).max()
        g_fd, _ = fd_gradient_hessian(centreline, q)
        assert rel(g_fd, g) < 1e-8


def test_twisted_frames_break_the_centreline_reduction():
    rng = np.random.default_rng(5)
    X = random_stencil(rng, 1.0)["X"]
    A1, A2 = initial_frames(X, EDGES, PAIRS, np.array([0.0, 0.0, 1.0]))
    E, g, _ = material_bend_element(
        X[0], X[1], X[2], 0.0, 0.4, A1[0], A2[0], A1[1], A2[1], 1.0, 1.0, 1.0, 0.0, 0.0
    )
    kb = curvature_binormal(X[1] - X[0], X[2] - X[1])
    assert pytest.approx(0.5 * (kb @ kb) * np.cos(0.2) ** 2, rel=1e-12) == E
    assert abs(g[7]) > 1e-3


def _rotation(rng):
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def test_invariant_under_rigid_motions():
    rng = np.random.default_rng(23)
    base = random_stencil(rng, 1.3)
    X, theta, A1, A2 = base["X"], base["theta"], base["A1"], base["A2"]
    args = (0.8, 1.0, 2.0, 0.3, -0.4)
    E, g, H = material_bend_element(
        X[0], X[1], X[2], theta[0], theta[1], A1[0], A2[0], A1[1], A2[1], *args
    )
    R = _rotation(rng)
    shift = rng.normal(size=3)
    Xr, A1r, A2r = X @ R.T + shift, A1 @ R.T, A2 @ R.T
    Er, gr, Hr = material_bend_element(
        Xr[0], Xr[1], Xr[2], theta[0], theta[1], A1r[0], A2r[0], A1r[1], A2r[1], *args
    )
    Q = np.zeros((11, 11))  # acts on [x0, theta0, x1, theta1, x2]
    for s in (0, 4, 8):
        Q[s : s + 3, s : s + 3] = R
    Q[3, 3] = Q[7, 7] = 1.0
    assert Er == pytest.approx(E, rel=1e-12)
    np.testing.assert_allclose(gr, Q @ g, atol=1e-12 * np.abs(g).max())
    np.testing.assert_allclose(Hr, Q @ H @ Q.T, atol=1e-12 * np.abs(H).max())


def test_batch_matches_elements():
    rng = np.random.default_rng(2)
    n_nodes = 9
    X, edges, pairs, triplets = random_polyline(rng, n_nodes)
    A1, A2 = initial_frames(X, edges, pairs, np.array([0.0, 0.0, 1.0]))
    theta = rng.uniform(-1, 1, n_nodes - 1)
    s = len(pairs)
    voronoi = rng.uniform(0.5, 1.5, s)
    EI1, EI2 = rng.uniform(0.5, 2.0, s), rng.uniform(0.5, 2.0, s)
    kbar = rng.normal(size=(s, 2))
    E, G, H = material_bend_batch(X, theta, triplets, pairs, A1, A2, voronoi, EI1, EI2, kbar, True)
    total = 0.0
    for k, (a, b, c) in enumerate(triplets):
        i, j = pairs[k]
        e, g, h = material_bend_element(
            X[a],
            X[b],
            X[c],
            theta[i],
            theta[j],
            A1[i],
            A2[i],
            A1[j],
            A2[j],
            voronoi[k],
            EI1[k],
            EI2[k],
            kbar[k, 0],
            kbar[k, 1],
        )
        total += e
        np.testing.assert_array_equal(G[k], g)
        np.testing.assert_array_equal(H[k], h)
    assert pytest.approx(total, rel=1e-14) == E
    E2, G2, H2 = material_bend_batch(
        X, theta, triplets, pairs, A1, A2, voronoi, 1.5, 0.5, kbar, False
    )
    assert H2.shape == (0, 11, 11)
    E3, G3, _ = material_bend_batch(
        X, theta, triplets, pairs, A1, A2, voronoi, np.full(s, 1.5), np.full(s, 0.5), kbar, True
    )
    assert E2 == E3
    np.testing.assert_array_equal(G2, G3)
