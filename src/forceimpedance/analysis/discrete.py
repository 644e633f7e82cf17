"""The force-controlled loop of one axis in discrete time, as the simulator runs it.

The controller (period Tc, :mod:`forceimpedance.kernels.controller`, push integrator
active, structured form of Fig. 4) samples the position, velocity and contact force
``fe = Ke (x - xe)``; its acceleration reference is held (zero-order hold) and sampled by the
inner loop (period Ti, ``Tc = m Ti``), optionally one inner period late (computation delay);
the inner loop ``Gaa(s)`` and the double integrator are discretised exactly at Ti. The
closed loop is a linear map of ``[plant state, x_delta, v_delta, u_push (, held reference)]``
per controller period; it is stable when every eigenvalue lies inside the unit circle.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control as ct
import numpy as np

from forceimpedance import _validate as v
from forceimpedance.controllers.gains import Impedance
from forceimpedance.controllers.linear import linear_maps
from forceimpedance.controllers.packing import pack
from forceimpedance.kernels import controller as k
from forceimpedance.plants.onedof.inner_loop import InnerLoop, discretize


@dataclass(frozen=True)
class DiscreteLoop:
    """Closed-loop matrix and the open force loop of one axis (period ``period``)."""

    closed: np.ndarray  # closed-loop state matrix
    open_ss: ct.StateSpace  # from the integrator output u to fe (integrator removed)
    integrator_gain: float  # Tc KF / Kf
    period: float

    def poles(self) -> np.ndarray:
        z = np.linalg.eigvals(self.closed)
        return z[np.argsort(-np.abs(z), kind="stable")]

    integrator: int = -1  # index of the push integrator's state in ``closed``

    def spectral_radius(self) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.closed))))

    def impedance_only_stable(self) -> bool:
        """Stability without the force loop (the integrator's state removed): then a small
        positive KF is stable too, its integrator pole moving in from z = 1."""
        keep = [i for i in range(self.closed.shape[0]) if i != self.integrator]
        sub = self.closed[np.ix_(keep, keep)]
        return bool(np.max(np.abs(np.linalg.eigvals(sub))) < 1.0)

    def is_stable(self) -> bool:
        return self.spectral_radius() < 1.0

    def loop_transfer(self) -> ct.TransferFunction:
        """Force loop broken at the integrator: ``L(z) = g/(z - 1) G_fe,u(z)`` (negative
        feedback), for margins."""
        integ = ct.tf([self.integrator_gain], [1.0, -1.0], self.period)
        return integ * ct.ss2tf(self.open_ss)

    def margins(self) -> dict:
        """Gain margin (factor), phase margin [deg] and their frequencies [rad/s]."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # python-control's method fallback
            gm, pm, _, wpc, wgc, _ = ct.stability_margins(self.loop_transfer(), returnall=False)
        return {
            "gain_margin": float(gm),
            "phase_margin_deg": float(pm),
            "phase_crossover_rad_s": float(wpc),
            "gain_crossover_rad_s": float(wgc),
        }


def _plant_blocks(inner: InnerLoop, ti: float, m: int, delay: bool):
    """Plant transition over one controller period (m inner periods, input held) and the
    input gains: all new, or, with the delay, the previous reference over the first inner
    period (``g_old``) and the new one over the rest (``g_new``)."""
    a, b = inner.state_space()
    phi, gam = discretize(a, b, ti, m)  # after j+1 inner periods
    g_all = gam[m - 1]
    if not delay:
        return phi[m - 1], g_all, None, a.shape[0]
    g_old = phi[m - 2] @ gam[0] if m > 1 else gam[0]
    return phi[m - 1], g_all - g_old, g_old, a.shape[0]


def discrete_loop(
    free: Impedance,
    contact: Impedance,
    KF: float,
    Ke: float,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    axis: int = 0,
) -> DiscreteLoop:
    """Build the discrete closed loop (see the module docstring)."""
    KF = v.positive("KF", KF)
    Ke = v.positive("Ke", Ke)
    tc = v.positive("controller_dt", controller_dt)
    ti = v.positive("inner_dt", inner_dt)
    m = v.whole_multiple("controller_dt", tc, "inner_dt", ti)
    inner = inner_loop or InnerLoop("ideal")
    mx, bx, kx = (float(free.M[axis]), float(free.B[axis]), float(free.K[axis]))
    mf, bf, kf = (float(contact.M[axis]), float(contact.B[axis]), float(contact.K[axis]))
    p = pack(tc, [mx], [bx], [kx], [mf], [bf], [kf], [KF], [0.0], k.FORM_STRUCTURED)
    g = p[0]["gi"]
    ca, cb, cc, cd = linear_maps(p)  # the controller's law, read off its kernel
    phi, g_new, g_old, n = _plant_blocks(inner, ti, m, delay)
    # the controller sees x, v (the plant's first two states) and fe = Ke x, every
    # reference constant (a perturbation of the equilibrium)
    sense = np.zeros((7, n))
    sense[0, 0] = 1.0
    sense[1, 1] = 1.0
    sense[2, 0] = Ke
    row_p = cd[0] @ sense  # acceleration reference from the plant state
    row_c = cc[0]  # ... and from the controller state
    nc = 3
    nd = 1 if delay else 0
    size = n + nc + nd
    a = np.zeros((size, size))
    # plant: z+ = phi z + g_new acc_k (+ g_old acc_{k-1})
    a[:n, :n] = phi + np.outer(g_new, row_p)
    a[:n, n : n + nc] = np.outer(g_new, row_c)
    if delay:
        a[:n, n + nc] = g_old
        a[n + nc, :n] = row_p
        a[n + nc, n : n + nc] = row_c
    # controller: s+ = A s + B w
    a[n : n + nc, :n] = cb @ sense
    a[n : n + nc, n : n + nc] = ca
    # open loop: remove the integrator state, feed u in, read fe
    keep = [i for i in range(size) if i != n + 2]
    a_open = a[np.ix_(keep, keep)]
    b_open = a[keep, n + 2].reshape(-1, 1)
    c_open = np.zeros((1, len(keep)))
    c_open[0, 0] = Ke
    open_ss = ct.ss(a_open, b_open, c_open, np.zeros((1, 1)), tc)
    return DiscreteLoop(a, open_ss, g, tc, n + 2)


def kf_max_discrete(
    free: Impedance,
    contact: Impedance,
    Ke: float,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    axis: int = 0,
    rtol: float = 1e-6,
) -> float:
    """Largest KF [1/s] for which the discrete loop is stable (0 if the impedance alone is
    unstable in contact), by :func:`largest_stable_gain`."""

    def loop(kf):
        return discrete_loop(
            free, contact, kf, Ke, controller_dt, inner_dt, inner_loop, delay, axis
        )

    return largest_stable_gain(
        lambda kf: loop(kf).is_stable(), loop(1.0).impedance_only_stable(), rtol
    )


def largest_stable_gain(stable, stable_without_force_loop: bool, rtol: float = 1e-6,
                        start: float = 1e-2, cap: float = 1e9) -> float:  # fmt: skip
    """Largest KF with ``stable(KF)`` true. 0 when the loop is unstable without the force
    loop; otherwise a geometric scan from ``start`` to the first unstable KF (bisecting
    between 0 and ``start`` if that is already unstable), then bisection to ``rtol``.
    ``inf`` when nothing below ``cap`` is unstable. (Starting at a small but not tiny KF
    keeps the integrator's pole, which sits at z = 1 - O(KF T), clear of rounding.)"""
    if not stable_without_force_loop:
        return 0.0
    lo, hi = 0.0, start
    if stable(hi):
        lo = hi
        while stable(hi):
            lo = hi
            hi *= 1.5
            if hi > cap:
                return math.inf
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo
