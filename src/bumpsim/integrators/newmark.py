"""Newmark time integration of any :class:`bumpsim.system.MechanicalSystem` with unilateral
point tyres and piecewise-linear suspension elements (SPEC 4, 5; SPEC-vehicles V1, V3, V4).

Between two switches the equations of motion are linear with constant coefficients,

    M q'' + C(c) q' + K(c) q = F(t, c)

with ``c`` the switch state: one contact flag per tyre, one stop state per element (free, on
the bump stop, on the rebound stop) and one damper state per element (compression or
extension). In contact, tyre ``i`` adds ``Kt_i`` and ``Ct_i`` on the diagonal of its coordinate
and ``Kt_i Z_i + Ct_i Z_i'`` to the load; airborne, the load is ``-Fst_i`` (the wheel falls
under its weight, paper Eq. 4). An element on its bump stop adds ``kb g g^T`` to ``K`` and
``kb cb g`` to the load, on its rebound stop ``kr g g^T`` and ``-kr cr g``; a damper in
extension adds ``(Cs_rebound - Cs) g g^T`` to ``C``. The driver's longitudinal acceleration
adds ``b a(t)`` (load transfer, SPEC-vehicles V4).

Each step solves Newmark's relations (Newmark 1959) in total form,

    u+ = u + h v + h^2 [(1/2 - beta) a + beta a+]
    v+ = v + h [(1 - gamma) a + gamma a+]
    M a+ + C v+ + K u+ = F(t+)

for the displacement increment. The inverse of the effective matrix
``K + M/(beta h^2) + gamma C/(beta h)`` of the regular step is computed once per switch state
and kept in a small cache keyed by the state (states are built when first met, never
enumerated: a full car with stops has thousands of combinations, a crossing meets a few).
Sub-steps shorter than 1 us recompute the acceleration from equilibrium,
``(M + gamma h C) a+ = F+ - K u+ - C (v + (1 - gamma) h a)``, which does not divide by ``h^2``.

Switches are located inside the step: tyre lift-off when the contact force
``Fc_i = Fst_i + Kt_i (Z_i - z_i) + Ct_i (Z_i' - z_i')`` falls to zero, re-contact when the tyre
compression ``delta_i = Fst_i / Kt_i + Z_i - z_i`` rises through zero (Cheng et al.); a stop
when ``s - cb`` (bump) or ``s + cr`` (rebound) changes sign, a damper when ``s'`` does. The
event time is found with the Illinois variant of regula falsi on the Newmark sub-step length,
so the event lies on the discrete Newmark solution itself; the state is continuous across the
switch and the acceleration is recomputed from equilibrium with the new state. The step is
then finished with the remaining length, so the regular time grid is kept. Steps also end
wherever a tyre passes a road sample (a kink of the piecewise-linear road) and wherever the
speed profile has a node (a jump of the acceleration).

The kernel is compiled with numba; :func:`integrate` is its Python front.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._checks import RegularGrid

__all__ = ["integrate", "NewmarkRun", "KernelOutput", "LIFTOFF", "LANDING", "STOP_KINDS"]

LIFTOFF = 0
LANDING = 1
BUMP_ON = 2
BUMP_OFF = 3
REBOUND_ON = 4
REBOUND_OFF = 5
EXTENSION = 6
COMPRESSION = 7
STOP_KINDS = {BUMP_ON: "bump on", BUMP_OFF: "bump off", REBOUND_ON: "rebound on",
              REBOUND_OFF: "rebound off", EXTENSION: "damper extension",
              COMPRESSION: "damper compression"}
"""Kinds of the element switches in :attr:`KernelOutput.element_kind`."""

SUBSTEP_FORMULA_MIN = 1e-6
"""Sub-steps at least this long [s] take Newmark's own acceleration update; shorter ones (the
remainders left by switches) recompute it from equilibrium."""
GAP_TOL = 1e-13
"""Tolerance of the re-contact root on the tyre compression [m]."""
CACHE_SIZE = 64
"""Switch states whose effective matrices are kept at once (recomputed when evicted)."""

# The compiled functions allocate nothing: every array (state, scratch, output) is made by the
# Python front and handed in. They are compiled without numba's reference counting (``_nrt``
# off), which otherwise costs an atomic increment and decrement for every array passed to an
# inner function, several times per step: about 3/4 of the step time of a 4-DOF system. The
# inlined step functions take the number of coordinates ``n`` as an argument, a compile-time
# constant in the kernel (see ``tag`` in :func:`_kernel`).
_JIT = dict(cache=True, error_model="numpy", _nrt=False)
_JIT_INLINE = dict(_JIT, inline="always")


# ----------------------------------------------------------------------------- small algebra
@njit(**_JIT_INLINE)
def _solve(W, n, out):
    """Solve the ``n x n`` system held in the augmented matrix ``W[:n, :n+1]`` (destroyed) into
    ``out``, by Gaussian elimination with partial pivoting."""
    for k in range(n):
        p = k
        big = abs(W[k, k])
        for i in range(k + 1, n):
            if abs(W[i, k]) > big:
                big = abs(W[i, k])
                p = i
        if p != k:
            for j in range(n + 1):
                tmp = W[k, j]
                W[k, j] = W[p, j]
                W[p, j] = tmp
        for i in range(k + 1, n):
            f = W[i, k] / W[k, k]
            for j in range(k, n + 1):
                W[i, j] -= f * W[k, j]
    for i in range(n - 1, -1, -1):
        s = W[i, n]
        for j in range(i + 1, n):
            s -= W[i, j] * out[j]
        out[i] = s / W[i, i]


@njit(**_JIT_INLINE)
def _road(px, pz, ps, lo, hi, x, k):
    """Elevation [m], slope [-] and piece index at ``x`` on the road ``px[lo:hi]``.

    ``k`` is a starting guess of the local piece index; beyond the ends the elevation is held
    constant and the slope is zero.
    """
    n = hi - lo
    if x <= px[lo]:
        return pz[lo], 0.0 if x < px[lo] else ps[lo], 0
    if x >= px[hi - 1]:
        return pz[hi - 1], 0.0, n - 2
    while k < n - 2 and px[lo + k + 1] <= x:
        k += 1
    while k > 0 and px[lo + k] > x:
        k -= 1
    return pz[lo + k] + ps[lo + k] * (x - px[lo + k]), ps[lo + k], k


@njit(**_JIT_INLINE)
def _kin(t, const, x0, V, kt, kx, kv, kk, ka, p):
    """Front-axle position [m], speed [m/s] and acceleration [m/s^2] at ``t`` [s] on piece ``p``
    of the speed profile: linear in ``x`` (slope ``kk`` [1/s]), ``v(t) = v_p e^{k s}``,
    ``x(t) = x_p + v_p (e^{k s} - 1) / k``, ``a = k v``; or of constant acceleration ``ka``."""
    if const:
        return x0 + V * t, V, 0.0
    s = t - kt[p]
    if ka[p] != 0.0:
        return kx[p] + kv[p] * s + 0.5 * ka[p] * s * s, kv[p] + ka[p] * s, ka[p]
    k = kk[p]
    if k == 0.0:
        return kx[p] + kv[p] * s, kv[p], 0.0
    e = math.exp(k * s)
    return kx[p] + kv[p] * math.expm1(k * s) / k, kv[p] * e, k * kv[p] * e


# ----------------------------------------------------------------------------- switch states
@njit(**_JIT)
def state_key(c, st, dm, nt, ne):
    """Integer key of a switch state: a contact bit per tyre, then two bits of stop state and
    one bit of damper side per element."""
    key = 0
    for i in range(nt):
        if c[i]:
            key |= 1 << i
    for j in range(ne):
        key |= (st[j] if st[j] >= 0 else 2) << (nt + 2 * j)
        key |= dm[j] << (nt + 2 * ne + j)
    return key


@njit(**_JIT)
def _state_index(c, st, dm, Mm, Kb, Cb, tdof, Kt, Ct, eg, ecb, ekb, ecr, ekr, edc,
                 dt, beta, gamma, keys, Kc, Cc, Sinv, Fk, meta, W, col):
    """Cache slot of the current switch state, building ``K(c)``, ``C(c)``, the constant load
    and the inverse effective matrix when the state is met for the first time (or was evicted).
    ``meta = [slots in use, next slot to evict]``."""
    n = Mm.shape[0]
    nt = tdof.shape[0]
    ne = eg.shape[0]
    key = state_key(c, st, dm, nt, ne)
    used = meta[0]
    for s in range(used):
        if keys[s] == key:
            return s
    cap = keys.shape[0]
    if used < cap:
        s = used
        meta[0] = used + 1
    else:
        s = meta[1]
        meta[1] = (s + 1) % cap
    keys[s] = key
    for i in range(n):
        Fk[s, i] = 0.0
        for j in range(n):
            Kc[s, i, j] = Kb[i, j]
            Cc[s, i, j] = Cb[i, j]
    for i in range(nt):
        if c[i]:
            Kc[s, tdof[i], tdof[i]] += Kt[i]
            Cc[s, tdof[i], tdof[i]] += Ct[i]
    for e in range(ne):
        kk = 0.0
        if st[e] == 1:
            kk = ekb[e]
            for i in range(n):
                Fk[s, i] += ekb[e] * ecb[e] * eg[e, i]
        elif st[e] == -1:
            kk = ekr[e]
            for i in range(n):
                Fk[s, i] -= ekr[e] * ecr[e] * eg[e, i]
        cc = edc[e] if dm[e] == 1 else 0.0
        for i in range(n):
            for j in range(n):
                Kc[s, i, j] += kk * eg[e, i] * eg[e, j]
                Cc[s, i, j] += cc * eg[e, i] * eg[e, j]
    # inverse of the regular step's effective matrix, column by column
    ib = 1.0 / (beta * dt)
    ib2 = ib / dt
    for j in range(n):
        for i in range(n):
            for k in range(n):
                W[i, k] = Kc[s, i, k] + gamma * ib * Cc[s, i, k] + Mm[i, k] * ib2
            W[i, n] = 1.0 if i == j else 0.0
        _solve(W, n, col)
        for i in range(n):
            Sinv[s, i, j] = col[i]
    return s


@njit(**_JIT_INLINE)
def switch(ev, nt, ne, c, armed, st, dm):
    """Carry out the switch of event function ``ev`` (tyre ``ev < nt``; then the bump, rebound
    and damper events of each element) on the state ``c, armed, st, dm``; returns its kind
    (:data:`LIFTOFF`, :data:`LANDING` or one of :data:`STOP_KINDS`)."""
    if ev < nt:
        c[ev] = not c[ev]
        armed[ev] = False
        return LANDING if c[ev] else LIFTOFF
    if ev < nt + 2 * ne:
        el = (ev - nt) // 2
        if (ev - nt) % 2 == 0:
            st[el] = 0 if st[el] == 1 else 1
            return BUMP_ON if st[el] == 1 else BUMP_OFF
        st[el] = 0 if st[el] == -1 else -1
        return REBOUND_ON if st[el] == -1 else REBOUND_OFF
    el = ev - nt - 2 * ne
    dm[el] = 1 - dm[el]
    return EXTENSION if dm[el] == 1 else COMPRESSION


@njit(**_JIT_INLINE)
def illinois_step(upper, x, gx, lo, hi, glo, ghi, side):
    """One bracket update of the Illinois variant of regula falsi: the trial ``x`` [s] with the
    value ``gx`` replaces the upper end (``upper``) or the lower one, and the value kept at the
    other end is halved when the same end was replaced twice in a row (``side``: -1 upper, +1
    lower, 0 at the start). Returns ``(lo, hi, glo, ghi, side)``."""
    if upper:
        if side == -1:
            glo *= 0.5
        return lo, x, glo, gx, -1
    if side == 1:
        ghi *= 0.5
    return x, hi, gx, ghi, 1


# ----------------------------------------------------------------------------- the step
@njit(**_JIT_INLINE)
def _load(s, Fk, c, tdof, Kt, Ct, Fst, Z, S, vel, acc, b, F, n, nt):
    """Load vector ``F(t, c)`` [N, N m]: constant part of the state, tyres, load transfer."""
    for i in range(n):
        F[i] = Fk[s, i] + b[i] * acc
    for i in range(nt):
        if c[i]:
            F[tdof[i]] += Kt[i] * Z[i] + Ct[i] * vel * S[i]
        else:
            F[tdof[i]] -= Fst[i]


@njit(**_JIT_INLINE)
def _mv(A, s, x, out, n):
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += A[s, i, j] * x[j]
        out[i] = acc


@njit(**_JIT_INLINE)
def _step(u, v, a, h, F1, Mm, mdiag, Kc, Cc, Sinv, s, regular, beta, gamma,
          un, vn, an, r, tmp, d, W, n):
    """One Newmark step of length ``h`` from ``(u, v, a)`` under the end load ``F1`` in the
    switch state of cache slot ``s``. On a regular step ``Sinv[s]`` is the inverse of the
    effective matrix; on a sub-step that matrix is factorised here."""
    ib = 1.0 / (beta * h)
    ib2 = ib / h
    c_a = (0.5 - beta) / beta
    for i in range(n):
        tmp[i] = v[i] * (1.0 - gamma / beta) + h * a[i] * ((1.0 - gamma) - gamma * c_a)
    _mv(Cc, s, tmp, r, n)
    _mv(Kc, s, u, tmp, n)
    if mdiag:
        for i in range(n):
            r[i] = F1[i] - tmp[i] - r[i] + Mm[i, i] * (v[i] * ib + c_a * a[i])
    else:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += Mm[i, j] * (v[j] * ib + c_a * a[j])
            r[i] = F1[i] - tmp[i] - r[i] + acc
    if regular:
        _mv(Sinv, s, r, d, n)
        for i in range(n):
            un[i] = u[i] + d[i]
            an[i] = d[i] * ib2 - v[i] * ib - c_a * a[i]
            vn[i] = v[i] + h * ((1.0 - gamma) * a[i] + gamma * an[i])
        return
    for i in range(n):
        for j in range(n):
            W[i, j] = Kc[s, i, j] + gamma * ib * Cc[s, i, j] + Mm[i, j] * ib2
        W[i, n] = r[i]
    _solve(W, n, d)
    for i in range(n):
        un[i] = u[i] + d[i]
    if h >= SUBSTEP_FORMULA_MIN:
        for i in range(n):
            an[i] = d[i] * ib2 - v[i] * ib - c_a * a[i]
            vn[i] = v[i] + h * ((1.0 - gamma) * a[i] + gamma * an[i])
        return
    # a very short sub-step: the acceleration from equilibrium (no division by h^2)
    for i in range(n):
        tmp[i] = v[i] + (1.0 - gamma) * h * a[i]
    _mv(Cc, s, tmp, r, n)
    _mv(Kc, s, un, tmp, n)
    for i in range(n):
        for j in range(n):
            W[i, j] = gamma * h * Cc[s, i, j] + Mm[i, j]
        W[i, n] = F1[i] - tmp[i] - r[i]
    _solve(W, n, an)
    for i in range(n):
        vn[i] = v[i] + h * ((1.0 - gamma) * a[i] + gamma * an[i])


@njit(**_JIT_INLINE)
def _equilibrium_acc(u, v, F, Mm, mdiag, Kc, Cc, s, a, r, tmp, W, n):
    """``a = M^-1 (F - C(c) v - K(c) u)`` [m/s^2, rad/s^2]."""
    _mv(Cc, s, v, r, n)
    _mv(Kc, s, u, tmp, n)
    if mdiag:
        for i in range(n):
            a[i] = (F[i] - r[i] - tmp[i]) / Mm[i, i]
        return
    for i in range(n):
        for j in range(n):
            W[i, j] = Mm[i, j]
        W[i, n] = F[i] - r[i] - tmp[i]
    _solve(W, n, a)


@njit(**_JIT_INLINE)
def _row(m, t, u, v, a, Z, S, vel, c, st, tdof, Kt, Ct, Fst, T, Q, QD, QDD, FC, ES, n):
    """Write output row ``m``: state, contact force (SPEC 4), stop states. What the rows'
    instants and the switches give is not written (:class:`KernelOutput` computes it when
    asked): the road under the tyres, the contact flags, the switch flags."""
    T[m] = t
    for i in range(n):
        Q[m, i] = u[i]
        QD[m, i] = v[i]
        QDD[m, i] = a[i]
    for i in range(tdof.shape[0]):
        j = tdof[i]
        f = Fst[i] + Kt[i] * (Z[i] - u[j]) + Ct[i] * (vel * S[i] - v[j])
        FC[m, i] = f if (c[i] and f > 0.0) else 0.0
    for e in range(ES.shape[1]):
        ES[m, e] = st[e]


@njit(**_JIT_INLINE)
def _dot(g, e, x):
    acc = 0.0
    for i in range(x.shape[0]):
        acc += g[e, i] * x[i]
    return acc


@njit(**_JIT)
def _event_value(ev, nt, ne, c, st, dm, u, v, Z, S, vel, tdof, Kt, Ct, Fst, eg, ecb, ecr):
    """Value of event function ``ev`` (tyre ``ev < nt``; then the bump, rebound and damper
    events of each element) for the state ``(u, v)`` and the road ``Z, S`` under the tyres."""
    if ev < nt:
        j = tdof[ev]
        if c[ev]:
            return Fst[ev] + Kt[ev] * (Z[ev] - u[j]) + Ct[ev] * (vel * S[ev] - v[j])
        return Fst[ev] / Kt[ev] + Z[ev] - u[j]
    e = ev - nt
    if e < 2 * ne:
        el = e // 2
        s = _dot(eg, el, u)
        if e % 2 == 0:
            return s - ecb[el]
        return s + ecr[el]
    return _dot(eg, e - 2 * ne, v)


@njit(**_JIT_INLINE)
def _triggers(nt, ne, c, armed, st, dm, u, v, Z, S, vel, tdof, Kt, Ct, Fst, eg, ecb, ekb,
              ecr, ekr, edc, trig, gend):
    """Which event functions changed sign by the step end (``trig``) and their end values
    (``gend``); returns whether any did.

    Tyre in contact: the force ``Fc <= 0``. Airborne: the compression ``delta > 0`` once the
    tyre has cleared the road (``armed``), or at once if the tyre pushes again before clearing
    it (a grazing lift-off). Stops and dampers: the sign of ``s - cb``, ``s + cr``, ``s'``
    against the current state.
    """
    anyt = False
    for i in range(nt):
        j = tdof[i]
        if c[i]:
            g = Fst[i] + Kt[i] * (Z[i] - u[j]) + Ct[i] * (vel * S[i] - v[j])
            tr = g <= 0.0
        else:
            g = Fst[i] / Kt[i] + Z[i] - u[j]
            tr = g > 0.0 and (armed[i] or Kt[i] * g + Ct[i] * (vel * S[i] - v[j]) > 0.0)
        trig[i] = tr
        gend[i] = g
        anyt = anyt or tr
    for e in range(ne):
        s = _dot(eg, e, u)
        ib = nt + 2 * e
        trig[ib] = False
        trig[ib + 1] = False
        if ekb[e] > 0.0:
            g = s - ecb[e]
            gend[ib] = g
            if (st[e] == 0 and g > 0.0) or (st[e] == 1 and g < 0.0):
                trig[ib] = True
        if ekr[e] > 0.0:
            g = s + ecr[e]
            gend[ib + 1] = g
            if (st[e] == 0 and g < 0.0) or (st[e] == -1 and g > 0.0):
                trig[ib + 1] = True
        idm = nt + 2 * ne + e
        trig[idm] = False
        if edc[e] != 0.0:
            sd = _dot(eg, e, v)
            gend[idm] = sd
            if (dm[e] == 0 and sd < 0.0) or (dm[e] == 1 and sd > 0.0):
                trig[idm] = True
        anyt = anyt or trig[ib] or trig[ib + 1] or trig[idm]
    return anyt


@njit(**_JIT_INLINE)
def _roads_at(t, const, x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs, rlo, rhi, toff, kidx, Z, S):
    """Road elevation and slope under every tyre at ``t``; returns ``(vel, acc)``."""
    xf, vel, acc = _kin(t, const, x0, V, kt, kx, kv, kk, ka, kp)
    for i in range(toff.shape[0]):
        Z[i], S[i], kidx[i] = _road(rx, rz, rs, rlo[i], rhi[i], xf - toff[i], kidx[i])
    return vel, acc


@njit(**_JIT)
def _locate(u, v, a, t0, h, nt, ne, c, armed, st, dm, trig, gend, const, x0, V, kt, kx, kv,
            kk, ka, kp, rx, rz, rs, rlo, rhi, toff, kidx, tdof, Kt, Ct, Fst, eg, ecb, ecr, b,
            Mm, mdiag, Kc, Cc, Sinv, Fk, sidx, beta, gamma, tol, F1, ut, vt, at, rw, tw, dw,
            W, Z, S):
    """The earliest switch inside a step of length ``h`` from ``t0``.

    For each event function that changed sign over the step, the root in the sub-step length
    is found by the Illinois variant of regula falsi, each trial being a Newmark sub-step from
    the step start, so the switch lies on the discrete solution. Returns the sub-step length
    [s] and the event index of the earliest switch.
    """
    n = u.shape[0]
    best_h = h
    best = -1
    nev = trig.shape[0]
    for ev in range(nev):
        if not trig[ev]:
            continue
        vel, acc = _roads_at(t0, const, x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs, rlo, rhi,
                             toff, kidx, Z, S)
        ga = _event_value(ev, nt, ne, c, st, dm, u, v, Z, S, vel, tdof, Kt, Ct, Fst, eg, ecb,
                          ecr)
        gb = gend[ev]
        ha = 0.0
        hb = h
        side = 0
        hc = h
        # airborne tyres: the gap tolerance [m]; else the event's own
        tl = GAP_TOL if (ev < nt and not c[ev]) else tol[ev]
        if ev < nt and not c[ev] and not armed[ev]:
            # grazing lift-off: the tyre pushes again before it has cleared the road
            hc = h
        elif ga == 0.0 or (ga > 0.0) == (gb > 0.0):
            hc = 0.0
        else:
            for it in range(100):
                hc = hb - gb * (hb - ha) / (gb - ga)
                if not (hc > ha and hc < hb):
                    hc = 0.5 * (ha + hb)
                vel, acc = _roads_at(t0 + hc, const, x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs,
                                     rlo, rhi, toff, kidx, Z, S)
                _load(sidx, Fk, c, tdof, Kt, Ct, Fst, Z, S, vel, acc, b, F1, n, nt)
                _step(u, v, a, hc, F1, Mm, mdiag, Kc, Cc, Sinv, sidx, False, beta, gamma,
                      ut, vt, at, rw, tw, dw, W, n)
                gc = _event_value(ev, nt, ne, c, st, dm, ut, vt, Z, S, vel, tdof, Kt, Ct,
                                  Fst, eg, ecb, ecr)
                if abs(gc) <= tl or hb - ha <= 1e-13:
                    break
                ha, hb, ga, gb, side = illinois_step((gc > 0.0) == (gb > 0.0), hc, gc, ha, hb,
                                                     ga, gb, side)
        if hc < best_h or best < 0:
            best_h = hc
            best = ev
    return best_h, best


@njit(**_JIT_INLINE)
def _grid_at(t_grid, grid, k, dt):
    """Grid instant ``k`` [s] of the call: ``t_grid[k]``, or, when ``t_grid`` is empty, of the
    regular grid ``grid = (first index, last index of a whole step, last instant, size)``:
    ``(first + k) dt`` (as :func:`bumpsim._checks.time_grid` computes it), then the last
    instant."""
    if t_grid.shape[0] > 0:
        return t_grid[k]
    j = grid[0] + k
    if j <= grid[1]:
        return j * dt
    return grid[2]


@njit(**_JIT_INLINE)
def _pieces_ahead(nk, tklo, tkhi, rlo, rz, rs, rx, split, on_piece, pz, ps, px):
    """The road piece each tyre is on until its next sample (steps split at the samples):
    start elevation ``pz`` [m], slope ``ps`` [-] and start ``px`` [m]; ``on_piece`` False where
    the tyre is before its road's first sample or past its last (the general rule then)."""
    for i in range(on_piece.shape[0]):
        j = nk[i]
        on_piece[i] = split and tklo[i] < j < tkhi[i]
        if on_piece[i]:
            r = rlo[i] + (j - tklo[i]) - 1
            pz[i] = rz[r]
            ps[i] = rs[r]
            px[i] = rx[r]


