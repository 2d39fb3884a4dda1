"""Compiled march of the exact integrator (see :mod:`bumpsim.integrators.exact`).

The state of a crossing is the augmented vector

    y = [q (n), q' (n), w0 (nt), w1 (nt), 1]

with ``w0_i = Kt_i Z_i + Ct_i V S_i`` the road load of tyre ``i`` and ``w1_i = Kt_i V S_i`` its
rate (``w0' = w1``, ``w1' = 0`` on a piece, the last entry constant). In every switch state the
system is ``y' = Abar y`` exactly, so on a piece of length ``h`` ``y(h) = e^{Abar h} y(0)``.

Propagators are Taylor sums of ``e^{Abar h}`` with ``rho h <= 1/2`` (``rho`` the spectral radius
of the stiffest switch state, pieces are split to that length by the front), exact to round-off
with TAYLOR_ORDER terms. Inside a piece (switch location, partial pieces, extrema) the solution
is the Taylor polynomial ``y(a + s) = sum_k (Abar^k y(a) / k!) s^k``, so every event function,
the contact force and its integrals are scalar polynomials there.

Every function here allocates nothing (numba without reference counting, ``_nrt=False``); all
arrays come from the Python front. ``tag`` (a tuple of ``n`` zeros) makes ``n`` a compile-time
constant of the kernel.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .newmark import LIFTOFF, illinois_step, state_key, switch

TAYLOR_ORDER = 20
"""Terms of the Taylor sums [-]: with ``rho h <= 1/2`` the remainder is below 1e-25 relative."""
N_SAMPLES = 16
"""Points at which a suspected event function is sampled on a piece before its root is refined
[-]: with ``rho h <= 1/2`` no mode turns by more than 1/2 rad between two samples."""
ROOT_BRACKET = 1e-13
"""Width [s] at which a switch-instant bracket is accepted."""
MAX_SWITCHES_PER_PIECE = 16

# margins of the cheap test on each piece (cubic Hermite interpolant of an event function from
# its values and rates at the piece ends): its error is below (rho h)^4 / 384 <= 1.6e-4 of the
# function's oscillation amplitude, far inside these margins, so a piece the test clears holds
# no sign change of the event function
FORCE_MARGIN = 0.02     # [-] of the static load
GAP_MARGIN = 2e-4       # [m]
STOP_MARGIN = 5e-4      # [m]
RATE_MARGIN = 2e-3      # [m/s]
GRAZE_LEVEL = 1e-9      # [-] of the static load: a grazing re-contact needs the would-be
                        # force above this (the lift-off leaves it at round-off, ~1e-13)
GAP_HAIR = 1e-13        # [m] a re-contact, a stop switch need the compression or the
RATE_HAIR = 1e-12       # [m/s] deflection (rate) past zero by this: a switch leaves its event
                        # function at round-off on the far side, which must not count again
METRIC_MARGIN = 1e-3    # [-] of the static load: extrema and the Fst crossings of D(%)


# status codes of _march
DONE = 0
NEED_ROOM = 1

_JIT = dict(cache=True, error_model="numpy", _nrt=False, fastmath={"reassoc", "contract"})
_JIT_INLINE = dict(_JIT, inline="always")

# Quadrature of F^2 and F^4 on a whole piece [0, h]: the Lobatto rule with end derivatives,
#   int_0^h g = h [HL_E (g(0) + g(h)) + HL_D h (g'(0) - g'(h)) + HL_W (g(x1 h) + g(x2 h))],
# x = (1 -+ 1/sqrt 7) / 2, exact to degree 7 like 4-point Gauss-Legendre (its error constant is
# 2.5 times Gauss-Legendre's), with two interior nodes instead of four: the end values and
# rates of F are exact and known anyway (the event test). Partial pieces: 8-point
# Gauss-Legendre on the Taylor polynomial.
HL_X = np.array([0.5 * (1.0 - 1.0 / np.sqrt(7.0)), 0.5 * (1.0 + 1.0 / np.sqrt(7.0))])
HL_W = np.full(2, 49.0 / 135.0)
HL_E = 37.0 / 270.0
HL_D = 1.0 / 180.0
_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)
GL8_X = 0.5 * (_GL8_X + 1.0)
GL8_W = 0.5 * _GL8_W


# ----------------------------------------------------------------------------- switch states
@njit(**_JIT)
def build_state(slot, c, st, dm, Minv, Kb, Cb, tdof, Kt, Ct, Fst, eg, ecb, ekb, ecr, ekr, edc,
                Abar, Ks, Cs, f, n):
    """Fill ``Abar[slot]`` for the switch state ``(c, st, dm)`` (scratch ``Ks, Cs, f``)."""
    m = Abar.shape[1]
    nt = tdof.shape[0]
    ne = eg.shape[0]
    W0 = 2 * n
    W1 = 2 * n + nt
    for i in range(n):
        f[i] = 0.0
        for j in range(n):
            Ks[i, j] = Kb[i, j]
            Cs[i, j] = Cb[i, j]
    for i in range(nt):
        if c[i]:
            Ks[tdof[i], tdof[i]] += Kt[i]
            Cs[tdof[i], tdof[i]] += Ct[i]
        else:
            f[tdof[i]] -= Fst[i]
    for e in range(ne):
        kk = 0.0
        if st[e] == 1:
            kk = ekb[e]
            for i in range(n):
                f[i] += ekb[e] * ecb[e] * eg[e, i]
        elif st[e] == -1:
            kk = ekr[e]
            for i in range(n):
                f[i] -= ekr[e] * ecr[e] * eg[e, i]
        cc = edc[e] if dm[e] == 1 else 0.0
        for i in range(n):
            for j in range(n):
                Ks[i, j] += kk * eg[e, i] * eg[e, j]
                Cs[i, j] += cc * eg[e, i] * eg[e, j]
    for i in range(m):
        for j in range(m):
            Abar[slot, i, j] = 0.0
    for i in range(n):
        Abar[slot, i, n + i] = 1.0
    for i in range(n):
        r = n + i
        for j in range(n):
            sk = 0.0
            sc = 0.0
            for k in range(n):
                sk += Minv[i, k] * Ks[k, j]
                sc += Minv[i, k] * Cs[k, j]
            Abar[slot, r, j] = -sk
            Abar[slot, r, n + j] = -sc
        sf = 0.0
        for k in range(n):
            sf += Minv[i, k] * f[k]
        Abar[slot, r, m - 1] = sf
        for t in range(nt):
            if c[t]:
                Abar[slot, r, W0 + t] = Minv[i, tdof[t]]
    for t in range(nt):
        Abar[slot, W0 + t, W1 + t] = 1.0


@njit(**_JIT)
def build_prop(slot, li, h, Abar, FK, P, I1, GR, glx, tdof, T, T2, n):
    """Propagator ``P[slot, li] = e^{Abar h}[:2n]`` (Taylor sum), the row of the force integral
    ``I1[slot, li, i] = c_i int_0^h e^{Abar s} ds`` and the force rows at the interior
    quadrature nodes ``x_k`` (``glx``, :data:`HL_X`), ``GR[slot, li, k, i] = c_i e^{Abar h
    x_k}``, of every tyre, from the force's Taylor rows ``FK[slot, i, k] = c_i Abar^k / k!``
    (:func:`build_fk`)."""
    m = Abar.shape[1]
    nt = tdof.shape[0]
    K = TAYLOR_ORDER
    # T = (Abar h)^k / k!, accumulated into P
    for i in range(m):
        for j in range(m):
            T[i, j] = 1.0 if i == j else 0.0
    for i in range(2 * n):
        for j in range(m):
            P[slot, li, i, j] = T[i, j]
    for k in range(1, K + 1):
        for i in range(m):
            for j in range(m):
                acc = 0.0
                for l in range(m):
                    acc += T[i, l] * Abar[slot, l, j]
                T2[i, j] = acc * h / k
        for i in range(m):
            for j in range(m):
                T[i, j] = T2[i, j]
        for i in range(2 * n):
            for j in range(m):
                P[slot, li, i, j] += T[i, j]
    # rows of the force: r_k = c Abar^k / k!; I1 = sum r_k h^(k+1)/(k+1), GR = sum r_k (h x)^k
    ng = glx.shape[0]
    for t in range(nt):
        for j in range(m):
            I1[slot, li, t, j] = 0.0
            for g in range(ng):
                GR[slot, li, g, t, j] = 0.0
        for k in range(K + 1):
            hk = h ** (k + 1) / (k + 1)
            for j in range(m):
                rk = FK[slot, t, k, j]
                I1[slot, li, t, j] += rk * hk
                for g in range(ng):
                    GR[slot, li, g, t, j] += rk * (h * glx[g]) ** k


# ----------------------------------------------------------------------------- functionals
@njit(**_JIT_INLINE)
def fval(kind, idx, y, n, nt, tdof, Kt, Ct, Fst, eg, ecb, ecr):
    """Linear functional ``kind`` of ``y``: 0 contact force of tyre ``idx`` [N] (the would-be
    force when airborne), 1 tyre compression ``delta`` [m], 2 ``s - cb``, 3 ``s + cr`` [m] of
    element ``idx``, 4 its deflection rate ``s'`` [m/s]."""
    m = y.shape[0]
    if kind == 0:
        d = tdof[idx]
        return Fst[idx] * y[m - 1] + y[2 * n + idx] - Kt[idx] * y[d] - Ct[idx] * y[n + d]
    if kind == 1:
        d = tdof[idx]
        return ((Fst[idx] * y[m - 1] + y[2 * n + idx] - Ct[idx] / Kt[idx] * y[2 * n + nt + idx])
                / Kt[idx] - y[d])
    acc = 0.0
    if kind == 4:
        for i in range(n):
            acc += eg[idx, i] * y[n + i]
        return acc
    for i in range(n):
        acc += eg[idx, i] * y[i]
    if kind == 2:
        return acc - ecb[idx] * y[m - 1]
    return acc + ecr[idx] * y[m - 1]


