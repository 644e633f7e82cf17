"""The compiled loop of the 1-dof simulation, shared by the single run and the batch.

One member: per controller period the controller kernel samples (x, v, fe), its output is
held; per inner period the plant advances exactly, ``z <- phi[m-1] z + gam[m-1] a``. The
state update never depends on what is recorded, so a batch member and a single run with the
same inputs give the same bits.
"""

from __future__ import annotations

import math

import numpy as np

from forceimpedance.kernels.controller import (
    ACC,
    F_ACT_SAT,
    F_FORCE_SAT,
    F_STALE,
    FAULT,
    N_OUT,
    XC,
    controller_step,
)
from forceimpedance.kernels.faults import (
    INJ_FORCE_DROPOUT,
    INJ_FORCE_INF,
    INJ_FORCE_NAN,
    INJ_POSITION_NAN,
)
from forceimpedance.kernels.jit import kernel, parallel_kernel, prange
from forceimpedance.kernels.quantize import quantize

N_REC1 = 6  # columns of ctrl_out


@kernel
def contact_force_1d(ke, ce, xe, x, v, bonded):
    """Elastic (optionally damped) surface of stiffness ke, damping ce at xe: force pushing
    back [N] (see :class:`~forceimpedance.plants.onedof.surface.ElasticSurface`); a bilateral
    surface pulls too once ``bonded``."""
    pen = x - xe
    f = ke * pen + ce * v
    if bonded:
        return f
    if pen <= 0.0:
        return 0.0
    return f if f > 0.0 else 0.0


@kernel
def measure_force(f, noise, resolution, force_range):
    """Force sensor: noise added, quantised to ``resolution`` (0: none), clipped to
    +-``force_range``. (Scalars only: arrays passed to a call cost reference counting.)"""
    m = quantize(f + noise, resolution)
    return min(max(m, -force_range), force_range)


@kernel
def run_1dof(p, s, phi, gam, z, xd, vd, ad, fd, surf, xe, fnoise, fsens, inj, acc_lim, pen_lim,
             m_ctrl, record_plant, states, acc_cmd, ctrl_out, ctrl_state):  # fmt: skip
    """Run one member in place (z, s advance). Returns 0, or 1 + the controller step at which
    the plant state became non-finite, or -(1 + the step) at which the penetration (its
    magnitude, for a bonded surface) exceeded ``pen_lim``.

    xe (n_ctrl,): surface position at each controller instant; fnoise (n_ctrl,) and fsens
    (resolution, range): the force sensor (:func:`measure_force`); inj (n_ctrl,): injected
    faults (:mod:`forceimpedance.sim.faults` bits); acc_lim: the acceleration the
    actuators can deliver (the reference is clipped, and the controller told next step).
    ctrl_out (n_ctrl, N_REC1): x, fe, acc_ref, x_ref, measured fe, fault at each controller
    instant; ctrl_state
    (n_ctrl, N_STATE): controller state before the step; with ``record_plant``, states
    (n_ctrl m_ctrl m_inner, nz) and acc_cmd (same rows) at every plant step."""
    n_ctrl = xd.shape[0]
    m_inner = phi.shape[0]
    nz = z.shape[0]
    x = np.zeros(1)
    vel = np.zeros(1)
    fe = np.zeros(1)
    sd = np.zeros(1)
    svd = np.zeros(1)
    sad = np.zeros(1)
    sfd = np.zeros(1)
    out = np.zeros((1, N_OUT))
    health = np.zeros(1)
    held = 0.0  # the force driver's last sample
    last_rec = 0.0  # the last finite reading, for the record
    act_sat = False
    znew = np.zeros(nz)
    last = m_inner - 1
    row = 0
    bonded = False
    for kc in range(n_ctrl):
        if surf[2] != 0.0 and z[0] > xe[kc]:
            bonded = True  # a bilateral surface bonds at the first sampled contact
        x[0] = z[0]
        vel[0] = z[1]
        f_true = contact_force_1d(surf[0], surf[1], xe[kc], z[0], z[1], bonded)
        pen = z[0] - xe[kc]
        if pen > pen_lim or (bonded and -pen > pen_lim):
            return -(kc + 1)
        code = int(inj[kc])
        h = 0.0
        if code & INJ_FORCE_DROPOUT:  # dropout: no new sample, the driver hands on the last one
            reading = held
            h += F_STALE
        else:
            reading = measure_force(f_true, fnoise[kc], fsens[0], fsens[1])
            held = reading
        if abs(reading) >= fsens[1]:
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
        sd[0] = xd[kc]
        svd[0] = vd[kc]
        sad[0] = ad[kc]
        sfd[0] = fd[kc]
        for j in range(s.shape[1]):
            ctrl_state[kc, j] = s[0, j]
        controller_step(p, s, x, vel, fe, sd, svd, sad, sfd, health, out)
        a = out[0, ACC]
        act_sat = abs(a) > acc_lim
        if act_sat:
            a = acc_lim if a > 0.0 else -acc_lim
        ctrl_out[kc, 0] = z[0]
        ctrl_out[kc, 1] = f_true
        ctrl_out[kc, 2] = a
        ctrl_out[kc, 3] = out[0, XC]
        ctrl_out[kc, 4] = last_rec
        ctrl_out[kc, 5] = out[0, FAULT]
        for _ in range(m_ctrl):
            if record_plant:
                for i in range(nz):
                    states[row, i] = z[i]
                acc_cmd[row] = a
                for j in range(1, m_inner):
                    for i in range(nz):
                        acc = gam[j - 1, i] * a
                        for c in range(nz):
                            acc += phi[j - 1, i, c] * z[c]
                        states[row + j, i] = acc
                    acc_cmd[row + j] = a
                row += m_inner
            for i in range(nz):
                acc = gam[last, i] * a
                for c in range(nz):
                    acc += phi[last, i, c] * z[c]
                znew[i] = acc
            for i in range(nz):
                z[i] = znew[i]
        for i in range(nz):
            if not math.isfinite(z[i]):
                return kc + 1
    return 0


@parallel_kernel
def run_1dof_batch(p, s, phi, gam, z, xd, vd, ad, fd, surf, xe, fnoise, fsens, inj, acc_lim,
                   pen_lim, m_ctrl, ctrl_out, ctrl_state, status):  # fmt: skip
    """Members 0..N-1 (first axis of every array) in parallel; plant steps not recorded."""
    dummy_states = np.zeros((1, 1))
    dummy_acc = np.zeros(1)
    for k in prange(p.shape[0]):
        status[k] = run_1dof(p[k], s[k], phi[k], gam[k], z[k], xd[k], vd[k], ad[k], fd[k],
                             surf[k], xe[k], fnoise[k], fsens[k], inj[k], acc_lim,
                             pen_lim[k], m_ctrl, False, dummy_states, dummy_acc, ctrl_out[k],
                             ctrl_state[k])  # fmt: skip
