"""Is the recorded contact stable? A detector of sustained force oscillations, growth and
contact lost.

Computed after a run from the recorded contact force (and, for contact lost, the planned
penetration of the reference) alone, never inside the loop. The
force is cut into blocks of ``BLOCK_S``; in each block its oscillation amplitude is the RMS
about the block's own straight line (a least-squares fit, so a ramp of the force or of
``fd`` is not an oscillation). A block *oscillates* when that amplitude exceeds
``REL_THRESHOLD`` of the block's force scale (the force limit ``fd`` there when finite, else
the mean force) plus ``ABS_THRESHOLD_N``. A stretch of consecutive oscillating blocks lasting
at least ``SUSTAIN_S`` is then classified by how its amplitude evolves (median of its second
half over the median of its first half, ``g``):

- a decaying transient (an impact ringing down, a step of ``fd``, a lightly damped stable
  loop near its bound, a light tool's bounce dying out): ok. Decaying is any of
  ``g < DECAY_RATIO``; the amplitude fell from block to block at least ``TREND_SHARE`` of
  the time (however slowly); or its *envelope* falls: the median of the slopes of
  log amplitude between every pair of blocks (the Theil-Sen line, which one outlying block
  such as an impact does not tilt) gives a ratio per second of at most ``DECAY_PER_S``, and
  the fall is significant: the Mann-Kendall statistic of the block amplitudes (the count
  of pairs that fall minus those that rise) is below zero by at least ``DECAY_Z`` of its
  standard deviation under no trend (one-sided 5 %). The envelope is fitted on the
  ``BLOCK_S`` amplitudes at both scales (more points than the slow scale's blocks), over
  at least ``FIT_MIN_BLOCKS`` of them (a sustained bounce cut by a planned retraction,
  three level blocks and the drop, is not a decay: ``edge_gap`` with the parallel
  baseline);
- the stretch reaches the end of the record, its amplitude rose from block to block at
  least ``TREND_SHARE`` of the time and ended ``GROWTH_RATIO`` times where it started:
  ``"diverging"`` (an exponential growth still on when the run ended);
- a stretch is cut in two (two excitations, each judged on its own: an impact, then a
  re-contact after a gap) where its amplitude falls below ``SPLIT_RATIO`` of its peak so
  far and the next block rises to ``SPLIT_RISE`` times it, or where a block jumps to
  ``JUMP_RATIO`` times the one before it after that one had fallen below ``JUMP_FLOOR`` of
  the peak so far (a ring-down struck anew before it had died out);
- otherwise a sustained oscillation: ``"chatter"`` when the contact is lost (force below
  ``CONTACT_N``) in at least half of its blocks (the tool bounces on the surface), else
  ``"limit_cycle"`` (it oscillates in contact).

An oscillation still below the threshold is ``"diverging"`` too when, over at least the
last ``QUIET_GROWTH_S`` of the record, it swings in every block, above ``QUIET_FLOOR_N``,
and its amplitude rises block after block (``TREND_SHARE``) by ``GROWTH_RATIO`` or more (a
loop just past its bound, growing slowly: caught before it is large).

Contact lost. When no oscillation is found, the run is ``"lost"`` when the tool left the
surface while the task meant contact and stayed off, judged from the force, ``fd`` and the
planned penetration of the reference (``depth``; without it, not judged): the rule and its
numbers are in :mod:`forceimpedance.sim.contact_lost`.

Why these numbers. ``REL_THRESHOLD`` and ``ABS_THRESHOLD_N`` are the force cap's own
tolerance (5 % of fd plus 1 N, ten times the force sensor's 0.1 N noise). Measured: the
paper's cases in steady contact oscillate by 0.1-0.5 N a block (RCID, noise and quantisation
on); their transients (first contact, the hump, the steps of fd) reach 3.7 N (case 1) and
8.4 N (case 2) in a 0.25 s block, 5.0 N and 13.1 N in a 0.5 s one, for a block or two; the
1-dof suite's impacts up to 141 N for a block or two (they settle, and a settling bows
rather than swings); the unstable runs named in issue 14 oscillate by 45-700 N for seconds.
``BLOCK_S`` holds three periods of the RCID bouncing at 13 Hz (KF 5x its axis bound) and
over ten of the fast sampled-loop oscillations (50-250 Hz). ``SUSTAIN_S``
and ``DECAY_RATIO``: the least damped stable contact of the design table (``docs/
stability.md``: damping 0.01 at 227 rad/s, KF at the designed gain) halves its amplitude every
0.3 s, so over one second its second-half median is under a third of the first's; a
loop at 0.95 of its bound (``tests/test_rcid_stability.py``: x0.7 per second) decays
block after block; a limit cycle keeps its amplitude (g near 1), its block amplitudes
rising and falling about it. ``DECAY_PER_S``: a bounce whose block amplitudes scatter
(the impacts fall unevenly into the blocks) and that decays by x0.6 a second is not
monotone, and over a 2 s stretch its halves' medians, a second apart, differ by x0.6
only (not below ``DECAY_RATIO``), yet it is stable; 0.8 a second (a time constant of
4.5 s) leaves it a margin and stays clear of the slowest loss of amplitude a sustained
oscillation shows (the RCID loop at 1.05 of its bound *grows* 4 % a second; a limit
cycle's envelope has no trend, and the significance test keeps its scatter from passing
as a decay). ``JUMP_RATIO`` and
``JUMP_FLOOR``: a light tool (20 kg, 7.5e6 N/m, found by the ``thorough`` hypothesis
profile of ``tests/test_properties.py``) rings down from its impact to 0.21-0.23 of its
peak in 0.5-0.75 s, just above ``SPLIT_RATIO``, when the re-contact after the gap strikes
it anew (x9.5 and x12.8 in one block); a sustained oscillation's block amplitudes vary by
well under x2 from block to block (the demo's chatter at KF 1e3 1/s: at most x1.6), and a
growth without a fall before it is never cut. ``SPLIT_RISE``: a decaying bounce's block
amplitudes rise by up to x1.45 from one block to the next (the scatter of its impacts),
which cut its tail off, to be judged alone, when any rise counted. The oscillation
rule runs at two scales, ``SCALES``: 0.25 s blocks over 1 s, and 0.5 s blocks over 1.5 s
for a slow bouncing (4-8 Hz: the 1-dof demo with KF at 2.3-20 times its bound), which
counts only where every 0.25 s block of it is above the threshold too and never below
``SLOW_KEEP`` of the 0.25 s peak before it (two impacts of a light tool that each ring
down, close together, are not one oscillation: ``tests/test_properties.py``'s transients);
the worse finding counts.
Known limits: oscillations slower than about 4 Hz (under two periods in a 0.5 s block)
and runs shorter than ``SUSTAIN_S`` are not judged (status ok); a decay slower than
``DECAY_PER_S`` whose block amplitudes are not monotone counts as sustained, and so may a
fast one that stays above the threshold for fewer than ``FIT_MIN_BLOCKS`` blocks, where
only the halves and the trend judge it (a 60 Hz ring from 21 N RMS decaying by x0.3 a
second, its amplitude wobbling by 25 %: a limit cycle for 2 of 8 wobbles, before and
after the envelope fit).

Every status but ``"ok"`` is a failure: :func:`warn_if_unstable` warns
(:class:`~forceimpedance.errors.UnstableContactWarning`), ``fic`` exits 3, sweeps count
the point unstable. ``"lost"`` is one too: the tool thrown off the surface by a gain far
past its bound, which a planned withdrawal, a force limit set to zero or an edge never
produce.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from forceimpedance._validate import user_stacklevel
from forceimpedance.errors import ParameterError, UnstableContactWarning
from forceimpedance.sim.contact_lost import (  # noqa: F401 - importable from here as before
    CONTACT_N,
    LOST_FD_N,
    LOST_RETREAT_M,
    LOST_S,
    LOST_SHARE,
    _lost,
)

STATUSES = ("ok", "chatter", "limit_cycle", "diverging", "lost")
BLOCK_S = 0.25  # s, block over which the oscillation amplitude is measured
SUSTAIN_S = 1.0  # s, shortest oscillating stretch that is judged
# (blocks of BLOCK_S, sustain [s]): the fast scale, and a slow one for bouncing at 4-8 Hz
SCALES = ((1, SUSTAIN_S), (2, 1.5 * SUSTAIN_S))
SLOW_KEEP = 0.35  # at the slow scale, the fine amplitude never below this share of its peak
REL_THRESHOLD = 0.05  # of fd (or of the mean force), as the cap's tolerance
ABS_THRESHOLD_N = 1.0  # N, ten times the force sensor's noise
DECAY_RATIO = 0.5  # second-half / first-half amplitude below this: decaying transient
GROWTH_RATIO = 1.5  # last / first amplitude of a stretch at the end of the record ...
SPLIT_RATIO = 0.2  # an amplitude below this share of the stretch's peak that rises again
# (by SPLIT_RISE or more) ends the stretch there (the force rang down, and something
# excited it anew)
SPLIT_RISE = 2.0  # the rise that counts: the next block at least this many times the low one
JUMP_RATIO = 3.0  # a block this many times the one before it starts a new stretch ...
JUMP_FLOOR = 0.5  # ... when that one had fallen below this share of the peak so far
DECAY_PER_S = 0.8  # Theil-Sen envelope ratio per second at most this: decaying ...
DECAY_Z = 1.645  # ... when its Mann-Kendall fall is this many sigma (one-sided 5 %)
FIT_MIN_BLOCKS = 5  # fewest blocks the envelope is fitted on
TREND_SHARE = 0.8  # falling (or rising) from block to block this often: a monotone trend
TREND_TOL = 0.01  # a block counts as rising (falling) when 1 % above (below) the one before
QUIET_GROWTH_S = 2.0  # s, shortest growth below the threshold that is judged ...
QUIET_FLOOR_N = 0.1  # N, ... from at least the force sensor's noise
MIN_SWINGS = 4  # swings of the force about its trend in a block: two periods


@dataclass(frozen=True)
class ContactStatus:
    """What the detector found in one run's contact force.

    Parameters
    ----------
    status : str
        One of :data:`STATUSES`: ``"ok"``, ``"chatter"`` (sustained oscillation with
        repeated contact loss), ``"limit_cycle"`` (sustained oscillation in contact),
        ``"diverging"`` (an oscillation still growing at the end of the run), ``"lost"``
        (the tool left the surface while the task meant contact and stayed off). A
        decaying oscillation is ``"ok"``.
    onset_s : float or None
        Start of the worst oscillating stretch [s] (lost: the last contact before it; None
        when ok).
    duration_s : float
        Its length [s] (lost: from the last contact to the end of the stretch; 0 when ok).
    amplitude_N : float
        Largest block amplitude in it (RMS about the block's straight line) [N]; when ok,
        the largest block amplitude of the whole run.
    threshold_N : float
        The threshold that amplitude was compared with, in the same block [N] (lost: the
        contact threshold ``CONTACT_N`` the force stayed below).
    growth : float or None
        Median amplitude of the stretch's second half over its first half [-] (None when
        lost).
    contact_share : float or None
        Lost: the share of the stretch's time in contact [-]; None otherwise.
    """

    status: str
    onset_s: float | None = None
    duration_s: float = 0.0
    amplitude_N: float = 0.0
    threshold_N: float = 0.0
    growth: float | None = None
    contact_share: float | None = None

    @property
    def ok(self) -> bool:
        """True when no sustained oscillation, growth or contact lost was found (a decaying
        oscillation is ok)."""
        return self.status == "ok"

    def describe(self) -> str:
        """One line for a warning or a log: the status, when, how large.

        Returns
        -------
        str
        """
        if self.ok:
            return f"contact ok (largest force oscillation {self.amplitude_N:.3g} N RMS)"
        if self.status == "lost":
            return (
                f"contact lost: the tool left the surface while the task meant contact "
                f"(fd >= {LOST_FD_N:g} N, reference inside the surface), from t="
                f"{self.onset_s:.3g} s for {self.duration_s:.3g} s, in contact "
                f"{100.0 * self.contact_share:.2g} % of that time (force oscillation up to "
                f"{self.amplitude_N:.3g} N RMS)"
            )
        what = {
            "chatter": "the tool bounces on the surface (contact lost and regained)",
            "limit_cycle": "a sustained force oscillation in contact (limit cycle)",
            "diverging": "a force oscillation still growing at the end of the run",
        }[self.status]
        return (
            f"contact {self.status}: {what}, from t={self.onset_s:.3g} s for "
            f"{self.duration_s:.3g} s, up to {self.amplitude_N:.3g} N RMS (threshold "
            f"{self.threshold_N:.3g} N, growth x{self.growth:.2g})"
        )


def _block_residuals(f: np.ndarray, n: int) -> np.ndarray:
    """Each block of ``n`` samples minus its least-squares straight line, (blocks, n)."""
    k = f.size // n
    y = f[: k * n].reshape(k, n)
    x = np.arange(n) - 0.5 * (n - 1)
    slope = (y @ x) / float(x @ x)
    return y - y.mean(axis=1, keepdims=True) - slope[:, None] * x[None, :]


def _swings(res: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Per block, the number of swings of the residual from beyond +h to beyond -h or back
    (a hysteresis of h per block, so that noise about zero is not counted)."""
    level = np.where(res > h[:, None], 1, np.where(res < -h[:, None], -1, 0))
    out = np.zeros(res.shape[0], dtype=int)
    for b in range(res.shape[0]):
        row = level[b][level[b] != 0]
        out[b] = int(np.count_nonzero(row[1:] != row[:-1])) if row.size else 0
    return out


def oscillation_amplitudes(
    t: np.ndarray, fe: np.ndarray, block: float = BLOCK_S
) -> tuple[np.ndarray, np.ndarray]:
    """The force's oscillation amplitude block by block (the detector's measure).

    Parameters
    ----------
    t : np.ndarray
        Sample instants [s], evenly spaced (at least two).
    fe : np.ndarray
        Contact force [N].
    block : float
        Block length [s] (default :data:`BLOCK_S`); a trailing partial block is dropped.

    Returns
    -------
    start : np.ndarray
        Start of each block [s].
    amplitude : np.ndarray
        RMS of the force about the block's least-squares straight line [N].
    """
    t = np.asarray(t, dtype=float)
    fe = np.asarray(fe, dtype=float)
    n = max(4, int(round(block / float(t[1] - t[0]))))
    res = _block_residuals(fe, n)
    return t[: res.shape[0] * n : n], np.sqrt(np.mean(res**2, axis=1))


def envelope_decays(amplitude: np.ndarray, block: float = BLOCK_S) -> bool:
    """Whether block amplitudes fall as a decaying envelope (the detector's fit rule).

    The Theil-Sen slope of log amplitude against time (the median of the slopes between
    every pair of blocks) gives a ratio per second of at most :data:`DECAY_PER_S`, and the
    Mann-Kendall statistic (pairs that rise minus pairs that fall) is at least
    :data:`DECAY_Z` standard deviations below zero (one-sided 5 %, normal approximation
    with a continuity correction). At least :data:`FIT_MIN_BLOCKS` blocks: then one
    outlying block at either end (an impact first, the drop of a planned retraction last)
    moves fewer than half of the pairwise slopes, so not their median.

    Parameters
    ----------
    amplitude : np.ndarray
        Consecutive block amplitudes [N], all > 0 (at least :data:`FIT_MIN_BLOCKS`, else
        False).
    block : float
        Block length [s].

    Returns
    -------
    bool
        True for a significant decay of at least ``1 - DECAY_PER_S`` a second.

    Examples
    --------
    >>> import numpy as np
    >>> from forceimpedance.sim.contact_status import envelope_decays
    >>> envelope_decays(10.0 * 0.6 ** (0.25 * np.arange(8)) * [1, 1.2, 0.9, 1.1, 1, 0.8, 1.2, 1])
    True
    >>> envelope_decays(10.0 * np.array([1, 1.2, 0.9, 1.1, 1, 0.8, 1.2, 1]))
    False
    """
    a = np.asarray(amplitude, dtype=float)
    m = a.size
    if m < FIT_MIN_BLOCKS or not np.all(a > 0.0):
        return False
    y = np.log(a)
    iu, ju = np.triu_indices(m, 1)
    slope = float(np.median((y[ju] - y[iu]) / ((ju - iu) * block)))  # [1/s]
    s = float(np.sum(np.sign(y[ju] - y[iu])))
    sd = math.sqrt(m * (m - 1) * (2 * m + 5) / 18.0)
    return math.exp(slope) <= DECAY_PER_S and (s + 1.0) / sd <= -DECAY_Z