@njit(**_JIT_INLINE)
def _next_kink(tk, nk, tkhi, split):
    """Earliest kink instant still ahead [s] over all kink lists (inf when none is left or the
    steps are not split at the samples)."""
    t = math.inf
    if split:
        for i in range(nk.shape[0]):
            if nk[i] < tkhi[i] and tk[nk[i]] < t:
                t = tk[nk[i]]
    return t


@njit(**_JIT)
def _kernel(Mm, mdiag, Kb, Cb, tdof, Kt, Ct, Fst, toff, rx, rz, rs, rlo, rhi,
            tk, tklo, tkhi, eg, ecb, ekb, ecr, ekr, edc, b,
            const, x0, V, kt, kx, kv, kk, ka,
            t_grid, grid, first, dt, beta, gamma, keys, Kc, Cc, Sinv, Fk, meta,
            fw, W, rw2, iw, bw, st, dm, gend,
            T, Q, QD, QDD, FC, ES, ev_item, ev_kind, ev_row, tol, split, tag, ttag):
    """The crossing loop over the steps of ``t_grid``. Writes one row per grid instant and per
    switch, in time order; returns ``(rows, switches)``, or switches beyond the capacity of
    ``ev_row`` when it was too small (the caller restores the workspace and retries with more
    room).

    The loop resumes where the previous call ended: the state lives in the workspace
    (``fw``: displacements, rates, accelerations and scratch; ``rw2``: road under the tyres
    and the piece each is on;
    ``iw``: road pieces, next kinks, speed piece and cache slot; ``bw``: contact, armed,
    kink and trigger flags; ``st``, ``dm``: stop and damper states). With ``first`` set the
    workspace holds ``q0`` in ``fw[0]``, the start stop states in ``st`` and the start speed
    piece in ``iw[2, 0]``, and row 0 is written at ``t_grid[0]``; otherwise ``t_grid[0]`` is
    the instant the previous call ended on and is not written again.

    Kink lists: ``tk[tklo[i]:tkhi[i]]`` are the instants at which tyre ``i`` passes the samples
    of its road (aligned with them), and list ``nt`` holds the speed-profile nodes.

    ``tag`` is a tuple of ``n`` zeros: its length is part of its type, so the kernel is
    compiled (and cached) once per number of coordinates with ``n`` a constant, and the small
    loops of the inlined step are unrolled as in a kernel written for that vehicle; ``ttag``,
    ``n_tyres`` zeros, does the same for the tyres."""
    n = len(tag)
    nt = len(ttag)
    ne = eg.shape[0]
    nevf = nt + 3 * ne
    cap = ev_row.shape[0]
    u = fw[0]
    v = fw[1]
    a = fw[2]
    un = fw[3]
    vn = fw[4]
    an = fw[5]
    ut = fw[6]
    vt = fw[7]
    at = fw[8]
    rw = fw[9]
    tw = fw[10]
    dw = fw[11]
    F1 = fw[12]
    col = fw[13]
    Z = rw2[0]
    S = rw2[1]
    Za = rw2[2]
    Sa = rw2[3]
    pz = rw2[4]                                 # the piece under each tyre until its next
    ps = rw2[5]                                 # sample: start elevation, slope, start
    px = rw2[6]
    kidx = iw[0, :nt]
    nk = iw[1]                                  # next kink strictly ahead, per list
    ks = iw[2]                                  # [speed piece, cache slot]
    c = bw[0, :nt]
    armed = bw[1, :nt]
    kink = bw[2, :nt + 1]
    trig = bw[3, :nevf]
    on_piece = bw[4, :nt]                       # whether pz, ps, px hold the piece
    nev = 0
    m = 0
    vel = V
    acc = 0.0
    if first:
        for i in range(n):
            v[i] = 0.0
            a[i] = 0.0
        for i in range(nt):
            kidx[i] = 0
            c[i] = True
            armed[i] = False
        for e in range(ne):
            dm[e] = 0
        kp = ks[0]
        sidx = _state_index(c, st, dm, Mm, Kb, Cb, tdof, Kt, Ct, eg, ecb, ekb, ecr, ekr, edc,
                            dt, beta, gamma, keys, Kc, Cc, Sinv, Fk, meta, W, col)
        t_first = _grid_at(t_grid, grid, 0, dt)
        vel, acc = _roads_at(t_first, const, x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs, rlo,
                             rhi, toff, kidx, Z, S)
        _load(sidx, Fk, c, tdof, Kt, Ct, Fst, Z, S, vel, acc, b, F1, n, nt)
        _equilibrium_acc(u, v, F1, Mm, mdiag, Kc, Cc, sidx, a, rw, tw, W, n)
        _row(0, t_first, u, v, a, Z, S, vel, c, st, tdof, Kt, Ct, Fst, T, Q, QD, QDD, FC, ES,
             n)
        m = 1
        for i in range(nt + 1):
            j = tklo[i]
            while j < tkhi[i] and tk[j] <= t_first:
                j += 1
            nk[i] = j
    else:
        kp = ks[0]
        sidx = ks[1]
    n_grid = t_grid.shape[0] if t_grid.shape[0] > 0 else grid[3]
    t_next = _next_kink(tk, nk, tkhi, split)
    _pieces_ahead(nk, tklo, tkhi, rlo, rz, rs, rx, split, on_piece, pz, ps, px)
    swapped = False
    step = 1
    while step < n_grid:
        # fast path: full steps with no kink inside and no switch (most steps), in a loop of
        # their own (few live values) until a step is not one of them
        while step < n_grid:
            t0 = _grid_at(t_grid, grid, step - 1, dt)
            t_final = _grid_at(t_grid, grid, step, dt)
            if not abs(t_final - t0 - dt) <= 1e-9 * dt:
                break
            if t_next <= t_final + 1e-12 * max(1.0, t_final):
                break
            xf, vel, acc = _kin(t_final, const, x0, V, kt, kx, kv, kk, ka, kp)
            for i in range(nt):
                # with steps split at the samples, the piece under a tyre is the one before
                # its next sample: no search (the road ends fall back to the general rule)
                # (``kidx``, a search hint only, is left as it was)
                if on_piece[i]:
                    S[i] = ps[i]
                    Z[i] = pz[i] + ps[i] * (xf - toff[i] - px[i])
                else:
                    Z[i], S[i], kidx[i] = _road(rx, rz, rs, rlo[i], rhi[i], xf - toff[i],
                                                kidx[i])
            _load(sidx, Fk, c, tdof, Kt, Ct, Fst, Z, S, vel, acc, b, F1, n, nt)
            _step(u, v, a, dt, F1, Mm, mdiag, Kc, Cc, Sinv, sidx, True, beta, gamma,
                  un, vn, an, rw, tw, dw, W, n)
            # the tyres' event values (as _triggers): contact force, or compression airborne
            hit = False
            for i in range(nt):
                j = tdof[i]
                if c[i]:
                    g = Fst[i] + Kt[i] * (Z[i] - un[j]) + Ct[i] * (vel * S[i] - vn[j])
                    gend[i] = g
                    hit = hit or g <= 0.0
                else:
                    g = Fst[i] / Kt[i] + Z[i] - un[j]
                    hit = hit or (g > 0.0 and (armed[i] or Kt[i] * g
                                               + Ct[i] * (vel * S[i] - vn[j]) > 0.0))
            if hit or (ne > 0 and _triggers(nt, ne, c, armed, st, dm, un, vn, Z, S, vel, tdof,
                                            Kt, Ct, Fst, eg, ecb, ekb, ecr, ekr, edc, trig,
                                            gend)):
                break               # a switch inside: the general path takes the step
            # the step's end state becomes the state: the buffers trade places
            u, un = un, u
            v, vn = vn, v
            a, an = an, a
            swapped = not swapped
            T[m] = t_final
            for i in range(n):
                Q[m, i] = u[i]
                QD[m, i] = v[i]
                QDD[m, i] = a[i]
            for i in range(nt):
                if c[i]:
                    # the contact force is the tyre's event value (_triggers)
                    FC[m, i] = gend[i] if gend[i] > 0.0 else 0.0
                else:
                    FC[m, i] = 0.0
                    if not armed[i]:
                        armed[i] = Fst[i] / Kt[i] + Z[i] - u[tdof[i]] <= 0.0
            for e in range(ES.shape[1]):
                ES[m, e] = st[e]
            m += 1
            step += 1
        if step >= n_grid:
            break
        t0 = _grid_at(t_grid, grid, step - 1, dt)
        t_final = _grid_at(t_grid, grid, step, dt)
        # general path: sub-steps at kinks and located switches
        while True:
            t_target = t_final
            if split:
                for i in range(nt + 1):
                    if nk[i] < tkhi[i] and tk[nk[i]] < t_target:
                        t_target = tk[nk[i]]
            eps_t = 1e-12 * max(1.0, t_final)
            anykink = False
            for i in range(nt + 1):
                kink[i] = split and nk[i] < tkhi[i] and abs(tk[nk[i]] - t_target) <= eps_t
                anykink = anykink or kink[i]
            if abs(t_final - t_target) <= eps_t:
                t_target = t_final
            guard = 0
            while True:
                h = t_target - t0
                if h <= 1e-15 * max(1.0, t_target):
                    # nothing left of this sub-step (a kink or a switch fell on its end)
                    for i in range(n):
                        un[i] = u[i]
                        vn[i] = v[i]
                        an[i] = a[i]
                    break
                full = abs(h - dt) <= 1e-9 * dt
                vel, acc = _roads_at(t_target, const, x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs,
                                     rlo, rhi, toff, kidx, Z, S)
                # at a kink the load is the limit from the piece just travelled
                for i in range(nt):
                    if kink[i]:
                        j = nk[i]
                        r = rlo[i] + (j - tklo[i])
                        S[i] = rs[r - 1] if j > tklo[i] else 0.0
                        Z[i] = rz[r]
                _load(sidx, Fk, c, tdof, Kt, Ct, Fst, Z, S, vel, acc, b, F1, n, nt)
                _step(u, v, a, h, F1, Mm, mdiag, Kc, Cc, Sinv, sidx, full, beta, gamma,
                      un, vn, an, rw, tw, dw, W, n)
                anyt = _triggers(nt, ne, c, armed, st, dm, un, vn, Z, S, vel, tdof, Kt, Ct,
                                 Fst, eg, ecb, ekb, ecr, ekr, edc, trig, gend)
                if not anyt or guard > 16:
                    break
                guard += 1
                hc, ev = _locate(u, v, a, t0, h, nt, ne, c, armed, st, dm, trig, gend, const,
                                 x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs, rlo, rhi, toff, kidx,
                                 tdof, Kt, Ct, Fst, eg, ecb, ecr, b, Mm, mdiag, Kc, Cc, Sinv,
                                 Fk, sidx, beta, gamma, tol, F1, ut, vt, at, rw, tw, dw, W,
                                 Za, Sa)
                # advance to the event
                te = t0 + hc
                vel, acc = _roads_at(te, const, x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs, rlo,
                                     rhi, toff, kidx, Za, Sa)
                if hc > 0.0:
                    _load(sidx, Fk, c, tdof, Kt, Ct, Fst, Za, Sa, vel, acc, b, F1, n, nt)
                    _step(u, v, a, hc, F1, Mm, mdiag, Kc, Cc, Sinv, sidx, False, beta,
                          gamma, ut, vt, at, rw, tw, dw, W, n)
                    for i in range(n):
                        u[i] = ut[i]
                        v[i] = vt[i]
                # switch, then the acceleration from equilibrium in the new state
                kind = switch(ev, nt, ne, c, armed, st, dm)
                sidx = _state_index(c, st, dm, Mm, Kb, Cb, tdof, Kt, Ct, eg, ecb, ekb, ecr,
                                    ekr, edc, dt, beta, gamma, keys, Kc, Cc, Sinv, Fk, meta, W, col)
                _load(sidx, Fk, c, tdof, Kt, Ct, Fst, Za, Sa, vel, acc, b, F1, n, nt)
                _equilibrium_acc(u, v, F1, Mm, mdiag, Kc, Cc, sidx, a, rw, tw, W, n)
                if nev >= cap:
                    return m, nev + 1          # out of room: the caller retries
                _row(m, te, u, v, a, Za, Sa, vel, c, st, tdof, Kt, Ct, Fst, T, Q, QD, QDD, FC,
                     ES, n)
                ev_item[nev] = ev
                ev_kind[nev] = kind
                ev_row[nev] = m
                m += 1
                nev += 1
                t0 = te
                if t_target - t0 <= 1e-15 * max(1.0, t_target):
                    for i in range(n):
                        un[i] = u[i]
                        vn[i] = v[i]
                        an[i] = a[i]
                    break
            for i in range(n):
                u[i] = un[i]
                v[i] = vn[i]
                a[i] = an[i]
            t0 = t_target
            if anykink:
                # past the kink the road rate (or the acceleration) jumps: acceleration from
                # equilibrium on the new piece
                for i in range(nt + 1):
                    if kink[i]:
                        nk[i] += 1
                if kink[nt]:
                    kp += 1
                vel, acc = _roads_at(t0, const, x0, V, kt, kx, kv, kk, ka, kp, rx, rz, rs, rlo,
                                     rhi, toff, kidx, Z, S)
                for i in range(nt):
                    if kink[i]:
                        j = nk[i] - tklo[i]
                        r = rlo[i] + j - 1
                        S[i] = rs[r] if j - 1 < rhi[i] - rlo[i] - 1 else 0.0
                _load(sidx, Fk, c, tdof, Kt, Ct, Fst, Z, S, vel, acc, b, F1, n, nt)
                _equilibrium_acc(u, v, F1, Mm, mdiag, Kc, Cc, sidx, a, rw, tw, W, n)
            # re-contact is armed once the airborne tyre is clear of the road (delta <= 0)
            for i in range(nt):
                if not c[i] and not armed[i]:
                    xf, vq, aq = _kin(t0, const, x0, V, kt, kx, kv, kk, ka, kp)
                    Zq, Sq, kidx[i] = _road(rx, rz, rs, rlo[i], rhi[i], xf - toff[i], kidx[i])
                    armed[i] = Fst[i] / Kt[i] + Zq - u[tdof[i]] <= 0.0
            if t0 >= t_final:
                break
        _row(m, t_final, u, v, a, Z, S, vel, c, st, tdof, Kt, Ct, Fst, T, Q, QD, QDD, FC, ES,
             n)
        m += 1
        step += 1
        t_next = _next_kink(tk, nk, tkhi, split)
        _pieces_ahead(nk, tklo, tkhi, rlo, rz, rs, rx, split, on_piece, pz, ps, px)
    if swapped:
        # the state is carried to the next call in fw[0:3]
        for i in range(n):
            un[i] = u[i]
            vn[i] = v[i]
            an[i] = a[i]
    ks[0] = kp
    ks[1] = sidx
    return m, nev


