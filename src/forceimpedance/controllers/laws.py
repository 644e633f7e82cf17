"""The controllers of the paper: Fig. 1, Fig. 2, Figs. 4 and 5."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import (
    DEFAULT_ALPHA,
    PAPER_KF,
    ForceLoop,
    Impedance,
    StiffnessAdaptation,
)
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import controller as k


@strict_kwargs
class ImpedanceController(Controller):
    """Conventional impedance control (Fig. 1, eq. 2).

    ``acc_ref = ad + Md^-1 [-fe + Bd (vd - v) + Kd (xd - x)]``; the compliant position
    reference integrates the admittance ``1/(Md s^2 + Bd s + Kd)`` of the force (eq. 4).

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    impedance : Impedance
        Desired impedance ``Md, Bd, Kd`` (eq. 1) [kg, N s/m, N/m], one to six axes.

    Raises
    ------
    ParameterError
        If ``period`` is not in [1e-6, 1] s.

    See Also
    --------
    NewImpedanceController, ForceImpedanceController

    Examples
    --------
    >>> import forceimpedance as fi
    >>> ctrl = fi.ImpedanceController(2e-3, fi.paper_impedance(1))
    >>> out = ctrl.step(x=0.0, v=0.0, fe=0.0, xd=1e-3)
    >>> round(float(out.acc_ref[0]), 9)  # Kd (xd - x) / Md [m/s^2]
    0.9
    """

    kind = "impedance"

    def __init__(self, period: float, impedance: Impedance) -> None:
        super().__init__(period, impedance, impedance, None, k.FORM_DIRECT)


@strict_kwargs
class NewImpedanceController(Controller):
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
        super().__init__(period, free, contact, None, k.FORM_STRUCTURED)


@strict_kwargs
class ForceImpedanceController(Controller):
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
        as a force ``Kd u``, eq. 15); it requires ``free == contact`` and gives the same
        output.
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
        max_age: int = k.DEFAULT_MAX_AGE,
    ) -> None:
        contact = free if contact is None else contact
        if form == "fig5":
            n = max(free.n_axes, contact.n_axes)
            if not free.broadcast(n).same_as(contact.broadcast(n)):
                raise ParameterError(
                    "form 'fig5' requires equal free-space and contact dynamics "
                    "(Mx=Mf, Bx=Bf, Kx=Kf); use form='fig4'"
                )
            code = k.FORM_DIRECT
        elif form == "fig4":
            code = k.FORM_STRUCTURED
        else:
            raise ParameterError(f"form must be 'fig4' or 'fig5', got {form!r}")
        self.form = form
        super().__init__(period, free, contact, ForceLoop(KF, alpha), code, max_age=max_age)


@strict_kwargs
class AdaptiveForceImpedanceController(Controller):
    """The force-impedance controller with a stiffness-adaptive force loop.

    The law of Fig. 4 (eqs. 5-8) with, at every step, an online estimate ``Ke_hat`` of the
    contact stiffness from the measured force and position, and from it the force-loop
    gain ``KF = bandwidth (1 + Kf / Ke_hat) / (1 + Ke_hat / slow_from)`` and the contact
    damping
    ``Bf max(1, sqrt(Ke_hat / damping_from))`` (:class:`StiffnessAdaptation`). With a
    stiffness known exactly the force error decays at ``bandwidth`` on every surface; the
    estimate is biased toward stiffer (slower gains) and returns to ``ke_max`` out of
    contact. With ``feedforward`` an active integrator also follows the reference's
    velocity, so a reference that keeps pressing in leaves no excess over ``fd``, and
    with ``surface_ff`` the surface's estimated motion ``x - fe / Ke_hat``, so a surface
    that rises under the tool (a hump) leaves none either. Below
    the limit, in free space and at rest the controller is the paper's (Fig. 3's static
    relation; no mode switch). See ``docs/controllers.md`` and ``docs/stability.md``.

    Parameters
    ----------
    period : float
        Sample period [s], > 0.
    free : Impedance
        Free-space error dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m] (eq. 6).
    contact : Impedance, optional
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] (eq. 5; ``Bf`` is the damping
        below ``damping_from``); default: ``free``.
    adaptation : StiffnessAdaptation, optional
        The estimate and the schedule (default: :class:`StiffnessAdaptation`'s).
    alpha : float or sequence of float
        Pulling limit factor [-], >= 0 (default 0.25).
    max_age : int
        Periods [-] of stale or invalid measurements ridden through before the safe stop,
        >= 0.

    Raises
    ------
    ParameterError
        If a gain is out of range.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.controllers import AdaptiveForceImpedanceController
    >>> ctrl = AdaptiveForceImpedanceController(2e-3, fi.paper_impedance(1))
    >>> out = ctrl.step(x=0.0, v=0.0, fe=0.0, xd=1e-3, fd=50.0)
    >>> round(float(out.acc_ref[0]), 9)  # free space: Kx (xd - x) / Mx [m/s^2]
    0.9
    >>> float(ctrl.state_array["ke_hat"][0])  # out of contact: the prior [N/m]
    50000000.0
    """

    kind = "force_impedance_adaptive"

    def __init__(
        self,
        period: float,
        free: Impedance,
        contact: Impedance | None = None,
        adaptation: StiffnessAdaptation | None = None,
        alpha: float | Sequence[float] = DEFAULT_ALPHA,
        max_age: int = k.DEFAULT_MAX_AGE,
    ) -> None:
        contact = free if contact is None else contact
        a = StiffnessAdaptation() if adaptation is None else adaptation
        if not isinstance(a, StiffnessAdaptation):
            raise ParameterError(f"adaptation must be a StiffnessAdaptation, got {a!r}")
        self.adaptation = a
        t = float(period) if isinstance(period, (int, float)) and period > 0 else 1.0
        fields = {
            "lam": a.bandwidth, "ke_min": a.ke_min, "ke_max": a.ke_max,
            "ke_damp": a.damping_from, "ke_slow": a.slow_from, "hp": -math.expm1(-t / a.tau_hp),
            "rate_up": -math.expm1(-t / a.tau_up), "rate_down": -math.expm1(-t / a.tau_down),
            "f_contact": a.f_contact, "f_gate": a.f_gate, "x_gate": a.x_gate,
            "feedforward": 1.0 if a.feedforward else 0.0, "surface_ff": a.surface_ff,
            "ff_after": a.ff_after, "ff_band": a.ff_band, "lead": a.lead,
            "lead_lp": -math.expm1(-t / a.tau_lead), "relax": -math.expm1(-t * a.relax),
            "land": a.land_gain,
        }  # fmt: skip
        # KF in the record is the gain at the prior (ke_max); the kernel schedules its own
        n = max(free.n_axes, contact.n_axes)
        kf = np.asarray(contact.broadcast(n).K, dtype=float)
        loop = ForceLoop(np.array([a.kf(a.ke_max, x) for x in kf]), alpha)
        super().__init__(period, free, contact, loop, k.FORM_ADAPTIVE, max_age=max_age,
                         adaptation=fields)  # fmt: skip
