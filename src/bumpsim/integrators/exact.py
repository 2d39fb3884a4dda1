"""Exact (matrix-exponential) integration of any :class:`bumpsim.system.MechanicalSystem` with
unilateral point tyres and piecewise-linear suspension elements, at constant speed.

Between two switches the equations of motion

    M q'' + C(c) q' + K(c) q = F(t, c)

are linear with constant coefficients (``c`` the switch state: contact of each tyre, stop and
damper state of each element, as in :mod:`bumpsim.integrators.newmark`). The road is piecewise
linear in ``x`` and the speed ``V`` constant, so between two instants at which some tyre passes
a road sample the load of a tyre in contact, ``w_i = Kt_i Z_i + Ct_i V S_i``, is affine in
time; airborne it is ``-Fst_i``, on a stop the element adds the constant ``+-k c g``. With the
augmented state

    y = [q, q', w0_1..w0_nt, w1_1..w1_nt, 1],   w0_i' = w1_i,  w1_i' = 0,

the system is ``y' = Abar(c) y`` and a piece of length ``h`` is exactly
``y(h) = e^{Abar h} y(0)`` (the block-triangular exponential of Van Loan 1978, "Computing
integrals involving the matrix exponential", IEEE Trans. Autom. Control 23(3), with the affine
input as states). Pieces end wherever a tyre passes a road sample (and, for output, at every
grid instant); pieces longer than ``1 / (2 rho)`` (``rho`` the spectral radius of the
stiffest switch state) are split, so that the Taylor sum of the exponential converges to
round-off in :data:`~bumpsim.integrators._exact_kernel.TAYLOR_ORDER` terms. Propagators are
computed by the compiled loop itself when a (switch state, piece length) pair is met first, and
cached per vehicle (:class:`ExactModel`), across crossings.

Switches follow the rules of the Newmark kernel (lift-off when ``Fc <= 0``; re-contact when
the compression ``delta`` rises through zero once the tyre has cleared the road; before that a
grazing re-contact when the force it would exert rises through zero; stops when ``s - cb`` or
``s + cr`` changes sign, dampers when ``s'`` does), in their continuous form: the tyre counts
as cleared from the instant ``delta`` reaches zero (located like a switch) rather than at the
next step end. Inside a piece the solution is the Taylor polynomial of ``y`` about the piece
start, so every event function is a scalar polynomial there; an event function whose cubic
Hermite interpolant (values and rates at the piece ends) comes near its switching side is
sampled at 17 points and its first root refined by Illinois regula falsi to a bracket of
1e-13 s. The switch is placed at the bracket end past the root.

:func:`integrate` writes rows like the Newmark kernel (``simulate(..., method="exact")``);
:func:`crossing_metrics` marches only the road-sample pieces and accumulates the per-tyre
metrics of a study row inside the loop (no rows).
"""
from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
from scipy.linalg import expm

from . import _exact_kernel as _k
from .newmark import KernelOutput, _pack_roads, as_system

__all__ = ["integrate", "crossing_metrics", "ExactModel", "propagator", "augmented_matrix",
           "H_RHO", "H_QUANTUM"]

H_RHO = 0.5
"""Longest piece as a fraction of ``1 / rho`` [-] (``rho`` [1/s] the largest modulus of the
eigenvalues of the stiffest switch state)."""
H_QUANTUM = 1e-13
"""Piece lengths are rounded to this for the propagator cache [s]."""
MIN_USES = 3
"""A piece length met fewer times than this in a crossing, and not cached yet, is propagated
by its Taylor polynomial instead of getting a cached propagator [-]."""
CACHE_SLOTS = 64
"""Switch states whose propagators are kept at once, per vehicle [-]."""
MAX_MODELS = 8
"""Vehicles whose caches are kept at once in a process [-]."""
CANDIDATES = 64
"""Pieces kept at once whose force may hold an extreme inside (their polynomials are evaluated
at the end of the run if they still can matter) [-]."""


