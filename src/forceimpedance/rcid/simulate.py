"""Run the RCID: set up arrays for :func:`simkernel.run_loop` and wrap its record."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..controllers import ForceImpedanceController
from ..errors import ParameterError, SimulationError
from ..gains import Impedance
from ..record import SimulationResult
from ..simulation.rates import Rates
from ..simulation.reference import Waypoints
from . import simkernel as sk
from .device import RCID
from .observer import gains as observer_gains
from .params import RCIDParams
from .sensors import draw_noise, sensor_table
from .surface import Surface
from .workspace import make_work


@dataclass(frozen=True)
class RCIDTask:
    """What the RCID is asked to do, in the surface frame W.

    ``x`` and ``z``: tool-tip reference along the surface and along the inward normal
    (Waypoints, [m]); the industrial robot carries the RCID base along ``x`` so that the tip
    would be at ``z_tip_home`` with the RCID at home (default: the reference at t = 0, so
    the run starts on its reference); the RCID does the fine motion.
    ``fd``: force limit along the normal (Waypoints, [N]); ``fd_tangential`` [N] and
    ``fd_torque`` [N m] limit the other axes.
    """

    x: Waypoints
    z: Waypoints
    fd: Waypoints
    z_tip_home: float | None = None
    fd_tangential: float = 100.0
    fd_torque: float = 5.0
    duration: float = 10.0


@dataclass(frozen=True)
class RCIDRun:
    """Everything a run needs (the scenario, built)."""

    task: RCIDTask
    surface: Surface
    free: Impedance
    contact: Impedance
    KF: tuple | float = 40.0
    alpha: float = 0.25
    rates: Rates = Rates()
    device: RCIDParams = RCIDParams()
    seed: int = 0
    penetration_limit: float = 5e-3  # m, beyond this the run stops as diverged


def _waypoint_arrays(profiles):
    """Pack three Waypoints: times (3, k), (values, rates) (2, 3, k), counts (3,)."""
    k = max(len(p.times) for p in profiles)
    bt = np.zeros((3, k))
    bv = np.zeros((2, 3, k))
    bn = np.zeros(3, dtype=np.int64)
    for a, p in enumerate(profiles):
        n = len(p.times)
        bt[a, :n] = p.times
        bv[0, a, :n] = p.values
        bv[1, a, :n] = p.rates
        bt[a, n:] = p.times[-1] + np.arange(1, k - n + 1)
        bv[0, a, n:] = p.values[-1]
        bn[a] = n
    return bt, bv, bn


def simulate_rcid(run: RCIDRun, inject: np.ndarray | None = None) -> SimulationResult:
    """Simulate the RCID task; returns named signals at the inner-loop rate.

    ``inject`` (n_controller_steps, 6): added to the controller's task acceleration
    reference (used to measure the inner loop)."""
    rates = run.rates
    dev = RCID(run.device)
    inner_dt = run.device.inner_loop.period
    if abs(inner_dt - rates.inner_dt) > 1e-12:
        raise ParameterError(
            f"inner_loop.period ({inner_dt!r} s) must equal rates.inner_dt ({rates.inner_dt!r} s)"
        )
    check_plant_step(dev, rates.plant_dt, run.surface.stiffness)
    task = run.task
    n_inner = int(round(task.duration / rates.inner_dt))
    if n_inner < 2:
        raise ParameterError(
            f"duration must cover at least two inner periods, got {task.duration!r}"
        )
    m_plant = rates.plant_per_inner
    m_ctrl = rates.inner_per_controller
    n_ctrl = (n_inner + m_ctrl - 1) // m_ctrl
    tc = np.arange(n_ctrl) * rates.controller_dt

    geo = run.device.geometry
    tip_home = geo.home_position() + geo.tool_offset()
    # robot base: follows x, holds the home tip at z_tip_home
    base_x = Waypoints(task.x.times, tuple(np.array(task.x.values) - tip_home[0]), task.x.rates)
    base_y = Waypoints((0.0,), (-tip_home[1],))
    z_home = task.z.values[0] if task.z_tip_home is None else task.z_tip_home
    base_z = Waypoints((0.0,), (z_home - tip_home[2],))
    bt, bv, bn = _waypoint_arrays((base_x, base_y, base_z))

    xd = np.zeros((n_ctrl, 6))
    vd = np.zeros((n_ctrl, 6))
    ad = np.zeros((n_ctrl, 6))
    xd[:, 0], vd[:, 0], ad[:, 0] = task.x.sample(tc)
    xd[:, 2], vd[:, 2], ad[:, 2] = task.z.sample(tc)
    fd = np.zeros((n_ctrl, 6))
    fd[:, 2] = task.fd.sample(tc)[0]
    if np.any(fd[:, 2] < 0.0):
        i = int(np.argmax(fd[:, 2] < 0.0))
        raise ParameterError(f"fd must be >= 0, got {float(fd[i, 2])!r} N at t={tc[i]:g} s")
    fd[:, 0] = fd[:, 1] = task.fd_tangential
    fd[:, 3:] = task.fd_torque

    ctrl = ForceImpedanceController(rates.controller_dt, run.free, run.contact, KF=run.KF,
                                    alpha=run.alpha)  # fmt: skip
    if ctrl.n_axes != 6:
        raise ParameterError(f"the RCID needs 6-axis gains, got {ctrl.n_axes}")
    cs = ctrl.state_array

    # initial state: home pose, at rest, legs holding the platform against gravity
    y = np.zeros(sk.N_Y)
    y[0:3] = dev.home.position
    y[3:7] = dev.home.quaternion
    mass, bias, grav, jac, _ = dev.terms(dev.home, np.zeros(3), np.zeros(3))
    y[13:19] = np.linalg.solve(jac.T, -grav)

    act = run.device.actuators
    dac = 2.0 * act.force_max / 2**act.dac_bits
    sens = sensor_table(run.device.sensors)
    noise = draw_noise(run.seed, n_inner)
    il = run.device.inner_loop
    l1, l2 = observer_gains(run.device.observer.bandwidth, rates.inner_dt)
    rec = np.zeros((n_inner, sk.N_REC))
    t0 = time.perf_counter()
    status, rows = sk.run_loop(
        y, n_inner, m_plant, m_ctrl, rates.plant_dt, rates.inner_dt, dev.base, dev.plat,
        geo.tool_offset(), dev.mp, dev.gravity, np.array([act.bandwidth, act.force_max, dac]),
        sens, noise, np.array([il.integral_gain, il.feedforward, il.reference_filter]),
        np.array([l1, l2]),
        ctrl.params, cs, xd, vd, ad, fd, bt, bv, bn, run.surface.pack(),
        run.penetration_limit, dev.home_lengths, geo.stroke, rec, make_work(),
        np.zeros((1, 6)) if inject is None else np.ascontiguousarray(inject, dtype=float),
        inject is not None,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    if status != sk.STATUS_OK:
        t_fail = rows * rates.inner_dt
        what = {
            sk.STATUS_NONFINITE: "the plant state became non-finite",
            sk.STATUS_PENETRATION: f"the penetration exceeded {run.penetration_limit * 1e3:g} mm",
            sk.STATUS_FK: "forward kinematics or the force distribution became singular",
            sk.STATUS_STROKE: f"a leg left its stroke of +-{geo.stroke * 1e3:g} mm",
        }[status]
        raise SimulationError(f"RCID run stopped at t={t_fail:.4f} s: {what}")
    return _result(rec, run, wall)


# The explicit integrator must resolve the bare contact mode of the platform on the surface,
# w = sqrt(Ke / m). At w h = 1 classical RK4 damps an oscillation by 0.6 % per step (a
# numerical damping ratio of 0.006, small beside the contact modes' 0.01 to 0.3); at w h = 2.4
# it halves it every step and would show stiff contacts as stable when they are not.
MAX_CONTACT_W_H = 1.0


def check_plant_step(dev: RCID, plant_dt: float, stiffness: float) -> None:
    """Raise ParameterError when plant_dt cannot resolve the bare contact mode."""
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


def _result(rec: np.ndarray, run: RCIDRun, wall: float) -> SimulationResult:
    sig = {"t": rec[:, sk.R_T]}
    units = {"t": "s"}

    def put(name, col, unit):
        sig[name] = rec[:, col].copy()
        units[name] = unit

    for a, ax in enumerate("xyz"):
        put(f"tip_{ax}", sk.R_TIP + a, "m")
        put(f"tip_v{ax}", sk.R_TIPV + a, "m/s")
        put(f"fe_{ax}", sk.R_FE + a, "N")
        put(f"base_{ax}", sk.R_BASE + a, "m")
        put(f"xd_{ax}", sk.R_XD + a, "m")
        put(f"rot_{ax}", sk.R_ORI + a, "rad")
        put(f"tip_a{ax}", sk.R_TIPA + a, "m/s^2")
        put(f"tip_alpha{ax}", sk.R_TIPA + 3 + a, "rad/s^2")
    for i, ax in enumerate(AXES):
        unit = "m" if i < 3 else "rad"
        put(f"fe_meas_{ax}", sk.R_FEM + i, "N" if i < 3 else "N m")
        put(f"xhat_{ax}", sk.R_XH + i, unit)
        put(f"vhat_{ax}", sk.R_VH + i, unit + "/s")
        put(f"acc_ref_{ax}", sk.R_ACC + i, unit + "/s^2")
        put(f"u_push_{ax}", sk.R_UP + i, unit)
        put(f"u_pull_{ax}", sk.R_UL + i, unit)
        put(f"x_delta_{ax}", sk.R_XDL + i, unit)
        put(f"leg_force_{i}", sk.R_LEGF + i, "N")
    put("penetration", sk.R_PEN, "m")
    put("fd", sk.R_FD, "N")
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