@njit(**_JIT_INLINE)
def deriv(Abar, slot, y, yd, n, nt):
    """``yd = Abar y`` on the entries the functionals read (q', q'', w0')."""
    m = y.shape[0]
    for i in range(n):
        yd[i] = y[n + i]
    for i in range(n):
        acc = 0.0
        for j in range(m):
            acc += Abar[slot, n + i, j] * y[j]
        yd[n + i] = acc
    for t in range(nt):
        yd[2 * n + t] = y[2 * n + nt + t]
        yd[2 * n + nt + t] = 0.0
    yd[m - 1] = 0.0


@njit(**_JIT_INLINE)
def hermite_bounds(f0, d0, f1, d1, h):
    """Bounds on ``[0, h]`` that enclose :func:`hermite_range`, without a root: the
    interpolant departs from its chord by ``t (1-t) [(h d0 - df)(1-t) - (h d1 - df) t]``
    (``df = f1 - f0``, ``t`` in [0, 1]), at most ``4/27 (|h d0 - df| + |h d1 - df|)``."""
    df = f1 - f0
    e = (4.0 / 27.0) * (abs(h * d0 - df) + abs(h * d1 - df))
    return min(f0, f1) - e, max(f0, f1) + e


@njit(**_JIT_INLINE)
def hermite_range(f0, d0, f1, d1, h):
    """Smallest and largest value on ``[0, h]`` of the cubic Hermite interpolant of the values
    ``f0, f1`` and rates ``d0, d1`` at the ends."""
    lo = min(f0, f1)
    hi = max(f0, f1)
    # p(t) = f0 + a t + b t^2 + c t^3 on t in [0, 1], slopes scaled by h
    a = d0 * h
    b = 3.0 * (f1 - f0) - 2.0 * d0 * h - d1 * h
    c = 2.0 * (f0 - f1) + d0 * h + d1 * h
    # p'(t) = a + 2 b t + 3 c t^2
    A = 3.0 * c
    B = 2.0 * b
    C = a
    if abs(A) < 1e-300:
        if abs(B) > 1e-300:
            t = -C / B
            if 0.0 < t < 1.0:
                v = f0 + t * (a + t * (b + t * c))
                lo = min(lo, v)
                hi = max(hi, v)
        return lo, hi
    disc = B * B - 4.0 * A * C
    if disc < 0.0:
        return lo, hi
    sq = math.sqrt(disc)
    for t in ((-B - sq) / (2.0 * A), (-B + sq) / (2.0 * A)):
        if 0.0 < t < 1.0:
            v = f0 + t * (a + t * (b + t * c))
            lo = min(lo, v)
            hi = max(hi, v)
    return lo, hi


