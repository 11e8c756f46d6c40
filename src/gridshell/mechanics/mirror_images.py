"""How a mirror acts on a rod network: which node each node's mirror image is, and which element
(edge or bending stencil) each element's image is. The symmetry group of a network
(:mod:`gridshell.mechanics.symmetry`) and its element orbits (:mod:`gridshell.mechanics.orbits`)
are built from these maps. Positions in m.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from gridshell.mechanics.network import RodNetwork


def _value_classes(values: np.ndarray, tol: float) -> np.ndarray:
    """Class of each value: sorted values chained by gaps <= ``tol`` share one, so any two
    values within ``tol`` of each other are in the same class."""
    order = np.argsort(values, kind="stable")
    classes = np.empty(len(values), dtype=np.int64)
    classes[order] = np.concatenate([[0], np.cumsum(np.diff(values[order]) > tol)])
    return classes


@njit(cache=True)
def _matching_nodes(classes, rows, count, sorted_keys, order, rest, g, tol):
    """(found, perm) of :func:`node_matcher`'s ``match``: the key of node i's image has the
    classes ``classes[rows]`` of its coordinates; the images' keys are the nodes' (unique)
    keys permuted exactly when g maps nodes to nodes, and then perm[i] is the node whose key is
    that of i's image; found when it is and every image lies within ``tol`` of its node."""
    n = rest.shape[0]
    perm = np.empty(n, np.int64)
    taken = np.zeros(n, np.bool_)
    for i in range(n):
        key = (classes[rows[0], i] * count + classes[rows[1], i]) * count + classes[rows[2], i]
        slot = np.searchsorted(sorted_keys, key)
        if slot >= n or sorted_keys[slot] != key or taken[slot]:
            return False, perm
        taken[slot] = True
        perm[i] = order[slot]
    for i in range(n):
        squared = 0.0
        for a in range(3):
            image = g[a, 0] * rest[i, 0] + g[a, 1] * rest[i, 1] + g[a, 2] * rest[i, 2]
            squared += (rest[perm[i], a] - image) ** 2
        if not math.sqrt(squared) <= tol:
            return False, perm
    return True, perm


def node_matcher(rest: np.ndarray, tol: float) -> Callable[[np.ndarray], np.ndarray | None]:
    """A function of a signed permutation matrix g: perm[n] = node within ``tol`` of g (rest
    position of n), or None where g does not map nodes to nodes.

    A mirror image's coordinates are (exactly) node coordinates or their negatives, so nodes
    are matched by the classes (:func:`_value_classes`) of their signed coordinates: a node
    within ``tol`` of an image has its classes. Where two nodes share their classes (coincident
    or nearly coincident nodes) a KD-tree finds the nearest node instead. The classes are found
    once, for every g asked about.
    """
    n = len(rest)
    classes = _value_classes(np.concatenate([rest.T, -rest.T]).ravel(), tol).reshape(6, n)
    count = int(classes.max(initial=0)) + 1

    def keys(rows: np.ndarray) -> np.ndarray:  # classes of three signed coordinates, one int
        return (classes[rows[0]] * count + classes[rows[1]]) * count + classes[rows[2]]

    own = keys(np.arange(3))
    order = np.argsort(own, kind="stable")
    sorted_keys = own[order]
    if count**3 >= np.iinfo(np.int64).max or np.any(sorted_keys[1:] == sorted_keys[:-1]):
        tree = cKDTree(rest)

        def nearest(g: np.ndarray) -> np.ndarray | None:
            dist, perm = tree.query(rest @ g.T)
            one_to_one = np.bincount(perm, minlength=n).max(initial=0) <= 1
            return perm if one_to_one and dist.max(initial=0) <= tol else None

        return nearest

    def match(g: np.ndarray) -> np.ndarray | None:
        source = np.argmax(np.abs(g), axis=1)  # image coordinate a is g[a, source[a]] * x[source]
        rows = source + 3 * (g[np.arange(3), source] < 0)
        found, perm = _matching_nodes(classes, rows, count, sorted_keys, order, rest, g, tol)
        return perm if found else None

    return match


@njit(cache=True)
def _element_key(first, middle, last, n_nodes):
    """An integer per element, the same for the element and its reverse: its end nodes ordered,
    its middle node (0 for an edge) kept."""
    return (min(first, last) * n_nodes + max(first, last)) * n_nodes + middle


@njit(cache=True)
def _element_index(rows, n_nodes):
    """(order, sorted keys) of the elements with node ``rows`` (k, 2 or 3): their
    :func:`_element_key`, stably sorted (the first of equal elements comes first)."""
    k, width = rows.shape
    has_middle = width == 3
    own = np.empty(k, np.int64)
    for e in range(k):
        mid = rows[e, 1] if has_middle else 0
        own[e] = _element_key(rows[e, 0], mid, rows[e, width - 1], n_nodes)
    order = np.argsort(own, kind="mergesort")
    return order, own[order]


@njit(cache=True)
def _images(rows, perms, n_nodes, order, keys):
    k, width = rows.shape
    has_middle = width == 3
    out = np.full((perms.shape[0], k), -1, np.int64)
    for g in range(perms.shape[0]):
        perm = perms[g]
        for e in range(k):
            mid = perm[rows[e, 1]] if has_middle else 0
            key = _element_key(perm[rows[e, 0]], mid, perm[rows[e, width - 1]], n_nodes)
            slot = np.searchsorted(keys, key)
            if slot < k and keys[slot] == key:
                out[g, e] = order[slot]
    return out


def element_images(network: RodNetwork, family: str, perms: np.ndarray) -> np.ndarray:
    """The image of every element of ``family`` ("edges" or "stencils": node rows ordered
    along a rod) under each node permutation of ``perms`` (G, N): its index in that family,
    an element and its reverse being one, or -1 where the image is no element; (G, k). The
    elements' sorted keys are found once per network."""
    rows = getattr(network, family)
    index = network.derived(
        ("element_index", family), lambda net: _element_index(rows, net.n_nodes)
    )
    return _images(rows, perms, network.n_nodes, *index)