def augmented_matrix(system, contact=None, stops=None, dampers=None) -> np.ndarray:
    """The matrix ``Abar`` of ``y' = Abar y`` for one switch state (see the module docstring).

    Parameters
    ----------
    system : bumpsim.system.MechanicalSystem or a vehicle with ``.system()``
    contact : sequence of bool, optional
        Contact of each tyre (default all in contact).
    stops : sequence of int, optional
        Stop state of each element: 0 free, 1 bump stop, -1 rebound stop (default free).
    dampers : sequence of int, optional
        Damper state of each element: 0 compression, 1 extension (default compression).

    Returns
    -------
    ndarray, shape (2n + 2 nt + 1, 2n + 2 nt + 1)
        [1/s] on the rate rows, [1/kg, 1/(kg m^2)] on the load columns.
    """
    model = ExactModel.of(as_system(system))
    nt, ne = model.nt, model.ne
    c = np.ones(nt, dtype=np.bool_) if contact is None else np.asarray(contact, dtype=np.bool_)
    st = np.zeros(ne, dtype=np.int64) if stops is None else np.asarray(stops, dtype=np.int64)
    dm = np.zeros(ne, dtype=np.int64) if dampers is None else np.asarray(dampers,
                                                                          dtype=np.int64)
    return model.abar(c, st, dm)


def propagator(A, h) -> np.ndarray:
    """``e^{A h}`` by ``scipy.linalg.expm`` (Pade, scaling and squaring): the independent
    reference of the kernel's Taylor propagators. ``h`` [s]."""
    return expm(np.asarray(A) * float(h))


