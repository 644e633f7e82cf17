"""Chiaverini & Sciavicco 1993: the PD position loop and the PI force loop act
together, ``M (a - ad) = B (vd - v) + K (xd - x) + kp ef + I``; the integral makes the
force loop dominate (fe -> fd, the position error along the force absorbs the
difference), and a desired force not aligned with the surface normal makes the tool
drift along the surface.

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

NAME = "parallel"
PARAMS, STATE = layout(NAME, fp.PARAMS_FIELDS, fp.STATE_FIELDS)


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
    """One axis (inputs valid): 0 with the outputs and state written, 1 on overflow."""
    engaged, integral = fp.switch(p, s, i, x, f, xd, fd)
    ef = fd - f
    pi_out = p[i, KP] * ef + integral if engaged != 0.0 else 0.0
    # Mx (a - ad) = Bx (vd - v) + Kx (xd - x) + kp ef + I
    acc = ad + (p[i, BX] * (vd - v) + p[i, KX] * (xd - x) + pi_out) / p[i, MX]
    xc = xd + pi_out / p[i, KX]
    vc = vd
    return fp.finish(p, s, out, i, ef, engaged, integral, freeze, acc, xc, vc)


@strict_kwargs
class ParallelController(BaselineController):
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


LAW = register(Law(
    name=NAME, description="parallel force/position (Chiaverini-Sciavicco)",
    params=PARAMS, state=STATE, step=step, build=fp.builder(ParallelController),
    options=("force", "force_axes", "switch"), signals=fp.SIGNALS, units=fp.UNITS, setpoint=True,
    # the whole force vector, desired (0, 0, fd), as Chiaverini and Sciavicco formulate it
    # (what makes it drift along an inclined surface)
    task_options={"force_axes": (True, True, True, False, False, False)},
    module=__name__,
))  # fmt: skip
ParallelController.LAW = LAW