def _classify(amp, lost, i, j, k, envelope) -> str | None:
    """The status of the oscillating stretch of blocks i..j-1 (k blocks in all), or None
    for a decaying transient. ``envelope``: (amplitudes, block [s]) of the stretch at the
    fine scale, for the envelope fit."""
    seg = amp[i:j]
    half = (j - i) // 2
    steps = j - i - 1
    falling = np.count_nonzero(seg[1:] < (1.0 - TREND_TOL) * seg[:-1]) >= TREND_SHARE * steps
    if falling or np.median(seg[-half:]) < DECAY_RATIO * np.median(seg[:half]):
        return None
    if envelope_decays(*envelope):
        return None
    rising = np.count_nonzero(seg[1:] > (1.0 + TREND_TOL) * seg[:-1]) >= TREND_SHARE * steps
    if j == k and rising and seg[-1] >= GROWTH_RATIO * seg[0]:
        return "diverging"
    if np.count_nonzero(lost[i:j]) >= 0.5 * (j - i):
        return "chatter"
    return "limit_cycle"


def contact_status(t: np.ndarray, fe: np.ndarray, fd: np.ndarray | None = None,
                   depth: np.ndarray | None = None) -> ContactStatus:  # fmt: skip
    """Classify a run's contact force (see the module docstring for the rule).

    Parameters
    ----------
    t : np.ndarray
        Sample instants [s], evenly spaced.
    fe : np.ndarray
        Contact force along the force-controlled axis [N].
    fd : np.ndarray, optional
        Force limit (or desired force) at the same instants [N]; ``inf`` or missing: the
        mean force sets the scale.
    depth : np.ndarray, optional
        Planned penetration of the reference into the surface at the same instants [m]
        (the reference minus the surface position along the inward normal; > 0: the
        reference is inside the surface). Needed to judge contact lost (``"lost"``);
        without it that is not judged.

    Returns
    -------
    ContactStatus

    Raises
    ------
    ParameterError
        If ``fe``, ``fd`` or ``depth`` has not one value per sample of ``t``.

    Examples
    --------
    >>> import numpy as np
    >>> from forceimpedance.sim.contact_status import contact_status
    >>> t = np.arange(0.0, 3.0, 1e-3)
    >>> contact_status(t, 50.0 + 0.1 * np.sin(2 * np.pi * 40 * t), np.full(t.size, 100.0)).status
    'ok'
    >>> bounce = np.maximum(0.0, 120.0 * np.sin(2 * np.pi * 13 * t))  # 0 to 120 N at 13 Hz
    >>> contact_status(t, bounce, np.full(t.size, 100.0)).status
    'chatter'
    >>> off = np.where(t < 1.0, 50.0, 0.0)  # in contact, then off with the reference inside
    >>> contact_status(t, off, np.full(t.size, 100.0), np.full(t.size, 1e-3)).status
    'lost'
    >>> contact_status(t, off, np.full(t.size, 100.0), np.where(t < 1.0, 1e-3, -1e-3)).status
    'ok'
    """
    t = np.asarray(t, dtype=float)
    fe = np.asarray(fe, dtype=float)
    for name, sig in (("fe", fe), ("fd", fd), ("depth", depth)):
        if sig is not None and np.shape(sig)[:1] != t.shape[:1]:
            raise ParameterError(
                f"{name} must have one value per sample of t ({t.shape[0]}), got shape "
                f"{np.shape(sig)}"
            )
    if t.size < 2:
        return ContactStatus("ok")
    dt = float(t[1] - t[0])
    n = max(4, int(round(BLOCK_S / dt)))
    fine, fine_amp, above = _judge(t, fe, fd, n, SUSTAIN_S, None)
    found = [fine]
    for factor, sustain in SCALES[1:]:
        # a slow oscillation is sustained only if it never dies down in between: every
        # fine block of it above its threshold and above SLOW_KEEP of the fine peak before
        # it (two impacts of a light tool that each ring down are two transients)
        k = above.size // factor
        keep = (above[: k * factor].reshape(k, factor).all(axis=1), fine_amp, factor)
        found.append(_judge(t, fe, fd, factor * n, sustain, keep)[0])
    bad = [f for f in found if not f.ok]
    if bad:
        return max(bad, key=lambda f: f.amplitude_N)
    if depth is not None:
        gone = _lost(t, fe, fd, np.asarray(depth, dtype=float), n, fine_amp)
        if gone is not None:
            onset, duration, amplitude, share = gone
            return ContactStatus("lost", onset, duration, amplitude, CONTACT_N, None, share)
    return max(found, key=lambda f: f.amplitude_N)


