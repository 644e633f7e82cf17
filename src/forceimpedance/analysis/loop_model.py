"""The sampled loop a verdict is made on: :class:`LoopModel` (controller period, inner loop
and its period, computation delay; the 1-dof model ``Gaa(s)`` or the RCID axis), the
largest stable KF at those rates (:func:`sampled_kf_max`) and the stiffnesses a check
covers (:func:`stiffness_grid`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.discrete import _parts, kf_max_discrete, largest_stable_gains
from forceimpedance.controllers.gains import Impedance
from forceimpedance.errors import ParameterError
from forceimpedance.plants.onedof.inner_loop import InnerLoop

if TYPE_CHECKING:  # the RCID's model (scipy.spatial, 0.6 s) is imported by the RCID model's
    # branches: the 1-dof analysis does not load it
    from forceimpedance.plants.rcid.params import RCIDParams

PLANTS = ("1dof", "rcid")
MODELS = ("gaa", "rcid")


def _hz(period: float) -> str:
    rate = 1.0 / period
    return f"{rate / 1000:g} kHz" if rate >= 1000 else f"{rate:g} Hz"


@dataclass(frozen=True)
class LoopModel:
    """Where the force loop runs: the rates and the model of what lies under the controller.

    The sampled-loop verdicts (:func:`sampled_kf_max`, :func:`check_controller_stability`,
    :mod:`.verdict`, :mod:`.design`) take one of these; :meth:`for_plant` gives the two
    simulated plants' own.

    Parameters
    ----------
    controller_dt : float
        Controller period Tc [s], in [1e-6, 1], a whole multiple of ``inner_dt`` (default
        2 ms, the paper's 500 Hz).
    inner_dt : float
        Inner acceleration loop period Ti [s], in [1e-6, 1] (default 1 ms, the paper's
        1 kHz).
    inner_loop : InnerLoop
        ``Gaa(s)`` of the 1-dof model (default ideal, the 1-dof suite's); not used by the
        RCID model.
    delay : bool
        One inner period of computation delay (1-dof model only).
    model : {"gaa", "rcid"}
        ``"gaa"``: the inner loop as ``Gaa(s)`` under a double integrator
        (:mod:`.discrete`, the 1-dof plant); ``"rcid"``: one RCID axis with its actuators,
        force feedforward, reference filter and observer (:mod:`.rcid_axis`).
    rcid_params : RCIDParams, optional
        The RCID's parameters for ``model="rcid"`` (default ones).

    Raises
    ------
    ParameterError
        If a period is not in [1e-6, 1] s, ``controller_dt`` is not a whole multiple of
        ``inner_dt``, ``model`` is unknown, or ``delay`` is asked of the RCID model.

    Examples
    --------
    >>> from forceimpedance.analysis.loop_model import LoopModel
    >>> LoopModel().describe()
    '500 Hz controller, 1 kHz ideal inner loop (1-dof model)'
    >>> LoopModel.for_plant("rcid", controller_dt=1e-3).describe()
    '1 kHz controller, 1 kHz RCID inner loop (RCID axis model)'
    """

    controller_dt: float = 2e-3
    inner_dt: float = 1e-3
    inner_loop: InnerLoop = field(default_factory=lambda: InnerLoop("ideal"))
    delay: bool = False
    model: str = "gaa"
    rcid_params: RCIDParams | None = None

    def __post_init__(self):
        if self.model not in MODELS:
            raise ParameterError(f"model must be one of {', '.join(MODELS)}, got {self.model!r}")
        object.__setattr__(self, "controller_dt", v.period("controller_dt", self.controller_dt))
        object.__setattr__(self, "inner_dt", v.period("inner_dt", self.inner_dt))
        v.whole_multiple("controller_dt", self.controller_dt, "inner_dt", self.inner_dt)
        if not isinstance(self.inner_loop, InnerLoop):
            raise ParameterError(f"inner_loop must be an InnerLoop, got {self.inner_loop!r}")
        if self.model == "rcid" and self.delay:
            raise ParameterError(
                "delay applies to the 1-dof model (model='gaa'); the RCID model has its own "
                "timing (measurement at the tick, actuator lag)"
            )

    @classmethod
    def for_plant(cls, plant: str, controller_dt: float = 2e-3, inner_dt: float = 1e-3,
                  inner_loop: InnerLoop | None = None, delay: bool = False,
                  rcid_params: RCIDParams | None = None) -> LoopModel:  # fmt: skip
        """The model of a simulated plant: ``"1dof"`` (``Gaa(s)``, default ideal) or
        ``"rcid"`` (the RCID axis model).

        Parameters
        ----------
        plant : {"1dof", "rcid"}
            Which plant.
        controller_dt, inner_dt : float
            Controller and inner-loop periods [s] (default 2 ms and 1 ms, both plants').
        inner_loop : InnerLoop, optional
            ``Gaa(s)`` for the 1-dof plant (default ideal).
        delay : bool
            One inner period of computation delay (1-dof only).
        rcid_params : RCIDParams, optional
            The RCID's parameters (default ones).

        Returns
        -------
        LoopModel
            The model.

        Raises
        ------
        ParameterError
            If ``plant`` is unknown or a value is out of range.
        """
        if plant not in PLANTS:
            raise ParameterError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        inner = inner_loop or InnerLoop("ideal")
        model = "gaa" if plant == "1dof" else "rcid"
        return cls(controller_dt, inner_dt, inner, delay, model, rcid_params)

    def with_rates(self, controller_dt: float, inner_dt: float) -> LoopModel:
        """The same model at other rates.

        Parameters
        ----------
        controller_dt, inner_dt : float
            Controller and inner-loop periods [s].

        Returns
        -------
        LoopModel
            A copy with the new periods.
        """
        return LoopModel(controller_dt, inner_dt, self.inner_loop, self.delay, self.model,
                         self.rcid_params)  # fmt: skip

    def describe(self) -> str:
        """One line: the rates and the model."""
        if self.model == "rcid":
            inner, what = "RCID inner loop", "RCID axis model"
        else:
            il = self.inner_loop
            inner = (
                "ideal inner loop"
                if il.kind == "ideal"
                else f"{il.kind.replace('_', ' ')} inner loop at {il.bandwidth:g} rad/s"
            )
            what = "1-dof model" + (", one inner period of delay" if self.delay else "")
        return f"{_hz(self.controller_dt)} controller, {_hz(self.inner_dt)} {inner} ({what})"

    def as_dict(self) -> dict:
        """JSON-ready: periods [s], rates [Hz], the model and the inner loop."""
        return {
            "model": self.model,
            "controller_dt": self.controller_dt,
            "inner_dt": self.inner_dt,
            "controller_rate_hz": 1.0 / self.controller_dt,
            "inner_rate_hz": 1.0 / self.inner_dt,
            "inner_loop": self.inner_loop.kind if self.model == "gaa" else "rcid",
            "inner_bandwidth": self.inner_loop.bandwidth if self.model == "gaa" else None,
            "delay": self.delay,
        }


def sampled_kf_max(free: Impedance, contact: Impedance, Ke: float, loop: LoopModel | None = None,
                   axis: int = 0) -> float:  # fmt: skip
    """Largest stable KF [1/s] of the sampled loop at the real rates.

    :func:`.discrete.kf_max_discrete` (``model="gaa"``) or :func:`.rcid_axis.kf_max_rcid`
    (``model="rcid"``; ``axis`` is then the RCID's task axis, 0..2, of the gain sets).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    Ke : float
        Surface stiffness [N/m], > 0.
    loop : LoopModel, optional
        Rates and model (default: :class:`LoopModel`'s, the 1-dof plant at 500 Hz / 1 kHz).
    axis : int
        Axis of the gain sets.

    Returns
    -------
    float
        The bound [1/s]; 0 when no positive KF is stable.

    Raises
    ------
    ParameterError
        If ``Ke`` is not > 0 or the rates are inconsistent.

    Examples
    --------
    The issue's example: 5e6 N/m, paper gains, ideal inner loop, 1 kHz controller.

    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max
    >>> imp = fi.paper_impedance(1)
    >>> round(sampled_kf_max(imp, imp, 5e6, LoopModel(controller_dt=1e-3)), 1)
    48.2
    """
    loop = loop or LoopModel()
    if loop.model == "rcid":
        from forceimpedance.analysis.rcid_axis import kf_max_rcid

        rcid_axis = axis if free.n_axes > 1 or contact.n_axes > 1 else 2
        if rcid_axis > 2:
            raise ParameterError(
                f"the RCID axis model covers the translational axes 0..2, got axis {axis}"
            )
        return kf_max_rcid(_one_axis(free, axis), _one_axis(contact, axis), Ke,
                           loop.rcid_params, loop.controller_dt, loop.inner_dt,
                           rcid_axis)  # fmt: skip
    return kf_max_discrete(free, contact, Ke, loop.controller_dt, loop.inner_dt, loop.inner_loop,
                           loop.delay, axis)  # fmt: skip


def _problems(free: Impedance, contact: Impedance, Ke, loop: LoopModel, axis: int):
    """The loops at the stiffnesses ``Ke`` [N/m] as :class:`~.discrete.GainProblem`, and
    the relative tolerance of their bound's search (the scalar functions' own: 1e-6 for
    the 1-dof model, 1e-5 for the RCID axis model)."""
    kes = [float(k) for k in np.atleast_1d(np.asarray(Ke, dtype=float))]
    if loop.model == "rcid":
        from forceimpedance.analysis.rcid_axis import gain_problem

        rcid_axis = axis if free.n_axes > 1 or contact.n_axes > 1 else 2
        if rcid_axis > 2:
            raise ParameterError(
                f"the RCID axis model covers the translational axes 0..2, got axis {axis}"
            )
        f1, c1 = _one_axis(free, axis), _one_axis(contact, axis)
        return [gain_problem(f1, c1, k, loop.rcid_params, loop.controller_dt, loop.inner_dt,
                             rcid_axis) for k in kes], 1e-5  # fmt: skip
    return [_parts(free, contact, k, loop.controller_dt, loop.inner_dt, loop.inner_loop,
                   loop.delay, axis).problem for k in kes], 1e-6  # fmt: skip


def sampled_kf_max_grid(free: Impedance, contact: Impedance, Ke, loop: LoopModel | None = None,
                        axis: int = 0) -> np.ndarray:  # fmt: skip
    """:func:`sampled_kf_max` at each stiffness of ``Ke``, the searches side by side
    (:func:`.discrete.largest_stable_gains`; the same numbers, bit for bit).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    Ke : sequence of float
        Surface stiffnesses [N/m], each > 0.
    loop : LoopModel, optional
        Rates and model (default :class:`LoopModel`'s).
    axis : int
        Axis of the gain sets.

    Returns
    -------
    np.ndarray
        The bound at each stiffness [1/s]; 0 where no positive KF is stable.
    """
    problems, rtol = _problems(free, contact, Ke, loop or LoopModel(), axis)
    return largest_stable_gains(problems, rtol)


def sampled_has_stable_gain(free: Impedance, contact: Impedance, Ke, loop: LoopModel | None = None,
                            axis: int = 0) -> np.ndarray:  # fmt: skip
    """Whether ``sampled_kf_max(...) > 0`` at each stiffness of ``Ke``, each search stopped
    at its first stable gain (:func:`.discrete.has_stable_gain`'s question, side by side).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    Ke : sequence of float
        Surface stiffnesses [N/m], each > 0.
    loop : LoopModel, optional
        Rates and model (default :class:`LoopModel`'s).
    axis : int
        Axis of the gain sets.

    Returns
    -------
    np.ndarray of bool
        True where some positive KF [1/s] is stable.
    """
    problems, rtol = _problems(free, contact, Ke, loop or LoopModel(), axis)
    return largest_stable_gains(problems, rtol, stop_at_stable=True) > 0.0


def sampled_stable_grid(free: Impedance, contact: Impedance, KF: float, Ke,
                        loop: LoopModel | None = None, axis: int = 0) -> np.ndarray:  # fmt: skip
    """:func:`sampled_stable` at each stiffness of ``Ke`` (one batched eigenvalue call).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    KF : float
        Force-loop gain [1/s], > 0.
    Ke : sequence of float
        Surface stiffnesses [N/m], each > 0.
    loop : LoopModel, optional
        Rates and model (default :class:`LoopModel`'s).
    axis : int
        Axis of the gain sets (RCID model: its task axis, 0..2).

    Returns
    -------
    np.ndarray of bool
        Every closed-loop eigenvalue inside the unit circle, at each stiffness.
    """
    KF = v.positive("KF", KF)
    problems, _ = _problems(free, contact, Ke, loop or LoopModel(), axis)
    out = np.zeros(len(problems), dtype=bool)
    sizes = np.array([p.base.shape[0] for p in problems], dtype=int)
    for n in np.unique(sizes):
        sel = np.flatnonzero(sizes == n)
        gain = np.array([KF * problems[i].g_unit for i in sel])
        mats = (np.stack([problems[i].base for i in sel])
                + gain[:, None, None] * np.stack([problems[i].slope for i in sel]))  # fmt: skip
        out[sel] = np.max(np.abs(np.linalg.eigvals(mats)), axis=-1) < 1.0
    return out


def _one_axis(imp: Impedance, axis: int) -> Impedance:
    return imp if imp.n_axes == 1 else Impedance(imp.M[axis], imp.B[axis], imp.K[axis])


def sampled_stable(free: Impedance, contact: Impedance, KF: float, Ke: float,
                   loop: LoopModel | None = None, axis: int = 0) -> bool:  # fmt: skip
    """Whether the sampled loop is stable at this KF (one eigenvalue problem; cheaper than
    the bound :func:`sampled_kf_max`).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    KF : float
        Force-loop gain [1/s], > 0.
    Ke : float
        Surface stiffness [N/m], > 0.
    loop : LoopModel, optional
        Rates and model (default :class:`LoopModel`'s).
    axis : int
        Axis of the gain sets (RCID model: its task axis, 0..2).

    Returns
    -------
    bool
        Every closed-loop eigenvalue inside the unit circle.
    """
    loop = loop or LoopModel()
    KF = v.positive("KF", KF)
    if loop.model == "rcid":
        from forceimpedance.analysis.rcid_axis import _stability as _rcid_stability

        rcid_axis = axis if free.n_axes > 1 or contact.n_axes > 1 else 2
        stable, _ = _rcid_stability(_one_axis(free, axis), _one_axis(contact, axis), Ke,
                                    loop.rcid_params, loop.controller_dt, loop.inner_dt,
                                    rcid_axis)  # fmt: skip
        return stable(KF)
    parts = _parts(free, contact, Ke, loop.controller_dt, loop.inner_dt, loop.inner_loop,
                   loop.delay, axis)  # fmt: skip
    return parts.stable(KF)


def stiffness_grid(Ke, n: int = 9) -> np.ndarray:
    """The stiffnesses a check covers: one value, or ``n`` log-spaced points of a range.

    Parameters
    ----------
    Ke : float or (float, float)
        A stiffness [N/m] or a range ``(ke_min, ke_max)`` [N/m], ``0 < ke_min <= ke_max``.
    n : int
        Points of a range, 2..400.

    Returns
    -------
    np.ndarray
        The stiffnesses [N/m].

    Raises
    ------
    ParameterError
        If a stiffness is not > 0 or the range is inverted.
    """
    if np.ndim(Ke) == 0:
        return np.array([v.positive("Ke", Ke)])
    if len(Ke) != 2:
        raise ParameterError(f"Ke must be a number or a (min, max) pair [N/m], got {Ke!r}")
    lo, hi = v.positive("Ke_min", Ke[0]), v.positive("Ke_max", Ke[1])
    if hi < lo:
        raise ParameterError(f"Ke_max ({hi:g}) must be >= Ke_min ({lo:g})")
    if not 2 <= int(n) <= 400:
        raise ParameterError(f"n must be in 2..400, got {n!r}")
    return np.geomspace(lo, hi, int(n)) if hi > lo else np.array([lo])
