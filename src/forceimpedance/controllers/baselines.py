"""Baseline interaction controllers, to compare the force-impedance controller against.

All three step through the same kernel as the paper's controllers
(:func:`forceimpedance.kernels.controller.controller_step`, forms ``FORM_HYBRID``,
``FORM_PARALLEL``, ``FORM_TRACKING``), output an acceleration reference for the inner loop,
and treat ``fd`` as a *desired* force (``setpoint = True``), not as a limit. Their force loop
is the PI law ``kp ef + I``, ``I' = ki ef``, ``ef = fd - fe``
(:class:`~forceimpedance.controllers.gains.ForcePI`), engaged on the force-controlled axes by
a contact switch with hysteresis (:class:`~forceimpedance.controllers.gains.ContactSwitch`):
such controllers need one, since a force loop left running in free space winds up (it drives
the tool at the surface at whatever speed the integral reaches). The equations, per axis,
with ``M, B, K`` the position gains:

* :class:`HybridController` (Raibert & Craig 1981): a selection per axis; a selected axis is
  position controlled, ``M (a - ad) = B (vd - v) + K (xd - x)``, until contact is detected,
  then force controlled, ``M a = kp ef + I - B v``; unselected axes stay position
  controlled.
* :class:`ParallelController` (Chiaverini & Sciavicco 1993): the PD position loop and the PI
  force loop act together, ``M (a - ad) = B (vd - v) + K (xd - x) + kp ef + I``; the integral
  makes the force loop dominate (fe -> fd, the position error along the force absorbs the
  difference), and a desired force not aligned with the surface normal makes the tool drift
  along the surface.
* :class:`ForceTrackingImpedanceController` (after Seraji & Colbaugh 1997): the impedance of
  eq. 2 about a reference adapted from the force error, ``M (a - ad) = -fe + B (vd - v)
  + K (xd + rho - x)``, ``K rho = kp ef + I``: the environment's position and stiffness need
  not be known. (Seraji and Colbaugh also adapt proportional and derivative terms; this
  baseline keeps the integral adaptation, with kp available.) With kp = 0 and ki = KF it is
  the force-impedance controller with equal dynamics (Fig. 5) without its limits: the
  comparison isolates what the one-sided limited integrators buy.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import PAPER_KF, ContactSwitch, ForcePI, Impedance
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import controller as k


def _selection(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=object).reshape(-1)
    if arr.size not in (1, n):
        raise ParameterError(f"{name} must have 1 or {n} axis values, got {arr.size}")
    out = []
    for i, x in enumerate(np.broadcast_to(arr, n)):
        if isinstance(x, (bool, np.bool_)) or x in (0, 1):
            out.append(1.0 if x else 0.0)
        else:
            raise ParameterError(f"{name}[{i}] must be true/false (or 1/0), got {x!r}")
    return np.array(out)


class _Baseline(Controller):
    setpoint = True
    form_code = 0
    default_force = ForcePI(kp=1.0, ki=PAPER_KF)

    def __init__(
        self,
        period: float,
        position: Impedance,
        force: ForcePI | None,
        force_axes: bool | Sequence[bool],
        switch: ContactSwitch | None,
    ) -> None:
        if not isinstance(position, Impedance):
            raise ParameterError(f"position must be an Impedance, got {position!r}")
        force = self.default_force if force is None else force
        switch = ContactSwitch() if switch is None else switch
        if not isinstance(force, ForcePI):
            raise ParameterError(f"force must be a ForcePI, got {force!r}")
        if not isinstance(switch, ContactSwitch):
            raise ParameterError(f"switch must be a ContactSwitch, got {switch!r}")
        n = position.n_axes
        self.force = force.broadcast(n)
        self.switch = switch
        self.force_axes = _selection("force_axes", force_axes, n)
        super().__init__(
            v.period("period", period), position, position, None, self.form_code,
            (self.force.kp, self.force.ki, self.force_axes),
            (switch.f_on, switch.f_off, switch.release),
        )  # fmt: skip
        self.position = self.free


@strict_kwargs
class HybridController(_Baseline):
    """Hybrid force/position control with a selection matrix and a contact switch
    (Raibert & Craig 1981).

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    position : Impedance
        Position loop ``M, B, K`` (virtual inertia [kg], damping [N s/m], stiffness [N/m])
        on every axis; the
        force-controlled axes keep ``B`` as active damping.
    force : ForcePI, optional
        Force loop (default kp = 1, ki = 40 1/s). On a contact of stiffness Ke with an
        ideal inner loop the engaged axis obeys ``M s^3 + B s^2 + kp Ke s + ki Ke = 0``:
        stable (Routh) iff ``ki < kp B / M`` (60 1/s with the paper's gains, any Ke), so
        kp > 0 is required; kp = 1 puts the contact mode at sqrt(Ke/M), as the paper's
        impedance does.
    force_axes : bool or sequence of bool
        Selection: True (or 1) on the force-controlled axes (default: every axis).
    switch : ContactSwitch, optional
        Contact detection (default 5 N on, 1 N off, release 1 mm).

    Raises
    ------
    ParameterError
        If ``period`` is not in [1e-6, 1] s, an argument has the wrong type, or
        ``force_axes`` is not one or ``n_axes`` true/false values.

    Notes
    -----
    ``fd`` is the desired force (``setpoint = True``): :meth:`step` needs it on the
    force-controlled axes (default 0).

    Examples
    --------
    >>> import forceimpedance as fi
    >>> ctrl = fi.HybridController(2e-3, fi.paper_impedance(1))
    >>> out = ctrl.step(x=0.0, v=0.0, fe=0.0, xd=1e-3, fd=50.0)  # free space
    >>> round(float(out.acc_ref[0]), 9)  # position control: K (xd - x) / M [m/s^2]
    0.9
    >>> out = ctrl.step(x=0.0, v=0.0, fe=10.0, xd=1e-3, fd=50.0)  # 10 N >= f_on: contact
    >>> round(float(out.acc_ref[0]), 9)  # force control: kp (fd - fe) / M [m/s^2]
    0.2
    """

    kind = "hybrid"
    form_code = k.FORM_HYBRID

    def __init__(
        self,
        period: float,
        position: Impedance,
        force: ForcePI | None = None,
        force_axes: bool | Sequence[bool] = True,
        switch: ContactSwitch | None = None,
    ) -> None:
        super().__init__(period, position, force, force_axes, switch)


@strict_kwargs
class ParallelController(_Baseline):
    """Parallel force/position control: PD position loop plus PI force loop
    (Chiaverini & Sciavicco 1993).

    In contact ``M s^3 + B s^2 + (K + kp Ke) s + ki Ke = 0``, stable iff
    ``ki Ke M < B (K + kp Ke)`` (kp = 1, ki = 40 1/s: every Ke).

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    position : Impedance
        PD position loop ``M, B, K`` [kg, N s/m, N/m] on every axis.
    force : ForcePI, optional
        PI force loop (default kp = 1, ki = 40 1/s), acting with the position loop on the
        force-controlled axes once contact is detected.
    force_axes : bool or sequence of bool
        Selection: True (or 1) on the force-controlled axes (default: every axis).
    switch : ContactSwitch, optional
        Contact detection (default 5 N on, 1 N off, release 1 mm).

    Raises
    ------
    ParameterError
        As :class:`HybridController`.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> ctrl = fi.ParallelController(2e-3, fi.paper_impedance(1))
    >>> out = ctrl.step(x=0.0, v=0.0, fe=10.0, xd=1e-3, fd=50.0)
    >>> round(float(out.acc_ref[0]), 9)  # [K (xd - x) + kp (fd - fe)] / M [m/s^2]
    1.1
    """

    kind = "parallel"
    form_code = k.FORM_PARALLEL

    def __init__(
        self,
        period: float,
        position: Impedance,
        force: ForcePI | None = None,
        force_axes: bool | Sequence[bool] = True,
        switch: ContactSwitch | None = None,
    ) -> None:
        super().__init__(period, position, force, force_axes, switch)


@strict_kwargs
class ForceTrackingImpedanceController(_Baseline):
    """Force-tracking impedance control with an adapted reference (after Seraji & Colbaugh
    1997).

    With the default force loop (kp = 0, ki = 40 1/s) the contact obeys
    ``M s^3 + B s^2 + (K + Ke) s + ki Ke = 0``: the cubic of eq. 15, stable for
    ``ki < B (K + Ke) / (M Ke)`` (eq. 16 with KF = ki: 65.4 1/s at 2e6 N/m).

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    position : Impedance
        The impedance ``Md, Bd, Kd`` of eq. 2 [kg, N s/m, N/m] on every axis.
    force : ForcePI, optional
        PI adaptation of the reference, ``K rho = kp ef + I`` (default kp = 0,
        ki = 40 1/s).
    force_axes : bool or sequence of bool
        Selection: True (or 1) on the force-controlled axes (default: every axis).
    switch : ContactSwitch, optional
        Contact detection (default 5 N on, 1 N off, release 1 mm).

    Raises
    ------
    ParameterError
        As :class:`HybridController`.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> ctrl = fi.ForceTrackingImpedanceController(2e-3, fi.paper_impedance(1))
    >>> out = ctrl.step(x=0.0, v=0.0, fe=10.0, xd=1e-3, fd=50.0)
    >>> round(float(out.acc_ref[0]), 9)  # [-fe + K (xd - x)] / M, rho still 0 [m/s^2]
    0.85
    """

    kind = "force_tracking"
    form_code = k.FORM_TRACKING
    default_force = ForcePI(kp=0.0, ki=PAPER_KF)

    def __init__(
        self,
        period: float,
        position: Impedance,
        force: ForcePI | None = None,
        force_axes: bool | Sequence[bool] = True,
        switch: ContactSwitch | None = None,
    ) -> None:
        super().__init__(period, position, force, force_axes, switch)