@njit(**_JIT)
def _road_rows(T, SW, const, x0, V, kt, kx, kv, kk, ka, rx, rz, rs, rlo, rhi, toff, tk, tklo,
               split, kidx, ZR, SR):
    """Road elevation [m] and slope [-] under every tyre at the rows of instants ``T`` [s]
    (``SW``: switch rows), as the kernel had them when it wrote those rows.

    The elevation is the road at the tyre's position; the slope that of the piece under the
    tyre, except on a grid row that falls on a road sample (within the kernel's 1e-12 s), where
    the kernel has just stepped onto the piece ahead: its slope. ``kidx`` is scratch (one
    piece index per tyre); rows in time order are found without a search.
    """
    nt = toff.shape[0]
    kp = 0
    for i in range(nt):
        kidx[i] = 0
    for m in range(T.shape[0]):
        t = T[m]
        eps_t = 1e-12 * max(1.0, t)
        if not const:
            while kp + 1 < kt.shape[0] and kt[kp + 1] <= t + eps_t:
                kp += 1
            while kp > 0 and kt[kp] > t + eps_t:
                kp -= 1
        xf, vel, acc = _kin(t, const, x0, V, kt, kx, kv, kk, ka, kp)
        for i in range(nt):
            z, sl, k = _road(rx, rz, rs, rlo[i], rhi[i], xf - toff[i], kidx[i])
            kidx[i] = k
            if split and t > 0.0 and not SW[m]:
                npts = rhi[i] - rlo[i]
                for j in range(k, min(k + 2, npts)):
                    if abs(tk[tklo[i] + j] - t) <= eps_t:
                        sl = rs[rlo[i] + j] if j < npts - 1 else 0.0
            ZR[m, i] = z
            SR[m, i] = sl


