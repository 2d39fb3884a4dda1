"""A bare compiled Newmark loop for the half car: the baseline of the speed targets.

It integrates the same equations of motion as bumpsim (paper Eq. 1, tyres always in contact,
linear), with the same Newmark scheme and step, over the same piecewise-linear road, and keeps
nothing but the extreme contact forces: no located switches, no sub-steps at road samples, no
output rows but the contact force of each tyre at each step (the least result a crossing has).
It is the least a compiled Newmark crossing can cost, so that benchmarks can print
"bumpsim / bare loop" measured in one process (the absolute times depend on the machine).

    bare_crossing(vehicle, road, speed, dt) -> contact forces [N], shape (steps + 1, 2)
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["bare_crossing"]


@njit(cache=True, error_model="numpy")
def _loop(M, K, C, Sinv, Kt, Ct, Fst, px, pz, x0, L, V, dt, n_steps, beta, gamma, q0, F):
    n = 4
    u = q0.copy()
    v = np.zeros(n)
    a = np.zeros(n)
    r = np.zeros(n)
    d = np.zeros(n)
    ib = 1.0 / (beta * dt)
    ib2 = ib / dt
    c_a = (0.5 - beta) / beta
    k1 = 0
    k2 = 0
    npx = px.shape[0]
    F[0, 0] = Fst[0]
    F[0, 1] = Fst[1]
    for step in range(1, n_steps + 1):
        x = x0 + V * step * dt
        while k1 < npx - 2 and px[k1 + 1] <= x:
            k1 += 1
        while k2 < npx - 2 and px[k2 + 1] <= x - L:
            k2 += 1
        s1 = (pz[k1 + 1] - pz[k1]) / (px[k1 + 1] - px[k1])
        s2 = (pz[k2 + 1] - pz[k2]) / (px[k2 + 1] - px[k2])
        Z1 = pz[k1] + s1 * (x - px[k1])
        Z2 = pz[k2] + s2 * (x - L - px[k2])
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += K[i, j] * u[j] + C[i, j] * (v[j] * (1.0 - gamma / beta)
                                                   + dt * a[j] * ((1.0 - gamma) - gamma * c_a))
            r[i] = -acc + M[i] * (v[i] * ib + c_a * a[i])
        r[2] += Kt[0] * Z1 + Ct[0] * V * s1
        r[3] += Kt[1] * Z2 + Ct[1] * V * s2
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += Sinv[i, j] * r[j]
            d[i] = acc
        for i in range(n):
            an = d[i] * ib2 - v[i] * ib - c_a * a[i]
            v[i] += dt * ((1.0 - gamma) * a[i] + gamma * an)
            a[i] = an
            u[i] += d[i]
        F[step, 0] = Fst[0] + Kt[0] * (Z1 - u[2]) + Ct[0] * (V * s1 - v[2])
        F[step, 1] = Fst[1] + Kt[1] * (Z2 - u[3]) + Ct[1] * (V * s2 - v[3])


def bare_crossing(vehicle, road, speed, dt, beta=0.25, gamma=0.5):
    """Integrate ``vehicle`` (half car) over ``road`` at ``speed`` [m/s] with step ``dt`` [s]
    from the front axle at ``road.start + L`` to the road's end, tyres always in contact.

    Returns the contact forces [N] of the front and rear tyre at every step, shape
    ``(steps + 1, 2)`` (negative where bumpsim's tyre would have left the road).
    """
    from bumpsim.simulate import static_equilibrium
    sys_ = vehicle.system()
    L = vehicle.wheelbase
    x0 = road.start + L
    n_steps = int((road.end - x0) / (speed * dt))
    K = sys_.stiffness.copy()
    C = sys_.damping.copy()
    Kt = np.array([t.stiffness for t in sys_.tyres])
    Ct = np.array([t.damping for t in sys_.tyres])
    Fst = np.array([t.static_load for t in sys_.tyres])
    for t in sys_.tyres:
        K[t.dof, t.dof] += t.stiffness
        C[t.dof, t.dof] += t.damping
    M = np.diag(sys_.mass).copy()
    Sinv = np.linalg.inv(K + np.diag(M) / (beta * dt * dt) + gamma * C / (beta * dt))
    q0 = static_equilibrium(sys_, (road, road), x0)
    F = np.empty((n_steps + 1, 2))
    _loop(M, K, C, Sinv, Kt, Ct, Fst, np.asarray(road.x, float), np.asarray(road.z, float), x0,
          L, float(speed), float(dt), n_steps, beta, gamma, np.asarray(q0, float), F)
    return F