@njit(**_JIT_INLINE)
def func_index(kind, idx, nt):
    """Row of functional ``kind`` of tyre or element ``idx`` in ``FK`` (see :func:`build_fk`)."""
    if kind < 2:
        return kind * nt + idx
    return 2 * nt + 3 * idx + (kind - 2)


@njit(**_JIT)
def build_fk(slot, Abar, FK, n, tdof, Kt, Ct, Fst, eg, ecb, ecr, r, r2):
    """Taylor rows of every functional in the state of ``slot``:
    ``FK[slot, f, k] = phi_f Abar^k / k!`` (k = 0..TAYLOR_ORDER), ``phi_f`` the row of
    :func:`fval` (tyre forces, tyre compressions, then per element ``s - cb``, ``s + cr``,
    ``s'``), so that a functional's Taylor coefficients on a piece are ``FK[slot, f] @ y``."""
    m = Abar.shape[1]
    nt = tdof.shape[0]
    ne = eg.shape[0]
    for f in range(2 * nt + 3 * ne):
        for j in range(m):
            r[j] = 0.0
        if f < nt:
            d = tdof[f]
            r[m - 1] = Fst[f]
            r[2 * n + f] = 1.0
            r[d] = -Kt[f]
            r[n + d] = -Ct[f]
        elif f < 2 * nt:
            t = f - nt
            d = tdof[t]
            r[m - 1] = Fst[t] / Kt[t]
            r[2 * n + t] = 1.0 / Kt[t]
            r[2 * n + nt + t] = -Ct[t] / Kt[t] / Kt[t]
            r[d] = -1.0
        else:
            e = (f - 2 * nt) // 3
            kind = 2 + (f - 2 * nt) % 3
            for i in range(n):
                if kind == 4:
                    r[n + i] = eg[e, i]
                else:
                    r[i] = eg[e, i]
            if kind == 2:
                r[m - 1] = -ecb[e]
            elif kind == 3:
                r[m - 1] = ecr[e]
        for j in range(m):
            FK[slot, f, 0, j] = r[j]
        for k in range(1, TAYLOR_ORDER + 1):
            for j in range(m):
                acc = 0.0
                for l in range(m):
                    acc += r[l] * Abar[slot, l, j]
                r2[j] = acc / k
            for j in range(m):
                r[j] = r2[j]
                FK[slot, f, k, j] = r2[j]


@njit(**_JIT_INLINE)
def fdot(FK, slot, f, k, y):
    """``FK[slot, f, k] @ y``: the k-th Taylor coefficient of functional ``f`` at ``y``."""
    acc = 0.0
    for j in range(y.shape[0]):
        acc += FK[slot, f, k, j] * y[j]
    return acc


@njit(**_JIT)
def fcoeffs(FK, slot, f, y, pc):
    """Taylor coefficients ``pc`` of functional ``f`` on a piece that starts in state ``y``."""
    m = y.shape[0]
    for k in range(TAYLOR_ORDER + 1):
        acc = 0.0
        for j in range(m):
            acc += FK[slot, f, k, j] * y[j]
        pc[k] = acc


# ----------------------------------------------------------------------------- Taylor pieces
@njit(**_JIT)
def krylov(Abar, slot, y, kv):
    """``kv[k] = Abar^k y / k!`` for k = 0..TAYLOR_ORDER."""
    m = y.shape[0]
    for j in range(m):
        kv[0, j] = y[j]
    for k in range(1, TAYLOR_ORDER + 1):
        for i in range(m):
            acc = 0.0
            for j in range(m):
                acc += Abar[slot, i, j] * kv[k - 1, j]
            kv[k, i] = acc / k


@njit(**_JIT_INLINE)
def taylor_state(kv, s, out):
    """``out = y(a + s)`` from the Krylov vectors of ``y(a)``."""
    m = out.shape[0]
    for j in range(m):
        acc = kv[TAYLOR_ORDER, j]
        for k in range(TAYLOR_ORDER - 1, -1, -1):
            acc = acc * s + kv[k, j]
        out[j] = acc


@njit(**_JIT)
def coeffs(kind, idx, kv, pc, n, nt, tdof, Kt, Ct, Fst, eg, ecb, ecr):
    """Taylor coefficients ``pc[k]`` of functional ``kind`` on the piece."""
    for k in range(TAYLOR_ORDER + 1):
        pc[k] = fval(kind, idx, kv[k], n, nt, tdof, Kt, Ct, Fst, eg, ecb, ecr)


@njit(**_JIT_INLINE)
def peval(pc, s):
    acc = pc[TAYLOR_ORDER]
    for k in range(TAYLOR_ORDER - 1, -1, -1):
        acc = acc * s + pc[k]
    return acc


@njit(**_JIT_INLINE)
def pderiv(pc, s):
    acc = TAYLOR_ORDER * pc[TAYLOR_ORDER]
    for k in range(TAYLOR_ORDER - 1, 0, -1):
        acc = acc * s + k * pc[k]
    return acc


@njit(**_JIT_INLINE)
def pint(pc, a, b):
    """``int_a^b p(s) ds``."""
    acc_b = pc[TAYLOR_ORDER] / (TAYLOR_ORDER + 1)
    acc_a = acc_b
    for k in range(TAYLOR_ORDER - 1, -1, -1):
        acc_b = acc_b * b + pc[k] / (k + 1)
        acc_a = acc_a * a + pc[k] / (k + 1)
    return acc_b * b - acc_a * a