class RoadOfRows:
    """The road under the tyres of one run at any of its rows (:func:`_road_rows`): the kernel
    does not write it (a third of the bytes of a half car's row)."""

    def __init__(self, model, split):
        self._args = model
        self._split = split
        self.n_tyres = model[13].shape[0]

    def __call__(self, t, is_switch):
        """``(road [m], slope [-])`` at the rows of instants ``t`` [s], shape
        ``(len(t), n_tyres)``; ``is_switch`` marks the switch rows."""
        t = np.ascontiguousarray(t, dtype=float)
        sw = np.ascontiguousarray(is_switch, dtype=np.bool_)
        Z = np.empty((t.size, self.n_tyres))
        S = np.empty((t.size, self.n_tyres))
        (const, x0, V, kt, kx, kv, kk, ka, rx, rz, rs, rlo, rhi, toff, tk, tklo) = self._args
        _road_rows(t, sw, const, x0, V, kt, kx, kv, kk, ka, rx, rz, rs, rlo, rhi, toff, tk,
                   tklo, self._split, np.zeros(self.n_tyres, dtype=np.int64), Z, S)
        return Z, S


def _contact_rows(m, c0, event_row, event_axle):
    """Contact flags of ``m`` rows (int8, shape (m, n_tyres)) from the flags ``c0`` before the
    first row and the tyre switches (rows ascending): each switch toggles its tyre from its
    row on."""
    out = np.empty((m, len(c0)), dtype=np.int8)
    for i, state in enumerate(c0):
        rows = event_row[event_axle == i]
        start = 0
        for r in rows:
            out[start:r, i] = state
            state = 1 - state
            start = r
        out[start:, i] = state
    return out


