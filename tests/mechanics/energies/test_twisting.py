"""Twisting energy: exact gradient/Hessian (finite differences), invariances, batch kernel.

Finite-difference convention: at a perturbed stencil the reference frames are the base frames
time-parallel-transported onto the perturbed tangents and the reference twist is updated
incrementally from its base value, exactly as the implicit solver does within a step.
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
    unpack,
)

from gridshell.mechanics.energies.frames import (
    curvature_binormal,
    edge_tangents,
    initial_frames,
    reference_twist,
    transport_frames,
)
from gridshell.mechanics.energies.material_bending import material_bend_element
from gridshell.mechanics.energies.twisting import twist_batch, twist_element


def transported(base, q):
    """Stencil of q with transported frames and the incrementally updated reference twist."""
    X, theta = unpack(q)
    T = edge_tangents(X, EDGES)
    A1, A2 = transport_frames(base["A1"], base["A2"], edge_tangents(base["X"], EDGES), T)
    m = reference_twist(A1, T, PAIRS, np.array([base["m"]]))[0]
    return X, theta, A1, A2, m


def twist_energy(base, q, p):
    X, theta, _, _, m = transported(base, q)
    return twist_element(X[0], X[1], X[2], theta[0], theta[1], m, p["lv"], p["GJ"], p["tau"])[0]


def rod_energy(base, q, p):
    """Material bending plus twisting of the stencil: the full DER model."""
    X, theta, A1, A2, _ = transported(base, q)
    bend = material_bend_element(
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
    return bend + twist_energy(base, q, p)


@pytest.mark.parametrize("phi", [0.05, 0.5, 1.0, 1.5, 2.0])
def test_gradient_and_hessian_match_finite_differences(phi):
    rng = np.random.default_rng(int(phi * 1000) + 5)
    base = random_stencil(rng, phi)
    p = dict(lv=rng.uniform(0.5, 1.5), GJ=rng.uniform(0.5, 2.0), tau=rng.uniform(-1.0, 1.0))
    X, theta = base["X"], base["theta"]
    _, g, H = twist_element(
        X[0], X[1], X[2], theta[0], theta[1], base["m"], p["lv"], p["GJ"], p["tau"]
    )
    g_fd, H_fd = fd_gradient_hessian(lambda q: twist_energy(base, q, p), pack(X, theta))
    assert rel(g_fd, g) < 1e-6
    assert rel(H_fd, H) < 1e-6
    np.testing.assert_array_equal(H, H.T)


@pytest.mark.parametrize("phi", [0.05, 1.2, 2.0])
def test_full_rod_stencil_matches_finite_differences(phi):
    """Anisotropic bending with rest curvature plus twisting with rest twist."""
    rng = np.random.default_rng(int(phi * 1000) + 99)
    base = random_stencil(rng, phi)
    p = dict(lv=rng.uniform(0.5, 1.5), GJ=0.8, tau=0.3, EI1=1.0, EI2=2.7, k1=0.4, k2=-0.6)
    X, theta, A1, A2 = base["X"], base["theta"], base["A1"], base["A2"]
    _, gb, Hb = material_bend_element(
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
        2.7,
        0.4,
        -0.6,
    )
    _, gt, Ht = twist_element(X[0], X[1], X[2], theta[0], theta[1], base["m"], p["lv"], 0.8, 0.3)
    g_fd, H_fd = fd_gradient_hessian(lambda q: rod_energy(base, q, p), pack(X, theta))
    assert rel(g_fd, gb + gt) < 1e-6
    assert rel(H_fd, Hb + Ht) < 1e-6


def test_reference_twist_gradient_is_half_binormal_over_length():
    """With transported frames dm/de0 = kb / (2 |e0|), dm/de1 = kb / (2 |e1|), dm/dtheta = 0."""
    rng = np.random.default_rng(4)
    base = random_stencil(rng, 0.9)
    X = base["X"]
    e0, e1 = X[1] - X[0], X[2] - X[1]
    kb = curvature_binormal(e0, e1)
    g0, g1 = kb / (2 * np.linalg.norm(e0)), kb / (2 * np.linalg.norm(e1))
    expected = np.concatenate([-g0, [0.0], g0 - g1, [0.0], g1])
    m_fd, _ = fd_gradient_hessian(lambda q: transported(base, q)[4], pack(X, base["theta"]))
    np.testing.assert_allclose(m_fd, expected, atol=1e-9)


def test_invariant_under_rigid_motions():
    rng = np.random.default_rng(31)
    base = random_stencil(rng, 1.4)
    X, theta, m = base["X"], base["theta"], base["m"]
    E, g, H = twist_element(X[0], X[1], X[2], theta[0], theta[1], m, 0.9, 1.2, 0.2)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R = Q if np.linalg.det(Q) > 0 else -Q
    Xr = X @ R.T + rng.normal(size=3)
    Er, gr, Hr = twist_element(Xr[0], Xr[1], Xr[2], theta[0], theta[1], m, 0.9, 1.2, 0.2)
    P = np.zeros((11, 11))
    for s in (0, 4, 8):
        P[s : s + 3, s : s + 3] = R
    P[3, 3] = P[7, 7] = 1.0
    assert Er == pytest.approx(E, rel=1e-13)
    np.testing.assert_allclose(gr, P @ g, atol=1e-12 * np.abs(g).max())
    np.testing.assert_allclose(Hr, P @ H @ P.T, atol=1e-12 * np.abs(H).max())
    # a rigidly rotated stencil with rigidly rotated frames has the same reference twist
    A1r = base["A1"] @ R.T
    assert reference_twist(A1r, edge_tangents(Xr, EDGES), PAIRS, np.array([m]))[0] == pytest.approx(
        m, abs=1e-12
    )


def test_batch_matches_elements():
    rng = np.random.default_rng(8)
    n_nodes = 9
    X, edges, pairs, triplets = random_polyline(rng, n_nodes)
    A1, _ = initial_frames(X, edges, pairs, np.array([0.0, 0.0, 1.0]))
    s = len(pairs)
    theta = rng.uniform(-1, 1, n_nodes - 1)
    ref = reference_twist(A1, edge_tangents(X, edges), pairs, np.zeros(s)) + rng.normal(size=s)
    voronoi = rng.uniform(0.5, 1.5, s)
    GJ = rng.uniform(0.5, 2.0, s)
    tau = rng.normal(size=s)
    E, G, H = twist_batch(X, theta, triplets, pairs, ref, voronoi, GJ, tau, True)
    total = 0.0
    for k, (a, b, c) in enumerate(triplets):
        i, j = pairs[k]
        e, g, h = twist_element(
            X[a], X[b], X[c], theta[i], theta[j], ref[k], voronoi[k], GJ[k], tau[k]
        )
        total += e
        np.testing.assert_array_equal(G[k], g)
        np.testing.assert_array_equal(H[k], h)
    assert pytest.approx(total, rel=1e-14) == E
    E2, G2, H2 = twist_batch(X, theta, triplets, pairs, ref, voronoi, 0.7, tau, False)
    assert H2.shape == (0, 11, 11)
    E3, G3, _ = twist_batch(X, theta, triplets, pairs, ref, voronoi, np.full(s, 0.7), tau, True)
    assert E2 == E3
    np.testing.assert_array_equal(G2, G3)