@njit(**_JIT)
def first_post(pc, sigma, strict, level, a, b):
    """First ``s`` in ``[a, b]`` at which ``sigma (p(s) - level)`` is on the post-switch side
    (``> 0`` if ``strict`` else ``>= 0``), as the end past the root of a bracket narrower than
    ROOT_BRACKET; ``-1`` if there is none at the N_SAMPLES + 1 sample points."""
    ga = sigma * (peval(pc, a) - level)
    if (ga > 0.0) if strict else (ga >= 0.0):
        return a
    lo = a
    glo = ga
    for k in range(1, N_SAMPLES + 1):
        s = a + (b - a) * k / N_SAMPLES
        gs = sigma * (peval(pc, s) - level)
        if (gs > 0.0) if strict else (gs >= 0.0):
            # bracket [lo, s]: glo pre, gs post -> Illinois regula falsi
            hi = s
            ghi = gs
            side = 0
            for it in range(200):
                if hi - lo <= ROOT_BRACKET:
                    break
                c = hi - ghi * (hi - lo) / (ghi - glo)
                if not (lo < c < hi):
                    c = 0.5 * (lo + hi)
                gc = sigma * (peval(pc, c) - level)
                lo, hi, glo, ghi, side = illinois_step(
                    (gc > 0.0) if strict else (gc >= 0.0), c, gc, lo, hi, glo, ghi, side)
            return hi
        lo = s
        glo = gs
    return -1.0


@njit(**_JIT)
def roots_in(pc, level, a, b, out):
    """Roots of ``p(s) = level`` in ``(a, b)`` found from sign changes at N_SAMPLES + 1
    points, refined by Illinois regula falsi to 1e-15 s; returns how many (into ``out``)."""
    nr = 0
    lo = a
    glo = peval(pc, a) - level
    for k in range(1, N_SAMPLES + 1):
        s = a + (b - a) * k / N_SAMPLES
        gs = peval(pc, s) - level
        if (glo < 0.0 < gs) or (gs < 0.0 < glo):
            l = lo
            gl = glo
            hh = s
            gh = gs
            side = 0
            c = 0.5 * (l + hh)
            for it in range(200):
                c = hh - gh * (hh - l) / (gh - gl)
                if not (l < c < hh):
                    c = 0.5 * (l + hh)
                gc = peval(pc, c) - level
                if gc == 0.0 or hh - l <= 1e-15:
                    break
                l, hh, gl, gh, side = illinois_step((gc > 0.0) == (gh > 0.0), c, gc, l, hh, gl,
                                                    gh, side)
            if nr < out.shape[0]:
                out[nr] = c
                nr += 1
        lo = s
        glo = gs
    return nr


@njit(**_JIT)
def dpeval(pc, s):
    return pderiv(pc, s)


@njit(**_JIT)
def extrema_in(pc, a, b, dc, out):
    """Interior extrema of ``p`` in ``(a, b)``: roots of ``p'`` (coefficients into ``dc``)."""
    for k in range(TAYLOR_ORDER):
        dc[k] = (k + 1) * pc[k + 1]
    dc[TAYLOR_ORDER] = 0.0
    return roots_in(dc, 0.0, a, b, out)


# ----------------------------------------------------------------------------- metrics
@njit(**_JIT)
def poly_metrics(t, pc, a, b, Fst_t, seg, acc, dseg, dc, rts):
    """Accumulate the force metrics of tyre ``t`` in contact on ``[a, b]`` from the Taylor
    polynomial ``pc`` of its force: int F, int F^2, int F^4 (8-node Gauss-Legendre), extrema
    and the purged deficit of segment ``seg`` (``>= 0``)."""
    L = b - a
    if L <= 0.0:
        return
    acc[t, 0] += pint(pc, a, b)
    s2 = 0.0
    s4 = 0.0
    for g in range(8):
        f = peval(pc, a + L * GL8_X[g])
        f2 = f * f
        s2 += GL8_W[g] * f2
        s4 += GL8_W[g] * f2 * f2
    acc[t, 1] += s2 * L
    acc[t, 2] += s4 * L
    fa = peval(pc, a)
    fb = peval(pc, b)
    acc[t, 4] = max(acc[t, 4], fa, fb)
    acc[t, 5] = min(acc[t, 5], fa, fb)
    ne_ = extrema_in(pc, a, b, dc, rts)
    for k in range(ne_):
        f = peval(pc, rts[k])
        acc[t, 4] = max(acc[t, 4], f)
        acc[t, 5] = min(acc[t, 5], f)
    if seg >= 0:
        nr = roots_in(pc, Fst_t, a, b, rts)
        lo = a
        for k in range(nr + 1):
            hi = rts[k] if k < nr else b
            if hi > lo:
                mid = 0.5 * (lo + hi)
                if peval(pc, mid) < Fst_t:
                    dseg[t, seg] += Fst_t * (hi - lo) - pint(pc, lo, hi)
            lo = hi


# ----------------------------------------------------------------------------- the march
@njit(**_JIT)
def find_slot(slot, c, st, dm, keys, meta, have, Minv, Kb, Cb, tdof, Kt, Ct, Fst, eg, ecb, ekb,
              ecr, ekr, edc, Abar, FK, Ks, Cs, fsc, r, r2, n):
    """Cache slot of the switch state ``(c, st, dm)``, built when met first (or evicted);
    ``meta = [slots in use, next slot to evict]``; ``slot`` is the current guess."""
    nt = tdof.shape[0]
    ne = eg.shape[0]
    key = state_key(c, st, dm, nt, ne)
    if keys[slot] == key:
        return slot
    for s_ in range(meta[0]):
        if keys[s_] == key:
            return s_
    cap = keys.shape[0]
    if meta[0] < cap:
        found = meta[0]
        meta[0] += 1
    else:
        found = meta[1]
        meta[1] = (found + 1) % cap
    keys[found] = key
    for q_ in range(have.shape[1]):
        have[found, q_] = False
    build_state(found, c, st, dm, Minv, Kb, Cb, tdof, Kt, Ct, Fst, eg, ecb, ekb, ecr, ekr, edc,
                Abar, Ks, Cs, fsc, n)
    build_fk(found, Abar, FK, n, tdof, Kt, Ct, Fst, eg, ecb, ecr, r, r2)
    return found