class KernelOutput:
    """Full-resolution output of :func:`integrate`: one row per grid instant and per switch.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Instants [s], ascending (a switch on a grid instant gives two rows).
    q, qdot, qddot : ndarray, shape (m, n)
        Coordinates of the system [m, rad], rates [m/s, rad/s], accelerations [m/s^2, rad/s^2];
        at a switch the acceleration after it.
    road, slope : ndarray, shape (m, n_tyres)
        Road elevation [m] and slope [-] under each tyre (the slope of the piece ahead at a
        sample point). Given, or computed when first read by ``road_of_rows`` (a
        :class:`RoadOfRows`), from the rows' instants.
    force : ndarray, shape (m, n_tyres)
        Contact forces [N] (SPEC 4), zero airborne.
    contact : ndarray of int8, shape (m, n_tyres)
        1 in contact (after the switch at a switch row). Given, or computed when first read
        from ``contact0`` (the flags before the first row's switches) and the tyre switches.
    stop : ndarray of int8, shape (m, n_elements)
        Stop state of each element: 0 free, +1 on the bump stop, -1 on the rebound stop.
    is_switch : ndarray of bool, shape (m,)
        Given, or computed when first read from the switch rows.
    event_axle, event_kind, event_row : ndarray, shape (k,)
        Tyre switches: tyre index, kind (0 lift-off, 1 re-contact) and row.
    element_index, element_kind, element_row : ndarray
        Element switches: element index, kind (:data:`STOP_KINDS`) and row.
    """

    __slots__ = ("t", "q", "qdot", "qddot", "_road", "_slope", "force", "_contact", "stop",
                 "_is_switch", "event_axle", "event_kind", "event_row", "element_index",
                 "element_kind", "element_row", "road_of_rows", "contact0")

    def __init__(self, **kw):
        self._road = self._slope = self.road_of_rows = None
        self._contact = self._is_switch = self.contact0 = None
        self.stop = None
        self.element_index = np.zeros(0, dtype=np.int64)
        self.element_kind = np.zeros(0, dtype=np.int8)
        self.element_row = np.zeros(0, dtype=np.int64)
        for k, val in kw.items():
            setattr(self, k, val)
        if self.stop is None:
            self.stop = np.zeros((self.t.size, 0), dtype=np.int8)

    @property
    def road_pending(self) -> bool:
        """Whether the road under the tyres is still to be computed (``road_of_rows``)."""
        return self._road is None and self.road_of_rows is not None

    def _fill_road(self):
        self._road, self._slope = self.road_of_rows(self.t, self.is_switch)

    @property
    def road(self):
        if self.road_pending:
            self._fill_road()
        return self._road

    @road.setter
    def road(self, value):
        self._road = value

    @property
    def slope(self):
        if self._slope is None and self.road_of_rows is not None:
            self._fill_road()
        return self._slope

    @slope.setter
    def slope(self, value):
        self._slope = value

    @property
    def contact(self):
        if self._contact is None:
            self._contact = _contact_rows(self.t.size, self.contact0, self.event_row,
                                          self.event_axle)
        return self._contact

    @contact.setter
    def contact(self, value):
        self._contact = value

    @property
    def is_switch(self):
        if self._is_switch is None:
            sw = np.zeros(self.t.size, dtype=np.bool_)
            sw[self.event_row] = True
            sw[self.element_row] = True
            self._is_switch = sw
        return self._is_switch

    @is_switch.setter
    def is_switch(self, value):
        self._is_switch = value

    def road_rows(self, rows):
        """Road elevation [m] under each tyre at the rows ``rows`` (indices or a slice), shape
        ``(k, n_tyres)``, computed for those rows only while the whole is not."""
        if not self.road_pending:
            return self._road[rows]
        return self.road_of_rows(self.t[rows], self.is_switch[rows])[0]

    @property
    def event_t(self):
        return self.t[self.event_row]

    @property
    def element_t(self):
        return self.t[self.element_row]


