"""Run the RCID: build the arguments of :func:`forceimpedance.kernels.rcid_loop.run_loop`
(model, inputs, controller, initial state) and wrap its record."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import numpy as np

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.gains import (
    Impedance,
)
from forceimpedance.controllers.law_config import LawConfig
from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels import rcid_loop as sk
from forceimpedance.kernels.controller import rows
from forceimpedance.kernels.jit import launch
from forceimpedance.kernels.rcid_workspace import (
    N_Y,
    Y_LEGF,
    Y_POS,
    Y_QUAT,
    make_work_stack,
    stack_members,
)
from forceimpedance.plants.rcid.device import RCID, wxyz
from forceimpedance.plants.rcid.observer import gains as observer_gains
from forceimpedance.plants.rcid.params import RCIDParams
from forceimpedance.plants.rcid.sensors import draw_noise, sensor_table
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.sim.contact_status import warn_if_unstable
from forceimpedance.sim.faults import INJ_POSITION_NAN, injection
from forceimpedance.sim.onedof import check_run_size, check_sensor_range
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.reference import Waypoints
from forceimpedance.sim.result import SimulationResult
from forceimpedance.sim.runner import checked_inject


@strict_kwargs
@dataclass(frozen=True)
class RCIDTask:
    """What the RCID is asked to do, in the surface frame W.

    The industrial robot carries the RCID base along ``x`` so that the tip would be at
    ``z_tip_home`` with the RCID at home; the RCID does the fine motion.

    Parameters
    ----------
    x, z : Waypoints
        Tool-tip reference along the surface and along the inward normal [m].
    fd : Waypoints
        Force limit along the normal [N] (the baselines: desired force).
    z_tip_home : float, optional
        Height of the tip with the RCID at home [m] (default: the z reference at t = 0, so
        the run starts on its reference).
    fd_tangential : float
        Force limit of the tangential axes [N].
    fd_torque : float
        Torque limit of the rotational axes [N m].
    duration : float
        Simulated time [s].
    """

    x: Waypoints
    z: Waypoints
    fd: Waypoints
    z_tip_home: float | None = None
    fd_tangential: float = 100.0
    fd_torque: float = 5.0
    duration: float = 10.0


@strict_kwargs
@dataclass(frozen=True)
class RCIDRun:
    """Everything a run needs (a scenario, built: :meth:`Scenario.build
    <forceimpedance.studies.scenario.Scenario.build>`).

    Parameters
    ----------
    task : RCIDTask
        References and limits.
    surface : ProfiledSurface
        The contact surface (:class:`forceimpedance.plants.rcid.ProfiledSurface`).
    free, contact : Impedance
        Free-space and contact dynamics, 6 axes [kg, N s/m, N/m; rotational: kg m^2,
        N m s/rad, N m/rad].
    law : LawConfig
        The control law and its own options (default: the paper's force-impedance
        controller, KF = 40 1/s, alpha = 0.25), built at ``rates.controller_dt``.
    rates : Rates
        Plant step, inner-loop and controller periods [s].
    device : RCIDParams
        The device.
    seed : int
        Seed of the sensor noise.
    penetration_limit : float
        Penetration beyond which the run stops as diverged [m].
    faults : tuple of Fault
        Injected sensor faults.
    """

    task: RCIDTask
    surface: ProfiledSurface
    free: Impedance
    contact: Impedance
    law: LawConfig = field(default_factory=LawConfig)
    rates: Rates = Rates()
    device: RCIDParams = RCIDParams()
    seed: int = 0
    penetration_limit: float = 5e-3  # m, beyond this the run stops as diverged
    faults: tuple = ()  # injected sensor faults (forceimpedance.sim.faults.Fault)

    plant: ClassVar[str] = "rcid"

    def simulate(self, rec_every: int = 1, inject: np.ndarray | None = None) -> SimulationResult:
        """Simulate the run (:func:`simulate_rcid`; :class:`~forceimpedance.sim.runner.Run`).

        Parameters
        ----------
        rec_every : int
            Record every ``rec_every``-th inner-loop tick.
        inject : np.ndarray, optional
            Added to the controller's task acceleration reference, one row of 6 per
            controller step [m/s^2, rad/s^2].

        Returns
        -------
        SimulationResult
        """
        return simulate_rcid(self, inject=inject, rec_every=rec_every)


def _waypoint_arrays(profiles):
    """Pack three Waypoints: times (3, k), (values, rates) (2, 3, k), counts (3,)."""
    k = max(len(p.times) for p in profiles)
    bt = np.zeros((3, k))
    bv = np.zeros((2, 3, k))
    bn = np.zeros(3, dtype=np.int64)
    for a, p in enumerate(profiles):
        n = len(p.times)
        bt[a, :n] = p.times
        bv[sk.BV_VALUE, a, :n] = p.values
        bv[sk.BV_RATE, a, :n] = p.rates
        bt[a, n:] = p.times[-1] + np.arange(1, k - n + 1)
        bv[sk.BV_VALUE, a, n:] = p.values[-1]
        bn[a] = n
    return bt, bv, bn


class PreparedRCID(NamedTuple):
    """The arguments of :func:`~forceimpedance.kernels.rcid_loop.run_loop` for one run,
    before the record and the scratch."""

    model: sk.RCIDModel
    inputs: sk.RCIDInputs
    law: object  # the controller's law (forceimpedance.laws.Law)
    cp: np.ndarray  # its parameter rows (6, n_params; opaque here)
    cs: np.ndarray  # its state rows (6, n_state; advanced in place by the run)
    y: np.ndarray  # initial plant state (N_Y,), layout Y_* of kernels.rcid_workspace


def prepare_rcid(run: RCIDRun, inject: np.ndarray | None = None) -> PreparedRCID:
    """Validate a run and build the arguments of the compiled loop.

    Parameters
    ----------
    run : RCIDRun
        The run.
    inject : (n_controller_steps, 6) array, optional
        Added to the controller's task acceleration reference [m/s^2, rad/s^2].

    Raises
    ------
    ParameterError
        Inconsistent rates, a plant step too coarse for the stiffness, a duration shorter
        than two inner periods or one controller period, more plant steps than
        :data:`forceimpedance.sim.rates.MAX_PLANT_STEPS`, a negative fd, a sensor range
        below fd, a fault kind the RCID has no sensor for.
    """
    rates, task = run.rates, run.task
    dev = RCID(run.device)
    n_inner, n_ctrl = _tick_counts(run, dev)
    tc = np.arange(n_ctrl) * rates.controller_dt
    bt, bv, bn = _robot_base(task, run.device.geometry)
    xd, vd, ad, fd = _task_references(task, tc)
    # the law's own task-space defaults (the baselines' force-controlled axes) and the
    # force sensor's noise (a law that takes it: the adaptive law's thresholds)
    sigma = run.device.sensors.force_sigma()
    noise = {"force_noise": sigma} if sigma > 0.0 else {}
    ctrl = run.law.build(rates.controller_dt, run.free, run.contact,
                         {**run.law.law.task_options, **noise})  # fmt: skip
    if ctrl.setpoint:  # fd is the desired force: along the normal only
        fd[:, sk.AX_X] = fd[:, sk.AX_Y] = 0.0
    else:  # fd limits every axis
        fd[:, sk.AX_X] = fd[:, sk.AX_Y] = task.fd_tangential
        fd[:, sk.AX_RX :] = task.fd_torque
    if ctrl.n_axes != 6:
        raise ParameterError(f"the RCID needs 6-axis gains, got {ctrl.n_axes}")
    y = _initial_state(dev)

    sensors = run.device.sensors
    if sensors.enabled:
        check_sensor_range(sensors.force_range, fd[:, sk.AX_Z], "sensors.force_range")
    if inject is not None:
        inject = checked_inject(inject, n_ctrl)
    inj = injection(run.faults, np.arange(n_inner) * rates.inner_dt)
    if np.any(inj.astype(np.int64) & INJ_POSITION_NAN):
        raise ParameterError(
            "fault kind position_nan is not available on the RCID (the pose comes from the "
            "leg sensors through forward kinematics); use force_nan, force_inf or force_dropout"
        )
    model = _model(run, dev)
    inputs = sk.RCIDInputs(
        n_inner=n_inner, noise=draw_noise(run.seed, n_inner), inj=inj,
        xd=xd, vd=vd, ad=ad, fd=fd, bt=bt, bv=bv, bn=bn,
        inject=np.zeros((1, 6)) if inject is None else inject,
        use_inject=inject is not None,
    )  # fmt: skip
    return PreparedRCID(model, inputs, ctrl.law, rows(ctrl.params).copy(),
                        rows(ctrl.state_array).copy(), y)  # fmt: skip


def _tick_counts(run: RCIDRun, dev: RCID) -> tuple[int, int]:
    """Check a run's rates and duration (the inner loop's period, the plant step against the
    stiffness, the plant steps and the run's memory); its inner ticks and controller steps."""
    rates = run.rates
    inner_dt = run.device.inner_loop.period
    if abs(inner_dt - rates.inner_dt) > 1e-12:
        raise ParameterError(
            f"inner_loop.period ({inner_dt!r} s) must equal rates.inner_dt ({rates.inner_dt!r} s)"
        )
    check_plant_step(dev, rates.plant_dt, run.surface.stiffness)
    task = run.task
    rates.plant_steps(task.duration, prefix="rates.")  # within MAX_PLANT_STEPS
    n_inner = int(round(task.duration / rates.inner_dt))
    if n_inner < 2:
        raise ParameterError(
            f"duration must cover at least two inner periods, got {task.duration!r}"
        )
    # the noise, injection and references per tick and a record row per tick at most
    check_run_size("the RCID run", n_inner, 8.0 * (sk.N_REC + 40),
                   "shorten duration (or record fewer ticks with rec_every)")  # fmt: skip
    m_ctrl = rates.inner_per_controller
    return n_inner, (n_inner + m_ctrl - 1) // m_ctrl


