"""The compiled loop of the 1-dof simulation, shared by the single run and the batch.

One member: per controller period the sensor reads the contact force (:func:`contact_force`,
the one copy of the 1-dof contact law) and the controller kernel samples (x, v, fe); its
output is held; per inner period the plant advances exactly, ``z <- phi[m-1] z + gam[m-1] a``.
The state update never depends on what is recorded, so a batch member and a single run with
the same inputs give the same bits.

Arguments are grouped (the pinocchio way) in named tuples:

* :class:`Plant` (shared by a batch's members): the exact discretisation of the inner loop
  and double integrator, the actuators' acceleration limit, the rate ratio;
* :class:`Inputs` (one per run): the surface and sensor rows, the penetration limit, and the
  references and sensor inputs at every controller instant;
* :class:`Record`: what the run writes: per controller instant a ``CTRL_RECORD`` row and the
  controller state before the step; per plant step (single runs only) the plant state, the
  commanded acceleration, the surface position and the contact force.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from forceimpedance.kernels.controller import (
    F_ACT_SAT,
    F_FORCE_SAT,
    F_STALE,
    O_ACC,
    O_FAULT,
    O_XREF,
    controller_step,
)
from forceimpedance.kernels.faults import (
    INJ_FORCE_DROPOUT,
    INJ_FORCE_INF,
    INJ_FORCE_NAN,
    INJ_POSITION_NAN,
)
from forceimpedance.kernels.jit import inline_kernel, kernel, parallel_kernel, prange
from forceimpedance.kernels.quantize import quantize

# Columns of the packed surface row (plants.onedof.Surface.pack) and sensor row
# (plants.onedof.ForceSensor.pack).
# SURF_PAD, SURF_KPAD: a pad over the part, its thickness [m] (0: none) and stiffness [N/m]
SURF_KE, SURF_CE, SURF_BILATERAL, SURF_PAD, SURF_KPAD = range(5)  # [N/m], [N s/m], 1: bonds
SENS_RESOLUTION, SENS_RANGE = range(2)  # [N], [N]

#: One row per controller instant.
CTRL_RECORD = np.dtype(
    [
        ("x", "f8"),  # plant position [m]
        ("fe", "f8"),  # true contact force [N]
        ("acc_ref", "f8"),  # acceleration reference applied (after the actuator limit) [m/s^2]
        ("x_ref", "f8"),  # compliant position reference [m]
        ("fe_meas", "f8"),  # the last finite force reading [N]
        ("fault", "f8"),  # controller fault bits
    ]
)

Plant = namedtuple("Plant", ["phi", "gam", "acc_limit", "m_ctrl"])
Plant.__doc__ = """The plant of a 1-dof run (shared by the members of a batch).

phi, gam : (m_inner, nz, nz), (m_inner, nz) arrays
    State transition and input gain after 1..m_inner plant steps of an inner period.
acc_limit : float
    The acceleration the actuators deliver [m/s^2]; the reference is clipped to it.
m_ctrl : int
    Inner periods per controller period.
"""

Inputs = namedtuple(
    "Inputs", ["surface", "sensor", "pen_limit", "xd", "vd", "ad", "fd", "xe", "fnoise", "inj",
               "xe_plant"]
)  # fmt: skip
Inputs.__doc__ = """One run's inputs (arrays per controller instant unless said).

surface : (5,) array, ``SURF_*`` columns; sensor : (2,) array, ``SENS_*`` columns.
pen_limit : float, [m]: a run whose penetration (bonded: its magnitude) passes it stops.
xd, vd, ad : desired position [m], velocity [m/s], acceleration [m/s^2].
fd : force limit (baselines: desired force) [N].
xe : surface position [m].
fnoise : force sensor noise samples [N].
inj : fault-injection codes (``INJ_*`` bits of :mod:`forceimpedance.kernels.faults`).
xe_plant : surface position at every plant step [m] (recorded runs; else empty).
"""

BatchInputs = namedtuple(
    "BatchInputs", ["surface", "sensor", "pen_limit", "xd", "vd", "ad", "fd", "xe", "fnoise",
                    "inj", "ref_row", "fd_row", "xe_row", "noise_row", "inj_row"]
)  # fmt: skip
BatchInputs.__doc__ = """The inputs of a batch: ``surface``, ``sensor``, ``pen_limit`` per member
(leading axis N); the signals per controller instant as tables of distinct rows, which the
members share (one reference profile, one surface position, no noise, no injected fault):
member k reads ``xd[ref_row[k]]`` (with ``vd``, ``ad``), ``fd[fd_row[k]]``,
``xe[xe_row[k]]``, ``fnoise[noise_row[k]]`` and ``inj[inj_row[k]]``."""

Record = namedtuple("Record", ["ctrl", "ctrl_state", "z", "acc", "fe"])
Record.__doc__ = """What a run writes.