def as_system(vehicle):
    """The :class:`~bumpsim.system.MechanicalSystem` of ``vehicle`` (itself if it is one)."""
    from ..system import MechanicalSystem
    if isinstance(vehicle, MechanicalSystem):
        return vehicle
    return vehicle.system()


def _slopes(x, z):
    return np.diff(z) / np.diff(x)


def _pack_roads(roads):
    """Concatenate the distinct road lines (the same arrays given twice are stored once)."""
    xs, zs, ss, lo, hi = [], [], [], [], []
    seen = {}
    pos = 0
    for x, z in roads:
        key = (id(x), id(z))
        if key not in seen:
            x = np.ascontiguousarray(x, dtype=float)
            z = np.ascontiguousarray(z, dtype=float)
            if x.size < 2:
                raise ValueError("a road line needs at least two samples")
            seen[key] = (pos, pos + x.size)
            xs.append(x)
            zs.append(z)
            ss.append(np.append(_slopes(x, z), 0.0))
            pos += x.size
        a, b_ = seen[key]
        lo.append(a)
        hi.append(b_)
    return (np.concatenate(xs), np.concatenate(zs), np.concatenate(ss),
            np.array(lo, dtype=np.int64), np.array(hi, dtype=np.int64))


def kinematics_arrays(speed, x_start):
    """Arrays of the front-axle kinematics the kernels take: ``(const, V, t_nodes, x_nodes,
    v_nodes, dv/dx, acceleration, piece at t = 0)``. ``speed`` is a number [m/s] or a
    :class:`bumpsim.SpeedProfile`."""
    if np.isscalar(speed) or getattr(speed, "is_constant", False):
        V = float(speed) if np.isscalar(speed) else float(speed.v[0])
        e = np.zeros(1)
        return True, V, e, e, e, e, e, 0
    t, x, v, k, a, p0 = speed.kernel_arrays(x_start)
    return False, float(speed.speed_at(x_start)), t, x, v, k, a, p0