def _robot_base(task: RCIDTask, geo) -> tuple:
    """The industrial robot's base waypoints, packed (:func:`_waypoint_arrays`): it follows
    the x reference and holds the tip at ``z_tip_home`` with the RCID at home."""
    tip_home = geo.home_position() + geo.tool_offset()
    base_x = Waypoints(task.x.times, tuple(np.array(task.x.values) - tip_home[0]), task.x.rates)
    base_y = Waypoints((0.0,), (-tip_home[1],))
    z_home = task.z.values[0] if task.z_tip_home is None else task.z_tip_home
    base_z = Waypoints((0.0,), (z_home - tip_home[2],))
    return _waypoint_arrays((base_x, base_y, base_z))


def _task_references(task: RCIDTask, tc: np.ndarray) -> tuple:
    """The tip's references at the controller steps ``tc`` (n_ctrl, 6): position, velocity
    and acceleration of the x and z references, the normal force limit ``fd`` (checked
    >= 0; the other axes' limits are set with the law)."""
    n_ctrl = tc.size
    xd = np.zeros((n_ctrl, 6))
    vd = np.zeros((n_ctrl, 6))
    ad = np.zeros((n_ctrl, 6))
    xd[:, sk.AX_X], vd[:, sk.AX_X], ad[:, sk.AX_X] = task.x.sample(tc)
    xd[:, sk.AX_Z], vd[:, sk.AX_Z], ad[:, sk.AX_Z] = task.z.sample(tc)
    fd = np.zeros((n_ctrl, 6))
    fd[:, sk.AX_Z] = task.fd.sample(tc)[0]
    if np.any(fd[:, sk.AX_Z] < 0.0):
        i = int(np.argmax(fd[:, sk.AX_Z] < 0.0))
        raise ParameterError(f"fd must be >= 0, got {float(fd[i, sk.AX_Z])!r} N at t={tc[i]:g} s")
    return xd, vd, ad, fd