class ExactModel:
    """A :class:`~bumpsim.system.MechanicalSystem` in the arrays of the compiled loop, with the
    switch-state and propagator caches that persist across crossings of the vehicle.

    Use :meth:`of` to share one model per vehicle in a process.
    """

    _models = OrderedDict()

    @classmethod
    def of(cls, system):
        key = _fingerprint(system)
        m = cls._models.get(key)
        if m is None:
            m = cls(system)
            cls._models[key] = m
            while len(cls._models) > MAX_MODELS:
                cls._models.popitem(last=False)
        else:
            cls._models.move_to_end(key)
        return m

    def __init__(self, system):
        s = system
        n = s.n_dof
        tyres = s.tyres
        nt = len(tyres)
        els = s.elements
        ne = len(els)
        self.system = s
        self.n, self.nt, self.ne = n, nt, ne
        self.m = 2 * n + 2 * nt + 1
        self.Minv = np.ascontiguousarray(np.linalg.inv(s.mass))
        self.Kb = np.ascontiguousarray(s.stiffness)
        self.Cb = np.ascontiguousarray(s.damping)
        self.tdof = np.array([t.dof for t in tyres], dtype=np.int64)
        self.Kt = np.array([t.stiffness for t in tyres], dtype=float)
        self.Ct = np.array([t.damping for t in tyres], dtype=float)
        self.Fst = np.array([t.static_load for t in tyres], dtype=float)
        self.toff = np.array([t.offset for t in tyres], dtype=float)
        self.eg = np.array([e.g for e in els], dtype=float).reshape(ne, n)
        self.ekb = np.array([e.bump_stiffness if e.has_bump_stop else 0.0 for e in els])
        self.ecb = np.array([e.bump_clearance if e.has_bump_stop else 0.0 for e in els])
        self.ekr = np.array([e.rebound_stiffness if e.has_rebound_stop else 0.0 for e in els])
        self.ecr = np.array([e.rebound_clearance if e.has_rebound_stop else 0.0 for e in els])
        self.edc = np.array([e.damping_rebound - e.damping for e in els], dtype=float)
        self._elements = (self.eg, self.ecb, self.ekb, self.ecr, self.ekr, self.edc)
        # scratch
        m = self.m
        self._scratch = (np.zeros((n, n)), np.zeros((n, n)), np.zeros(n),
                         np.zeros((m, m)), np.zeros((m, m)), np.zeros(m), np.zeros(m))
        # switch-state cache
        self.keys = np.full(CACHE_SLOTS, -1, dtype=np.int64)
        self.meta = np.zeros(2, dtype=np.int64)
        self.Abar = np.zeros((CACHE_SLOTS, m, m))
        self.FK = np.zeros((CACHE_SLOTS, 2 * nt + 3 * ne, _k.TAYLOR_ORDER + 1, m))
        self.lengths = {}
        self._road_pieces = OrderedDict()
        self._alloc(16)
        self.rho = self._spectral_radius()
        self.h_max = H_RHO / self.rho

    # ------------------------------------------------------------------ caches
    def _alloc(self, nlen):
        m, n, nt = self.m, self.n, self.nt
        ng = _k.HL_X.size
        old = getattr(self, "have", None)
        have = np.zeros((CACHE_SLOTS, nlen), dtype=np.bool_)
        P = np.zeros((CACHE_SLOTS, nlen, 2 * n, m))
        I1 = np.zeros((CACHE_SLOTS, nlen, nt, m))
        GR = np.zeros((CACHE_SLOTS, nlen, ng, nt, m))
        if old is not None:
            k = old.shape[1]
            have[:, :k] = old
            P[:, :k] = self.P
            I1[:, :k] = self.I1
            GR[:, :k] = self.GR
        self.have, self.P, self.I1, self.GR = have, P, I1, GR

    def length_map(self, quanta, counts):
        """Cache index of each distinct piece length of a crossing (``quanta`` in units of
        H_QUANTUM, ``counts`` how many pieces have it); ``-1``: propagate by the Taylor
        polynomial (a length met fewer than MIN_USES times and not cached yet)."""
        idx = np.full(quanta.size, -1, dtype=np.int64)
        for k, (qq, cnt) in enumerate(zip(quanta.tolist(), counts.tolist())):
            i = self.lengths.get(qq)
            if i is None and cnt >= MIN_USES:
                i = len(self.lengths)
                self.lengths[qq] = i
            if i is not None:
                idx[k] = i
        if len(self.lengths) > self.have.shape[1]:
            self._alloc(max(2 * self.have.shape[1], len(self.lengths)))
        return idx

    def _state_arrays(self, c, st, dm):
        return (np.asarray(c, dtype=np.bool_), np.asarray(st, dtype=np.int64),
                np.asarray(dm, dtype=np.int64))

    def slot(self, c, st, dm):
        """Cache slot of a switch state (built if new)."""
        c, st, dm = self._state_arrays(c, st, dm)
        Ks, Cs, f, _, _, r, r2 = self._scratch
        return _k.find_slot(0, c, st, dm, self.keys, self.meta, self.have, self.Minv, self.Kb,
                            self.Cb, self.tdof, self.Kt, self.Ct, self.Fst, *self._elements,
                            self.Abar, self.FK, Ks, Cs, f, r, r2, self.n)

    def abar(self, c, st, dm):
        """A copy of ``Abar`` of one switch state."""
        return self.Abar[self.slot(c, st, dm)].copy()

    def _spectral_radius(self):
        """Largest eigenvalue modulus [1/s] over the stiffest states: all tyres in contact with
        every stop engaged and the dampers in extension, the linear state, all airborne."""
        nt, ne = self.nt, self.ne
        cands = [(np.ones(nt), np.zeros(ne), np.zeros(ne)),
                 (np.ones(nt), np.where(self.ekb > 0, 1, np.where(self.ekr > 0, -1, 0)),
                  (self.edc != 0).astype(int)),
                 (np.ones(nt), np.where(self.ekr > 0, -1, np.where(self.ekb > 0, 1, 0)),
                  (self.edc != 0).astype(int)),
                 (np.zeros(nt), np.zeros(ne), (self.edc != 0).astype(int))]
        rho = 0.0
        n = self.n
        for c, st, dm in cands:
            A = self.abar(c, st, dm)[:2 * n, :2 * n]
            rho = max(rho, float(np.max(np.abs(np.linalg.eigvals(A)))))
        # reset the cache so that slot 0 is free for the crossing's start state
        self.keys[:] = -1
        self.meta[:] = 0
        return rho

    # ------------------------------------------------------------------ the march
    def march(self, pieces, q0, *, rows=None, n_segments=0, event_capacity=256):
        """Run the compiled loop over ``pieces`` (:func:`_pieces`) from ``q0`` at rest.

        With ``rows`` (the grid size), returns the :class:`KernelOutput`; else the metrics
        arrays ``(acc, dseg, nlift)`` (see :func:`bumpsim.integrators._exact_kernel.march`).
        """
        n, nt, ne, m = self.n, self.nt, self.ne, self.m
        hlen, lidx, Zs, Sl, sid, grid_end, tb, RZ, RS, V = pieces
        y = np.zeros(m)
        y[:n] = q0
        c = np.ones(nt, dtype=np.bool_)
        armed = np.zeros(nt, dtype=np.bool_)
        s0 = self.eg @ np.asarray(q0, dtype=float) if ne else np.zeros(0)
        st = np.zeros(ne, dtype=np.int64)
        st[(self.ekb > 0) & (s0 > self.ecb)] = 1
        st[(self.ekr > 0) & (s0 < -self.ecr)] = -1
        dm = np.zeros(ne, dtype=np.int64)
        evtrig = np.zeros(nt + 3 * ne, dtype=np.bool_)
        frng = np.zeros((10, nt))
        cand = (np.zeros((CANDIDATES, m)), np.zeros((CANDIDATES, 2), dtype=np.int64),
                np.zeros((CANDIDATES, 3)))
        acc = np.zeros((nt, 6))
        acc[:, 4] = -np.inf
        acc[:, 5] = np.inf
        dseg = np.zeros((nt, max(int(n_segments), 1)))
        nlift = np.zeros(nt, dtype=np.int64)
        ist = np.zeros(8, dtype=np.int64)
        K = _k.TAYLOR_ORDER
        work = (y, np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros((K + 1, m)),
                np.zeros(K + 1), np.zeros(K + 1), np.zeros(2 * _k.N_SAMPLES + 2))
        Ks, Cs, f, T, T2, r, r2 = self._scratch
        cap = int(event_capacity) + _k.MAX_SWITCHES_PER_PIECE + 1
        nrows = (int(rows) if rows else 0)
        out = _row_arrays(nrows + cap if rows else 1, n, nt, ne)
        ev = (np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int8),
              np.empty(cap, dtype=np.int64))
        j = 0
        tag = (0,) * n
        while True:
            status = _k.march(j, hlen.size, hlen, lidx, Zs, Sl, sid, grid_end, tb, RZ, RS, V,
                              self.Minv, self.Kb, self.Cb, self.tdof, self.Kt, self.Ct,
                              self.Fst, *self._elements, self.keys, self.meta, self.Abar,
                              self.FK, self.have, self.P, self.I1, self.GR, _k.HL_X, _k.HL_W,
                              *work, Ks, Cs, f, T, T2, r, r2,
                              c, armed, st, dm, evtrig, frng, *cand, acc, dseg, nlift, ist,
                              bool(rows), *out, *ev, tag)
            if status == _k.DONE:
                break
            # out of room for switches: grow and resume at the piece the loop stopped at
            j = int(ist[3])
            cap *= 4
            out = _grow(out, nrows + cap)
            ev = _grow(ev, cap)
        self.last_counts = ist[4:8].copy()
        self.last_metrics = (acc, dseg, nlift)
        if not rows:
            return acc, dseg, nlift
        mrow, nev = int(ist[1]), int(ist[2])
        T_, Q, QD, QDD, ZR, SR, FC, CT, ES, SW = (a[:mrow] for a in out)
        ev_item, ev_kind, ev_row = (a[:nev] for a in ev)
        is_tyre = ev_item < nt
        is_el = ~is_tyre
        el_index = np.where(ev_item[is_el] < nt + 2 * ne, (ev_item[is_el] - nt) // 2,
                            ev_item[is_el] - nt - 2 * ne)
        return KernelOutput(t=T_, q=Q, qdot=QD, qddot=QDD, road=ZR, slope=SR, force=FC,
                            contact=CT, stop=ES, is_switch=SW,
                            event_axle=ev_item[is_tyre].astype(np.int8),
                            event_kind=ev_kind[is_tyre], event_row=ev_row[is_tyre],
                            element_index=el_index.astype(np.int64),
                            element_kind=ev_kind[is_el], element_row=ev_row[is_el])


