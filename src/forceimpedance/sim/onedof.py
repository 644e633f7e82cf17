"""Multi-rate simulation of one axis: controller -> inner loop -> plant -> surface.

Timing per controller period ``Tc``: the controller samples position, velocity and contact
force, computes the acceleration reference and holds it; the inner loop samples it every
``Ti`` and drives the plant, whose state is advanced (exactly, see
:mod:`forceimpedance.plants.onedof.inner_loop`) every plant step ``h``. The contact force is
evaluated from the plant state at every plant step for the record.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels.controller import rows
from forceimpedance.kernels.onedof import CTRL_RECORD, Inputs, Plant, Record, run_1dof
from forceimpedance.plants.onedof.inner_loop import InnerLoop, discretize
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.plants.onedof.surface import ElasticSurface
from forceimpedance.sim.contact_status import warn_if_unstable
from forceimpedance.sim.faults import Fault, injection
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.reference import Profile, as_profile
from forceimpedance.sim.result import SimulationResult

UNITS = {
    "t": "s",
    "x": "m",
    "v": "m/s",
    "a": "m/s^2",
    "xd": "m",
    "vd": "m/s",
    "fd": "N",
    "fe": "N",
    "xe": "m",
    "acc_ref": "m/s^2",
    "x_ref": "m",
    "fe_meas": "N",
    "fault": "1",
}


def check_controller(controller: Controller, rates: Rates, label: str = "controller") -> None:
    """Require a 1-axis controller whose period is the rates' controller period.

    Parameters
    ----------
    controller : Controller
        The controller to run.
    rates : Rates
        The simulation's periods.
    label : str
        Name of the controller in the error message.

    Raises
    ------
    ParameterError
        If the controller has more than one axis or its period differs from
        ``rates.controller_dt``, or is not a Controller.
    """
    v.instance(label, controller, Controller, "a Controller (forceimpedance.controllers)")
    if controller.n_axes != 1:
        raise ParameterError(f"{label} must have 1 axis, got {controller.n_axes}")
    if abs(controller.period - rates.controller_dt) > 1e-12 * rates.controller_dt:
        raise ParameterError(
            f"{label} period ({controller.period!r} s) must equal "
            f"controller_dt ({rates.controller_dt!r} s)"
        )


def raise_for_status(status: int, controller_dt: float, pen_lim: float, label: str = "run") -> None:
    """SimulationError naming the time and the quantity for a non-zero kernel status.

    Parameters
    ----------
    status : int
        Status of the compiled loop: 0 ok; k > 0, the plant state became non-finite
        after controller step k - 1; -k - 1 < 0, the penetration passed ``pen_lim`` at
        controller step k.
    controller_dt : float
        Controller period [s], to name the time.
    pen_lim : float
        The run's penetration limit [m].
    label : str
        Name of the run in the message.

    Raises
    ------
    SimulationError
        If ``status`` is not 0.
    """
    if status > 0:  # after step status - 1, i.e. at the next sample
        t = status * controller_dt
        raise SimulationError(f"{label} stopped at t={t:g} s: the plant state became non-finite")
    if status < 0:
        t = (-status - 1) * controller_dt
        raise SimulationError(
            f"{label} stopped at t={t:g} s: the penetration exceeded {pen_lim * 1e3:g} mm "
            "(penetration_limit): the run diverged"
        )


#: The largest finite force limit or desired force [N]: beyond any manipulator's force (1e308
#: overflowed the contact judgement's statistics into inf instead of being refused).
FD_MAX = 1e9


def check_sensor_range(force_range: float, fd: np.ndarray, label: str) -> None:
    """Require the force sensor's range to exceed the largest finite fd.

    A sensor whose range does not exceed it could not show the limit being passed (a
    saturated reading is only a lower bound).

    Parameters
    ----------
    force_range : float
        Measuring range of the sensor [N].
    fd : np.ndarray
        Force limit (or desired force) samples [N]; infinite samples are ignored.
    label : str
        Name of the range in the error message.

    Raises
    ------
    ParameterError
        If ``force_range`` does not exceed the largest finite ``fd``.
    """
    finite = fd[np.isfinite(fd)]
    if finite.size and not force_range > finite.max():
        raise ParameterError(
            f"{label} ({force_range:g} N) must exceed the largest fd ({finite.max():g} N): "
            "a saturated reading could not show the limit being passed"
        )


MAX_RUN_BYTES = 4 * 2**30  # what one run (or batch) may allocate for its arrays and record


def check_run_size(label: str, n_samples: int, bytes_per_sample: float, hint: str) -> None:
    """Refuse a run whose arrays would pass ``MAX_RUN_BYTES``, before allocating them.

    Parameters
    ----------
    label : str
        What is run, for the message.
    n_samples : int
        Samples the run stores (plant steps, ticks, ...).
    bytes_per_sample : float
        Its memory per sample [B].
    hint : str
        What to change.

    Raises
    ------
    ParameterError
        With the estimate and the limit.
    """
    need = float(n_samples) * bytes_per_sample
    if need > MAX_RUN_BYTES:
        raise ParameterError(
            f"{label} would store {float(n_samples):.3g} samples (about {need / 2**30:.3g} GiB, "
            f"more than the {MAX_RUN_BYTES / 2**30:g} GiB a run may take): {hint}"
        )


def controller_times(duration: float, rates: Rates) -> np.ndarray:
    """The controller instants of a run of ``duration``.

    Parameters
    ----------
    duration : float
        Simulated time [s], at least ``rates.controller_dt``.
    rates : Rates
        The simulation's periods.

    Returns
    -------
    np.ndarray
        ``k Tc`` for k = 0 .. round(duration / Tc) - 1 [s].

    Raises
    ------
    ParameterError
        If ``duration`` is shorter than one controller period.
    """
    n_ctrl = int(round(duration / rates.controller_dt))
    if n_ctrl < 1:
        raise ParameterError(
            f"duration ({duration!r} s) must be at least controller_dt ({rates.controller_dt!r} s)"
        )
    return np.arange(n_ctrl) * rates.controller_dt


def sample_references(
    xd: Profile | float,
    fd: Profile | float,
    t: np.ndarray,
    label: str = "fd",
    controller: Controller | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    """The references sampled at the controller instants.

    A controller that tracks fd as a desired force (``controller.setpoint``) needs it
    finite.

    Parameters
    ----------
    xd : Profile or float
        Desired position [m].
    fd : Profile or float
        Force limit or desired force [N] (``inf``: not given).
    t : np.ndarray
        Controller instants [s].
    label : str
        Name of ``fd`` in the error messages.
    controller : Controller, optional
        The controller the references are for (checked for ``setpoint``).

    Returns
    -------
    xd, vd, ad : np.ndarray
        Desired position [m], velocity [m/s] and acceleration [m/s^2].
    fd : np.ndarray
        Force limit [N] (inf: no limit).
    fd_given : bool
        False when ``fd`` was the constant ``inf``.

    Raises
    ------
    ParameterError
        If ``fd`` is negative or above :data:`FD_MAX` at a sample, or not given for a
        setpoint controller.
    """
    xd_s, vd_s, ad_s = as_profile("xd", xd).sample(t)
    # one force limit: a number (inf: none) or a profile of time, never a list of them
    fd_given = isinstance(fd, Profile) or v.real(label, fd, "N", "a Profile") != np.inf
    if getattr(controller, "setpoint", False) and not fd_given:
        raise ParameterError(
            f"{label} must be given (a finite desired force) for the {controller.kind} "
            "controller, got inf"
        )
    fd_s = as_profile("fd", fd).sample(t)[0] if fd_given else np.full(t.size, np.inf)
    if np.any(fd_s < 0.0):
        i = int(np.argmax(fd_s < 0.0))
        raise ParameterError(f"{label} must be >= 0, got {float(fd_s[i])!r} N at t={t[i]:g} s")
    big = np.isfinite(fd_s) & (fd_s > FD_MAX)
    if np.any(big):
        i = int(np.argmax(big))
        raise ParameterError(f"{label} must be at most {FD_MAX:g} N (beyond any manipulator's "
                             f"force; inf: no limit), got {float(fd_s[i])!r} N at t={t[i]:g} "
                             "s")  # fmt: skip
    return xd_s, vd_s, ad_s, fd_s, fd_given


class _Run(NamedTuple):
    """The checked arguments of one run with its controller instants and the references
    sampled at them (:func:`_checked_run`)."""

    rates: Rates
    inner_loop: InnerLoop
    t_ctrl: np.ndarray  # controller instants [s]
    xd: Profile  # the desired position, sampled again at the plant steps for the record
    xd_s: np.ndarray  # desired position at the controller instants [m]
    vd_s: np.ndarray  # desired velocity [m/s]
    ad_s: np.ndarray  # desired acceleration [m/s^2]
    fd_s: np.ndarray  # force limit (baselines: desired force) [N], inf: none
    fd_given: bool  # False when fd was the constant inf
    pen_lim: float  # penetration limit [m]
    fnoise: np.ndarray  # force sensor noise per controller instant [N]
    sensor_row: np.ndarray  # the sensor's row of the kernel (SENS_* columns)
    inj: np.ndarray  # fault-injection codes per controller instant


def _checked_run(
    controller: Controller,
    surface: ElasticSurface,
    xd: Profile | float,
    fd: Profile | float,
    duration: float,
    rates: Rates | None,
    inner_loop: InnerLoop | None,
    force_sensor: ForceSensor | None,
    faults: Sequence[Fault] | None,
    penetration_limit: float,
) -> _Run:
    """Validate :func:`simulate_1dof`'s arguments (defaults filled in, the run's size within
    its budgets) and sample the references, the sensor noise and the faults at the controller
    instants; raises ParameterError as :func:`simulate_1dof` documents."""
    rates = v.instance("rates", rates or Rates(), Rates, "a Rates")
    inner_loop = v.instance("inner_loop", inner_loop or InnerLoop(), InnerLoop, "an InnerLoop")
    v.instance("surface", surface, ElasticSurface, "an ElasticSurface")
    if force_sensor is not None:
        v.instance("force_sensor", force_sensor, ForceSensor, "a ForceSensor")
    if faults is not None and (isinstance(faults, Fault) or not isinstance(faults, Sequence)):
        raise ParameterError(f"faults must be a sequence of Fault objects, got {faults!r}")
    duration = v.positive("duration", duration)
    check_controller(controller, rates)
    rates.plant_steps(duration)  # within the step budget (MAX_PLANT_STEPS)
    m_inner = rates.plant_per_inner
    m_ctrl = rates.inner_per_controller
    n_plant = round(duration / rates.controller_dt) * m_ctrl * m_inner
    check_run_size("the run", n_plant, 8.0 * (inner_loop.state_space()[0].shape[0] + 20),
                   "shorten duration or use a longer plant_dt")  # fmt: skip
    t_ctrl = controller_times(duration, rates)
    n_ctrl = t_ctrl.size
    xd_p = as_profile("xd", xd)
    xd_s, vd_s, ad_s, fd_s, fd_given = sample_references(xd, fd, t_ctrl, controller=controller)
    pen_lim = v.positive("penetration_limit", penetration_limit)
    sensor = force_sensor or ForceSensor()
    check_sensor_range(sensor.range, fd_s, "force_sensor.range")
    fnoise, sensor_row = sensor.pack(n_ctrl)
    inj = injection(faults, t_ctrl)
    return _Run(rates, inner_loop, t_ctrl, xd_p, xd_s, vd_s, ad_s, fd_s, fd_given, pen_lim,
                fnoise, sensor_row, inj)  # fmt: skip


def _kernel_arguments(
    run: _Run, controller: Controller, surface: ElasticSurface, x0: float | None, v0: float
) -> tuple[Plant, Inputs, np.ndarray, Record, np.ndarray]:
    """The compiled loop's plant, inputs, initial plant state and (empty) record of a checked
    run, and the plant instants [s] the record is at; raises ParameterError for a non-finite
    ``x0`` or ``v0``."""
    rates, inner_loop = run.rates, run.inner_loop
    m_inner = rates.plant_per_inner
    m_ctrl = rates.inner_per_controller
    n_ctrl = run.t_ctrl.size
    a_mat, b_vec = inner_loop.state_space()
    phi, gam = discretize(a_mat, b_vec, rates.plant_dt, m_inner)
    nz = a_mat.shape[0]
    z = np.zeros(nz)
    z[0] = run.xd_s[0] if x0 is None else v.finite("x0", x0)
    z[1] = v.finite("v0", v0)

    n_rec = n_ctrl * m_ctrl * m_inner
    t = np.arange(n_rec) * rates.plant_dt
    xe_all = surface.position_at(t)
    rec = Record(
        np.empty(n_ctrl, dtype=CTRL_RECORD), np.empty((n_ctrl, len(controller.law.state.names))),
        np.empty((n_rec, nz)), np.empty(n_rec), np.empty(n_rec),
    )  # fmt: skip
    member = Inputs(surface.pack(), run.sensor_row, run.pen_lim, run.xd_s, run.vd_s, run.ad_s,
                    run.fd_s, surface.position_at(run.t_ctrl), run.fnoise, run.inj,
                    xe_all)  # fmt: skip
    plant = Plant(phi, gam, inner_loop.acc_limit, m_ctrl)
    return plant, member, z, rec, t


def _step(
    run: _Run, controller: Controller, surface: ElasticSurface, x0: float | None, v0: float
) -> tuple[np.ndarray, Inputs, Record]:
    """Step the compiled loop through a checked run from ``x0``, ``v0`` (the controller's
    state advanced in place): the plant instants [s], the loop's inputs and its record;
    raises SimulationError for a non-zero status (:func:`raise_for_status`)."""
    plant, member, z, rec, t = _kernel_arguments(run, controller, surface, x0, v0)
    # the parameters as a (writable) copy, the state in place: the run advances it
    status = run_1dof(plant, member, controller.law.address, rows(controller.params).copy(),
                      rows(controller.state_array), z, rec)  # fmt: skip
    raise_for_status(status, run.rates.controller_dt, run.pen_lim)
    return t, member, rec


def _result(
    run: _Run,
    controller: Controller,
    surface: ElasticSurface,
    t: np.ndarray,
    member: Inputs,
    rec: Record,
) -> SimulationResult:
    """The record of a finished run as a :class:`SimulationResult`: every signal at the plant
    instants ``t`` [s] (the controller's held between its samples), their units and the
    run's settings."""
    rates = run.rates
    law = controller.law
    per = rates.inner_per_controller * rates.plant_per_inner
    ctrl_out = rec.ctrl
    ctrl_state = rec.ctrl_state
    xs = rec.z[:, 0]
    vs = rec.z[:, 1]
    acc = rec.z[:, 2] if rec.z.shape[1] > 2 else rec.acc
    hold = np.repeat
    signals = {
        "t": t,
        "x": xs.copy(),
        "v": vs.copy(),
        "a": acc.copy(),
        "xd": run.xd.sample(t)[0],
        "vd": run.xd.sample(t)[1],
        "fe": rec.fe,
        "xe": member.xe_plant,
        "acc_ref": hold(ctrl_out["acc_ref"], per),
        "x_ref": hold(ctrl_out["x_ref"], per),
        "fe_meas": hold(ctrl_out["fe_meas"], per),
        "fault": hold(ctrl_out["fault"], per),
    }
    units = dict(UNITS)
    for name in law.signals:  # the law's recorded state, before each step
        signals[name] = hold(ctrl_state[:, law.state.names.index(name)], per)
        units[name] = law.units.get(name, "")
    if run.fd_given:
        signals["fd"] = hold(run.fd_s, per)
    meta = {
        "controller": controller.kind,
        "plant_dt": rates.plant_dt,
        "inner_dt": rates.inner_dt,
        "controller_dt": rates.controller_dt,
        "inner_loop": run.inner_loop.kind,
        "Ke": surface.stiffness,
        "xe": surface.position,
    }
    return SimulationResult(signals, {k: units[k] for k in signals}, meta)


@strict_kwargs
def simulate_1dof(
    controller: Controller,
    surface: ElasticSurface,
    xd: Profile | float,
    fd: Profile | float = np.inf,
    duration: float = 1.0,
    rates: Rates | None = None,
    inner_loop: InnerLoop | None = None,
    x0: float | None = None,
    v0: float = 0.0,
    force_sensor: ForceSensor | None = None,
    faults: Sequence[Fault] | None = None,
    penetration_limit: float = 1.0,
) -> SimulationResult:
    """Simulate one axis of ``controller`` against ``surface``.

    Parameters
    ----------
    controller : Controller
        A 1-axis controller whose period equals ``rates.controller_dt``; it is stepped from
        its current state (call ``reset`` first for a fresh run) and left in its final
        state.
    surface : ElasticSurface
        The environment: Ke [N/m], xe [m] (eq. 7), optionally damping, bonding, motion.
    xd : Profile or float
        Desired position [m] (with its derivatives).
    fd : Profile or float
        Force limit [N], >= 0 at every sample (``inf``: no limit); for the baselines the
        desired force, required.
    duration : float
        Simulated time [s], > 0.
    rates : Rates, optional
        Plant step, inner-loop and controller periods (default 0.1 / 1 / 2 ms).
    inner_loop : InnerLoop, optional
        Model of the inner acceleration loop ``Gaa(s)`` (default: second order at
        400 rad/s).
    x0, v0 : float
        Initial position [m] (default: the desired position at t = 0) and velocity [m/s].
        The plant starts with zero acceleration.
    force_sensor : ForceSensor, optional
        The measured force the controller sees (default: exact); its range must exceed the
        largest finite fd.
    faults : sequence of Fault, optional
        Injected sensor faults (:class:`forceimpedance.sim.faults.Fault`); the controller's
        fault bits are recorded as ``fault``.
    penetration_limit : float
        [m], > 0: a run whose penetration (or, bonded, its magnitude) passes it stops with
        a SimulationError (default 1 m: beyond any physical contact, soft foam included).

    Returns
    -------
    SimulationResult
        The signals at every plant step (the controller's held between its samples), their
        units and the run's settings in ``meta``.

    Raises
    ------
    ParameterError
        If an argument is out of range (the controller's axes or period, ``duration``,
        a negative ``fd``, the sensor range), or the run would take more plant steps than
        :data:`forceimpedance.sim.rates.MAX_PLANT_STEPS`.
    SimulationError
        If the plant state becomes non-finite or the penetration passes
        ``penetration_limit``.

    Warns
    -----
    UnstableContactWarning
        When the recorded contact force oscillates or grows, or the contact is lost while
        the task means it (``result.contact_status``,
        :mod:`forceimpedance.sim.contact_status`).

    See Also
    --------
    forceimpedance.sim.batch.simulate_1dof_batch : many runs in one compiled call.

    Examples
    --------
    Approach a surface 1 mm away and plan 2 mm into it, with a force limit of 100 N: the
    force settles at the limit, the position at ``xe + fd / Ke`` (position limited force
    control).

    >>> import forceimpedance as fi
    >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    >>> res = fi.simulate_1dof(
    ...     ctrl, fi.ElasticSurface(stiffness=2e6, position=0.0),
    ...     xd=fi.Waypoints((0.0, 0.5), (-1e-3, 2e-3)), fd=100.0, duration=2.0,
    ...     inner_loop=fi.InnerLoop("ideal"),
    ... )
    >>> round(float(res.fe[-1]), 1), res.units["fe"]
    (100.0, 'N')
    >>> round(float(res.x[-1]) * 1e3, 3)  # [mm]
    0.05
    """
    run = _checked_run(controller, surface, xd, fd, duration, rates, inner_loop, force_sensor,
                       faults, penetration_limit)  # fmt: skip
    t, member, rec = _step(run, controller, surface, x0, v0)
    result = _result(run, controller, surface, t, member, rec)
    warn_if_unstable(result.contact_status)  # never silent (batch results: on demand)
    return result


@strict_kwargs
@dataclass(frozen=True)
class OneDofRun:
    """Everything a 1-dof run needs: the arguments of :func:`simulate_1dof` as one
    description (:class:`~forceimpedance.sim.runner.Run`, as the RCID's and the arm's).

    Parameters
    ----------
    controller : Controller
        A 1-axis controller whose period equals ``rates.controller_dt``; each
        :meth:`simulate` runs a copy from its state at rest (the description is not
        advanced).
    surface : ElasticSurface
        The environment.
    xd : Profile or float
        Desired position [m].
    fd : Profile or float
        Force limit [N] (``inf``: none); for the baselines the desired force.
    duration : float
        Simulated time [s].
    rates : Rates, optional
        Plant step, inner-loop and controller periods (default 0.1 / 1 / 2 ms).
    inner_loop : InnerLoop, optional
        The inner acceleration loop ``Gaa(s)`` (default: second order at 400 rad/s).
    x0, v0 : float
        Initial position [m] (default: the desired position at t = 0) and velocity [m/s].
    force_sensor : ForceSensor, optional
        The measured force the controller sees (default: exact).
    faults : tuple of Fault
        Injected sensor faults.
    penetration_limit : float
        Penetration beyond which the run stops as diverged [m].
    """

    plant: ClassVar[str] = "1dof"

    controller: Controller
    surface: ElasticSurface
    xd: Profile | float
    fd: Profile | float = np.inf
    duration: float = 1.0
    rates: Rates | None = None
    inner_loop: InnerLoop | None = None
    x0: float | None = None
    v0: float = 0.0
    force_sensor: ForceSensor | None = None
    faults: tuple = ()
    penetration_limit: float = 1.0

    def simulate(self, rec_every: int = 1) -> SimulationResult:
        """Simulate the run (:func:`simulate_1dof`) from the controller at rest.

        Parameters
        ----------
        rec_every : int
            1: the 1-dof plant records every plant step.

        Returns
        -------
        SimulationResult
            :func:`simulate_1dof`'s result, with ``meta["wall_time_s"]``: the wall time of
            the compiled loop's call [s] (as the RCID's and the arm's runs report it).

        Raises
        ------
        ParameterError
            If ``rec_every`` is not 1, or a value is out of range.
        """
        if rec_every != 1:
            raise ParameterError(f"rec_every must be 1 for the 1-dof plant (it records every "
                                 f"plant step), got {rec_every!r}")  # fmt: skip
        ctrl = copy.deepcopy(self.controller)
        ctrl.reset()
        # simulate_1dof's steps, the compiled call timed apart
        run = _checked_run(ctrl, self.surface, self.xd, self.fd, self.duration, self.rates,
                           self.inner_loop, self.force_sensor, list(self.faults) or None,
                           self.penetration_limit)  # fmt: skip
        start = time.perf_counter()
        t, member, rec = _step(run, ctrl, self.surface, self.x0, self.v0)
        wall = time.perf_counter() - start
        result = _result(run, ctrl, self.surface, t, member, rec)
        result.meta["wall_time_s"] = wall
        warn_if_unstable(result.contact_status)  # never silent, as simulate_1dof
        return result