def _initial_state(dev: RCID) -> np.ndarray:
    """The plant's initial state (N_Y,): home pose, at rest, legs holding the platform
    against gravity."""
    y = np.zeros(N_Y)
    y[Y_POS : Y_POS + 3] = dev.home.position
    y[Y_QUAT : Y_QUAT + 4] = wxyz(dev.home)  # the kernels' order, scalar first
    mass, bias, grav, jac, _ = dev.terms(dev.home, np.zeros(3), np.zeros(3))
    y[Y_LEGF : Y_LEGF + 6] = np.linalg.solve(jac.T, -grav)
    return y


def _model(run: RCIDRun, dev: RCID) -> sk.RCIDModel:
    """The compiled loop's constants: the device (geometry, mass, actuators and DAC, sensors,
    inner loop and observer gains), the surface, the penetration limit and the rates."""
    rates, geo, sensors = run.rates, run.device.geometry, run.device.sensors
    act = run.device.actuators
    il = run.device.inner_loop
    l1, l2 = observer_gains(run.device.observer.bandwidth, rates.inner_dt)
    return sk.RCIDModel(
        base=dev.base, plat=dev.plat, rtool=geo.tool_offset(), mp=dev.mp, g=dev.gravity,
        lhome=dev.home_lengths, stroke=float(geo.stroke),
        act_bw=float(act.bandwidth), f_max=float(act.force_max),
        dac_step=float(2.0 * act.force_max / 2**act.dac_bits),
        sens=sensor_table(sensors),
        ft_range=float(sensors.force_range) if sensors.enabled else math.inf,
        ki=float(il.integral_gain), ff=float(il.feedforward), ref_bw=float(il.reference_filter),
        l1=float(l1), l2=float(l2), sp=run.surface.pack(),
        pen_limit=float(run.penetration_limit), h=float(rates.plant_dt),
        ti=float(rates.inner_dt), m_plant=int(rates.plant_per_inner),
        m_ctrl=int(rates.inner_per_controller),
    )  # fmt: skip