@njit(**_JIT)
def flush_candidates(nc, cy, ci, cf, acc, Fst, FK, pc, dc, rts):
    """Evaluate the extremes inside the candidate pieces ``0 .. nc-1`` that can still reach
    past the tyre's extremes so far (bounds ``cf[q, 0]`` above, ``cf[q, 1]`` below, with
    METRIC_MARGIN) on their force polynomials; returns 0 (the buffer is empty)."""
    for q in range(nc):
        t = ci[q, 0]
        mg = METRIC_MARGIN * Fst[t]
        if cf[q, 0] + mg > acc[t, 4] or cf[q, 1] - mg < acc[t, 5]:
            fcoeffs(FK, ci[q, 1], t, cy[q], pc)
            k_ = extrema_in(pc, 0.0, cf[q, 2], dc, rts)
            for k in range(k_):
                f = peval(pc, rts[k])
                acc[t, 4] = max(acc[t, 4], f)
                acc[t, 5] = min(acc[t, 5], f)
    return 0


@njit(**_JIT)
def add_candidate(nc, t, slot, h, hi, lo, y, cy, ci, cf, acc, Fst, FK, pc, dc, rts):
    """Keep a whole piece of length ``h`` [s] that starts in state ``y`` as a candidate for an
    extreme of tyre ``t``'s force inside it (Hermite bounds ``hi``, ``lo`` [N]); a full buffer
    is first purged of the candidates the extremes so far have overtaken, then flushed.
    Returns the new count."""
    cap = ci.shape[0]
    if nc == cap:
        w = 0
        for q in range(nc):
            tq = ci[q, 0]
            mg = METRIC_MARGIN * Fst[tq]
            if cf[q, 0] + mg > acc[tq, 4] or cf[q, 1] - mg < acc[tq, 5]:
                if w != q:
                    ci[w, 0] = ci[q, 0]
                    ci[w, 1] = ci[q, 1]
                    for k in range(3):
                        cf[w, k] = cf[q, k]
                    for k in range(y.shape[0]):
                        cy[w, k] = cy[q, k]
                w += 1
        nc = w
        if nc == cap:
            nc = flush_candidates(nc, cy, ci, cf, acc, Fst, FK, pc, dc, rts)
    ci[nc, 0] = t
    ci[nc, 1] = slot
    cf[nc, 0] = hi
    cf[nc, 1] = lo
    cf[nc, 2] = h
    for k in range(y.shape[0]):
        cy[nc, k] = y[k]
    return nc + 1


@njit(**_JIT)
def slot_of(slot, nc, c, st, dm, keys, meta, have, Minv, Kb, Cb, tdof, Kt, Ct, Fst, eg, ecb,
            ekb, ecr, ekr, edc, Abar, FK, Ks, Cs, fsc, r, r2, n, cy, ci, cf, acc, pc, dc, rts):
    """:func:`find_slot` in the march: a full cache may evict a slot that candidates refer to,
    so they are evaluated first. Returns the slot and the candidates left."""
    if meta[0] >= keys.shape[0]:
        nc = flush_candidates(nc, cy, ci, cf, acc, Fst, FK, pc, dc, rts)
    return find_slot(slot, c, st, dm, keys, meta, have, Minv, Kb, Cb, tdof, Kt, Ct, Fst, eg,
                     ecb, ekb, ecr, ekr, edc, Abar, FK, Ks, Cs, fsc, r, r2, n), nc


@njit(**_JIT_INLINE)
def frange(FK, slot, f, y, y1, L):
    """Range of the cubic Hermite interpolant of functional ``f`` on a piece of length ``L``
    [s] from its values and rates at the start state ``y`` and the end state ``y1``."""
    return hermite_range(fdot(FK, slot, f, 0, y), fdot(FK, slot, f, 1, y),
                         fdot(FK, slot, f, 0, y1), fdot(FK, slot, f, 1, y1), L)