def _fingerprint(s):
    parts = [s.mass.tobytes(), s.stiffness.tobytes(), s.damping.tobytes(), repr(s.tyres),
             repr(s.elements)]
    return hash(tuple(parts))


def _row_arrays(rows, n, nt, ne):
    return (np.empty(rows), np.empty((rows, n)), np.empty((rows, n)), np.empty((rows, n)),
            np.empty((rows, nt)), np.empty((rows, nt)), np.empty((rows, nt)),
            np.empty((rows, nt), dtype=np.int8), np.empty((rows, ne), dtype=np.int8),
            np.empty(rows, dtype=np.bool_))


def _grow(arrays, size):
    out = []
    for a in arrays:
        b = np.empty((size,) + a.shape[1:], dtype=a.dtype)
        k = min(a.shape[0], size)
        b[:k] = a[:k]
        out.append(b)
    return tuple(out)


# ----------------------------------------------------------------------------- the pieces
def _pieces(model, roads, V, x0, t_end, t_grid=None, edges=None):
    """Piece arrays of one crossing for :meth:`ExactModel.march`.

    ``roads`` per tyre ``(x, z)``; tyre ``i`` at ``x0 + V t - offset_i``. Boundaries: the
    instants at which each tyre passes a road sample or a D(%) segment edge (``edges`` [m],
    the same for every tyre), the grid instants (``t_grid``), then pieces longer than
    ``model.h_max`` split evenly (:func:`bumpsim.integrators._exact_kernel.build_pieces`).
    """
    nt = model.nt
    toff = model.toff
    rx, rz, rs, rlo, rhi = _pack_roads(roads)
    lists = [(rx[rlo[i]:rhi[i]] + toff[i] - x0) / V for i in range(nt)]
    grid = [False] * nt
    e = np.zeros(0) if edges is None else np.ascontiguousarray(edges, dtype=float)
    if e.size:
        lists += [(e + toff[i] - x0) / V for i in range(nt)]
        grid += [False] * nt
    if t_grid is not None:
        lists.append(np.asarray(t_grid, dtype=float))
        grid.append(True)
    packed = (rx, rz, rs, rlo, rhi)
    tb, isg, hq, loc, Zs, Sl, sid, qtab, qcnt = _merge(model, packed, lists, grid, t_end,
                                                        model.h_max, x0, V, e)
    local = model.length_map(qtab, qcnt)
    lidx = np.append(local, -1)[loc]
    cached = lidx >= 0
    hq[cached] = qtab[loc[cached]] * H_QUANTUM
    RZ, RS = _row_roads(model, packed, Zs, Sl, x0, x0 + V * tb[-1])
    return (hq, lidx, Zs, Sl, sid, isg[1:].copy(), tb, RZ, RS, float(V))


