"""Batched 1-dof simulation: N independent runs in one compiled call (members in parallel).

Every member runs :func:`._kernel1d.run_1dof`, the kernel :func:`simulate_1dof` runs, so a
member gives the same bits as the single run with the same inputs. The batch records at the
controller rate only (position, contact force, acceleration reference, compliant reference
and the controller state), which is what sweeps need.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import N_PARAMS, N_STATE
from forceimpedance.kernels.jit import launch
from forceimpedance.kernels.onedof import N_REC1, run_1dof_batch
from forceimpedance.plants.onedof.inner_loop import InnerLoop, discretize
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.plants.onedof.surface import ElasticSurface
from forceimpedance.sim.onedof import (
    check_controller,
    check_sensor_range,
    controller_times,
    raise_for_status,
    sample_references,
)
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.reference import Profile


@strict_kwargs
@dataclass(frozen=True)
class Member:
    """One run of a batch (the arguments of :func:`simulate_1dof`)."""

    controller: Controller
    surface: ElasticSurface
    xd: Profile | float
    fd: Profile | float = np.inf
    x0: float | None = None
    v0: float = 0.0
    force_sensor: ForceSensor | None = None
    penetration_limit: float = 1.0


@dataclass(frozen=True)
class BatchResult:
    """Controller-rate signals, shape (N, n_controller_steps) each; t shape (n,)."""

    t: np.ndarray
    x: np.ndarray
    fe: np.ndarray
    fe_meas: np.ndarray
    acc_ref: np.ndarray
    x_ref: np.ndarray
    x_delta: np.ndarray
    u_push: np.ndarray
    u_pull: np.ndarray
    xd: np.ndarray
    fd: np.ndarray


@strict_kwargs
def simulate_1dof_batch(
    members: list[Member],
    duration: float,
    rates: Rates | None = None,
    inner_loop: InnerLoop | None = None,
) -> BatchResult:
    """Run every member for ``duration`` [s] at the same rates and inner-loop model."""
    return run_prepared(prepare_batch(members, duration, rates, inner_loop))


@dataclass(frozen=True)
class PreparedBatch:
    """The arrays of a batch, ready for the compiled loop (see :func:`prepare_batch`)."""

    arrays: tuple
    tc: np.ndarray
    controller_dt: float


def run_prepared(batch: PreparedBatch) -> BatchResult:
    """Step a prepared batch (copies of the initial states are used: it can run again)."""
    p, s, phi, gam, z, xd, vd, ad, fd, surf, xe, fnoise, fsens, inj, acc_lim, pen, m_ctrl = (
        batch.arrays
    )
    s = s.copy()
    z = z.copy()
    n, n_ctrl = xd.shape
    ctrl_out = np.empty((n, n_ctrl, N_REC1))
    ctrl_state = np.empty((n, n_ctrl, N_STATE))
    status = np.zeros(n, dtype=np.int64)
    launch(run_1dof_batch, p, s, phi, gam, z, xd, vd, ad, fd, surf, xe, fnoise, fsens, inj,
           acc_lim, pen, m_ctrl, ctrl_out, ctrl_state, status)  # fmt: skip
    bad = np.flatnonzero(status)
    if bad.size:
        k = int(bad[0])
        raise_for_status(int(status[k]), batch.controller_dt, float(pen[k]), f"member {k}")
    return BatchResult(
        t=batch.tc, x=ctrl_out[:, :, 0], fe=ctrl_out[:, :, 1], fe_meas=ctrl_out[:, :, 4],
        acc_ref=ctrl_out[:, :, 2],
        x_ref=ctrl_out[:, :, 3], x_delta=ctrl_state[:, :, 0], u_push=ctrl_state[:, :, 2],
        u_pull=ctrl_state[:, :, 3], xd=xd, fd=fd,
    )  # fmt: skip


def prepare_batch(
    members: list[Member],
    duration: float,
    rates: Rates | None = None,
    inner_loop: InnerLoop | None = None,
) -> PreparedBatch:
    """Validate the members and sample their references into the batch arrays."""
    rates = rates or Rates()
    inner_loop = inner_loop or InnerLoop()
    duration = v.positive("duration", duration)
    if not members:
        raise ParameterError("members must hold at least one run, got none")
    n = len(members)
    m_inner = rates.plant_per_inner
    m_ctrl = rates.inner_per_controller
    tc = controller_times(duration, rates)
    n_ctrl = tc.size
    a_mat, b_vec = inner_loop.state_space()
    phi1, gam1 = discretize(a_mat, b_vec, rates.plant_dt, m_inner)
    nz = a_mat.shape[0]
    p = np.empty((n, 1, N_PARAMS))
    s = np.empty((n, 1, N_STATE))
    z = np.zeros((n, nz))
    xd = np.empty((n, n_ctrl))
    vd = np.empty((n, n_ctrl))
    ad = np.empty((n, n_ctrl))
    fd = np.empty((n, n_ctrl))
    surf = np.empty((n, 3))
    xe = np.empty((n, n_ctrl))
    fnoise = np.empty((n, n_ctrl))
    fsens = np.empty((n, 2))
    for k, m in enumerate(members):
        c = m.controller
        check_controller(c, rates, f"members[{k}].controller")
        p[k] = c.params
        s[k] = c.state_array
        xd[k], vd[k], ad[k], fd[k], _ = sample_references(m.xd, m.fd, tc, f"members[{k}].fd", c)
        z[k, 0] = xd[k, 0] if m.x0 is None else v.finite("x0", m.x0)
        z[k, 1] = v.finite("v0", m.v0)
        surf[k] = m.surface.pack()
        xe[k] = m.surface.position_at(tc)
        sensor = m.force_sensor or ForceSensor()
        check_sensor_range(sensor.range, fd[k], f"members[{k}].force_sensor.range")
        fnoise[k], fsens[k] = sensor.pack(n_ctrl)
    phi = np.ascontiguousarray(np.broadcast_to(phi1, (n, *phi1.shape)))
    gam = np.ascontiguousarray(np.broadcast_to(gam1, (n, *gam1.shape)))
    inj = np.zeros((n, n_ctrl))
    pen = np.array([v.positive(f"members[{k}].penetration_limit", m.penetration_limit)
                    for k, m in enumerate(members)])  # fmt: skip
    arrays = (p, s, phi, gam, z, xd, vd, ad, fd, surf, xe, fnoise, fsens, inj,
              inner_loop.acc_limit, pen, m_ctrl)  # fmt: skip
    return PreparedBatch(arrays, tc,
                         rates.controller_dt)  # fmt: skip