@njit(**_JIT)
def march(j0, npieces, hlen, lidx, Zs, Sl, sid, grid_end, tb, RZ, RS, V,
          Minv, Kb, Cb, tdof, Kt, Ct, Fst, eg, ecb, ekb, ecr, ekr, edc,
          keys, meta, Abar, FK, have, P, I1, GR, glx, glw,
          y, y1, yd0, yd1, yt, kv, pc, dc, rts, Ks, Cs, fsc, T, T2, r, r2,
          c, armed, st, dm, evtrig, frng, cy, ci, cf, acc, dseg, nlift, ist,
          rows, T_, Q, QD, QDD, ZR, SR, FC, CT, ES, SW, ev_item, ev_kind, ev_row, tag):
    """March the pieces ``j0 .. npieces-1`` of a crossing.

    ``y[:2n]`` holds the state at the start of piece ``j0``; ``ist = [slot, rows written,
    events recorded, next piece]``. With ``rows`` set, a row is written at every piece end
    flagged in ``grid_end`` and at every switch; metrics are accumulated in ``acc`` (per
    tyre: int F, int F^2, int F^4 [N^k s], airborne time [s], max F, min F [N]), ``dseg``
    (per tyre and D(%) segment: int max(Fst - F, 0) dt [N s]) and ``nlift``.
    Returns DONE, or NEED_ROOM when the event arrays are full (``ist[3]`` is the piece to
    resume from, with the state as at its start).
    """
    n = len(tag)
    m = y.shape[0]
    nt = tdof.shape[0]
    ne = eg.shape[0]
    W0 = 2 * n
    W1 = 2 * n + nt
    slot = ist[0]
    mrow = ist[1]
    nev = ist[2]
    cap_ev = ev_row.shape[0]
    dirty = True
    nc = 0
    carry = False       # the last piece was whole and quiet: its end values carry over
    if rows and mrow == 0:
        slot = find_slot(slot, c, st, dm, keys, meta, have, Minv, Kb, Cb, tdof, Kt, Ct,
                         Fst, eg, ecb, ekb, ecr, ekr, edc, Abar, FK, Ks, Cs, fsc, r, r2, n)
        for t in range(nt):
            y[W0 + t] = Kt[t] * RZ[0, t] + Ct[t] * V * RS[0, t]
            y[W1 + t] = Kt[t] * V * RS[0, t]
        y[m - 1] = 1.0
        write_row(0, tb[0], y, c, st, False, Abar, slot, yd0, n, tdof, Kt, Ct, Fst, V,
                  T_, Q, QD, QDD, ZR, SR, FC, CT, ES, SW)
        mrow = 1
    for j in range(j0, npieces):
        ist[3] = j
        h = hlen[j]
        # road of the piece into the augmented state
        for t in range(nt):
            y[W0 + t] = Kt[t] * Zs[j, t] + Ct[t] * V * Sl[j, t]
            y[W1 + t] = Kt[t] * V * Sl[j, t]
            # the load's jump at the piece start (y1 holds the last piece's end)
            frng[6, t] = y[W0 + t] - y1[W0 + t]
            frng[7, t] = y[W1 + t] - y1[W1 + t]
        y[m - 1] = 1.0
        if rows and nev + MAX_SWITCHES_PER_PIECE + 1 > cap_ev:
            nc = flush_candidates(nc, cy, ci, cf, acc, Fst, FK, pc, dc, rts)
            ist[0] = slot
            ist[1] = mrow
            ist[2] = nev
            return NEED_ROOM
        a = 0.0
        have_kv = False
        li = lidx[j]
        for guard in range(MAX_SWITCHES_PER_PIECE + 1):
            # ---- the switch state's slot (looked up only after a switch)
            if dirty:
                slot, nc = slot_of(slot, nc, c, st, dm, keys, meta, have, Minv, Kb, Cb, tdof,
                                   Kt, Ct, Fst, eg, ecb, ekb, ecr, ekr, edc, Abar, FK, Ks, Cs,
                                   fsc, r, r2, n, cy, ci, cf, acc, pc, dc, rts)
                dirty = False
            whole = a == 0.0 and li >= 0
            # ---- end of the piece (or of its remainder)
            if whole:
                if not have[slot, li]:
                    build_prop(slot, li, h, Abar, FK, P, I1, GR, glx, tdof, T, T2, n)
                    have[slot, li] = True
                for i in range(2 * n):
                    acc_ = 0.0
                    for k in range(m):
                        acc_ += P[slot, li, i, k] * y[k]
                    y1[i] = acc_
                for t in range(nt):
                    y1[W0 + t] = y[W0 + t] + h * y[W1 + t]
                    y1[W1 + t] = y[W1 + t]
                y1[m - 1] = 1.0
                have_kv = False
            else:
                krylov(Abar, slot, y, kv)
                ist[4] += 1
                have_kv = True
                taylor_state(kv, h - a, y1)
            # ---- which event functions may reach their post-switch side on [a, h]
            L = h - a
            anysus = False
            for t in range(nt):
                if c[t]:
                    if carry:
                        # after a quiet piece in the same state the force and its rate at
                        # this start are those at its end plus the load's jump
                        f0 = frng[4, t] + frng[6, t]
                        d0 = frng[5, t]
                        for u in range(nt):
                            d0 += (FK[slot, t, 1, W0 + u] * frng[6, u]
                                   + FK[slot, t, 1, W1 + u] * frng[7, u])
                    else:
                        f0 = fdot(FK, slot, t, 0, y)
                        d0 = fdot(FK, slot, t, 1, y)
                    f1 = fdot(FK, slot, t, 0, y1)
                    d1 = fdot(FK, slot, t, 1, y1)
                    frng[4, t] = f1
                    frng[5, t] = d1
                    frng[8, t] = f0
                    frng[9, t] = d0
                    # a cheap enclosure of the Hermite range; the range itself only where the
                    # enclosure says an event or a metric may need it
                    lo, hi = hermite_bounds(f0, d0, f1, d1, L)
                    mg = METRIC_MARGIN * Fst[t]
                    if (lo <= FORCE_MARGIN * Fst[t] or hi + mg > max(acc[t, 4], f0, f1)
                            or lo - mg < min(acc[t, 5], f0, f1)
                            or (sid[j, t] >= 0 and lo - mg < Fst[t] < hi + mg)):
                        lo, hi = hermite_range(f0, d0, f1, d1, L)
                    frng[0, t] = lo
                    frng[1, t] = hi
                    frng[2, t] = min(f0, f1)
                    frng[3, t] = max(f0, f1)
                    evtrig[t] = lo <= FORCE_MARGIN * Fst[t]
                else:
                    lo, hi = frange(FK, slot, nt + t, y, y1, L)
                    if armed[t]:
                        evtrig[t] = hi >= -GAP_MARGIN
                    else:
                        # arming (delta <= 0) or grazing (would-be force > 0)
                        lo2, hi2 = frange(FK, slot, t, y, y1, L)
                        evtrig[t] = lo <= GAP_MARGIN or hi2 >= -FORCE_MARGIN * Fst[t]
                anysus = anysus or evtrig[t]
            for e in range(ne):
                for kind in (2, 3, 4):
                    ev = nt + 2 * e + (kind - 2) if kind < 4 else nt + 2 * ne + e
                    evtrig[ev] = False
                    # a bump stop switches from free or on it, a rebound stop likewise
                    if kind == 2 and (ekb[e] <= 0.0 or st[e] == -1):
                        continue
                    if kind == 3 and (ekr[e] <= 0.0 or st[e] == 1):
                        continue
                    if kind == 4 and edc[e] == 0.0:
                        continue
                    lo, hi = frange(FK, slot, func_index(kind, e, nt), y, y1, L)
                    mg = RATE_MARGIN if kind == 4 else STOP_MARGIN
                    if kind == 2:
                        sus = hi >= -mg if st[e] == 0 else lo <= mg
                    elif kind == 3:
                        sus = lo <= mg if st[e] == 0 else hi >= -mg
                    else:
                        sus = lo <= mg if dm[e] == 0 else hi >= -mg
                    evtrig[ev] = sus
                    anysus = anysus or sus
            # ---- locate the earliest switch among the suspects on the Taylor polynomial
            best = -1.0
            best_ev = -1
            best_arm = False
            if anysus and guard < MAX_SWITCHES_PER_PIECE:
                ist[5] += 1
                for ev in range(nt + 3 * ne):
                    if not evtrig[ev]:
                        continue
                    arm = False
                    if ev < nt:
                        if c[ev]:
                            fcoeffs(FK, slot, ev, y, pc)
                            s_ = first_post(pc, -1.0, False, 0.0, 0.0, L)
                        elif armed[ev]:
                            fcoeffs(FK, slot, nt + ev, y, pc)
                            s_ = first_post(pc, 1.0, True, GAP_HAIR, 0.0, L)
                        else:
                            fcoeffs(FK, slot, nt + ev, y, pc)
                            s_ = first_post(pc, -1.0, False, 0.0, 0.0, L)
                            arm = s_ >= 0.0
                            fcoeffs(FK, slot, ev, y, pc)
                            # rising through zero: above a hair of the static load, so
                            # that the round-off left by the lift-off does not count
                            s2 = first_post(pc, 1.0, True, GRAZE_LEVEL * Fst[ev], 0.0, L)
                            if s2 >= 0.0 and (s_ < 0.0 or s2 < s_):
                                s_ = s2
                                arm = False
                    else:
                        k_ = ev - nt
                        if k_ < 2 * ne:
                            e = k_ // 2
                            kind = 2 + k_ % 2
                            if kind == 2:
                                sg = 1.0 if st[e] == 0 else -1.0
                            else:
                                sg = -1.0 if st[e] == 0 else 1.0
                        else:
                            e = k_ - 2 * ne
                            kind = 4
                            sg = -1.0 if dm[e] == 0 else 1.0
                        fcoeffs(FK, slot, func_index(kind, e, nt), y, pc)
                        s_ = first_post(pc, sg, True, sg * (RATE_HAIR if kind == 4 else GAP_HAIR),
                                        0.0, L)
                    if s_ >= 0.0 and (best < 0.0 or s_ < best):
                        best = s_
                        best_ev = ev
                        best_arm = arm
            b = h if best < 0.0 else a + best
            # ---- metrics over [a, b] in the current state
            for t in range(nt):
                sg_ = sid[j, t]
                if not c[t]:
                    acc[t, 3] += b - a
                    acc[t, 5] = min(acc[t, 5], 0.0)
                    if sg_ >= 0:
                        dseg[t, sg_] += Fst[t] * (b - a)
                    continue
                exact_needed = not (whole and best < 0.0)
                if not exact_needed:
                    lo = frng[0, t]
                    hi = frng[1, t]
                    # the end values are exact: the extremes reach them
                    acc[t, 4] = max(acc[t, 4], frng[3, t])
                    acc[t, 5] = min(acc[t, 5], frng[2, t])
                    mg = METRIC_MARGIN * Fst[t]
                    if sg_ >= 0 and lo - mg < Fst[t] < hi + mg:
                        exact_needed = True
                    elif hi + mg > acc[t, 4] or lo - mg < acc[t, 5]:
                        # the piece may hold an extreme inside: kept as a candidate, its
                        # polynomial evaluated only if it can still matter at the end
                        nc = add_candidate(nc, t, slot, h, hi, lo, y, cy, ci, cf, acc, Fst,
                                           FK, pc, dc, rts)
                if exact_needed:
                    ist[6] += 1
                    fcoeffs(FK, slot, t, y, pc)
                    poly_metrics(t, pc, 0.0, b - a, Fst[t], sg_, acc, dseg, dc, rts)
                else:
                    s1 = 0.0
                    for k in range(m):
                        s1 += I1[slot, li, t, k] * y[k]
                    acc[t, 0] += s1
                    # the rule's end terms from the exact end values and rates
                    f0 = frng[8, t]
                    d0 = frng[9, t]
                    f1 = frng[4, t]
                    d1 = frng[5, t]
                    q0 = f0 * f0
                    q1 = f1 * f1
                    s2 = HL_E * (q0 + q1) + HL_D * h * 2.0 * (f0 * d0 - f1 * d1)
                    s4 = HL_E * (q0 * q0 + q1 * q1) + HL_D * h * 4.0 * (q0 * f0 * d0
                                                                         - q1 * f1 * d1)
                    for g in range(glx.shape[0]):
                        f = 0.0
                        for k in range(m):
                            f += GR[slot, li, g, t, k] * y[k]
                        f2 = f * f
                        s2 += glw[g] * f2
                        s4 += glw[g] * f2 * f2
                    acc[t, 1] += s2 * h
                    acc[t, 2] += s4 * h
                    if sg_ >= 0 and hi < Fst[t]:
                        dseg[t, sg_] += Fst[t] * h - s1
            if best < 0.0:
                carry = whole
                break
            carry = False
            # ---- the switch at b
            if not have_kv:
                krylov(Abar, slot, y, kv)
                have_kv = True
            taylor_state(kv, best, y)
            y[m - 1] = 1.0
            if best_arm:
                armed[best_ev] = True
                a = b
                have_kv = False
                continue
            ev = best_ev
            kind = switch(ev, nt, ne, c, armed, st, dm)
            if kind == LIFTOFF:
                nlift[ev] += 1
            dirty = True
            if rows:
                # the row is written in the new state
                slot, nc = slot_of(slot, nc, c, st, dm, keys, meta, have, Minv, Kb, Cb, tdof,
                                   Kt, Ct, Fst, eg, ecb, ekb, ecr, ekr, edc, Abar, FK, Ks, Cs,
                                   fsc, r, r2, n, cy, ci, cf, acc, pc, dc, rts)
                dirty = False
                write_row(mrow, tb[j] + b, y, c, st, True, Abar, slot, yd0, n, tdof, Kt, Ct,
                          Fst, V, T_, Q, QD, QDD, ZR, SR, FC, CT, ES, SW)
                ev_item[nev] = ev
                ev_kind[nev] = kind
                ev_row[nev] = mrow
                mrow += 1
                nev += 1
            a = b
            have_kv = False
        # ---- end of the piece
        for i in range(2 * n):
            y[i] = y1[i]
        if rows and grid_end[j]:
            for t in range(nt):
                y[W0 + t] = Kt[t] * RZ[j + 1, t] + Ct[t] * V * RS[j + 1, t]
                y[W1 + t] = Kt[t] * V * RS[j + 1, t]
            write_row(mrow, tb[j + 1], y, c, st, False, Abar, slot, yd0, n, tdof, Kt, Ct, Fst,
                      V, T_, Q, QD, QDD, ZR, SR, FC, CT, ES, SW)
            mrow += 1
    nc = flush_candidates(nc, cy, ci, cf, acc, Fst, FK, pc, dc, rts)
    ist[0] = slot
    ist[1] = mrow
    ist[2] = nev
    ist[3] = npieces
    return DONE


