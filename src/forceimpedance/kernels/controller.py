"""The guard around every control law: validity, stale data, the safe stop, fault bits.

A control law (:mod:`forceimpedance.laws`) is a compiled per-axis step of one signature
(:func:`forceimpedance.kernels.jit.law_kernel`)::

    status = step(p, s, i, x, v, fe, xd, vd, ad, fd, freeze, out)

for axis ``i`` of the parameter rows ``p`` and state rows ``s`` (float64 matrices, one row
per axis: the law's own record layouts, whose first fields are the header below), the
measurements and references of the axis, ``freeze`` (an actuator at its limit: integrators
hold) and the output rows ``out``. The step writes ``out[i, O_ACC]``, ``out[i, O_XREF]``,
``out[i, O_VREF]`` and advances ``s[i]``, and returns 0; or, when finite inputs overflow it,
writes nothing and returns 1. The compiled loops call it through its C-callable entry
(:func:`forceimpedance.kernels.jit.law_address`), one signature for every law.

:func:`controller_step` runs a law over every axis, with what every law shares:

* ``PARAMS`` header, the first fields of every law's parameter record: ``max_age``
  (periods of stale or invalid data ridden through), ``Mx``, ``Bx`` (the free-space
  inertia [kg] and damping [N s/m] the safe stop brakes with);
* ``STATE`` header, the first field of every law's state record: ``age`` (periods since
  the last valid, fresh measurement);
* ``OUTPUT``: the acceleration reference, the compliant references, fault bits.

The simulators and :class:`~forceimpedance.controllers.base.Controller` hand the law to
:func:`controller_step` as an argument: one compiled loop serves every law.
"""

from __future__ import annotations

import math

import numpy as np

from forceimpedance.kernels.jit import as_law, data_pointer, inline_kernel, kernel

#: Fields every law's parameter record starts with (in this order).
PARAMS_HEADER = ("max_age", "Mx", "Bx")
#: Fields every law's state record starts with.
STATE_HEADER = ("age",)
P_MAX_AGE, P_MX, P_BX = 0, 1, 2
S_AGE = 0
#: Per-axis output of one step.
OUTPUT = np.dtype(
    [
        ("acc_ref", "f8"),  # acceleration reference for the inner loop [m/s^2]
        ("x_ref", "f8"), ("v_ref", "f8"),  # compliant position [m] and velocity [m/s] refs
        ("fault", "f8"),  # fault bits below (0: none)
    ]
)  # fmt: skip
O_ACC, O_XREF, O_VREF, O_FAULT = 0, 1, 2, 3

# Bits of the health input (set by the sensor and actuator drivers) and of the fault output.
F_INVALID = 1  # output: a non-finite or out-of-range input this step (outputs held)
F_STALE = 2  # health: the force sensor delivered no new sample (its last one is used)
F_FORCE_SAT = 4  # health: the force reading is at the sensor's range (a lower bound)
F_ACT_SAT = 8  # health: an actuator was at its limit (the integrators are frozen)
F_DROPOUT = 16  # output: stale or invalid for more than max_age periods: safe stop
HEALTH_BITS = F_STALE | F_FORCE_SAT | F_ACT_SAT
DEFAULT_MAX_AGE = 5  # periods (10 ms at 500 Hz)


def rows(records: np.ndarray) -> np.ndarray:
    """The float64 matrix view (one row per record) of an all-float64 record array, which
    the compiled loops take (the same memory: writes show in ``records``).

    Parameters
    ----------
    records : np.ndarray
        Records of a law's ``PARAMS`` or ``STATE`` layout (or ``OUTPUT``), C-contiguous,
        any shape.

    Returns
    -------
    np.ndarray
        float64, shape ``records.shape + (n_fields,)``.
    """
    if not records.flags.c_contiguous:
        raise ValueError("records must be C-contiguous to be viewed in place")
    return records.view(np.float64).reshape(*records.shape, len(records.dtype.names))


@kernel
def health_words_valid(health):
    """Whether every entry of ``health`` is an integer bit word 0..63 (NaN is not)."""
    for i in range(health.shape[0]):
        h = health[i]
        if not (0.0 <= h < 64.0 and h == math.floor(h)):
            return False
    return True