def _judge(t, fe, fd, n, sustain, continuous) -> tuple[ContactStatus, np.ndarray, np.ndarray]:
    """The status with blocks of ``n`` samples, stretches of ``sustain`` [s] or more, and
    the block amplitudes and whether each is above its threshold. ``continuous`` ((per
    block mask, fine amplitudes, fine blocks per block) at the slow scale, or
    None at the fine scale, which alone also looks for a quiet growth) must hold in every
    block of a stretch."""
    dt = float(t[1] - t[0])
    k = fe.size // n
    if k == 0:
        return ContactStatus("ok"), np.zeros(0), np.zeros(0, dtype=bool)
    res = _block_residuals(fe, n)
    amp = np.sqrt(np.mean(res**2, axis=1))
    fb = fe[: k * n].reshape(k, n)
    scale = np.abs(fb.mean(axis=1))
    if fd is not None:
        fdb = np.asarray(fd, dtype=float)[: k * n].reshape(k, n)
        finite = np.isfinite(fdb).all(axis=1)
        scale = np.where(finite, np.median(np.where(np.isfinite(fdb), fdb, 0.0), axis=1), scale)
    thr = REL_THRESHOLD * scale + ABS_THRESHOLD_N
    # an oscillation swings both ways at least MIN_SWINGS times a block (two periods); a
    # smooth transient (an exponential settling, a kink at contact) bows once or twice
    osc = (amp > thr) & (_swings(res, 0.5 * thr) >= MIN_SWINGS)
    if continuous is not None:
        osc &= continuous[0][:k]
    lost = (np.abs(fb) < CONTACT_N).any(axis=1)
    need = max(1, math.ceil(sustain / (n * dt) - 1e-9))
    worst = None
    i = 0
    while i < k:
        if not osc[i]:
            i += 1
            continue
        j = i
        peak = 0.0
        while j < k and osc[j]:
            if j > i and amp[j] >= JUMP_RATIO * amp[j - 1] and amp[j - 1] < JUMP_FLOOR * peak:
                break  # rang down and struck anew: block j starts the next stretch
            if amp[j] < SPLIT_RATIO * peak and j + 1 < k and amp[j + 1] >= SPLIT_RISE * amp[j]:
                j += 1  # died down and rose again: a new excitation, judged apart
                break
            peak = max(peak, amp[j])
            j += 1
        if continuous is None:
            envelope = (amp[i:j], n * dt)
        else:
            _, fine_amp, f = continuous
            envelope = (fine_amp[i * f : j * f], n * dt / f)
        status = _classify(amp, lost, i, j, k, envelope) if j - i >= need else None
        if status is not None and continuous is not None:
            seg = fine_amp[i * f : j * f]
            if np.any(seg[1:] < SLOW_KEEP * np.maximum.accumulate(seg)[:-1]):
                status = None
        if status is not None:
            seg = amp[i:j]
            half = (j - i) // 2
            m = i + int(np.argmax(seg))
            growth = float(np.median(seg[-half:]) / np.median(seg[:half]))
            found = ContactStatus(status, float(t[i * n]), float((j - i) * n * dt),
                                  float(amp[m]), float(thr[m]), growth)  # fmt: skip
            if worst is None or found.amplitude_N > worst.amplitude_N:
                worst = found
        i = j
    above = amp > thr
    if worst is not None:
        return worst, amp, above
    grows = _quiet_growth(amp, res, k, n * dt) if continuous is None else None
    if grows is not None:
        i, g = grows
        return ContactStatus("diverging", float(t[i * n]), float((k - i) * n * dt),
                             float(amp[-1]), float(thr[-1]), g), amp, above  # fmt: skip
    m = int(np.argmax(amp))
    ok = ContactStatus("ok", amplitude_N=float(amp[m]), threshold_N=float(thr[m]))
    return ok, amp, above


