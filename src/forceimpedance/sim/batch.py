"""Batched 1-dof simulation: N independent runs in one compiled call (members in parallel).

Every member runs :func:`forceimpedance.kernels.onedof.run_1dof`, the kernel
:func:`~forceimpedance.sim.onedof.simulate_1dof` runs, so a member gives the same bits as the
single run with the same inputs. The batch records at the
controller rate only (position, contact force, acceleration reference, compliant reference
and the controller state), which is what sweeps need.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import rows
from forceimpedance.kernels.jit import launch
from forceimpedance.kernels.onedof import CTRL_RECORD, BatchInputs, Plant, run_1dof_batch
from forceimpedance.plants.onedof.inner_loop import InnerLoop, discretize
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.plants.onedof.surface import ElasticSurface
from forceimpedance.sim.onedof import (
    check_controller,
    check_run_size,
    check_sensor_range,
    controller_times,
    raise_for_status,
)
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.reference import Profile, as_profile


@strict_kwargs
@dataclass(frozen=True)
class Member:
    """One run of a batch (the arguments of :func:`~forceimpedance.sim.onedof.simulate_1dof`).

    Parameters
    ----------
    controller : Controller
        A 1-axis controller whose period is the batch's controller period; its parameters
        and current state are copied (it is not advanced).
    surface : ElasticSurface
        The environment of this run.
    xd : Profile or float
        Desired position [m].
    fd : Profile or float
        Force limit [N], >= 0 (``inf``: none); for the baselines the desired force,
        required.
    x0 : float, optional
        Initial position [m] (default: the desired position at t = 0).
    v0 : float
        Initial velocity [m/s].
    force_sensor : ForceSensor, optional
        The measured force the controller sees (default: exact).
    penetration_limit : float
        [m], > 0: the batch stops with a SimulationError when this member's penetration
        passes it.
    """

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
    """Controller-rate signals of a batch, shape (N, n) each, n the controller steps.

    Parameters
    ----------
    t : np.ndarray
        Controller instants [s], shape (n,).
    x : np.ndarray
        Position [m] at the controller samples.
    fe : np.ndarray
        Contact force [N].
    fe_meas : np.ndarray
        Measured contact force the controller saw [N].
    acc_ref : np.ndarray
        Acceleration reference [m/s^2].
    x_ref : np.ndarray
        Compliant position reference [m].
    state : dict of str to np.ndarray
        The recorded state of the members' laws (:attr:`forceimpedance.laws.Law.signals`:
        for the paper's laws ``x_delta``, ``u_push``, ``u_pull`` [m]) at the samples,
        before each step; a signal is NaN for the members whose law has no such state.
        Each is also an attribute (``batch.u_push``).
    inputs : BatchInputs
        The batch's inputs (:class:`forceimpedance.kernels.onedof.BatchInputs`); the
        properties ``xd`` (desired position [m]) and ``fd`` (force limit [N], inf: none)
        expand them per member.
    """

    t: np.ndarray
    x: np.ndarray
    fe: np.ndarray
    fe_meas: np.ndarray
    acc_ref: np.ndarray
    x_ref: np.ndarray
    state: dict = field(repr=False)
    inputs: BatchInputs = field(repr=False)

    def __getattr__(self, name: str) -> np.ndarray:
        state = self.__dict__.get("state")
        if state is not None and name in state:
            return state[name]
        raise AttributeError(f"BatchResult has no signal {name!r}")

    @functools.cached_property
    def xd(self) -> np.ndarray:
        """Desired position [m] (expanded on first use from the rows the members share)."""
        return self.inputs.xd[self.inputs.ref_row]

    @functools.cached_property
    def fd(self) -> np.ndarray:
        """Force limit [N] (inf: none; expanded on first use)."""
        return self.inputs.fd[self.inputs.fd_row]


@strict_kwargs
def simulate_1dof_batch(
    members: list[Member],
    duration: float,
    rates: Rates | None = None,
    inner_loop: InnerLoop | None = None,
) -> BatchResult:
    """Run every member for ``duration`` at the same rates and inner-loop model.

    The members run in parallel in one compiled call; each gives the same numbers as
    :func:`~forceimpedance.sim.onedof.simulate_1dof` with the same inputs, recorded at the
    controller rate only.

    Parameters
    ----------
    members : list of Member
        The runs, at least one.
    duration : float
        Simulated time [s], > 0.
    rates : Rates, optional
        Plant step, inner-loop and controller periods (default 0.1 / 1 / 2 ms).
    inner_loop : InnerLoop, optional
        Model of the inner acceleration loop (default: second order at 400 rad/s).

    Returns
    -------
    BatchResult

    Raises
    ------
    ParameterError
        If there is no member or a member's argument is out of range (the error names the
        first offending member).
    SimulationError
        If a member's plant state becomes non-finite or its penetration passes its limit.

    Examples
    --------
    The same task against two surfaces:

    >>> import forceimpedance as fi
    >>> from forceimpedance.sim import Member, simulate_1dof_batch
    >>> xd = fi.Waypoints((0.0, 0.5), (-1e-3, 2e-3))
    >>> members = [
    ...     Member(fi.ForceImpedanceController(2e-3, fi.paper_impedance(1)),
    ...            fi.ElasticSurface(stiffness), xd, fd=100.0)
    ...     for stiffness in (2e5, 2e6)
    ... ]
    >>> out = simulate_1dof_batch(members, 2.0, inner_loop=fi.InnerLoop("ideal"))
    >>> out.fe.shape
    (2, 1000)
    >>> out.fe[:, -1].round(1)  # [N]
    array([100., 100.])
    """
    return run_prepared(prepare_batch(members, duration, rates, inner_loop))


@dataclass(frozen=True)
class PreparedBatch:
    """The arrays of a batch, ready for the compiled loop (see :func:`prepare_batch`).

    Parameters
    ----------
    plant : Plant
        The shared :class:`forceimpedance.kernels.onedof.Plant`.
    inputs : BatchInputs
        The members' inputs (:class:`forceimpedance.kernels.onedof.BatchInputs`: per-member
        rows and the signal tables they share).
    groups : tuple of LawGroup
        The members by law: each group's law, member indices, parameter and initial state
        rows.
    z0 : np.ndarray
        The initial plant states, shape (N, nz).
    tc : np.ndarray
        Controller instants [s].
    controller_dt : float
        Controller period [s].
    """

    plant: Plant
    inputs: BatchInputs
    groups: tuple
    z0: np.ndarray
    tc: np.ndarray
    controller_dt: float


def run_prepared(batch: PreparedBatch) -> BatchResult:
    """Step a prepared batch (copies of the initial states are used: it can run again).

    Parameters
    ----------
    batch : PreparedBatch
        From :func:`prepare_batch`.

    Returns
    -------
    BatchResult

    Raises
    ------
    SimulationError
        If a member's plant state becomes non-finite or its penetration passes its limit.
    """
    z = batch.z0.copy()
    n = batch.inputs.ref_row.shape[0]
    n_ctrl = batch.tc.size
    ctrl = np.empty((n, n_ctrl), dtype=CTRL_RECORD)
    status = np.zeros(n, dtype=np.int64)
    state = {}
    for g in batch.groups:
        s = g.state.copy()
        ctrl_state = np.empty((g.index.size, n_ctrl, s.shape[-1]))
        launch(run_1dof_batch, batch.plant, batch.inputs, g.law.address, g.index, g.params, s, z,
               ctrl, ctrl_state, status)  # fmt: skip
        for name in g.law.signals:
            if name not in state:
                state[name] = np.full((n, n_ctrl), np.nan)
            state[name][g.index] = ctrl_state[:, :, g.law.state.names.index(name)]
    bad = np.flatnonzero(status)
    if bad.size:
        k = int(bad[0])
        raise_for_status(int(status[k]), batch.controller_dt, float(batch.inputs.pen_limit[k]),
                         f"member {k}")  # fmt: skip
    return BatchResult(
        t=batch.tc, x=ctrl["x"], fe=ctrl["fe"], fe_meas=ctrl["fe_meas"], acc_ref=ctrl["acc_ref"],
        x_ref=ctrl["x_ref"], state=state, inputs=batch.inputs,
    )  # fmt: skip


_EXACT_SENSOR = ForceSensor()


def _group(groups: dict, ref, name: str, k: int) -> int:
    """Add member k to the group of its reference (one profile object, or one number);
    returns the group's row."""
    key = id(ref) if isinstance(ref, Profile) else (name, float(ref))
    entry = groups.get(key)
    if entry is None:
        entry = groups[key] = (len(groups), ref, [])
    entry[2].append(k)
    return entry[0]


