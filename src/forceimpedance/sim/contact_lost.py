"""Contact lost: the tool left the surface while the task meant contact, and stayed off.

The rule of the ``"lost"`` status, which :func:`forceimpedance.sim.contact_status.contact_status`
judges when it finds no oscillation, on its blocks of ``BLOCK_S``
(:mod:`forceimpedance.sim.contact_status`), from the recorded contact force, the force limit
``fd`` and the planned penetration of the reference.

The run is ``"lost"`` when the tool left the surface while the task meant contact and stayed
off: at least ``LOST_S`` of consecutive ``BLOCK_S`` blocks, each out of contact
(``|fe| < CONTACT_N``) at least ``LOST_SHARE`` of its samples (brief touches of a tool that
bounces off and flies for tenths of a second still count as off), after a contact that was
lost while contact was intended, and lasting until the intended contact ends (or the record
does) without the contact coming back (a block in contact more than ``1 - LOST_SHARE`` of
its intended samples ends the stretch as a return: after an impact above ``fd`` the force
loop may hold the tool off the surface for seconds while its integrator unwinds at about
``KF fd / Kf``, and then lands it; ``tests/test_properties.py``'s transients do). *Intended*
means, at every sample from the last contact to the end of the stretch, ``fd >= LOST_FD_N``
(a force limit that lets a contact force clearly above ``CONTACT_N`` through; ``fd``
missing or infinite: no limit, so no objection) and the reference inside the surface and
not withdrawing: ``depth > 0``, its planned penetration along the inward normal (1-dof:
``xd - xe``; RCID and arm: ``xd_z - surface_z``), and no more than ``LOST_RETREAT_M``
below its deepest since the last contact (a withdrawal lifts a force-limited tool off
while the reference is still deep: ``press_10mm_s`` carries 25 mm of the limit's offset
back out with it; a surface receding under the tool counts as a withdrawal too). The
force limit alone cannot tell a loss from a plan:
every shipped task keeps ``fd > 0`` while it withdraws the reference, and a surface that
drops away (``edge_gap``) takes the contact with it; the planned penetration can (a
retraction or an edge makes it negative), so it is an input (``depth``) and without it
contact lost is not judged. Reducing ``fd`` to zero, withdrawing the reference, an edge,
and the tool's slow way back to the surface after any of them (``fd`` returning from zero)
are therefore never flagged.

Why these numbers. ``LOST_S``, ``LOST_SHARE``: with KF 1e4-1e8 1/s at 2e6 N/m (the sampled
bound is 52 1/s) the demo's tool leaves the surface at the second press and touches it only
for 4-10 ms every 0.2-0.5 s (in contact 1-5 % of the time) while the reference is 0.3-3 mm
inside it; chatter is in contact about half the time (the RCID bounce at 13 Hz), so 90 %
off tells them apart; one second is twice the longest flight measured there (0.48 s).
``LOST_RETREAT_M``: a tenth of a millimetre, well below how far the shipped tasks'
references withdraw before a force-limited contact ends (0.5-25 mm).

Known limits: a contact planned so shallow that its force stays under ``CONTACT_N`` reads as
lost; a loss on a surface receding under the tool is not judged.
"""

from __future__ import annotations

import math

import numpy as np

CONTACT_N = 0.5  # N, a force below this is no contact (as studies.metrics.CONTACT_N)
LOST_FD_N = 2.0 * CONTACT_N  # N, fd at least this (with the reference inside): contact meant
LOST_SHARE = 0.9  # out of contact this share of a block's samples: the block lost contact
LOST_S = 1.0  # s, shortest stretch of blocks that lost contact that is judged
LOST_RETREAT_M = 1e-4  # m, the reference withdrawn this far since the last contact: not meant


def _lost(t, fe, fd, depth, n, amp) -> tuple[float, float, float, float] | None:
    """The first stretch of contact lost (see the module docstring) as (onset [s], duration
    [s], largest block amplitude [N], share of the time in contact [-]), or None; ``n``: the
    samples of a block, ``amp``: the block amplitudes [N]."""
    touch = np.abs(fe) >= CONTACT_N
    k = fe.size // n
    if k == 0 or not touch.any():
        return None
    first = int(np.argmax(touch))
    # the last contact at or before each sample (-1: none yet)
    last = np.maximum.accumulate(np.where(touch, np.arange(fe.size), -1))
    # the reference's deepest planned penetration since that contact: a running maximum
    # that restarts at every contact (each group's offset exceeds every earlier value)
    group = np.cumsum(touch)
    span = float(depth.max() - depth.min()) + 1.0
    deepest = np.maximum.accumulate(depth + span * group) - span * group
    intended = (depth > 0.0) & (depth >= deepest - LOST_RETREAT_M)
    if fd is not None:
        fd = np.asarray(fd, dtype=float)
        intended &= ~(fd < LOST_FD_N)  # nan-free; inf (no limit) counts as intended
    # samples since the last time contact was not intended (-1: always intended so far)
    unmeant = np.maximum.accumulate(np.where(intended, -1, np.arange(fe.size)))
    tb = touch[: k * n].reshape(k, n)
    ib = intended[: k * n].reshape(k, n)
    starts = np.arange(k) * n
    off = ((1.0 - tb.mean(axis=1)) >= LOST_SHARE) & ib.all(axis=1) & (starts > first)
    # the contact before the block was lost while contact was meant: intended throughout
    # from that last contact on
    off &= unmeant[starts] < last[starts]
    need = max(1, math.ceil(LOST_S / (n * float(t[1] - t[0])) - 1e-9))
    i = 0
    while i < k:
        if not off[i]:
            i += 1
            continue
        j = i
        while j < k and off[j]:  # each block intended throughout: no gap between
            j += 1
        if j - i >= need and not _returned(tb, ib, j):
            a, b = int(last[starts[i]]), min(j * n, fe.size) - 1
            return (float(t[a]), float(t[b] - t[a]), float(amp[i:j].max()),
                    float(touch[a + 1 : b + 1].mean()))  # fmt: skip
        i = j
    return None


def _returned(tb, ib, j) -> bool:
    """Whether the contact came back in block j, after a stretch of blocks that lost it:
    the block is in contact more than ``1 - LOST_SHARE`` of its intended samples before
    the intended contact ends (no block j: the record ended first)."""
    if j >= tb.shape[0]:
        return False
    stop = ib.shape[1] if ib[j].all() else int(np.argmin(ib[j]))  # intent ends there
    span = tb[j][:stop]
    return span.size > 0 and span.mean() > 1.0 - LOST_SHARE