@kernel
def controller_step(law, p, s, x, v, fe, xd, vd, ad, fd, health, out):
    """Advance every axis by one period of ``law``.

    Parameters
    ----------
    law : int
        The address of a law's compiled step (its ``address``, :mod:`forceimpedance.laws`;
        without numba, the step itself).
    p : (n, n_params) array
        One parameter row per axis (the law's ``PARAMS`` layout).
    s : (n, n_state) array
        One state row per axis (the law's ``STATE`` layout), advanced in place.
    x, v : (n,) arrays
        Measured position [m] and velocity [m/s].
    fe : (n,) array
        Measured contact force, positive pushing back [N].
    xd, vd, ad : (n,) arrays
        Desired position [m], velocity [m/s], acceleration [m/s^2].
    fd : (n,) array
        Force limit >= 0 (the baselines: desired force) [N].
    health : (n,) array
        Bits from the drivers: ``F_STALE``, ``F_FORCE_SAT``, ``F_ACT_SAT``.
    out : (n, 4) array
        One ``OUTPUT`` row per axis, written.

    Notes
    -----
    Faults, per axis (the fault output is the sum of the bits):

    * invalid inputs (a non-finite measurement or reference, fd NaN or < 0, or finite
      values so large that the law overflows), ``F_INVALID``: the axis keeps its outputs
      of the last valid step (zero before any) and its state is not advanced; the next
      valid step goes on as if the invalid one had not happened;
    * a stale force sample, ``F_STALE``: the law runs on the last sample (a dropout of up
      to ``max_age`` periods is ridden through);
    * stale or invalid for more than ``max_age`` periods in a row, ``F_DROPOUT``: safe
      stop, ``acc_ref = -(Bx/Mx) v`` (the axis brakes to rest where it is; 0 if that is
      not finite), ``v_ref = 0``, ``x_ref`` held, state frozen, until valid fresh data
      returns;
    * force reading saturated, ``F_FORCE_SAT``: reported; the law runs on the clipped
      reading, a lower bound of the true force: with a sensor range above fd the force
      loop keeps withdrawing;
    * actuator saturated, ``F_ACT_SAT``: reported; the law is told to freeze its
      integrators while it lasts (no windup).

    So the controller never emits a non-finite command.
    """
    # the arrays are read and written through their data pointers (borrowed for the call):
    # arrays held across the guard's branches cost their reference counting at every call
    # (measured 60 ns per call for the 1-dof loop); this frame has no branch
    n = p.shape[0]
    _guard(as_law(law), data_pointer(p), data_pointer(s), data_pointer(out), n, p.shape[1],
           s.shape[1], data_pointer(x), data_pointer(v), data_pointer(fe), data_pointer(xd),
           data_pointer(vd), data_pointer(ad), data_pointer(fd), data_pointer(health))  # fmt: skip


@kernel
def _guard(step, p, s, out, n, n_p, n_s, x, v, fe, xd, vd, ad, fd, health):
    """:func:`controller_step` on the tables' pointers (rows of ``n_p``, ``n_s`` and 4
    values per axis)."""
    for i in range(n):
        pi = i * n_p
        si = i * n_s
        oi = i * 4
        h = health[i]
        bits = int(h) if 0.0 <= h < 64.0 else 0
        flags = float(bits & HEALTH_BITS)
        valid = (
            math.isfinite(x[i]) and math.isfinite(v[i]) and math.isfinite(fe[i])
            and math.isfinite(xd[i]) and math.isfinite(vd[i]) and math.isfinite(ad[i])
            and fd[i] >= 0.0
        )  # fmt: skip
        age0 = s[si + S_AGE]
        if valid and (bits & F_STALE) == 0:
            s[si + S_AGE] = 0.0
        else:
            s[si + S_AGE] += 1.0
        if s[si + S_AGE] > p[pi + P_MAX_AGE]:
            _safe_stop(p, out, pi, oi, v[i], flags + (0.0 if valid else F_INVALID))
            continue
        if not valid:
            out[oi + O_FAULT] = flags + F_INVALID
            continue
        freeze = (bits & F_ACT_SAT) != 0
        status = step(p, s, out, n, n_p, n_s, i, x[i], v[i], fe[i], xd[i], vd[i], ad[i],
                      fd[i], freeze)  # fmt: skip
        if status == 0:
            out[oi + O_FAULT] = flags
        else:
            # valid inputs the law overflowed on (outputs held): counted as invalid data,
            # so that a persistent overflow reaches the safe stop after max_age periods
            out[oi + O_FAULT] = flags + F_INVALID
            s[si + S_AGE] = age0 + 1.0
            if s[si + S_AGE] > p[pi + P_MAX_AGE]:
                _safe_stop(p, out, pi, oi, v[i], flags + F_INVALID)


@inline_kernel
def _safe_stop(p, out, pi, oi, v, flags):
    """The dropout's outputs of the axis at offsets ``pi``, ``oi``: brake to rest where the
    axis is, ``acc_ref = -(Bx/Mx) v`` (0 if that is not finite), ``v_ref = 0``, ``x_ref``
    held; fault ``flags + F_DROPOUT``."""
    brake = -p[pi + P_BX] / p[pi + P_MX] * v
    out[oi + O_ACC] = brake if math.isfinite(brake) else 0.0
    out[oi + O_VREF] = 0.0
    out[oi + O_FAULT] = flags + F_DROPOUT