@njit(**_JIT)
def write_row(mr, t, y, c, st, switch, Abar, slot, yd, n, tdof, Kt, Ct, Fst, V,
              T_, Q, QD, QDD, ZR, SR, FC, CT, ES, SW):
    """Row ``mr``: state, acceleration ``Abar y`` in the current state, road, force, flags."""
    nt = tdof.shape[0]
    m = y.shape[0]
    T_[mr] = t
    for i in range(n):
        Q[mr, i] = y[i]
        QD[mr, i] = y[n + i]
    for i in range(n):
        acc = 0.0
        for j in range(m):
            acc += Abar[slot, n + i, j] * y[j]
        QDD[mr, i] = acc
    for i in range(nt):
        S = y[2 * n + nt + i] / (Kt[i] * V)
        Z = (y[2 * n + i] - Ct[i] * V * S) / Kt[i]
        ZR[mr, i] = Z
        SR[mr, i] = S
        d = tdof[i]
        f = Fst[i] + Kt[i] * (Z - y[d]) + Ct[i] * (V * S - y[n + d])
        FC[mr, i] = f if (c[i] and f > 0.0) else 0.0
        CT[mr, i] = 1 if c[i] else 0
    for e in range(ES.shape[1]):
        ES[mr, e] = st[e]
    SW[mr] = switch