def _merge(model, packed, lists, grid, span, h_max, x0, V, e):
    """The pieces of the merged instant lists ``lists`` (grid lists flagged in ``grid``) on
    ``[0, span]``, split to ``h_max`` (:func:`bumpsim.integrators._exact_kernel.build_pieces`,
    ``x0`` [m] and ``V`` [m/s] placing the tyres): ``(tb, isg, h, loc, Zs, Sl, sid, quanta,
    counts)`` trimmed to the pieces made."""
    nt = model.nt
    rx, rz, rs, rlo, rhi = packed
    sizes = np.array([a.size for a in lists], dtype=np.int64)
    llo = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    room = int(sizes.sum()) + 4
    if math.isfinite(h_max):
        room += int(math.ceil(span / h_max))
    tb = np.empty(room)
    isg = np.empty(room, dtype=np.bool_)
    hq = np.empty(room)
    loc = np.empty(room, dtype=np.int64)
    Zs = np.empty((room, nt))
    Sl = np.empty((room, nt))
    sid = np.empty((room, nt), dtype=np.int64)
    qtab = np.empty(64, dtype=np.int64)
    qcnt = np.empty(64, dtype=np.int64)
    npc, nq = _k.build_pieces(np.concatenate(lists), llo, llo + sizes,
                              np.array(grid, dtype=np.bool_), float(span), float(h_max),
                              float(x0), float(V), rx, rz, rs, rlo, rhi, model.toff,
                              e if e.size else np.zeros(1), tb, isg, hq, loc, Zs, Sl, sid,
                              qtab, qcnt)
    return (tb[:npc + 1], isg[:npc + 1], hq[:npc], loc[:npc], Zs[:npc], Sl[:npc], sid[:npc],
            qtab[:nq], qcnt[:nq])


