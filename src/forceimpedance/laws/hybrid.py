"""Raibert & Craig 1981: a selection per axis; a selected axis is position controlled,
``M (a - ad) = B (vd - v) + K (xd - x)``, until contact is detected, then force
controlled, ``M a = kp ef + I - B v``; unselected axes stay position controlled.

A PI force loop engaged by a contact switch (:mod:`forceimpedance.laws.force_pi`), ``fd``
the desired force.
"""

from __future__ import annotations

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.records import layout
from forceimpedance.controllers.registry import Law, register
from forceimpedance.kernels.jit import law_kernel
from forceimpedance.laws import force_pi as fp
from forceimpedance.laws.force_pi import BX, KP, KX, MX, BaselineController

NAME = "hybrid"
PARAMS, STATE = layout(NAME, fp.PARAMS_FIELDS, fp.STATE_FIELDS)


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
    """One axis (inputs valid): 0 with the outputs and state written, 1 on overflow."""
    engaged, integral = fp.switch(p, s, i, x, f, xd, fd)
    ef = fd - f
    pi_out = p[i, KP] * ef + integral if engaged != 0.0 else 0.0
    if engaged != 0.0:
        # force control on the selected axis: Mx a = kp ef + I - Bx v
        acc = (pi_out - p[i, BX] * v) / p[i, MX]
        xc = x + pi_out / p[i, KX]
        vc = 0.0
    else:
        # position control: Mx (a - ad) = Bx (vd - v) + Kx (xd - x)
        acc = ad + (p[i, BX] * (vd - v) + p[i, KX] * (xd - x)) / p[i, MX]
        xc = xd
        vc = vd
    return fp.finish(p, s, out, i, ef, engaged, integral, freeze, acc, xc, vc)


@strict_kwargs
class HybridController(BaselineController):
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


LAW = register(Law(
    name=NAME, description="hybrid force/position, contact switch (Raibert-Craig)",
    params=PARAMS, state=STATE, step=step, build=fp.builder(HybridController),
    options=("force", "force_axes", "switch"), signals=fp.SIGNALS, units=fp.UNITS, setpoint=True,
    task_options=fp.NORMAL_ONLY,
    module=__name__,
))  # fmt: skip
HybridController.LAW = LAW
