"""The force-impedance controller (Fig. 4, eqs. 5-8) and the new impedance structure
(Fig. 2): the structured law.

Per axis, the contact admittance ``Mf xD'' + Bf xD' + Kf xD = -fe`` (eq. 5) gives the
contact displacement ``xD``; the free-space error dynamics track ``xd + xD + u`` (eq. 6),
``u = u_push + u_pull`` the outputs of the two one-sided limited integrators of the force
loop (eq. 8, ``u' = (KF/Kf) (f_limit - fe)``, ``u_push <= 0``, ``u_pull >= 0``) entering
through ``Kx`` (Fig. 4, eq. 7). Without a force loop (``KF = 0``) it is the new impedance
structure of Fig. 2.

Discretisation (period T): the admittance is discretised exactly under a zero-order hold
of the measured force (its matrix exponential: ``p00 .. p11``, ``g0``, ``g1``); each
limited integrator exactly, which for a held input is the rectangle rule (gain
``gi = T KF / Kf``), then clamped to its side. The acceleration reference at sample k uses
the state at k and the measurement at k, as the continuous law does; the state is then
advanced to k+1. As T -> 0 the sampled law tends to the continuous one
(``tests/test_simulation.py::test_discrete_converges_to_continuous``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import (
    DEFAULT_ALPHA,
    PAPER_KF,
    ForceLoop,
    Impedance,
    require_force_limited,
)
from forceimpedance.controllers.records import index_of, layout
from forceimpedance.controllers.registry import Law, LinearRegime, register
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import DEFAULT_MAX_AGE, O_ACC, O_VREF, O_XREF
from forceimpedance.kernels.jit import inline_kernel, law_kernel

NAME = "force_impedance"
#: The structured law's fields (SI units), after the header ``max_age, Mx, Bx``.
PARAMS, STATE = layout(
    NAME,
    params=(
        "Kx",  # free-space stiffness [N/m] (Mx [kg], Bx [N s/m] in the header)
        "Mf", "Bf", "Kf",  # contact impedance [kg, N s/m, N/m]
        "gi",  # limited integrators' gain per period, T KF / Kf [m/N]
        "alpha",  # pull limit factor: the pulling force is limited to alpha fd
        # ZOH of the admittance: [xD, vD]+ = [[p00, p01], [p10, p11]] [xD, vD] + [g0, g1] fe
        "p00", "p01", "p10", "p11", "g0", "g1",
    ),
    state=(
        "x_delta", "v_delta",  # contact displacement [m], its rate [m/s]
        "u_push", "u_pull",  # limited integrators (<= 0, >= 0) [m]
    ),
)  # fmt: skip
MX, BX, KX, MF, BF, KF, GI, ALPHA = index_of(PARAMS, "Mx Bx Kx Mf Bf Kf gi alpha")
P00, P01, P10, P11, G0, G1 = index_of(PARAMS, "p00 p01 p10 p11 g0 g1")
XD, VD, UP, UL = index_of(STATE, "x_delta v_delta u_push u_pull")


def zoh_coefficients(period: float, mf: float, bf: float, kf: float) -> tuple:
    """Exact zero-order-hold coefficients of the contact admittance (eq. 5).

    Parameters
    ----------
    period : float
        Controller period [s].
    mf, bf, kf : float
        ``Mf xD'' + Bf xD' + Kf xD = -fe`` [kg, N s/m, N/m].

    Returns
    -------
    tuple of float
        ``(p00, p01, p10, p11, g0, g1)``: ``[xD, vD]+ = P [xD, vD] + g fe`` (the augmented
        matrix exponential).
    """
    from scipy.linalg import expm

    aug = np.zeros((3, 3))
    aug[:2, :2] = [[0.0, 1.0], [-kf / mf, -bf / mf]]
    aug[1, 2] = -1.0 / mf
    e = expm(aug * period)
    return e[0, 0], e[0, 1], e[1, 0], e[1, 1], e[0, 2], e[1, 2]


def _mbk(imp) -> tuple:
    """``(M, B, K)`` per axis of an Impedance or of a triple of sequences."""
    if isinstance(imp, Impedance):
        return imp.M, imp.B, imp.K
    m, b, k = imp
    return np.atleast_1d(m), np.atleast_1d(b), np.atleast_1d(k)


def pack(period: float, free, contact, KF: Sequence[float],
         alpha: Sequence[float], max_age: int = DEFAULT_MAX_AGE, dtype: np.dtype = PARAMS
         ) -> np.ndarray:  # fmt: skip
    """Parameter records of the structured law (``PARAMS``, one per axis).

    Not validated here (the controllers do it).

    Parameters
    ----------
    period : float
        Controller period T [s].
    free, contact : Impedance or (M, B, K)
        Free-space and contact dynamics, one value per axis [kg, N s/m, N/m] (an
        :class:`Impedance` or a triple of sequences, not validated: the analysis packs
        values beyond a controller's ranges).
    KF, alpha : sequence of float
        Force-loop integral gain [1/s] (0: no force loop) and pull limit factor [-].
    max_age : int
        Periods [-] of stale or invalid data ridden through before the safe stop.
    dtype : np.dtype
        The record layout to fill (a law that extends this one's fields passes its own).

    Returns
    -------
    np.ndarray
        Records with the exact ZOH coefficients of the contact admittance (eq. 5) and the
        limited integrators' gain per period ``T KF / Kf`` (eq. 8).
    """
    (mx, bx, kx), (mfs, bfs, kfs) = _mbk(free), _mbk(contact)
    n = len(mx)
    p = np.zeros(n, dtype=dtype)
    for i in range(n):
        r = p[i]
        r["Mx"], r["Bx"], r["Kx"] = mx[i], bx[i], kx[i]
        mf, bf, kf = mfs[i], bfs[i], kfs[i]
        r["Mf"], r["Bf"], r["Kf"] = mf, bf, kf
        r["gi"] = period * KF[i] / kf if KF[i] > 0.0 else 0.0  # KF = 0: no force loop
        r["alpha"] = alpha[i]
        (r["p00"], r["p01"], r["p10"], r["p11"], r["g0"],
         r["g1"]) = zoh_coefficients(period, mf, bf, kf)  # fmt: skip
    p["max_age"] = max_age
    return p


def impedance_setup(period, free, contact, force_loop, max_age):
    """Validate the gain sets of a structured-family law and broadcast them to one axis
    count.

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    force_loop : ForceLoop or None
        The limited-integrator force loop (eq. 8), or none.
    max_age : int
        Periods [-] of stale data ridden through, >= 0.

    Returns
    -------
    tuple
        ``(period, free, contact, force_loop, n_axes)``, broadcast.

    Raises
    ------
    ParameterError
        If ``period`` is out of [1e-6, 1] s, ``max_age`` is not an integer >= 0, a gain set
        is not an :class:`Impedance`, the axis counts disagree, or a force-limited axis
        has zero stiffness.
    """
    period = v.period("period", period)
    if isinstance(max_age, bool) or not isinstance(max_age, int) or max_age < 0:
        raise ParameterError(f"max_age must be an integer >= 0 (periods), got {max_age!r}")
    for name, imp in (("free", free), ("contact", contact)):
        if not isinstance(imp, Impedance):
            raise ParameterError(
                f"{name} must be an Impedance (M, B, K per axis), got {type(imp).__name__}"
            )
    n = max(free.n_axes, contact.n_axes)
    free, contact = free.broadcast(n), contact.broadcast(n)
    force_loop = force_loop.broadcast(n) if force_loop is not None else None
    gain = force_loop.KF if force_loop is not None else np.zeros(n)
    # a force limit acts through Kx (Fig. 4) and integrates fe / Kf (eq. 8)
    limited = [i for i in range(n) if gain[i] > 0.0]
    require_force_limited(free, contact, f"the force loop (KF > 0 on axis {limited})", limited)
    return period, free, contact, force_loop, n


@inline_kernel
def advance(p, s, out, i, f, fd, freeze, acc, xc, vc):
    """The structured family's shared update (compiled, inlined where it is called).

    The exact ZOH of the admittance (eq. 5), the limited integrators (eq. 8), and the
    outputs written with the next state.

    Parameters
    ----------
    p, s, out : np.ndarray
        The parameter, state and output rows of every axis.
    i : int
        The axis (row) [-].
    f, fd : float
        Measured force and force limit [N].
    freeze : bool
        An actuator at its limit: the integrators hold.
    acc, xc, vc : float
        The law's acceleration reference [m/s^2], compliant position [m] and velocity
        [m/s].

    Returns
    -------
    int
        0 when written, 1 (nothing written) if anything overflowed.
    """
    x_d = s[i, XD]
    v_d = s[i, VD]
    xn = p[i, P00] * x_d + p[i, P01] * v_d + p[i, G0] * f
    vn = p[i, P10] * x_d + p[i, P11] * v_d + p[i, G1] * f
    # eq. 8: one-sided limited integrators of the force error divided by Kf.
    if freeze:
        up = s[i, UP]
        ul = s[i, UL]
    else:
        up = min(0.0, s[i, UP] + p[i, GI] * (fd - f))
        ul = max(0.0, s[i, UL] + p[i, GI] * (-p[i, ALPHA] * fd - f))
    return commit(s, out, i, acc, xc, vc, xn, vn, up, ul)


@inline_kernel
def commit(s, out, i, acc, xc, vc, xn, vn, up, ul):
    """Write the outputs and next state of the structured family (compiled, inlined).

    Parameters
    ----------
    s, out : np.ndarray
        The state and output rows of every axis.
    i : int
        The axis (row) [-].
    acc, xc, vc : float
        Acceleration reference [m/s^2], compliant position [m] and velocity [m/s].
    xn, vn : float
        Next contact displacement [m] and its rate [m/s].
    up, ul : float
        Next push and pull integrator outputs [m].

    Returns
    -------
    int
        0 when written, 1 (nothing written) when a value is not finite.
    """
    if not (
        math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc) and math.isfinite(xn)
        and math.isfinite(vn) and math.isfinite(up) and math.isfinite(ul)
    ):  # fmt: skip
        return 1
    out[i, O_ACC] = acc
    out[i, O_XREF] = xc
    out[i, O_VREF] = vc
    s[i, XD] = xn
    s[i, VD] = vn
    s[i, UP] = up
    s[i, UL] = ul
    return 0


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
    """One axis of the structured law (inputs valid): 0 with the outputs and next state
    written, or 1 (nothing written) when finite inputs overflow it."""
    x_d = s[i, XD]
    v_d = s[i, VD]
    u = s[i, UP] + s[i, UL]
    # eq. 5 (Fig. 2): contact admittance driven by the force
    a_d = (-f - p[i, BF] * v_d - p[i, KF] * x_d) / p[i, MF]
    # eq. 6 with the force loop (Fig. 4, eq. 7): track xd + xD, u through Kx only
    acc = ad + a_d + (p[i, BX] * (vd + v_d - v) + p[i, KX] * (xd + x_d + u - x)) / p[i, MX]
    return advance(p, s, out, i, f, fd, freeze, acc, xd + x_d + u, vd + v_d)


class StructuredController(Controller):
    """Shared by the controllers over the structured state (``x_delta``, ``v_delta``,
    ``u_push``, ``u_pull``): their reset."""

    @strict_kwargs
    def reset(
        self,
        x_delta: float | Sequence[float] = 0.0,
        v_delta: float | Sequence[float] = 0.0,
        u_push: float | Sequence[float] = 0.0,
        u_pull: float | Sequence[float] = 0.0,
    ) -> None:
        """Set the internal state (default: all zero, as before any contact).

        The age of the last valid sample (and an adaptive law's estimate, back to its
        prior) are reset too. A scalar is broadcast over the axes.

        Parameters
        ----------
        x_delta : float or sequence of float
            Contact displacement [m], finite.
        v_delta : float or sequence of float
            Its rate [m/s], finite.
        u_push : float or sequence of float
            Push integrator output [m], <= 0.
        u_pull : float or sequence of float
            Pull integrator output [m], >= 0.

        Raises
        ------
        ParameterError
            If a value is not finite, has the wrong number of axes, or an integrator is
            set beyond its clamp.
        """
        n = self.n_axes
        up = v.axis_vector("u_push", u_push, v.finite, n)
        ul = v.axis_vector("u_pull", u_pull, v.finite, n)
        if np.any(up > 0.0):
            raise ParameterError(f"u_push must be <= 0 (push integrator limit), got {up}")
        if np.any(ul < 0.0):
            raise ParameterError(f"u_pull must be >= 0 (pull integrator limit), got {ul}")
        super().reset(x_delta=x_delta, v_delta=v_delta, u_push=up, u_pull=ul)


@strict_kwargs
class NewImpedanceController(StructuredController):
    """The new impedance structure (Fig. 2, eqs. 5-6).

    Independent free-space error dynamics ``free`` (Mx, Bx, Kx) and contact admittance
    ``contact`` (Mf, Bf, Kf): the force drives the contact displacement,
    ``Mf xD'' + Bf xD' + Kf xD = -fe`` (eq. 5), and the error about the compliant
    reference ``xd + xD`` decays as ``Mx s^2 + Bx s + Kx`` (eq. 6).

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    free : Impedance
        Free-space error dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact admittance ``Mf, Bf, Kf`` [kg, N s/m, N/m].

    Raises
    ------
    ParameterError
        If ``period`` is not in [1e-6, 1] s or the gain sets have incompatible numbers of axes.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> ctrl = fi.NewImpedanceController(
    ...     2e-3, fi.paper_impedance(1), fi.Impedance(200.0, 4e3, 1e5))
    >>> out = ctrl.step(x=0.0, v=0.0, fe=0.0, xd=1e-3)
    >>> round(float(out.acc_ref[0]), 9)  # Kx (xd - x) / Mx in free space [m/s^2]
    0.9
    """

    kind = "new_impedance"

    def __init__(self, period: float, free: Impedance, contact: Impedance) -> None:
        period, free, contact, _, n = impedance_setup(period, free, contact, None,
                                                      DEFAULT_MAX_AGE)  # fmt: skip
        self.free, self.contact, self.force_loop = free, contact, None
        super().__init__(period, LAW, pack(period, free, contact, np.zeros(n), np.zeros(n)))


@strict_kwargs
class ForceImpedanceController(StructuredController):
    """The force-impedance controller (Fig. 4, eqs. 7-9).

    A limited-integrator force loop (eq. 8) moves the position reference through Kx:
    below the force limit ``fd`` the controller is an impedance controller (force limited
    impedance control); when the planned trajectory would press harder than ``fd`` the push
    integrator pulls the reference back and the force settles at ``fd`` (position limited
    force control). No mode switch.

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    free : Impedance
        Free-space error dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m] (eq. 6).
    contact : Impedance, optional
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] (eq. 5); default: ``free`` (equal
        dynamics, Fig. 5).
    KF : float or sequence of float
        Force-loop integral gain [1/s], > 0 (default 40 1/s, the paper's). With equal
        dynamics and an ideal inner loop the loop is stable for ``KF < Bd (Kd + Ke) /
        (Md Ke)`` (eq. 16, :func:`~forceimpedance.analysis.continuous.kf_max`).
    alpha : float or sequence of float
        Pulling limit factor [-], >= 0: the force is limited to ``-alpha*fd`` when pulling
        (default 0.25).
    form : {"fig4", "fig5"}
        ``"fig5"`` implements the equal-dynamics form of Fig. 5 (force-loop output entering
        as a force ``Kd u``, eq. 15, the impedance law's step); it requires
        ``free == contact`` and gives the same output.
    max_age : int
        Periods [-] of stale or invalid measurements ridden through before the safe stop,
        >= 0.

    Raises
    ------
    ParameterError
        If a gain is out of range, ``form`` is unknown, or ``form="fig5"`` is asked for
        with different free-space and contact dynamics.

    See Also
    --------
    forceimpedance.analysis.stability.check_controller_stability

    Examples
    --------
    Pressing with 150 N against a limit of 100 N: the push integrator starts to pull the
    position reference back.

    >>> import forceimpedance as fi
    >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    >>> out = ctrl.step(x=0.0, v=0.0, fe=150.0, xd=1e-3, fd=100.0)
    >>> round(float(out.acc_ref[0]), 9)  # Kx (xd - x) / Mx - fe / Mf [m/s^2]
    0.15
    >>> ctrl.state.u_push  # -(T KF / Kf) (fe - fd) [m]
    array([-2.22222222e-05])
    """

    kind = "force_impedance"

    def __init__(
        self,
        period: float,
        free: Impedance,
        contact: Impedance | None = None,
        KF: float | Sequence[float] = PAPER_KF,
        alpha: float | Sequence[float] = DEFAULT_ALPHA,
        form: Literal["fig4", "fig5"] = "fig4",
        max_age: int = DEFAULT_MAX_AGE,
    ) -> None:
        contact = free if contact is None else contact
        if form not in ("fig4", "fig5"):
            raise ParameterError(f"form must be 'fig4' or 'fig5', got {form!r}")
        period, free, contact, loop, n = impedance_setup(period, free, contact,
                                                         ForceLoop(KF, alpha), max_age)  # fmt: skip
        law = LAW
        if form == "fig5":
            if not free.same_as(contact):
                raise ParameterError(
                    "form 'fig5' requires equal free-space and contact dynamics "
                    "(Mx=Mf, Bx=Bf, Kx=Kf); use form='fig4'"
                )
            from forceimpedance.laws.impedance import LAW as law
        self.form = form
        self.free, self.contact, self.force_loop = free, contact, loop
        params = pack(period, free, contact, loop.KF, loop.alpha, max_age, law.params)
        super().__init__(period, law, params)


def build(period: float, free: Impedance, contact: Impedance | None, options) -> Controller:
    """The law's controller from a scenario's gains.

    Parameters
    ----------
    period : float
        Sample period [s].
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance or None
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] (None: ``free``).
    options : mapping
        ``KF`` [1/s], ``alpha`` [-] (:class:`ForceImpedanceController`).

    Returns
    -------
    Controller
    """
    opts = dict(options)
    return ForceImpedanceController(period, free, contact, **opts)


LAW = register(Law(
    name=NAME,
    description="force-impedance controller (Fig. 4)",
    params=PARAMS, state=STATE, step=step, build=build,
    options=("KF", "alpha"),
    signals=("x_delta", "u_push", "u_pull"),
    units={"x_delta": "m", "u_push": "m", "u_pull": "m"},
    # the push integrator deep inside its active region, the pull one clamped at rest by a
    # large pushing force (a unit change of any variable keeps both regimes)
    linear=LinearRegime(state=("x_delta", "v_delta", "u_push"),
                        base_state={"u_push": -1.0}, base_inputs={"fe": 1e3}),
    kf_bound=True,
    module=__name__,
))  # fmt: skip