def _row_roads(model, packed, Zs, Sl, x_first, x_last):
    """Road and slope under each tyre at every piece start and at the end, for the rows: the
    pieces' own, but at the first and the last instant by the Newmark kernel's rule
    (:func:`_road_at`; the front axle at ``x_first`` and ``x_last`` [m])."""
    rx, rz, rs, rlo, rhi = packed
    npc, nt = Zs.shape
    RZ = np.empty((npc + 1, nt))
    RS = np.empty((npc + 1, nt))
    RZ[:npc] = Zs
    RS[:npc] = Sl
    for i in range(nt):
        px, pz, ps = rx[rlo[i]:rhi[i]], rz[rlo[i]:rhi[i]], rs[rlo[i]:rhi[i] - 1]
        RZ[0, i], RS[0, i] = _road_at(px, pz, ps, x_first - model.toff[i])
        RZ[npc, i], RS[npc, i] = _road_at(px, pz, ps, x_last - model.toff[i])
    return RZ, RS


ROAD_PIECES = 4
"""Roads whose speed-independent piece structure (:func:`_road_pieces`) a model keeps [-]."""


class _RoadPieces:
    """The pieces of a run over a road in distance travelled by the front axle: boundaries where
    a tyre passes a road sample or a D(%) edge, the road under each tyre at each piece start,
    the tyres' segments, and the distinct piece lengths; independent of the speed."""

    def __init__(self, model, roads, x0, x_end, edges):
        nt = model.nt
        toff = model.toff
        rx, rz, rs, rlo, rhi = _pack_roads(roads)
        dist = float(x_end) - float(x0)
        lists = [rx[rlo[i]:rhi[i]] + (toff[i] - x0) for i in range(nt)]
        e = np.zeros(0) if edges is None else np.ascontiguousarray(edges, dtype=float)
        if e.size:
            lists += [e + (toff[i] - x0) for i in range(nt)]
        packed = (rx, rz, rs, rlo, rhi)
        # "time" in the merge is the distance travelled (unit speed), no split
        tb, isg, hx, loc, Zs, Sl, sid, qtab, qcnt = _merge(
            model, packed, lists, [False] * len(lists), dist, np.inf, x0, 1.0, e)
        self.xb, self.hx, self.loc = tb, hx, loc
        self.hx_max = float(hx.max()) if hx.size else 0.0
        self.qx, self.counts = qtab, qcnt
        self.Zs, self.Sl, self.sid = Zs, Sl, sid
        self.grid_end = isg[1:].copy()
        self.RZ, self.RS = _row_roads(model, packed, Zs, Sl, x0, x0 + tb[-1])
        self.roads = [(x, z) for x, z in roads]      # held: the key is their identity

    def at_speed(self, model, V):
        """The piece arrays of :meth:`ExactModel.march` at speed ``V`` [m/s]."""
        # lengths in time quanta: a length's x quantum over V (H_QUANTUM in m and in s)
        qt = np.floor(self.qx / V + 0.5).astype(np.int64)
        local = model.length_map(qt, self.counts)
        # per group (the last entry: pieces beyond the table) the cache index and the length
        lidx = np.append(local, -1)[self.loc]
        hq = np.append(qt * H_QUANTUM, 0.0)[self.loc]
        taylor = np.flatnonzero(lidx < 0)          # exact lengths where no propagator is kept
        hq[taylor] = self.hx[taylor] / V
        return (hq, lidx, self.Zs, self.Sl, self.sid, self.grid_end, self.xb / V, self.RZ,
                self.RS, float(V))