def _raise_for(status: int, tick: int, run: RCIDRun, label: str = "RCID run") -> None:
    if status == sk.STATUS_OK:
        return
    what = {
        sk.STATUS_NONFINITE: "the plant state became non-finite",
        sk.STATUS_PENETRATION: f"the penetration exceeded {run.penetration_limit * 1e3:g} mm",
        sk.STATUS_FK: "forward kinematics or the force distribution became singular",
        sk.STATUS_STROKE: f"a leg left its stroke of +-{run.device.geometry.stroke * 1e3:g} mm",
    }[status]
    raise SimulationError(f"{label} stopped at t={tick * run.rates.inner_dt:.4f} s: {what}")


@strict_kwargs
def simulate_rcid(
    run: RCIDRun, inject: np.ndarray | None = None, rec_every: int = 1
) -> SimulationResult:
    """Simulate an RCID run.

    Parameters
    ----------
    run : RCIDRun
        The run (see :func:`forceimpedance.studies.scenario.load` to build one).
    inject : (n_controller_steps, 6) array, optional
        Added to the controller's task acceleration reference [m/s^2, rad/s^2] (used to
        measure the inner loop).
    rec_every : int
        Record every ``rec_every``-th inner-loop tick.

    Returns
    -------
    SimulationResult
        Named signals at the recorded ticks (tool tip, forces, estimates, controller state,
        leg forces, fault bits; units in ``result.units``).

    Raises
    ------
    SimulationError
        The run stopped: non-finite state, penetration beyond the limit, a leg off its
        stroke, forward kinematics failing.

    Warns
    -----
    UnstableContactWarning
        When the recorded normal force oscillates or grows, or the contact is lost while
        the task means it (``result.contact_status``,
        :mod:`forceimpedance.sim.contact_status`).
    """
    # a batch of one: the same compiled loop as the batch (one compilation, not two; the
    # loop called from a prange body is compiled with its arrays known not to alias)
    rec, status, ticks, wall = _run_prepared([prepare_rcid(run, inject)], rec_every)
    _raise_for(int(status[0]), int(ticks[0]), run)
    result = _result(rec[0], run, wall)
    warn_if_unstable(result.contact_status, "RCID run")  # never silent (batch: on demand)
    return result