class LawGroup(NamedTuple):
    """The members of a batch that run one law."""

    law: object  # forceimpedance.laws.Law
    index: np.ndarray  # the members' indices (int64)
    params: np.ndarray  # their parameter rows, (n_members, 1, n_params) float64
    state: np.ndarray  # their initial state rows, (n_members, 1, n_state) float64


def _law_groups(controllers: list) -> tuple:
    """The members grouped by law, in order of first appearance."""
    by_law: dict = {}
    for k, c in enumerate(controllers):
        by_law.setdefault(c.law.name, (c.law, []))[1].append(k)
    groups = []
    for law, index in by_law.values():
        p = np.stack([rows(controllers[k].params) for k in index])
        s = np.stack([rows(controllers[k].state_array) for k in index])
        groups.append(LawGroup(law, np.array(index, dtype=np.int64), p, s))
    return tuple(groups)


class _Rows(NamedTuple):
    """Which row of each signal table every member of a batch reads, and the tables of surface
    positions and sensor noise (:func:`_member_rows`)."""

    ref_row: np.ndarray  # each member's row of xd, vd, ad (int64)
    fd_row: np.ndarray  # its row of fd
    xe_row: np.ndarray  # its row of xe
    noise_row: np.ndarray  # its row of fnoise (0: no noise)
    x_groups: dict  # one entry per distinct xd: (row, the reference, the members' indices)
    f_groups: dict  # one per distinct fd (inf: none)
    xe: list  # the table of surface positions [m] at the controller instants, by row
    fnoise: list  # the table of force sensor noise [N], by row


