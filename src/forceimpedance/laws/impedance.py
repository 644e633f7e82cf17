"""Conventional impedance control (Fig. 1, eq. 2), and with the force loop entering
through ``Kd`` the force-impedance controller with equal dynamics (Fig. 5, eq. 15).

Per axis: ``Md e'' + Bd e' + Kd e = -fe + Kd u`` with ``e = x - xd``, i.e.
``acc_ref = ad + Md^-1 [-fe + Bd (vd - v) + Kd (xd + u - x)]``; the compliant position
reference integrates the admittance ``1/(Md s^2 + Bd s + Kd)`` of the force (eq. 4) as
the structured law's does, with the same records and update
(:mod:`forceimpedance.laws.force_impedance`).
"""

from __future__ import annotations

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import Impedance
from forceimpedance.controllers.records import layout
from forceimpedance.controllers.registry import Law, LinearRegime, register
from forceimpedance.kernels.controller import DEFAULT_MAX_AGE
from forceimpedance.kernels.jit import law_kernel
from forceimpedance.laws import force_impedance as fi_law
from forceimpedance.laws.force_impedance import BX, KX, MX, UL, UP, XD, advance

NAME = "impedance"
#: The force-impedance law's fields (its records, under this law's name).
PARAMS, STATE = layout(NAME, fi_law.PARAMS.names[3:], fi_law.STATE.names[1:])


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
    """One axis of eq. 2 with the force loop through Kd (Fig. 5), inputs valid: 0 with
    the outputs and next state written, or 1 (nothing written) on overflow."""
    u = s[i, UP] + s[i, UL]
    # eq. 2, plus the force-loop output through Kd (Fig. 5): Md e'' + Bd e' + Kd e = -fe + Kd u
    acc = ad + (-f + p[i, BX] * (vd - v) + p[i, KX] * (xd + u - x)) / p[i, MX]
    return advance(p, s, out, i, f, fd, freeze, acc, xd + s[i, XD] + u, vd + s[i, fi_law.VD])


@strict_kwargs
class ImpedanceController(fi_law.StructuredController):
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
        period, free, contact, _, n = fi_law.impedance_setup(period, impedance, impedance,
                                                             None, DEFAULT_MAX_AGE)  # fmt: skip
        self.free, self.contact, self.force_loop = free, contact, None
        zero = [0.0] * n
        super().__init__(period, LAW, fi_law.pack(period, free, contact, zero, zero,
                                                  DEFAULT_MAX_AGE, PARAMS))  # fmt: skip


def build(period: float, free: Impedance, contact: Impedance | None, options) -> Controller:
    """The law's controller from a scenario's gains: the impedance ``free``.

    Parameters
    ----------
    period : float
        Sample period [s].
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance or None
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m]; not used.
    options : mapping
        None taken (empty).

    Returns
    -------
    Controller
    """
    return ImpedanceController(period, free, **dict(options))


LAW = register(Law(
    name=NAME, description="conventional impedance control (Fig. 1)",
    params=PARAMS, state=STATE, step=step, build=build,
    signals=("x_delta", "u_push", "u_pull"),
    units={"x_delta": "m", "u_push": "m", "u_pull": "m"},
    linear=LinearRegime(state=("x_delta", "v_delta", "u_push"),
                        base_state={"u_push": -1.0}, base_inputs={"fe": 1e3}),
    module=__name__,
))  # fmt: skip