def _road_pieces(model, roads, x0, x_end, edges):
    """The cached :class:`_RoadPieces` of ``roads`` (by identity of their arrays) on a model."""
    e = b"" if edges is None else np.ascontiguousarray(edges, dtype=float).tobytes()
    key = (tuple((id(x), id(z)) for x, z in roads), float(x0), float(x_end), e)
    cache = model._road_pieces
    rp = cache.get(key)
    if rp is not None and all(a is x and b is z for (a, b), (x, z) in zip(rp.roads, roads)):
        cache.move_to_end(key)
        return rp
    rp = _RoadPieces(model, roads, x0, x_end, edges)
    cache[key] = rp
    while len(cache) > ROAD_PIECES:
        cache.popitem(last=False)
    return rp


def _road_at(px, pz, ps, x):
    """Elevation [m] and slope of the piece ahead [-] at ``x`` (the Newmark kernel's rule)."""
    if x < px[0] or x >= px[-1]:
        return float(np.interp(x, px, pz)), (float(ps[0]) if x == px[0] else 0.0)
    k = min(int(np.searchsorted(px, x, side="right")) - 1, ps.size - 1)
    return float(pz[k] + ps[k] * (x - px[k])), float(ps[k])


def _constant_speed(speed) -> float:
    from ..errors import InputError
    if np.isscalar(speed):
        return float(speed)
    if getattr(speed, "is_constant", False):
        return float(speed.v[0])
    raise InputError('method = "exact" needs a constant speed: a varying speed profile makes '
                     'the road input Z(x(t)) non-affine in time between samples; use '
                     'method = "newmark" for speed profiles and driver models')


# ----------------------------------------------------------------------------- fronts
def integrate(system, roads, speed, t_grid, x_start, q0, *, dt=None, beta=0.25, gamma=0.5,
              split_at_samples=True, event_capacity=256) -> KernelOutput:
    """Integrate one crossing exactly, piece by piece, with located switches.

    Same signature and output as :func:`bumpsim.integrators.newmark.integrate`, so that
    ``bumpsim.simulate(..., method="exact")`` can use it.

    Parameters
    ----------
    system : bumpsim.system.MechanicalSystem or a vehicle with ``.system()``
        Quarter, half or full car, with or without stops, asymmetric dampers.
    roads : sequence of (x, z)
        Road samples [m] under each tyre, in the order of ``system.tyres``.
    speed : float
        Forward speed V [m/s], > 0 (a constant :class:`bumpsim.SpeedProfile` is accepted).
    t_grid : ndarray, shape (m,)
        Output instants [s], increasing, ``t_grid[0] = 0``; one row each.
    x_start : float
        Front-axle position at t = 0 [m]; tyre ``i`` is ``offset_i`` behind it.
    q0 : ndarray, shape (n,)
        Initial displacements [m, rad] (velocities zero, every tyre in contact).
    dt : float, optional
        Nominal grid step [s]; only the grid instants matter.
    beta, gamma, split_at_samples
        Accepted for the common integrator signature and ignored (no time-stepping formula;
        pieces always end at the road samples).
    event_capacity : int
        Initial room for switch rows; grown automatically.

    Returns
    -------
    KernelOutput
        One row per grid instant and per switch, in time order.

    Raises
    ------
    InputError
        For a varying speed profile.
    """
    del dt, beta, gamma, split_at_samples
    sys_ = as_system(system)
    if len(roads) != len(sys_.tyres):
        raise ValueError(f"{len(sys_.tyres)} tyres need {len(sys_.tyres)} road lines, "
                         f"got {len(roads)}")
    V = _constant_speed(speed)
    model = ExactModel.of(sys_)
    t_grid = np.ascontiguousarray(t_grid, dtype=float)
    pieces = _pieces(model, roads, V, float(x_start), float(t_grid[-1]), t_grid=t_grid)
    return model.march(pieces, np.asarray(q0, dtype=float), rows=t_grid.size,
                       event_capacity=event_capacity)