def _member_rows(members: list[Member], rates: Rates, tc: np.ndarray) -> _Rows:
    """Check each member's controller and fd against the ``rates`` and give it its rows:
    members sharing a reference (one profile object, or one number), a flat surface at one
    position, no noise, share one row of the signal tables; ``tc``: the controller instants
    [s]. Raises ParameterError naming the first offending member."""
    n = len(members)
    n_ctrl = tc.size
    x_groups: dict = {}
    f_groups: dict = {}
    flat_rows: dict = {}  # surface position -> its row of xe (surfaces without offset)
    ref_row = np.empty(n, dtype=np.int64)
    fd_row = np.empty(n, dtype=np.int64)
    xe_row = np.empty(n, dtype=np.int64)
    noise_row = np.zeros(n, dtype=np.int64)  # row 0: no noise
    noise_rows = [np.zeros(n_ctrl)]
    xe_rows = []
    for k, m in enumerate(members):
        c = m.controller
        check_controller(c, rates, f"members[{k}].controller")
        ref_row[k] = _group(x_groups, m.xd, "xd", k)
        if isinstance(m.fd, Profile) or float(m.fd) != np.inf:
            fd_row[k] = _group(f_groups, m.fd, "fd", k)
        elif c.setpoint:
            raise ParameterError(
                f"members[{k}].fd must be given (a finite desired force) for the {c.kind} "
                "controller, got inf"
            )
        else:
            fd_row[k] = _group(f_groups, np.inf, "fd", k)
        surface = m.surface
        if surface.offset is None:
            row = flat_rows.get(surface.position)
            if row is None:
                row = flat_rows[surface.position] = len(xe_rows)
                xe_rows.append(np.full(n_ctrl, surface.position))
        else:
            row = len(xe_rows)
            xe_rows.append(surface.position_at(tc))
        xe_row[k] = row
        sensor = m.force_sensor
        if sensor is not None and sensor.noise != 0.0:
            noise_row[k] = len(noise_rows)
            noise_rows.append(sensor.noise_samples(n_ctrl))
    return _Rows(ref_row, fd_row, xe_row, noise_row, x_groups, f_groups, xe_rows, noise_rows)


