"""What the baselines share: a PI force loop engaged by a contact switch, their records
and their controller class (the laws: :mod:`.hybrid`, :mod:`.parallel`,
:mod:`.force_tracking`).

They output an acceleration reference for the inner loop and treat ``fd`` as a *desired*
force, not as a limit. Their force loop is the PI law ``kp ef + I``, ``I' = ki ef``,
``ef = fd - fe`` (:class:`~forceimpedance.controllers.gains.ForcePI`), engaged on the
force-controlled axes by a contact switch with hysteresis
(:class:`~forceimpedance.controllers.gains.ContactSwitch`): such controllers need one,
since a force loop left running in free space winds up (it drives the tool at the surface
at whatever speed the integral reaches). The switch engages when ``|fe| >= f_on`` and
releases when ``|fe| < f_off`` or, where fd > 0, when the reference has withdrawn more
than ``release`` behind the measured position; the integral ``I`` is zero while released.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import PAPER_KF, ContactSwitch, ForcePI, Impedance
from forceimpedance.controllers.records import index_of, layout
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import DEFAULT_MAX_AGE, O_ACC, O_VREF, O_XREF
from forceimpedance.kernels.jit import inline_kernel

#: The baselines' fields after the header ``max_age, Mx, Bx`` (the position gains M, B).
PARAMS_FIELDS = (
    "Kx",  # position stiffness [N/m]
    "kp",  # proportional force gain [1]
    "ki_T",  # integral force gain times the period, T ki [1]
    "force_axis",  # 1 where the axis is force controlled
    "f_on", "f_off",  # contact switch thresholds [N]
    "release",  # withdrawal behind the tool that releases [m]
)  # fmt: skip
STATE_FIELDS = (
    "force_integral",  # integral of the force error, I [N]
    "engaged",  # contact switch, 1 engaged
)
_P, _S = layout("force_pi", PARAMS_FIELDS, STATE_FIELDS)
MX, BX, KX, KP, KI_T, AXIS, F_ON, F_OFF, RELEASE = index_of(
    _P, "Mx Bx Kx kp ki_T force_axis f_on f_off release")
INTEGRAL, ENGAGED = index_of(_S, "force_integral engaged")
#: On the RCID's six task axes, the normal force only (the tangential axes and the
#: orientation keep position control: a force-controlled x would let the robot's sliding
#: carry the platform off its stroke); the hybrid and force-tracking laws' task default.
NORMAL_ONLY = {"force_axes": (False, False, True, False, False, False)}
#: The state the simulators record.
SIGNALS = ("force_integral", "engaged")
UNITS = {"force_integral": "N", "engaged": "1"}


@inline_kernel
def switch(p, s, i, x, f, xd, fd):
    """The contact switch and the integral after it (compiled).

    Parameters
    ----------
    p, s : np.ndarray
        The parameter and state rows of every axis.
    i : int
        The axis (row) [-].
    x, f, xd, fd : float
        Measured position [m] and force [N], desired position [m] and force [N].

    Returns
    -------
    engaged : float
        1 while the force loop is engaged.
    integral : float
        The force integral [N] (0 at an engagement or a release).
    """
    engaged = s[i, ENGAGED]
    integral = s[i, INTEGRAL]
    if p[i, AXIS] != 0.0:
        if engaged == 0.0:
            if abs(f) >= p[i, F_ON]:
                engaged = 1.0
                integral = 0.0
        elif abs(f) < p[i, F_OFF] or (fd > 0.0 and xd < x - p[i, RELEASE]):
            engaged = 0.0
            integral = 0.0
    return engaged, integral


@inline_kernel
def finish(p, s, out, i, ef, engaged, integral, freeze, acc, xc, vc):
    """Advance the integral and write the outputs and state (compiled).

    Parameters
    ----------
    p, s, out : np.ndarray
        The parameter, state and output rows of every axis.
    i : int
        The axis (row) [-].
    ef : float
        Force error ``fd - fe`` [N].
    engaged : float
        The switch of :func:`switch` [-] (1: engaged).
    integral : float
        The integral of :func:`switch` [N].
    freeze : bool
        An actuator at its limit: the integral holds.
    acc, xc, vc : float
        Acceleration reference [m/s^2], compliant position [m] and velocity [m/s].

    Returns
    -------
    int
        0 when written, 1 (nothing written) if anything overflowed.
    """
    if engaged == 0.0:
        integral_next = 0.0
    elif freeze:
        integral_next = integral
    else:
        integral_next = integral + p[i, KI_T] * ef
    if not (
        math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc)
        and math.isfinite(integral_next)
    ):  # fmt: skip
        return 1
    out[i, O_ACC] = acc
    out[i, O_XREF] = xc
    out[i, O_VREF] = vc
    s[i, INTEGRAL] = integral_next
    s[i, ENGAGED] = engaged
    return 0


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


class BaselineController(Controller):
    """A PI force loop with a contact switch over position gains (the baselines' shared
    construction; each baseline class names its law in ``LAW``).

    Parameters
    ----------
    period : float
        Sample period [s], in [1e-6, 1].
    position : Impedance
        Position gains ``M, B, K`` [kg, N s/m, N/m] on every axis.
    force : ForcePI, optional
        The PI force loop (default: the class's ``default_force``).
    force_axes : bool or sequence of bool
        The force-controlled axes (default: every axis).
    switch : ContactSwitch, optional
        Contact detection (default: :class:`ContactSwitch`'s).

    Raises
    ------
    ParameterError
        If an argument has the wrong type or ``force_axes`` is not one or ``n_axes``
        true/false values.
    """

    LAW = None
    default_force = ForcePI(kp=1.0, ki=PAPER_KF)

    def __init__(
        self,
        period: float,
        position: Impedance,
        force: ForcePI | None = None,
        force_axes: bool | Sequence[bool] = True,
        switch: ContactSwitch | None = None,
    ) -> None:
        period = v.period("period", period)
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
        self.position = self.free = self.contact = position
        self.force_loop = None
        law = self.LAW
        p = np.zeros(n, dtype=law.params)
        p["Mx"], p["Bx"], p["Kx"] = position.M, position.B, position.K
        p["kp"] = self.force.kp
        p["ki_T"] = period * np.asarray(self.force.ki)
        p["force_axis"] = self.force_axes
        p["f_on"], p["f_off"], p["release"] = switch.f_on, switch.f_off, switch.release
        p["max_age"] = DEFAULT_MAX_AGE
        super().__init__(period, law, p)


def builder(cls):
    """The ``build`` of a baseline law.

    Parameters
    ----------
    cls : type
        The baseline's controller class.

    Returns
    -------
    callable
        ``build(period, free, contact, options)``: the controller from a scenario's
        position gains ``free`` and the options ``force`` (ForcePI), ``force_axes``,
        ``switch`` (``contact`` is not used).
    """

    def build(period: float, free: Impedance, contact: Impedance | None, options) -> Controller:
        return cls(period, free, **dict(options))

    return build
