"""Thinning of full-resolution histories for figures: the node span of a road window and the
min/max envelope of a whole run (numpy only, shared by the result objects and the figures)."""
from __future__ import annotations

import numpy as np

__all__ = ["ENVELOPE_BINS", "node_span", "envelope"]

ENVELOPE_BINS = 6000
"""Bins of the min/max force envelope of whole-run figures (a 5 km run has millions of
nodes; the envelope keeps every dip to zero visible)."""


def node_span(x, xlim):
    """The slice of the nodes whose positions ``x`` [m] (ascending) cover ``xlim`` [m], one
    node beyond each end (all nodes when ``xlim`` is None)."""
    if xlim is None:
        return slice(None)
    k0, k1 = np.searchsorted(x, [xlim[0], xlim[1]])
    return slice(max(k0 - 1, 0), min(k1 + 1, x.size))


def envelope(x, y, bins=ENVELOPE_BINS):
    """A min/max envelope of ``y(x)`` over ``bins`` equal spans of ``x`` [same units]: two
    points per bin (the minimum and the maximum, in their order) and both ends, so that no dip
    or peak is lost; short histories (at most ``2 bins`` points) are returned whole."""
    x = np.asarray(x)
    y = np.asarray(y)
    if x.size <= 2 * bins:
        return x, y
    edges = np.linspace(x[0], x[-1], bins + 1)
    idx = np.searchsorted(x, edges[1:-1])
    starts = np.concatenate(([0], idx))
    ends = np.concatenate((idx, [x.size]))
    keep = starts < ends
    starts, ends = starts[keep], ends[keep]
    imin = np.array([s + int(np.argmin(y[s:e])) for s, e in zip(starts, ends)])
    imax = np.array([s + int(np.argmax(y[s:e])) for s, e in zip(starts, ends)])
    k = np.sort(np.unique(np.concatenate((imin, imax, [0, x.size - 1]))))
    return x[k], y[k]
