"""The controllers of the paper: Fig. 1, Fig. 2, Figs. 4 and 5."""

from __future__ import annotations

from collections.abc import Sequence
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

    Parameters
    ----------
    period : float
        Sample period [s], > 0.
    impedance : Impedance
        Desired impedance ``Md, Bd, Kd`` (eq. 1) [kg, N s/m, N/m], one to six axes.

    Raises
    ------
    ParameterError
        If ``period`` is not > 0.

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
        Sample period [s], > 0.
    free : Impedance
        Free-space error dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact admittance ``Mf, Bf, Kf`` [kg, N s/m, N/m].

    Raises
    ------
    ParameterError
        If ``period`` is not > 0 or the gain sets have incompatible numbers of axes.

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
        Sample period [s], > 0.
    free : Impedance
        Free-space error dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m] (eq. 6).
    contact : Impedance, optional
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] (eq. 5); default: ``free`` (equal
        dynamics, Fig. 5).
    KF : float or sequence of float
        Force-loop integral gain [1/s], > 0 (default 40 1/s, the paper's). With equal
        dynamics and an ideal inner loop the loop is stable for ``KF < Bd (Kd + Ke) /
        (Md Ke)`` (eq. 16, :func:`~forceimpedance.analysis.stability.kf_max`).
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