def _run_prepared(prepared: list, rec_every: int):
    """Run prepared members (sharing duration and rates) through the compiled batch loop;
    returns the records (n, n_rows, N_REC), the statuses and ticks reached (n,) and the
    wall time [s]."""

    def stack(arrays):
        return np.ascontiguousarray(np.stack(arrays))

    n = len(prepared)
    n_inner = prepared[0].inputs.n_inner
    n_rows = (n_inner + rec_every - 1) // rec_every
    rec = np.zeros((n, n_rows, sk.N_REC))
    status = np.zeros(n, dtype=np.int64)
    ticks = np.zeros(n, dtype=np.int64)
    by_law: dict = {}
    for i, p in enumerate(prepared):
        by_law.setdefault(p.law.name, []).append(i)
    t0 = time.perf_counter()
    for index in by_law.values():  # one launch per law (members in parallel)
        group = [prepared[i] for i in index]
        law = group[0].law
        g_rec = rec if len(index) == n else np.zeros((len(index), n_rows, sk.N_REC))
        g_status = np.zeros(len(index), dtype=np.int64)
        g_ticks = np.zeros(len(index), dtype=np.int64)
        launch(
            sk.run_loop_batch,
            stack_members([p.model for p in group]), stack_members([p.inputs for p in group]),
            law.address, law.signal_columns, stack([p.cp for p in group]),
            stack([p.cs for p in group]), stack([p.y for p in group]),
            make_work_stack(len(index)), g_rec, rec_every, g_status, g_ticks,
        )  # fmt: skip
        if g_rec is not rec:
            rec[index] = g_rec
        status[index], ticks[index] = g_status, g_ticks
    return rec, status, ticks, time.perf_counter() - t0


@strict_kwargs
def simulate_rcid_batch(runs: list[RCIDRun], rec_every: int = 10) -> list[SimulationResult]:
    """Simulate N runs in one compiled call (members in parallel); each member gives the
    bits of :func:`simulate_rcid` with the same run and ``rec_every``.

    Parameters
    ----------
    runs : list of RCIDRun
        The runs; they must share their duration and rates.
    rec_every : int
        Record every ``rec_every``-th inner-loop tick.

    Returns
    -------
    list of SimulationResult
        One per run, in order.
    """
    if not runs:
        raise ParameterError("runs must hold at least one run, got none")
    if int(rec_every) < 1:
        raise ParameterError(f"rec_every must be >= 1, got {rec_every!r}")
    prepared = [prepare_rcid(r) for r in runs]

    def shared(p):
        m = p.model
        return {"n_inner": p.inputs.n_inner, "m_plant": m.m_plant, "m_ctrl": m.m_ctrl,
                "h": m.h, "ti": m.ti}  # fmt: skip

    first = shared(prepared[0])
    for i, p in enumerate(prepared[1:], start=1):
        for key, value in shared(p).items():
            if value != first[key]:
                raise ParameterError(
                    f"runs[{i}] differs from runs[0] in {key} ({value!r} vs {first[key]!r}): "
                    "a batch shares its duration and rates"
                )
    k = max(p.inputs.bt.shape[1] for p in prepared)
    for i, p in enumerate(prepared):  # pad the robot waypoints to a common length (held)
        bt, bv = p.inputs.bt, p.inputs.bv
        n = bt.shape[1]
        if n < k:
            bt = np.concatenate([bt, bt[:, -1:] + np.arange(1, k - n + 1)], axis=1)
            bv = np.concatenate([bv, np.repeat(bv[:, :, -1:], k - n, axis=2)], axis=2)
            bv[sk.BV_RATE, :, n:] = 0.0
            prepared[i] = p._replace(inputs=p.inputs._replace(bt=bt, bv=bv))

    rec, status, ticks, wall = _run_prepared(prepared, rec_every)
    out = []
    for i, r in enumerate(runs):
        _raise_for(int(status[i]), int(ticks[i]), r, f"batch member {i}")
        out.append(_result(rec[i], r, wall / len(runs)))
    return out


# The explicit integrator must resolve the bare contact mode of the platform on the surface,
# w = sqrt(Ke / m). At w h = 1 classical RK4 damps an oscillation by 0.6 % per step (a
# numerical damping ratio of 0.006, small beside the contact modes' 0.01 to 0.3); at w h = 2.4
# it halves it every step and would show stiff contacts as stable when they are not.
MAX_CONTACT_W_H = 1.0