ctrl : (n_ctrl,) ``CTRL_RECORD`` rows; ctrl_state : (n_ctrl, n_state) the law's state rows (before
each step). With a plant record (``z`` has rows): z (n_plant, nz) plant state, acc (n_plant,)
commanded acceleration [m/s^2], fe (n_plant,) contact force [N], at every plant step.
"""


@inline_kernel
def contact_force(ke, ce, xe, x, v, bonded, pad, k_pad):
    """Elastic (optionally damped) surface of stiffness ``ke`` [N/m], damping ``ce``
    [N s/m] at ``xe`` [m]: force pushing back on a tool at ``x`` [m] moving at ``v`` [m/s]
    [N] (see :class:`forceimpedance.plants.onedof.Surface`). It acts only while penetrated
    and never pulls, unless the surface is bilateral and ``bonded``: then it pulls too.
    With a pad (``pad`` > 0 [m] thick, stiffness ``k_pad`` [N/m]) the spring is bilinear in
    the penetration p: ``k_pad p`` while p < pad, then ``k_pad pad + ke (p - pad)``;
    ``pad`` = 0 is the plain spring, computed as it always was."""
    pen = x - xe
    if pad > 0.0 and pen < pad:  # in the pad (bonded and pulled: the pad stretches)
        f = k_pad * pen + ce * v
    elif pad > 0.0:  # through the pad, on the part beneath
        f = k_pad * pad + ke * (pen - pad) + ce * v
    else:
        f = ke * pen + ce * v
    if bonded:
        return f
    if pen <= 0.0:
        return 0.0
    return f if f > 0.0 else 0.0


@kernel
def contact_force_many(surface, xe, x, v, bonded, out):
    """:func:`contact_force` at every sample (arrays of equal length; ``bonded`` bool)."""
    for i in range(x.shape[0]):
        out[i] = contact_force(surface[SURF_KE], surface[SURF_CE], xe[i], x[i], v[i], bonded[i],
                               surface[SURF_PAD], surface[SURF_KPAD])  # fmt: skip


@inline_kernel
def measure_force(f, noise, resolution, force_range):
    """Force sensor: noise added, quantised to ``resolution`` (0: none), clipped to
    +-``force_range`` [N]."""
    m = quantize(f + noise, resolution)
    return min(max(m, -force_range), force_range)


@inline_kernel
def _advance(phi, gam, j, z, a, out):
    """out = phi[j] z + gam[j] a."""
    nz = z.shape[0]
    for i in range(nz):
        acc = gam[j, i] * a
        for c in range(nz):
            acc += phi[j, i, c] * z[c]
        out[i] = acc


@kernel
def run_1dof(plant, m, law, p, s, z, rec):
    """Run one member in place (``z``, the plant state, and ``s``, the controller state,
    advance; ``law``: the law's compiled step, ``p``: its parameter row, shape (1, n)).

    Returns 0, or 1 + the controller step at which the plant state became non-finite, or
    -(1 + the step) at which the penetration (its magnitude, for a bonded surface)
    exceeded ``m.pen_limit``."""
    n_ctrl = m.xd.shape[0]
    m_inner = plant.phi.shape[0]
    nz = z.shape[0]
    record_plant = rec.z.shape[0] > 0
    ke = m.surface[SURF_KE]
    ce = m.surface[SURF_CE]
    bilateral = m.surface[SURF_BILATERAL] != 0.0
    pad = m.surface[SURF_PAD]
    k_pad = m.surface[SURF_KPAD]
    resolution = m.sensor[SENS_RESOLUTION]
    force_range = m.sensor[SENS_RANGE]
    x = np.zeros(1)
    vel = np.zeros(1)
    fe = np.zeros(1)
    sd = np.zeros(1)
    svd = np.zeros(1)
    sad = np.zeros(1)
    sfd = np.zeros(1)
    out = np.zeros((1, 4))
    health = np.zeros(1)
    held = 0.0  # the force driver's last sample
    last_rec = 0.0  # the last finite reading, for the record
    act_sat = False
    znew = np.zeros(nz)
    last = m_inner - 1
    row = 0
    bonded = False
    for kc in range(n_ctrl):
        if bilateral and z[0] > m.xe[kc]:
            bonded = True  # a bilateral surface bonds at the first sampled contact
        x[0] = z[0]
        vel[0] = z[1]
        f_true = contact_force(ke, ce, m.xe[kc], z[0], z[1], bonded, pad, k_pad)
        pen = z[0] - m.xe[kc]
        if pen > m.pen_limit or (bonded and -pen > m.pen_limit):
            return -(kc + 1)
        code = int(m.inj[kc])
        h = 0.0
        if code & INJ_FORCE_DROPOUT:  # no new sample: the driver hands on the last one
            reading = held
            h += F_STALE
        else:
            reading = measure_force(f_true, m.fnoise[kc], resolution, force_range)
            held = reading
        if abs(reading) >= force_range:
            h += F_FORCE_SAT
        if code & INJ_FORCE_NAN:
            reading = math.nan
        if code & INJ_FORCE_INF:
            reading = math.inf
        if act_sat:
            h += F_ACT_SAT
        health[0] = h
        fe[0] = reading
        if math.isfinite(reading):
            last_rec = reading
        if code & INJ_POSITION_NAN:
            x[0] = math.nan
            vel[0] = math.nan
        sd[0] = m.xd[kc]
        svd[0] = m.vd[kc]
        sad[0] = m.ad[kc]
        sfd[0] = m.fd[kc]
        for c in range(s.shape[1]):
            rec.ctrl_state[kc, c] = s[0, c]
        controller_step(law, p, s, x, vel, fe, sd, svd, sad, sfd, health, out)
        a = out[0, O_ACC]
        act_sat = abs(a) > plant.acc_limit
        if act_sat:
            a = plant.acc_limit if a > 0.0 else -plant.acc_limit
        r = rec.ctrl[kc]
        r["x"] = z[0]
        r["fe"] = f_true
        r["acc_ref"] = a
        r["x_ref"] = out[0, O_XREF]
        r["fe_meas"] = last_rec
        r["fault"] = out[0, O_FAULT]
        for _ in range(plant.m_ctrl):
            if record_plant:
                for i in range(nz):
                    rec.z[row, i] = z[i]
                for j in range(1, m_inner):
                    _advance(plant.phi, plant.gam, j - 1, z, a, rec.z[row + j])
                for j in range(m_inner):
                    rec.acc[row + j] = a
                    zj = rec.z[row + j]
                    rec.fe[row + j] = contact_force(ke, ce, m.xe_plant[row + j], zj[0], zj[1],
                                                    bonded, pad, k_pad)  # fmt: skip
                row += m_inner
            _advance(plant.phi, plant.gam, last, z, a, znew)
            for i in range(nz):
                z[i] = znew[i]
        for i in range(nz):
            if not math.isfinite(z[i]):
                return kc + 1
    return 0


@kernel
def inputs_of(batch, k, no_plant_record):
    """The :class:`Inputs` of member k of a :class:`BatchInputs` (its rows of the tables;
    ``no_plant_record``: an empty array for ``xe_plant``)."""
    r = batch.ref_row[k]
    return Inputs(batch.surface[k], batch.sensor[k], batch.pen_limit[k], batch.xd[r],
                  batch.vd[r], batch.ad[r], batch.fd[batch.fd_row[k]],
                  batch.xe[batch.xe_row[k]], batch.fnoise[batch.noise_row[k]],
                  batch.inj[batch.inj_row[k]], no_plant_record)  # fmt: skip


@parallel_kernel
def run_1dof_batch(plant, members, law, index, p, s, z, ctrl, ctrl_state, status):
    """Members ``index[j]`` of a :class:`BatchInputs`, all of one law, in parallel: ``p``,
    ``s``, ``ctrl_state`` are the group's (row j), ``z``, ``ctrl``, ``status`` the whole
    batch's (row ``index[j]``); plant steps not recorded; ``status[k]``: the return value
    of :func:`run_1dof`."""
    no_z = np.zeros((0, z.shape[1]))
    no_acc = np.zeros(0)
    for j in prange(index.shape[0]):
        k = index[j]
        rec = Record(ctrl[k], ctrl_state[j], no_z, no_acc, no_acc)
        status[k] = run_1dof(plant, inputs_of(members, k, no_acc), law, p[j], s[j], z[k], rec)
