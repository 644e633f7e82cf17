"""The controllers of the paper: Fig. 1, Fig. 2, Figs. 4 and 5."""

from __future__ import annotations

from typing import Literal

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import DEFAULT_ALPHA, PAPER_KF, ForceLoop, Impedance
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import controller as k


@strict_kwargs
class ImpedanceController(Controller):
    """Conventional impedance control (Fig. 1, eq. 2).

    ``acc_ref = ad + Md^-1 [-fe + Bd (vd - v) + Kd (xd - x)]``; the compliant position
    reference integrates the admittance ``1/(Md s^2 + Bd s + Kd)`` of the force (eq. 4).
    """

    kind = "impedance"

    def __init__(self, period: float, impedance: Impedance):
        super().__init__(period, impedance, impedance, None, k.FORM_DIRECT)


@strict_kwargs
class NewImpedanceController(Controller):
    """The new impedance structure (Fig. 2, eqs. 5-6).

    Independent free-space error dynamics ``free`` (Mx, Bx, Kx) and contact admittance
    ``contact`` (Mf, Bf, Kf).
    """

    kind = "new_impedance"

    def __init__(self, period: float, free: Impedance, contact: Impedance):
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
        Sample period [s].
    free, contact : Impedance
        Free-space error dynamics (Mx, Bx, Kx) and contact dynamics (Mf, Bf, Kf).
    KF : float or sequence
        Force-loop integral gain [1/s].
    alpha : float or sequence
        Pulling limit factor: the force is limited to ``-alpha*fd`` when pulling.
    form : "fig4" or "fig5"
        ``"fig5"`` implements the equal-dynamics form of Fig. 5 (force-loop output entering
        as a force ``Kd u``); it requires ``free == contact`` and gives the same output.
    max_age : int
        Periods of stale or invalid measurements ridden through before the safe stop.
    """

    kind = "force_impedance"

    def __init__(
        self,
        period: float,
        free: Impedance,
        contact: Impedance | None = None,
        KF=PAPER_KF,
        alpha=DEFAULT_ALPHA,
        form: Literal["fig4", "fig5"] = "fig4",
        max_age: int = k.DEFAULT_MAX_AGE,
    ):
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