def _quiet_growth(amp, res, k, block):
    """(first block, growth) of an oscillation still below the threshold that grows to the
    end of the record (see the module docstring), or None."""
    swinging = (_swings(res, 0.5 * amp) >= MIN_SWINGS) & (amp > QUIET_FLOOR_N)
    i = k
    while i > 0 and swinging[i - 1]:
        i -= 1
    need = math.ceil(QUIET_GROWTH_S / block - 1e-9)
    if k - i < need:
        return None
    seg = amp[i:]
    rises = np.count_nonzero(seg[1:] > (1.0 + TREND_TOL) * seg[:-1])
    rising = rises >= TREND_SHARE * (seg.size - 1)
    if rising and seg[-1] >= GROWTH_RATIO * seg[0]:
        return i, float(seg[-1] / seg[0])
    return None


def warn_if_unstable(status: ContactStatus, label: str = "the run",
                     stacklevel: int | None = None) -> bool:  # fmt: skip
    """Warn (:class:`~forceimpedance.errors.UnstableContactWarning`) when ``status`` is not ok.

    Parameters
    ----------
    status : ContactStatus
        A run's status.
    label : str
        The run, for the message.
    stacklevel : int, optional
        As in :func:`warnings.warn`, counted from the caller of this function; default:
        the first line outside forceimpedance (the user's call of the simulation).

    Returns
    -------
    bool
        True when the status is ok (nothing was warned).
    """
    if status.ok:
        return True
    level = user_stacklevel() if stacklevel is None else stacklevel + 1
    warnings.warn(f"{label}: {status.describe()}", UnstableContactWarning, stacklevel=level)
    return False