# ----------------------------------------------------------------------------- the pieces
@njit(**_JIT)
def build_pieces(tl, llo, lhi, lgrid, t_end, h_max, x0, V, rx, rz, rs, rlo, rhi, toff, edges,
                 tb, isg, hq, loc, Zs, Sl, sid, qtab, qcnt):
    """Merge the sorted instant lists ``tl[llo[k]:lhi[k]]`` (grid lists flagged in ``lgrid``)
    into piece boundaries on ``[0, t_end]``, instants within 1e-12 s (relative) merged (at the
    grid instant if one is among them), pieces longer than ``h_max`` split evenly; fill the
    piece arrays (length rounded to H_QUANTUM, its local length id, the road under each tyre
    at the piece start and its slope, the D(%) segment of each tyre). Returns the number of
    pieces and of distinct lengths (``qtab`` their quanta, ``qcnt`` their counts; id -1
    beyond the table's room)."""
    nl = llo.shape[0]
    nt = toff.shape[0]
    # (llo is advanced in place: the caller passes a copy)
    tb[0] = 0.0
    isg[0] = True
    nb = 1
    while True:
        # smallest pending instant
        best = np.inf
        for k in range(nl):
            while llo[k] < lhi[k] and tl[llo[k]] <= 0.0:
                llo[k] += 1
            if llo[k] < lhi[k] and tl[llo[k]] < best:
                best = tl[llo[k]]
        if best >= t_end or best == np.inf:
            break
        # merge everything within the tolerance of it
        tol = 1e-12 * max(1.0, best)
        grid = False
        tg = best
        for k in range(nl):
            while llo[k] < lhi[k] and tl[llo[k]] <= best + tol:
                if lgrid[k]:
                    grid = True
                    tg = tl[llo[k]]
                llo[k] += 1
        if tg - tb[nb - 1] <= 1e-12 * max(1.0, tg):
            if grid:
                isg[nb - 1] = True
            continue
        if t_end - tg <= 1e-12 * max(1.0, t_end):
            break
        tb[nb] = tg
        isg[nb] = grid
        nb += 1
    tb[nb] = t_end
    isg[nb] = True
    nb += 1
    # split long pieces evenly (from the end, in place: the array has the room)
    extra = 0
    for j in range(nb - 1):
        h = tb[j + 1] - tb[j]
        ns = int(math.ceil(h / h_max - 1e-9))
        if ns > 1:
            extra += ns - 1
    if extra > 0:
        w = nb - 1 + extra
        tb[w] = tb[nb - 1]
        isg[w] = isg[nb - 1]
        for j in range(nb - 2, -1, -1):
            h = tb[j + 1] - tb[j]
            ns = max(int(math.ceil(h / h_max - 1e-9)), 1)
            t0 = tb[j]
            g0 = isg[j]
            for s in range(ns - 1, -1, -1):
                w -= 1
                tb[w] = t0 + h * s / ns
                isg[w] = g0 if s == 0 else False
        nb += extra
    npc = nb - 1
    # pieces: length, local length id, road, segment
    nq = 0
    nseg = edges.shape[0] - 1
    for i in range(nt):
        k = rlo[i]
        ke = 0
        for j in range(npc):
            xa = x0 + V * tb[j] - toff[i]
            xm = x0 + V * 0.5 * (tb[j] + tb[j + 1]) - toff[i]
            while k < rhi[i] - 2 and rx[k + 1] <= xm:
                k += 1
            if xm >= rx[rlo[i]] and xm < rx[rhi[i] - 1]:
                Sl[j, i] = rs[k]
                Zs[j, i] = rz[k] + rs[k] * (xa - rx[k])
            else:
                Sl[j, i] = 0.0
                if xa <= rx[rlo[i]]:
                    Zs[j, i] = rz[rlo[i]]
                elif xa >= rx[rhi[i] - 1]:
                    Zs[j, i] = rz[rhi[i] - 1]
                else:
                    Zs[j, i] = rz[k] + rs[k] * (xa - rx[k])
            if nseg > 0:
                while ke < nseg and edges[ke + 1] <= xm:
                    ke += 1
                sid[j, i] = ke if (xm >= edges[0] and ke < nseg) else -1
            else:
                sid[j, i] = -1
    for j in range(npc):
        h = tb[j + 1] - tb[j]
        q = np.int64(math.floor(h / H_QUANTUM_K + 0.5))
        idx = -1
        for r in range(nq):
            if qtab[r] == q:
                idx = r
                break
        if idx < 0 and nq < qtab.shape[0]:
            idx = nq
            qtab[nq] = q
            qcnt[nq] = 0
            nq += 1
        if idx >= 0:
            qcnt[idx] += 1
        loc[j] = idx
        hq[j] = h
    return npc, nq


H_QUANTUM_K = 1e-13
