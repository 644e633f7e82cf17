"""After Seraji & Colbaugh 1997: the impedance of eq. 2 about a reference adapted from
the force error, ``M (a - ad) = -fe + B (vd - v) + K (xd + rho - x)``,
``K rho = kp ef + I``: the environment's position and stiffness need not be known.
(Seraji and Colbaugh also adapt proportional and derivative terms; this baseline keeps
the integral adaptation, with kp available.) With kp = 0 and ki = KF it is the
force-impedance controller with equal dynamics (Fig. 5) without its limits: the
comparison isolates what the one-sided limited integrators buy.

A PI force loop engaged by a contact switch (:mod:`forceimpedance.laws.force_pi`), ``fd``
the desired force.
"""

from __future__ import annotations

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.gains import PAPER_KF, ForcePI
from forceimpedance.controllers.records import layout
from forceimpedance.controllers.registry import Law, register
from forceimpedance.kernels.jit import law_kernel
from forceimpedance.laws import force_pi as fp
from forceimpedance.laws.force_pi import BX, KP, KX, MX, BaselineController

NAME = "force_tracking"
PARAMS, STATE = layout(NAME, fp.PARAMS_FIELDS, fp.STATE_FIELDS)


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
    """One axis (inputs valid): 0 with the outputs and state written, 1 on overflow."""
    engaged, integral = fp.switch(p, s, i, x, f, xd, fd)
    ef = fd - f
    pi_out = p[i, KP] * ef + integral if engaged != 0.0 else 0.0
    # Md (a - ad) = -fe + Bd (vd - v) + Kd (xd + rho - x), Kd rho = kp ef + I
    acc = ad + (-f + p[i, BX] * (vd - v) + p[i, KX] * (xd - x) + pi_out) / p[i, MX]
    xc = xd + pi_out / p[i, KX]
    vc = vd
    return fp.finish(p, s, out, i, ef, engaged, integral, freeze, acc, xc, vc)


@strict_kwargs
class ForceTrackingImpedanceController(BaselineController):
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
    default_force = ForcePI(kp=0.0, ki=PAPER_KF)


LAW = register(Law(
    name=NAME, description="force-tracking impedance, adapted reference (after Seraji-Colbaugh)",
    params=PARAMS, state=STATE, step=step, build=fp.builder(ForceTrackingImpedanceController),
    options=("force", "force_axes", "switch"), signals=fp.SIGNALS, units=fp.UNITS, setpoint=True,
    task_options=fp.NORMAL_ONLY,
    module=__name__,
))  # fmt: skip
ForceTrackingImpedanceController.LAW = LAW