def _position_tables(x_groups: dict, tc: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The desired position [m], velocity [m/s] and acceleration [m/s^2] tables: one row per
    distinct reference of ``x_groups``, sampled at the controller instants ``tc`` [s]."""
    xd = np.empty((len(x_groups), tc.size))
    vd = np.empty_like(xd)
    ad = np.empty_like(xd)
    for row, ref, _ in x_groups.values():
        xd[row], vd[row], ad[row] = as_profile("xd", ref).sample(tc)
    return xd, vd, ad


def _force_table(
    f_groups: dict, fd_row: np.ndarray, fsens: np.ndarray, tc: np.ndarray
) -> np.ndarray:
    """The force limit table [N] (inf: none): one row per distinct fd of ``f_groups``,
    sampled at the controller instants ``tc`` [s], with the checks of a single run (fd >= 0,
    each member's sensor range ``fsens[:, 1]`` [N] above its largest finite fd); raises
    ParameterError naming the first offending member."""
    n_ctrl = tc.size
    fd = np.empty((len(f_groups), n_ctrl))
    top = np.full(len(f_groups), -np.inf)  # the largest finite fd of each row
    negative = []
    for row, ref, idx in f_groups.values():
        f = np.full(n_ctrl, np.inf) if ref is np.inf else as_profile("fd", ref).sample(tc)[0]
        if np.any(f < 0.0):
            negative.append((idx[0], f))
        finite = f[np.isfinite(f)]
        if finite.size:
            top[row] = finite.max()
        fd[row] = f
    if negative:  # the checks of a single run, the first offending member named
        k, f = min(negative, key=lambda item: item[0])
        i = int(np.argmax(f < 0.0))
        raise ParameterError(
            f"members[{k}].fd must be >= 0, got {float(f[i])!r} N at t={tc[i]:g} s"
        )
    top_k = top[fd_row]
    bad = np.flatnonzero(np.isfinite(top_k) & ~(fsens[:, 1] > top_k))
    if bad.size:
        k = int(bad[0])
        check_sensor_range(float(fsens[k, 1]), fd[fd_row[k]], f"members[{k}].force_sensor.range")
    return fd


def _initial_states(
    members: list[Member], xd: np.ndarray, ref_row: np.ndarray, nz: int
) -> np.ndarray:
    """The members' initial plant states, (N, nz): ``x0`` (default: the desired position at
    t = 0, column 0 of the ``xd`` table [m] at each member's ``ref_row``), ``v0``, and no
    acceleration; raises ParameterError for a non-finite one."""
    z = np.zeros((len(members), nz))
    z[:, 0] = [xd[ref_row[k], 0] if m.x0 is None else v.finite("x0", m.x0)
               for k, m in enumerate(members)]  # fmt: skip
    z[:, 1] = [v.finite("v0", m.v0) for m in members]
    return z


def prepare_batch(
    members: list[Member],
    duration: float,
    rates: Rates | None = None,
    inner_loop: InnerLoop | None = None,
) -> PreparedBatch:
    """Validate the members and sample their references into the batch arrays.

    Parameters
    ----------
    members : list of Member
        The runs, at least one.
    duration : float
        Simulated time [s], > 0.
    rates : Rates, optional
        The periods (default 0.1 / 1 / 2 ms).
    inner_loop : InnerLoop, optional
        The inner-loop model (default: second order at 400 rad/s).

    Returns
    -------
    PreparedBatch

    Raises
    ------
    ParameterError
        As :func:`simulate_1dof_batch`.
    """
    rates = rates or Rates()
    inner_loop = inner_loop or InnerLoop()
    duration = v.positive("duration", duration)
    if not members:
        raise ParameterError("members must hold at least one run, got none")
    rates.plant_steps(duration)  # each member within the step budget (MAX_PLANT_STEPS)
    n = len(members)
    m_inner = rates.plant_per_inner
    m_ctrl = rates.inner_per_controller
    check_run_size("the batch", n * round(duration / rates.controller_dt), 200.0,
                   "shorten duration or split the batch")  # fmt: skip
    tc = controller_times(duration, rates)
    a_mat, b_vec = inner_loop.state_space()
    phi, gam = discretize(a_mat, b_vec, rates.plant_dt, m_inner)
    shared = _member_rows(members, rates, tc)
    xd, vd, ad = _position_tables(shared.x_groups, tc)
    sensors = [m.force_sensor or _EXACT_SENSOR for m in members]
    fsens = np.array([(ss.resolution, ss.range) for ss in sensors]).reshape(n, 2)
    fd = _force_table(shared.f_groups, shared.fd_row, fsens, tc)
    groups = _law_groups([m.controller for m in members])
    surf = np.array([m.surface.pack() for m in members])
    z = _initial_states(members, xd, shared.ref_row, a_mat.shape[0])
    pen = np.array([v.positive(f"members[{k}].penetration_limit", m.penetration_limit)
                    for k, m in enumerate(members)])  # fmt: skip
    inputs = BatchInputs(
        surf, fsens, pen, xd, vd, ad, fd, np.array(shared.xe), np.array(shared.fnoise),
        np.zeros((1, tc.size)), shared.ref_row, shared.fd_row, shared.xe_row, shared.noise_row,
        np.zeros(n, dtype=np.int64),
    )  # fmt: skip
    plant = Plant(phi, gam, inner_loop.acc_limit, m_ctrl)
    return PreparedBatch(plant, inputs, groups, z, tc, rates.controller_dt)