_NO_GRID = np.zeros(0)


def _output_arrays(rows, n, nt, ne):
    """The output rows of one :meth:`NewmarkRun.advance` call, carved from one block.

    One large allocation instead of ten: numpy backs it with transparent huge pages, so
    first writing it costs a few page faults instead of one per 4 kB page (about half the
    time of a 200 m crossing went into those faults). ``(T, Q, QD, QDD, FC, ES)``, each
    C-contiguous.
    """
    layout = ((None, np.float64), (n, np.float64), (n, np.float64), (n, np.float64),
              (nt, np.float64), (ne, np.int8))
    sizes = [rows * (1 if w is None else w) * np.dtype(d).itemsize for w, d in layout]
    block = np.empty(sum(sizes), dtype=np.uint8)
    out = []
    pos = 0
    for (w, dtype), size in zip(layout, sizes):
        a = block[pos:pos + size].view(dtype)
        out.append(a if w is None else a.reshape(rows, w))
        pos += size
    return tuple(out)


class NewmarkRun:
    """One crossing integrated by Newmark's method with located switches, in as many calls of
    :meth:`advance` as wanted (a long crossing is then never held whole in memory).

    Parameters
    ----------
    system : bumpsim.system.MechanicalSystem
        The vehicle (``Vehicle.system()``, ``QuarterCar.system()``, ...).
    roads : sequence of (x, z)
        Road samples [m] under each tyre of the system, in the order of ``system.tyres``,
        each piecewise linear between its samples. Tyre ``i`` is at ``x_front(t) -
        offset_i``.
    speed : float or bumpsim.SpeedProfile
        Forward speed V [m/s], > 0, or the front axle's speed profile ``v(x)``.
    x_start : float
        Front-axle position at t = 0 [m].
    q0 : ndarray, shape (n,)
        Initial displacements [m, rad] (velocities are zero, every tyre in contact).
    dt : float
        Regular step [s].
    beta, gamma : float
        Newmark parameters [-] (1/4, 1/2: average acceleration, unconditionally stable).
    split_at_samples : bool
        End a sub-step wherever a tyre passes a road sample (a kink of the piecewise-linear
        road, where the road rate ``dZ/dt`` jumps), and recompute the acceleration there. This
        keeps second-order convergence on sampled roads.
    """

    def __init__(self, system, roads, speed, x_start, q0, *, dt, beta=0.25, gamma=0.5,
                 split_at_samples=True):
        sys_ = as_system(system)
        n = sys_.n_dof
        tyres = sys_.tyres
        nt = len(tyres)
        if len(roads) != nt:
            raise ValueError(f"{nt} tyres need {nt} road lines, got {len(roads)}")
        Mm = np.ascontiguousarray(sys_.mass)
        tdof = np.array([t.dof for t in tyres], dtype=np.int64)
        Kt = np.array([t.stiffness for t in tyres], dtype=float)
        Ct = np.array([t.damping for t in tyres], dtype=float)
        Fst = np.array([t.static_load for t in tyres], dtype=float)
        toff = np.array([t.offset for t in tyres], dtype=float)
        rx, rz, rs, rlo, rhi = _pack_roads(roads)
        els = sys_.elements
        ne = len(els)
        eg = np.array([e.g for e in els], dtype=float).reshape(ne, n)
        ekb = np.array([e.bump_stiffness if e.has_bump_stop else 0.0 for e in els])
        ecb = np.array([e.bump_clearance if e.has_bump_stop else 0.0 for e in els])
        ekr = np.array([e.rebound_stiffness if e.has_rebound_stop else 0.0 for e in els])
        ecr = np.array([e.rebound_clearance if e.has_rebound_stop else 0.0 for e in els])
        edc = np.array([e.damping_rebound - e.damping for e in els], dtype=float)
        b = np.ascontiguousarray(sys_.load_transfer, dtype=float)
        x0 = float(x_start)
        const, V, kt, kx, kv, kk, ka, kp0 = kinematics_arrays(speed, x0)
        # instants at which each tyre passes each sample of its road, then the speed nodes
        lists = []
        for i in range(nt):
            xr = rx[rlo[i]:rhi[i]] + toff[i]
            lists.append((xr - x0) / V if const else speed.time_at(xr, x0))
        lists.append(kt[1:] if not const else np.zeros(0))
        tklo = np.cumsum([0] + [a.size for a in lists[:-1]]).astype(np.int64)
        tkhi = tklo + np.array([a.size for a in lists], dtype=np.int64)
        tk = np.concatenate(lists)
        # tolerances of the event roots: force [N] for tyres in contact, gap [m] airborne,
        # deflection [m] for stops, deflection rate [m/s] for dampers
        tol = np.concatenate([1e-10 * Fst, np.full(2 * ne, 1e-13), np.full(ne, 1e-12)])
        self._model = (Mm, bool(np.all(Mm == np.diag(np.diag(Mm)))), sys_.stiffness,
                       sys_.damping, tdof, Kt, Ct, Fst, toff, rx, rz, rs, rlo, rhi, tk, tklo,
                       tkhi, eg, ecb, ekb, ecr, ekr, edc, b, const, x0, V, kt, kx, kv, kk, ka)
        self._numerics = (float(dt), float(beta), float(gamma))
        self.road_of_rows = RoadOfRows((const, x0, V, kt, kx, kv, kk, ka, rx, rz, rs, rlo, rhi,
                                        toff, tk, tklo), bool(split_at_samples))
        """The road under the tyres at any rows of the run (:class:`RoadOfRows`)."""
        self._tol = tol
        self._split = bool(split_at_samples)
        self.n_dof, self.n_tyres, self.n_elements = n, nt, ne
        # the workspace: the state carried from one call to the next, scratch, and the cache
        # of switch states
        q0 = np.ascontiguousarray(q0, dtype=float)
        s0 = eg @ q0 if ne else np.zeros(0)
        st0 = np.zeros(ne, dtype=np.int64)
        st0[(ekb > 0) & (s0 > ecb)] = 1          # stop states at the start (free at static
        st0[(ekr > 0) & (s0 < -ecr)] = -1        # equilibrium, unless the start is deflected)
        nevf = nt + 3 * ne
        fw = np.zeros((14, n))
        fw[0] = q0
        iw = np.zeros((3, nt + 1), dtype=np.int64)
        iw[2, 0] = kp0
        self._work = [np.full(CACHE_SIZE, -1, dtype=np.int64),          # keys
                      np.zeros((CACHE_SIZE, n, n)), np.zeros((CACHE_SIZE, n, n)),  # K(c), C(c)
                      np.zeros((CACHE_SIZE, n, n)), np.zeros((CACHE_SIZE, n)),     # S^-1, F(c)
                      np.zeros(2, dtype=np.int64),                                 # slots
                      fw, np.zeros((n, n + 1)), np.zeros((7, nt)), iw,
                      np.zeros((5, max(nt + 1, nevf)), dtype=np.bool_), st0,
                      np.zeros(ne, dtype=np.int64), np.zeros(nevf)]
        self._first = True
        self.t = None
        """Instant [s] the run has reached (None before the first call)."""

    def advance(self, t_grid, event_capacity=256) -> KernelOutput:
        """Integrate over the grid instants ``t_grid`` [s] and return their rows.

        ``t_grid`` is an array, or a :class:`bumpsim._checks.RegularGrid` (the whole run in
        one call, its instants computed in the kernel).

        On the first call ``t_grid[0]`` is the start (t = 0, written as the first row); on the
        next ones it must be the instant the previous call ended on (not written again).
        Steps are of ``dt`` except possibly the last. ``event_capacity`` is the initial room
        for switch instants, grown automatically if exceeded.
        """
        if isinstance(t_grid, RegularGrid):
            # the instants computed in the kernel: no array of them
            if not self._first:
                raise ValueError("a RegularGrid is integrated in one call, from t = 0")
            grid = (0, t_grid.n_full, t_grid.last, t_grid.size)
            n_rows, t_last = t_grid.size, t_grid.last
            t_grid = _NO_GRID
        else:
            t_grid = np.ascontiguousarray(t_grid, dtype=float)
            if not self._first and t_grid[0] != self.t:
                raise ValueError(f"the run is at t = {self.t!r} s, the grid starts at "
                                 f"{t_grid[0]!r} s")
            grid = (0, -1, 0.0, t_grid.shape[0])
            n_rows, t_last = t_grid.shape[0], float(t_grid[-1])
        n, nt, ne = self.n_dof, self.n_tyres, self.n_elements
        dt, beta, gamma = self._numerics
        saved = [w.copy() for w in self._work]
        # contact flags at the call's start (every tyre in contact at t = 0)
        c0 = np.ones(nt, dtype=np.int8) if self._first else saved[10][0, :nt].astype(np.int8)
        cap = int(event_capacity)
        while True:
            rows = n_rows + cap
            out = _output_arrays(rows, n, nt, ne)
            ev_item = np.empty(cap, dtype=np.int64)
            ev_kind = np.empty(cap, dtype=np.int8)
            ev_row = np.empty(cap, dtype=np.int64)
            m, nev = _kernel(*self._model, t_grid, grid, self._first, dt, beta, gamma,
                             *self._work,
                             *out, ev_item, ev_kind, ev_row, self._tol, self._split, (0,) * n,
                             (0,) * nt)
            if nev <= cap:
                break
            for w, s in zip(self._work, saved):     # out of room: from the call's start again
                w[...] = s
            cap *= 4
        self._first = False
        self.t = t_last
        T, Q, QD, QDD, FC, ES = out
        ev_item, ev_kind, ev_row = ev_item[:nev], ev_kind[:nev], ev_row[:nev]
        is_tyre = ev_item < nt
        is_el = ~is_tyre
        el_index = np.where(ev_item[is_el] < nt + 2 * ne, (ev_item[is_el] - nt) // 2,
                            ev_item[is_el] - nt - 2 * ne)
        return KernelOutput(t=T[:m], q=Q[:m], qdot=QD[:m], qddot=QDD[:m],
                            road_of_rows=self.road_of_rows, force=FC[:m], stop=ES[:m],
                            contact0=c0, event_axle=ev_item[is_tyre].astype(np.int8),
                            event_kind=ev_kind[is_tyre], event_row=ev_row[is_tyre],
                            element_index=el_index.astype(np.int64),
                            element_kind=ev_kind[is_el], element_row=ev_row[is_el])


def integrate(system, roads, speed, t_grid, x_start, q0, *, dt, beta=0.25, gamma=0.5,
              split_at_samples=True, event_capacity=256) -> KernelOutput:
    """Integrate one crossing with Newmark's method and located switches.

    The whole crossing in one call of :class:`NewmarkRun` (see there for the parameters);
    ``t_grid`` [s] are the grid instants, increasing, ``t_grid[0] = 0``, steps of ``dt`` except
    possibly the last.
    """
    run = NewmarkRun(system, roads, speed, x_start, q0, dt=dt, beta=beta, gamma=gamma,
                     split_at_samples=split_at_samples)
    return run.advance(t_grid, event_capacity=event_capacity)