def check_plant_step(dev: RCID, plant_dt: float, stiffness: float) -> None:
    """Check that the plant step resolves the bare contact mode ``sqrt(Ke/m)``.

    Parameters
    ----------
    dev : RCID
        The device (its smallest translational effective mass is used).
    plant_dt : float
        Plant integration step [s].
    stiffness : float
        Surface stiffness [N/m].

    Raises
    ------
    ParameterError
        When ``sqrt(Ke/m) plant_dt > MAX_CONTACT_W_H``, naming the largest step allowed.
    """
    mass, *_ = dev.terms(dev.home, np.zeros(3), np.zeros(3))
    m = min(1.0 / np.diag(np.linalg.inv(mass))[:3])
    w = math.sqrt(stiffness / m)
    if w * plant_dt > MAX_CONTACT_W_H:
        raise ParameterError(
            f"rates.plant_dt ({plant_dt:g} s) is too coarse for surface.stiffness "
            f"({stiffness:g} N/m): the bare contact mode sqrt(Ke/m) = {w:.0f} rad/s needs "
            f"plant_dt <= {MAX_CONTACT_W_H / w:.3g} s"
        )


AXES = ("x", "y", "z", "rx", "ry", "rz")


#: A law's unit of a translational axis -> the same quantity on a rotational axis.
ROTATIONAL_UNIT = {"m": "rad", "m/s": "rad/s", "N": "N m", "N/m": "N m/rad", "N s/m": "N m s/rad"}


def axis_unit(unit: str, linear: bool) -> str:
    """The unit of a law's signal on an axis.

    Parameters
    ----------
    unit : str
        The law's unit (for a translational axis).
    linear : bool
        True on a translational axis, False on a rotational one.

    Returns
    -------
    str
    """
    return unit if linear else ROTATIONAL_UNIT.get(unit, unit)


def _result(rec: np.ndarray, run: RCIDRun, wall: float) -> SimulationResult:
    law = run.law.law
    sig = {"t": rec[:, sk.R_T]}
    units = {"t": "s"}

    def put(name, col, unit):
        sig[name] = rec[:, col]  # a view: rec lives as long as the result
        units[name] = unit

    for a, ax in enumerate("xyz"):
        put(f"tip_{ax}", sk.R_TIP + a, "m")
        put(f"tip_v{ax}", sk.R_TIPV + a, "m/s")
        put(f"fe_{ax}", sk.R_FE + a, "N")
        put(f"base_{ax}", sk.R_BASE + a, "m")
        put(f"xd_{ax}", sk.R_XD + a, "m")
        put(f"rot_{ax}", sk.R_ORI + a, "rad")
        put(f"tip_a{ax}", sk.R_TIPA + a, "m/s^2")
        put(f"tip_alpha{ax}", sk.R_TIP_ALPHA + a, "rad/s^2")
    for i, ax in enumerate(AXES):
        linear = i < sk.AX_RX
        unit = "m" if linear else "rad"
        put(f"fe_meas_{ax}", sk.R_FEM + i, "N" if linear else "N m")
        put(f"xhat_{ax}", sk.R_XH + i, unit)
        put(f"vhat_{ax}", sk.R_VH + i, unit + "/s")
        put(f"acc_ref_{ax}", sk.R_ACC + i, unit + "/s^2")
        for j, name in enumerate(law.signals):  # the law's state, before each row's step
            put(f"{name}_{ax}", sk.R_SIGNAL[j] + i, axis_unit(law.units.get(name, ""), linear))
        put(f"leg_force_{i}", sk.R_LEGF + i, "N")
    put("penetration", sk.R_PEN, "m")
    put("fd", sk.R_FD, "N")
    put("fault_z", sk.R_FAULT, "1")
    put("fault_any", sk.R_FAULT_ANY, "1")
    sig["surface_z"] = run.surface.height(sig["tip_x"])
    units["surface_z"] = "m"
    meta = {
        "plant_dt": run.rates.plant_dt,
        "inner_dt": run.rates.inner_dt,
        "controller_dt": run.rates.controller_dt,
        "Ke": run.surface.stiffness,
        "seed": run.seed,
        "wall_time_s": wall,
    }
    return SimulationResult(sig, units, meta)