class CrossingMetrics:
    """Per-tyre results of :func:`crossing_metrics` (arrays in the order of the tyres).

    Attributes
    ----------
    force_integral, force2_integral, force4_integral : ndarray
        ``int F dt`` [N s], ``int F^2 dt`` [N^2 s], ``int F^4 dt`` [N^4 s] over the run.
    airborne_time : ndarray
        Time airborne [s].
    max_force, min_force : ndarray
        Extreme contact forces [N] (inside the pieces included).
    n_liftoffs : ndarray of int
    deficit : ndarray, shape (n_tyres, n_segments)
        ``int max(Fst - F, 0) dx`` over each D(%) segment [N m] (``F = 0`` airborne).
    D_percent : ndarray, shape (n_tyres, n_segments)
        D(%) of each segment [%].
    duration : float
        Length of the run [s].
    speed : float
        [m/s].
    """

    def __init__(self, acc, dseg, nlift, duration, V, Fst, seg_len):
        self.force_integral = acc[:, 0].copy()
        self.force2_integral = acc[:, 1].copy()
        self.force4_integral = acc[:, 2].copy()
        self.airborne_time = acc[:, 3].copy()
        self.max_force = acc[:, 4].copy()
        self.min_force = np.maximum(acc[:, 5], 0.0)
        self.n_liftoffs = nlift.copy()
        self.duration = float(duration)
        self.speed = float(V)
        self.deficit = dseg * V
        if seg_len is None:
            self.D_percent = np.zeros((acc.shape[0], 0))
            self.deficit = self.D_percent
        else:
            self.D_percent = np.clip(100.0 * self.deficit / (Fst[:, None] * seg_len), 0.0,
                                     100.0)

    def mean_force(self):
        return self.force_integral / self.duration

    def dlc(self, Fst):
        """Dynamic load coefficient ``std(F) / Fst`` [-] per tyre (time-weighted)."""
        mean = self.force_integral / self.duration
        var = np.maximum(self.force2_integral / self.duration - mean ** 2, 0.0)
        return np.sqrt(var) / np.asarray(Fst)

    def stress_factor(self, Fst):
        """Fourth-power weighted stress factor ``mean((F / Fst)^4)`` [-] per tyre."""
        return self.force4_integral / self.duration / np.asarray(Fst) ** 4


def crossing_metrics(system, roads, speed, x_start, x_end, q0, *, edges=None):
    """One crossing reduced inside the compiled loop: no rows are written.

    Parameters
    ----------
    system : bumpsim.system.MechanicalSystem or a vehicle with ``.system()``
    roads : sequence of (x, z)
        Road samples [m] under each tyre.
    speed : float
        Constant forward speed V [m/s].
    x_start, x_end : float
        Front-axle positions at which the run starts and ends [m].
    q0 : ndarray, shape (n,)
        Initial displacements [m, rad] (at rest, every tyre in contact).
    edges : array_like, optional
        D(%) segment edges [m] along each tyre's own path, increasing (equal segments).

    Returns
    -------
    CrossingMetrics
    """
    sys_ = as_system(system)
    V = _constant_speed(speed)
    model = ExactModel.of(sys_)
    x0 = float(x_start)
    t_end = (float(x_end) - x0) / V
    e = None if edges is None else np.asarray(edges, dtype=float)
    rp = _road_pieces(model, roads, x0, float(x_end), e)
    if rp.hx_max <= model.h_max * V:
        pieces = rp.at_speed(model, V)
    else:               # slow enough for pieces longer than h_max: split them in time
        pieces = _pieces(model, roads, V, x0, t_end, edges=e)
    nseg = 0 if e is None else e.size - 1
    acc, dseg, nlift = model.march(pieces, np.asarray(q0, dtype=float), n_segments=nseg)
    seg_len = None if e is None else np.diff(e)[None, :]
    return CrossingMetrics(acc, dseg[:, :nseg], nlift, t_end, V, model.Fst, seg_len)
