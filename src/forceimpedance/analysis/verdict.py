"""One force-loop verdict at the real rates, the continuous-time one beside it, and what to
change when the loop is unstable (``fic stability``).

The sampled loop (:class:`~.stability.LoopModel`: controller period, inner loop and its
period, computation delay, or the RCID axis model) decides; the continuous-time analysis
(eq. 16 and its general case, :func:`~.stability.kf_max`) is reported beside it, since the
sampling can only lower its bound. When the sampled loop is unstable the verdict says why
(KF beyond the bound, or no KF stable at all) and what would make it stable: a lower KF,
faster rates, contact dynamics inside the stable window (:func:`.design.stable_dynamics_window`)
and the contact dynamics :func:`.design.design_contact` proposes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.continuous import kf_max
from forceimpedance.analysis.design import design_contact, least_damped, stable_dynamics_window
from forceimpedance.analysis.discrete import discrete_loop
from forceimpedance.analysis.loop_model import LoopModel, _hz, sampled_kf_max
from forceimpedance.controllers.gains import Impedance

#: The smallest KF a verdict is told for [1/s]: below about 1e-15 1/s the sampled loop's
#: integrator pole is 1 to double precision and the verdict read "UNSTABLE ... beyond the
#: bound 52 1/s" for KF = 1e-300; 1e-6 1/s (a time constant of 12 days) keeps a wide margin.
KF_MIN = 1e-6


@dataclass(frozen=True)
class Verdict:
    """The force loop of one axis judged at the real rates, and in continuous time.

    Parameters
    ----------
    KF, Ke : float
        The gain [1/s] and stiffness [N/m] judged.
    loop : LoopModel
        Rates and model of the sampled loop.
    kf_max : float
        Largest stable KF of the sampled loop [1/s] (0: none).
    stable : bool
        The sampled loop's verdict (every eigenvalue inside the unit circle at KF).
    spectral_radius : float
        Largest closed-loop eigenvalue modulus at KF [-] (stable: < 1).
    pole_rad_s, pole_damping : float
        The least damped closed-loop pole at KF: natural frequency [rad/s] and damping
        ratio [-] (z -> s).
    kf_max_continuous : float
        The continuous-time bound [1/s] (the 1-dof ``Gaa(s)``; the RCID model: ideal inner
        loop).
    stable_continuous : bool
        ``KF < kf_max_continuous``.
    reason : str
        Why the sampled loop is unstable ('' when stable).
    remedies : tuple of str
        What would make it stable, one sentence each (empty when stable).
    window : (float, float) or None
        The stable window of equal dynamics' natural frequency [rad/s] at this stiffness for
        the contact inertia and damping ratio (NaNs: none), computed when unstable.
    proposal : dict or None
        :meth:`.design.ContactDesign.as_dict` for this stiffness, computed when unstable.
    faster : dict
        Sampled bounds at faster rates [1/s], by label, computed when unstable.
    """

    KF: float
    Ke: float
    loop: LoopModel
    kf_max: float
    stable: bool
    spectral_radius: float
    pole_rad_s: float
    pole_damping: float
    kf_max_continuous: float
    stable_continuous: bool
    reason: str = ""
    remedies: tuple = ()
    window: tuple | None = None
    proposal: dict | None = None
    faster: dict | None = None

    def as_dict(self) -> dict:
        """JSON-ready (undefined numbers as None): ``sampled`` and ``continuous`` verdicts,
        ``reason``, ``remedies``, ``window_rad_s``, ``proposal``, ``faster``, ``loop``."""

        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "KF": self.KF,
            "Ke": self.Ke,
            "loop": self.loop.as_dict(),
            "sampled": {
                "stable": self.stable,
                "kf_max": num(self.kf_max),
                "spectral_radius": num(self.spectral_radius),
                "least_damped_pole_rad_s": num(self.pole_rad_s),
                "least_damped_pole_damping": num(self.pole_damping),
            },
            "continuous": {
                "stable": self.stable_continuous,
                "kf_max": num(self.kf_max_continuous),
            },
            "reason": self.reason,
            "remedies": list(self.remedies),
            "window_rad_s": None if self.window is None else [num(w) for w in self.window],
            "proposal": self.proposal,
            "faster": None if self.faster is None else {k: num(b) for k, b in self.faster.items()},
        }


def _closed_poles(free, contact, KF, Ke, loop, axis):
    if loop.model == "rcid":
        from forceimpedance.analysis.rcid_axis import period_map
        from forceimpedance.plants.rcid.params import RCIDParams

        params = loop.rcid_params or RCIDParams()
        mat = period_map(free, contact, KF, Ke, params, loop.controller_dt, loop.inner_dt,
                         2 if free.n_axes == 1 else axis)  # fmt: skip
        return np.linalg.eigvals(mat)
    return discrete_loop(free, contact, KF, Ke, loop.controller_dt, loop.inner_dt,
                         loop.inner_loop, loop.delay, axis).poles()  # fmt: skip


def _faster_rates(loop: LoopModel) -> list[tuple[str, LoopModel]]:
    tc, ti = loop.controller_dt, loop.inner_dt
    out = []
    for c, i in ((tc / 2, min(ti, tc / 2)), (tc, ti / 2)):
        if (c, i) == (tc, ti) or min(c, i) < v.PERIOD_RANGE[0]:
            continue  # (a 1 MHz inner loop halved was refused as "inner_dt ... got 5e-07")
        faster = loop.with_rates(c, i)
        out.append((f"{_hz(c)} controller, {_hz(i)} inner loop", faster))
    return out


def stability_verdict(free: Impedance, contact: Impedance, KF: float, Ke: float,
                      loop: LoopModel | None = None, axis: int = 0,
                      remedies: bool = True) -> Verdict:  # fmt: skip
    """Judge the force loop of one axis at the real rates (and in continuous time).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    KF : float
        Force-loop integral gain [1/s], at least :data:`KF_MIN`.
    Ke : float
        Surface stiffness [N/m], > 0.
    loop : LoopModel, optional
        Rates and model (default: the 1-dof plant at 500 Hz / 1 kHz, ideal inner loop).
    axis : int
        Axis of the gain sets.
    remedies : bool
        When unstable, work out what to change (the window, a proposal, faster rates).

    Returns
    -------
    Verdict
        Both verdicts, and when unstable the reason and the remedies.

    Raises
    ------
    ParameterError
        If a value is out of range (KF below :data:`KF_MIN` included).

    Examples
    --------
    The issue's example: 5e6 N/m and KF = 50 1/s are stable in continuous time (eq. 16:
    62.2 1/s) but not at 500 Hz (35.9 1/s) nor at 1 kHz (48.2 1/s):

    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis.verdict import stability_verdict
    >>> imp = fi.paper_impedance(1)
    >>> vd = stability_verdict(imp, imp, 50.0, 5e6)
    >>> vd.stable, vd.stable_continuous, round(vd.kf_max, 1), round(vd.kf_max_continuous, 2)
    (False, True, 35.9, 62.16)
    >>> round(vd.faster["1 kHz controller, 1 kHz inner loop"], 1)
    48.2
    """
    loop = loop or LoopModel()
    KF = v.positive("KF", KF)
    if KF < KF_MIN:
        raise v.ParameterError(
            f"KF must be at least {KF_MIN:g} 1/s (a slower force loop's integrator pole rounds "
            f"onto the unit circle: no verdict can be told), got {KF!r}"
        )
    Ke = v.stiffness("Ke", Ke)
    bound = sampled_kf_max(free, contact, Ke, loop, axis)
    z = _closed_poles(free, contact, KF, Ke, loop, axis)
    radius = float(np.max(np.abs(z)))
    wn, zeta = least_damped(z, loop.controller_dt)
    inner = loop.inner_loop if loop.model == "gaa" else None
    cont = kf_max(free, contact, Ke, axis, inner)
    stable = radius < 1.0
    base = Verdict(KF, Ke, loop, bound, stable, radius, wn, zeta, cont, KF < cont)
    if stable or not remedies:
        return base
    reason = _reason(KF, Ke, bound, cont, loop.describe())
    fixes, window, prop, faster = _remedies(free, contact, KF, Ke, loop, axis, bound, inner)
    return Verdict(KF, Ke, loop, bound, stable, radius, wn, zeta, cont, KF < cont, reason,
                   tuple(fixes), window, prop.as_dict(), faster)  # fmt: skip


def _reason(KF: float, Ke: float, bound: float, cont: float, where: str) -> str:
    """Why the sampled loop is unstable: KF beyond its bound ``bound`` [1/s] (the
    continuous-time ``cont`` beside it), or no positive KF stable at all."""
    if bound > 0.0:
        return (
            f"KF = {KF:g} 1/s is beyond the sampled loop's bound {bound:.4g} 1/s at "
            f"Ke = {Ke:g} N/m ({where}); the continuous-time bound is {cont:.4g} 1/s"
        )
    return (
        f"no KF > 0 is stable at Ke = {Ke:g} N/m ({where}): the loop is unstable in "
        "contact even without the force loop"
    )


def _remedies(free, contact, KF, Ke, loop, axis, bound, inner):
    """What would make an unstable loop stable, one sentence each, in this order: a lower KF,
    faster rates, equal dynamics inside the stable window, the contact dynamics
    :func:`.design.design_contact` proposes; with the window, the proposal and the bounds
    at faster rates the sentences came from."""
    fixes = []
    if bound > 0.0:
        fixes.append(
            f"lower KF below {bound:.4g} 1/s ({bound / 2:.3g} 1/s with a gain margin of 2)"
        )
    faster, sentences = _at_faster_rates(free, contact, KF, Ke, loop, axis)
    fixes += sentences
    window, sentence = _window_fix(contact, Ke, loop, axis, inner)
    fixes.append(sentence)
    # fic design's own question and defaults (its grid over [Ke, 1.25 Ke]), so that
    # `fic design --ke-min Ke --ke-max Ke` prints the proposal this sentence gives
    prop = design_contact(free, contact, Ke, Ke, loop)
    fixes += _proposal_fix(prop, Ke)
    return fixes, window, prop, faster


def _at_faster_rates(free, contact, KF, Ke, loop, axis) -> tuple[dict, list[str]]:
    """The sampled bounds [1/s] at :func:`_faster_rates`, by label, and a sentence for each
    rate that has a stable KF (whether its bound is above KF or still below)."""
    faster = {}
    for label, fl in _faster_rates(loop):
        faster[label] = sampled_kf_max(free, contact, Ke, fl, axis)
    sentences = []
    for label, b in faster.items():
        if b > 0.0:
            verb = "above" if b > KF else "still below"
            sentences.append(f"at {label} the bound is {b:.4g} 1/s ({verb} KF = {KF:g} 1/s)")
    return faster, sentences


def _window_fix(contact, Ke, loop, axis, inner) -> tuple[tuple[float, float], str]:
    """The stable window [rad/s] of equal dynamics' natural frequency at this stiffness with
    the contact inertia and damping ratio (:func:`.design.stable_dynamics_window`), and the
    sentence saying it (or that there is none)."""
    mf = float(contact.M[axis if contact.n_axes > 1 else 0])
    zf = float(contact.damping_ratio()[axis if contact.n_axes > 1 else 0])
    wf = float(contact.natural_frequency()[axis if contact.n_axes > 1 else 0])
    window = stable_dynamics_window(mf, zf, Ke, Ke, loop.controller_dt, loop.inner_dt,
                                    inner, loop.delay, n_ke=1, n_w=31, model=loop.model,
                                    rcid_params=loop.rcid_params)  # fmt: skip
    if math.isfinite(window[0]):
        return window, (
            f"equal free-space and contact dynamics with M = {mf:g} kg and damping ratio "
            f"{zf:.3g} have some stable KF at this stiffness for a natural frequency in "
            f"[{window[0]:.4g}, {window[1]:.4g}] rad/s (the contact dynamics: {wf:.4g} rad/s)"
        )
    return window, (
        f"no natural frequency in 1..3000 rad/s of equal dynamics with M = {mf:g} kg and "
        f"damping ratio {zf:.3g} has a stable KF at this stiffness and these rates"
    )


def _proposal_fix(prop, Ke: float) -> list[str]:
    """The sentence for :func:`.design.design_contact`'s proposal ``prop`` at the stiffness
    ``Ke`` [N/m]: its contact dynamics and KF, naming the ``fic design`` command that prints
    them, or those at the faster rates it found (none when neither exists)."""
    if prop.feasible:
        c = prop.contact
        return [
            f"or contact dynamics Mf = {float(c.M[0]):.4g} kg, Bf = {float(c.B[0]):.4g} N s/m, "
            f"Kf = {float(c.K[0]):.4g} N/m with KF = {prop.design.KF:.3g} 1/s (fic design "
            f"--ke-min {Ke:g} --ke-max {Ke:g}, the same gains and rates)"
        ]
    if prop.alternative is not None:
        a = prop.alternative
        return [
            f"no contact dynamics tried has a stable KF at these rates; at "
            f"{a.loop.describe()}: Mf = {float(a.contact.M[0]):.4g} kg, "
            f"Bf = {float(a.contact.B[0]):.4g} N s/m, Kf = {float(a.contact.K[0]):.4g} N/m, "
            f"KF = {a.design.KF:.3g} 1/s"
        ]
    return []
