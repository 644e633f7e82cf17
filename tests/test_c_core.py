"""The laws' C99 core (``c/``) against the compiled kernels, bit for bit.

The CMake project is configured and built once per session (its plain and its
``-fsanitize=address,undefined`` variants) and its ctest tests run; the test library
(``c/tests/fic_testing.c``: the core, a batch loop) is loaded with cffi in ABI mode, its
declarations taken from the headers themselves (preprocessed by gcc). For every ported law,
random runs (gains anywhere in the law's validated ranges, 1 to 6 axes, NaN, infinite, huge
and negative inputs, stale, saturated and out-of-range health words, resets) and the
recorded controller inputs of the paper's two RCID cases are stepped by the C core (a loop
in C) and by :func:`forceimpedance.kernels.controller.controller_step` (a compiled loop);
every output and every state field after every step must have the same float64 bits.

A new law's C twin is one entry of :data:`LAWS` (its random controller) besides its source
file, its header and its line in the C law table.
"""

from __future__ import annotations

import functools
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import forceimpedance.laws as laws
from forceimpedance.controllers.gains import (
    FORCE_LOOP_K_MIN,
    GAIN_RANGES,
    KF_MAX,
    ContactSwitch,
    ForcePI,
    Impedance,
    axis_kind,
)
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import (
    F_ACT_SAT,
    F_DROPOUT,
    F_FORCE_SAT,
    F_INVALID,
    F_STALE,
    controller_step,
)
from forceimpedance.kernels.jit import kernel
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.laws.adaptive import AdaptiveForceImpedanceController
from forceimpedance.laws.force_impedance import (
    ForceImpedanceController,
    NewImpedanceController,
)
from forceimpedance.laws.force_tracking import ForceTrackingImpedanceController
from forceimpedance.laws.hybrid import HybridController
from forceimpedance.laws.impedance import ImpedanceController
from forceimpedance.laws.parallel import ParallelController

C_DIR = Path(__file__).resolve().parents[1] / "c"
#: Random steps per law (at least).
STEPS_PER_LAW = 100_000
#: The adaptive law's random runs take each branch of its estimate and integrators at least
#: this often (axis steps; see _estimator_branches); measured over the 101769 steps: 54126
#: accepted, 83046 dead zone, 23441 sign gate, 5907 innovation gate, 25912 projected, 18093
#: floor, 25500 limit feed-forward, 917 surface feed-forward, 81493 known, 5788 losses.
ADAPTIVE_BRANCHES_AT_LEAST = {"accepted": 5000, "dead_zone": 5000, "sign_gate": 2000,
                              "innovation_gate": 500, "projected": 2000, "floor": 1000,
                              "limit_ff": 2000, "surface_ff": 100, "known": 5000,
                              "contact_loss": 500}  # fmt: skip
#: The ZOH coefficients of the C init and of scipy's expm (the Python pack), dimensionless
#: (see _dimensionless), over gains of practical controllers (natural frequency 1..1000
#: rad/s, damping ratio 0.1..10, period 0.1..10 ms, inertia 0.1..1000): measured 1.0e-14
#: over 20000 random gain sets, 1.9e-15 over this test's.
ZOH_PRACTICAL_BOUND = 1e-13
#: C's ZOH against an exact (50-digit) reference anywhere in the validated ranges: the
#: largest dimensionless error relative to the largest dimensionless coefficient, in units of
#: eps * max(1, nu)^2, nu = max(w T, Bf T / Mf) (the phase w T of a lightly damped axis is
#: known to eps w T, and the squarings double its error each): measured 1.8 over 5000
#: random gain sets, 1.4 over this test's 600 (scipy's expm: 30).
ZOH_REFERENCE_BOUND = 4.0


def _run(cmd, cwd=None):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True)
    assert proc.returncode == 0, (
        f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n"
        f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    )
    return proc.stdout


@pytest.fixture(scope="session")
def c_build(tmp_path_factory):
    """The C project built (plain and sanitizer variants) and its ctest run: (build dir,
    ctest's output). Fails, does not skip, without the tools (CI has them)."""
    for tool in ("cmake", "ctest", "gcc", "g++"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} not found: the C core's tests need cmake, gcc and g++")
    build = tmp_path_factory.mktemp("c_core")
    generator = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run(["cmake", "-S", C_DIR, "-B", build, *generator, "-DCMAKE_BUILD_TYPE=Release",
          "-DCMAKE_C_COMPILER=gcc", "-DCMAKE_CXX_COMPILER=g++"])  # fmt: skip
    _run(["cmake", "--build", build, "-j", "2"])
    return build, _run(["ctest", "--output-on-failure"], cwd=build)


@pytest.fixture(scope="session")
def clib(c_build):
    """(ffi, lib) of the test library, declared from the public headers."""
    import cffi

    build, _ = c_build
    header = _run(["gcc", "-E", "-P", f"-I{C_DIR / 'include'}",
                   C_DIR / "include/forceimpedance/forceimpedance.h",
                   C_DIR / "tests/fic_testing.h"])  # fmt: skip
    ffi = cffi.FFI()
    ffi.cdef(header)
    return ffi, ffi.dlopen(str(build / "libfic_testing.so"))


# -- random controllers of every law -------------------------------------------------------


def _loguniform(rng, low, high):
    return float(10.0 ** rng.uniform(math.log10(low), math.log10(high)))


def _gains(rng, n, force_loop):
    """An Impedance on ``n`` axes inside GAIN_RANGES: mostly a physical controller (a
    natural frequency and a damping ratio), else anywhere in the ranges; zero stiffness
    on some axes without a force loop (``force_loop[i]`` False)."""
    m_, b_, k_ = [], [], []
    for i in range(n):
        r = GAIN_RANGES[axis_kind(i)]
        lever = 1.0 if i < 3 else 1e-2
        if rng.random() < 0.6:
            m = _loguniform(rng, 0.1, 1e3) * lever
            w, z = _loguniform(rng, 1.0, 300.0), _loguniform(rng, 0.1, 5.0)
            k, b = m * w * w, 2.0 * z * w * m
        else:
            m = _loguniform(rng, *r["M"][:2])
            b = _loguniform(rng, 1e-6, r["B"][1])
            k = _loguniform(rng, 1e-3, r["K"][1])
        if not force_loop[i] and rng.random() < 0.3:
            k = 0.0
        m_.append(min(max(m, r["M"][0]), r["M"][1]))
        b_.append(min(b, r["B"][1]))
        k_.append(min(max(k, FORCE_LOOP_K_MIN if force_loop[i] else 0.0), r["K"][1]))
    return Impedance(m_, b_, k_)


def _period(rng):
    return _loguniform(rng, 1e-4, 1e-2) if rng.random() < 0.8 else _loguniform(rng, 1e-6, 1.0)


def _force_loop(rng, n):
    """KF per axis: mostly tens of 1/s, sometimes up to KF_MAX, 0 on some axes (and the
    pull factor alpha)."""
    kf = [0.0 if rng.random() < 0.2 else (_loguniform(rng, 1.0, 300.0) if rng.random() < 0.9
          else _loguniform(rng, 1.0, KF_MAX)) for _ in range(n)]  # fmt: skip
    return kf, [float(rng.uniform(0.0, 1.0)) for _ in range(n)]


def _draw_force_impedance(rng, n):
    kf, alpha = _force_loop(rng, n)
    if rng.random() < 0.15:  # the new impedance structure: no force loop
        kf = [0.0] * n
    on = [k > 0.0 for k in kf]
    free = _gains(rng, n, on)
    contact = free if rng.random() < 0.3 else _gains(rng, n, on)
    if not any(on):
        return NewImpedanceController(_period(rng), free, contact)
    return ForceImpedanceController(_period(rng), free, contact, KF=kf, alpha=alpha,
                                    max_age=int(rng.integers(0, 9)))  # fmt: skip


def _draw_impedance(rng, n):
    kf, alpha = _force_loop(rng, n)
    if rng.random() < 0.4 or not any(k > 0.0 for k in kf):
        return ImpedanceController(_period(rng), _gains(rng, n, [False] * n))
    imp = _gains(rng, n, [k > 0.0 for k in kf])  # Fig. 5: the force loop through Kd
    return ForceImpedanceController(_period(rng), imp, imp, KF=kf, alpha=alpha, form="fig5",
                                    max_age=int(rng.integers(0, 9)))  # fmt: skip


def _baseline(cls):
    def draw(rng, n):
        kp = [0.0 if rng.random() < 0.3 else _loguniform(rng, 1e-2, 10.0) for _ in range(n)]
        ki = [0.0 if rng.random() < 0.2 else _loguniform(rng, 1e-1, 300.0) for _ in range(n)]
        f_on = _loguniform(rng, 0.5, 50.0)
        switch = ContactSwitch(f_on=f_on, f_off=f_on * float(rng.uniform(0.05, 0.95)),
                               release=_loguniform(rng, 1e-5, 1e-2))  # fmt: skip
        axes = [bool(rng.random() < 0.8) for _ in range(n)]
        return cls(_period(rng), _gains(rng, n, [False] * n), force=ForcePI(kp=kp, ki=ki),
                   force_axes=axes, switch=switch)  # fmt: skip

    return draw


def _adaptation(rng, noise=None):
    """A StiffnessAdaptation anywhere in its validated ranges (mostly near its defaults)."""
    near = rng.random() < 0.6
    ke_min = _loguniform(rng, 10.0, 1e4) if near else _loguniform(rng, 1.0, 1e11)
    ke_max = ke_min * (_loguniform(rng, 1e2, 1e6) if near else _loguniform(rng, 1.001, 1e8))
    return StiffnessAdaptation(
        bandwidth=_loguniform(rng, 3.0, 100.0) if near else _loguniform(rng, 1e-3, 1e4),
        ke_min=ke_min, ke_max=min(ke_max, 1e12),
        damping_from=_loguniform(rng, 1.0, 1e12), slow_from=_loguniform(rng, 1.0, 1e12),
        tau_hp=_loguniform(rng, 1e-3, 0.5) if near else _loguniform(rng, 1e-6, 10.0),
        tau_est=_loguniform(rng, 1e-2, 1.0) if near else _loguniform(rng, 1e-6, 10.0),
        force_noise=noise, lead=0.0 if rng.random() < 0.2 else float(rng.uniform(0.0, 1.0)) ** 2,
        surface_ff=bool(rng.random() < 0.8))  # fmt: skip


def _draw_adaptive(rng, n, noise=None):
    """An AdaptiveForceImpedanceController on n axes (a draw whose gain at the prior
    exceeds KF_MAX is drawn again)."""
    while True:
        try:
            return AdaptiveForceImpedanceController(
                _period(rng), _gains(rng, n, [True] * n),
                None if rng.random() < 0.3 else _gains(rng, n, [True] * n),
                adaptation=_adaptation(rng, noise), alpha=_force_loop(rng, n)[1],
                max_age=int(rng.integers(0, 9)))  # fmt: skip
        except ParameterError:
            continue


#: Every ported law: its registered name (the C table's) -> a random controller of it.
LAWS = {
    "force_impedance": _draw_force_impedance,
    "impedance": _draw_impedance,
    "hybrid": _baseline(HybridController),
    "parallel": _baseline(ParallelController),
    "force_tracking": _baseline(ForceTrackingImpedanceController),
    "force_impedance_adaptive": _draw_adaptive,
}
#: Registered laws without a C twin (yet), and why.
NOT_PORTED: dict[str, str] = {}


# -- random inputs -----------------------------------------------------------------------


def _walk(rng, n_steps, n, scale):
    """Smooth random signals (a random walk with noise) [scale]."""
    steps = rng.normal(size=(n_steps, n)) * (scale / math.sqrt(n_steps))
    noise = rng.normal(size=(n_steps, n)) * (scale * rng.uniform(0.0, 0.2))
    return np.cumsum(steps, axis=0) * rng.uniform(0.5, 3.0) + noise


def _inputs(rng, n_steps, n, setpoint):
    """(n_steps, 8, n) inputs x, v, fe, xd, vd, ad, fd, health, with NaN, infinite, huge
    and negative values and health words at random rates."""
    xs, fs = _loguniform(rng, 1e-5, 1e-1), _loguniform(rng, 0.5, 1e3)
    inp = np.empty((n_steps, 8, n))
    inp[:, 0] = _walk(rng, n_steps, n, xs)
    inp[:, 1] = _walk(rng, n_steps, n, xs * 10.0)
    # the force: contact phases (a smooth push, pulling at times) and free space
    contact = _walk(rng, n_steps, n, 1.0) > rng.uniform(-0.5, 0.5)
    inp[:, 2] = np.where(contact, np.abs(_walk(rng, n_steps, n, fs)) * rng.choice([1.0, -0.3]),
                         rng.normal(size=(n_steps, n)) * 0.01 * fs)  # fmt: skip
    inp[:, 3] = inp[:, 0] + _walk(rng, n_steps, n, xs)
    inp[:, 4] = _walk(rng, n_steps, n, xs * 10.0)
    inp[:, 5] = _walk(rng, n_steps, n, xs * 100.0)
    fd = fs * rng.uniform(0.1, 2.0, size=n)
    if not setpoint and rng.random() < 0.2:
        fd[rng.random(n) < 0.5] = np.inf  # no limit
    inp[:, 6] = fd * np.where(rng.random((n_steps, 1)) < 0.999, 1.0, 0.5).cumprod(axis=0)
    if rng.random() < 0.3:
        inp[:, 6] = np.abs(_walk(rng, n_steps, n, fs))
    # special values, at rates drawn per run
    vals = inp[:, :7]
    for value, rate in ((np.nan, 0.01), (np.inf, 0.004), (-np.inf, 0.004), (1e308, 0.003),
                        (-1.7e308, 0.003), (1e200, 0.002)):  # fmt: skip
        hit = rng.random(vals.shape) < rate * rng.uniform(0.0, 2.0)
        vals[hit] = value
    vals[:, 6][rng.random((n_steps, n)) < 0.005] = -1.0  # a negative limit: invalid
    # health: stale bursts (a dropout beyond max_age), saturations, other words
    health = np.zeros((n_steps, n))
    t = 0
    while t < n_steps:
        t += int(rng.geometric(0.01))
        length = int(rng.integers(1, 14))
        health[t : t + length] += F_STALE * (rng.random(n) < 0.7)
        t += length
    health += F_FORCE_SAT * (rng.random((n_steps, n)) < 0.03)
    health += F_ACT_SAT * (rng.random((n_steps, n)) < 0.05 * rng.uniform(0.0, 2.0))
    odd = rng.random((n_steps, n)) < 0.01
    health[odd] = rng.choice([1.0, 16.0, 32.0, 63.0, 64.0, 66.0, 200.0], size=int(odd.sum()))
    inp[:, 7] = health
    return inp


def _segments(rng, n_steps, levels):
    """A piecewise-linear signal through random ``levels()`` held or ramped over segments
    of 20..600 steps (one per axis column)."""
    out = np.empty(n_steps)
    t, a = 0, levels()
    while t < n_steps:
        length = int(rng.integers(20, 600))
        b = a if rng.random() < 0.3 else levels()
        ramp = int(rng.integers(1, length + 1))
        seg = np.concatenate([np.linspace(a, b, ramp), np.full(length - ramp, b)])
        out[t : t + length] = seg[: n_steps - t]
        t, a = t + length, b
    return out


def _contact_inputs(rng, n_steps, n, noise):
    """(n_steps, 8, n) inputs of contacts that exercise the adaptive law's estimator: per
    axis an elastic surface (1e3..1e7 N/m, at times moving under the tool) and the tool
    loading it in ramps, holding, unloading and leaving it (contact loss), the force
    measured with noise (0.3..3 times the law's), the limit in steps and ramps (at times
    within a few noise levels of zero, at times none), the reference pressing beyond the
    surface or short of it; the sensor's stale bursts passing its last sample again
    (beyond max_age at times), NaN, infinite and huge inputs, saturations and other health
    words."""
    period = 2e-3
    inp = np.empty((n_steps, 8, n))
    for i in range(n):
        ke = _loguniform(rng, 1e3, 1e7)
        sigma = noise * float(rng.uniform(0.3, 3.0))
        fmax = noise * _loguniform(rng, 20.0, 2000.0)
        xe = np.full(n_steps, float(rng.uniform(-1e-3, 1e-3)))
        if rng.random() < 0.4:  # the surface moving under the tool
            xe += (fmax / ke) * 0.3 * np.sin(np.arange(n_steps) * rng.uniform(1e-3, 3e-2))
        scale = fmax / ke  # a depth of fmax [m]
        depth = _segments(rng, n_steps, lambda s=scale: s * (
            float(rng.uniform(0.0, 1.0)) if rng.random() < 0.75
            else -float(rng.uniform(0.1, 2))))  # fmt: skip
        x = xe + depth + rng.normal(size=n_steps) * (0.02 * sigma / ke)
        f = np.maximum(ke * (x - xe), 0.0) + rng.normal(size=n_steps) * sigma
        inp[:, 0, i], inp[:, 2, i] = x, f
        inp[:, 1, i] = np.gradient(x, period)
        inp[:, 3, i] = x + _segments(rng, n_steps, lambda s=scale: s * float(
            rng.uniform(-1.0, 3.0)))  # fmt: skip
        inp[:, 4, i] = np.gradient(inp[:, 3, i], period)
        inp[:, 5, i] = rng.normal(size=n_steps) * 1e-3
        fd = _segments(rng, n_steps, lambda fm=fmax: fm * float(rng.uniform(0.05, 1.2)) if
                       rng.random() < 0.85 else noise * float(rng.uniform(0.5, 8.0)))  # fmt: skip
        if rng.random() < 0.1:
            fd[: n_steps // 2] = np.inf  # no limit, then one
        inp[:, 6, i] = fd
    health = np.zeros((n_steps, n))
    t = 0
    while t < n_steps:  # stale bursts: the last sample passed again
        t += int(rng.geometric(0.01))
        length = int(rng.integers(1, 14))
        axes = rng.random(n) < 0.7
        if t < n_steps:
            burst = slice(t, min(t + length, n_steps))
            inp[burst, 2, axes] = inp[t - 1, 2, axes]
            health[burst] += F_STALE * axes
        t += length
    health += F_FORCE_SAT * (rng.random((n_steps, n)) < 0.02)
    health += F_ACT_SAT * (rng.random((n_steps, n)) < 0.04)
    odd = rng.random((n_steps, n)) < 0.005
    health[odd] = rng.choice([1.0, 16.0, 32.0, 63.0, 64.0, 66.0, 200.0], size=int(odd.sum()))
    inp[:, 7] = health
    vals = inp[:, :7]
    for value, rate in ((np.nan, 0.002), (np.inf, 0.0005), (-np.inf, 0.0005), (1e308, 0.001),
                        (-1.7e308, 0.001), (1e200, 0.001)):  # fmt: skip
        vals[rng.random(vals.shape) < rate] = value
    vals[:, 6][rng.random((n_steps, n)) < 0.002] = -1.0
    return inp


@functools.cache
def _contact_episodes():
    """The adaptive law's random runs: (n_axes, inputs, resets, max_age, noise), at least
    STEPS_PER_LAW steps in all."""
    rng = np.random.default_rng(2026)
    runs, total = [], 0
    while total < STEPS_PER_LAW:
        n, n_steps = 1 + len(runs) % 6, int(rng.integers(1500, 6000))
        noise = _loguniform(rng, 1e-3, 10.0)
        runs.append((n, _contact_inputs(rng, n_steps, n, noise), rng.random(n_steps) < 0.001,
                     float(rng.integers(0, 9)), noise))  # fmt: skip
        total += n_steps
    return runs


def _estimator_branches(law, p_rows, s0, inputs, reset, outputs, states):
    """How often each branch of the adaptive law's estimate and integrators was taken in a
    run, recomputed from the kernel's states before and after each step (counts of axis
    steps): samples accepted, in the dead zone, refused by the sign gate, by the
    innovation gate, projected onto the range; steps on the floor, with the limit's
    feed-forward, the surface's, with the estimate known; contact losses. Also checks
    that a sample not accepted left the fit as it was."""
    names = law.state.names
    pn = law.params.names

    def col(a, name):
        return a[..., names.index(name)]

    prev = np.concatenate([s0[None], states[:-1]])
    prev[reset] = 0.0
    fault = outputs[:, 3].astype(np.int64)
    adv = (fault & (F_INVALID | F_DROPOUT)) == 0
    health = inputs[:, 7].astype(np.int64)
    freeze = ((np.where(health < 64, health, 0)) & F_ACT_SAT) != 0
    x, f, xd, fd = inputs[:, 0], inputs[:, 2], inputs[:, 3], inputs[:, 6]
    noise, ke_min, ke_max = (p_rows[:, pn.index(k)] for k in ("noise", "ke_min", "ke_max"))
    with np.errstate(all="ignore"):
        thr = np.where((fd > 0.0) & (fd < 8.0 * noise), 0.5 * fd, 4.0 * noise)
        touching = np.abs(f) > thr
        cont = adv & touching & (col(prev, "in_contact") == 1.0)
        hx, hf = x - col(prev, "mx"), f - col(prev, "mf")
        e = hx - col(prev, "c_hat") * hf
        regulating = (col(prev, "u_push") < 0.0) | (col(prev, "u_pull") > 0.0)
        outlier = (regulating & (col(prev, "n_eff") > 0.0) & (e * hf > 0.0)
                   & (e * e > 9.0 * col(prev, "r_var")))  # fmt: skip
        excite, sign = np.abs(hf) > 3.0 * noise, hf * hx > 0.0
        accepted = cont & excite & sign & ~outlier
        c, ne = col(states, "c_hat"), col(states, "n_eff")
        se = np.where(ne > 0.0, np.sqrt(col(states, "r_var") * col(states, "p_c")), np.inf)
        cu = np.where(f > fd, np.minimum(1.0 / ke_min, c + 2.0 * se),
                      np.maximum(1.0 / ke_max, c - 2.0 * se))  # fmt: skip
        floor = x - xd - cu * np.maximum(f, 0.0)
        up = col(states, "u_push")
        fd0 = col(prev, "fd_prev")
        limit_ff = (adv & np.isfinite(fd) & np.isfinite(fd0) & (fd != fd0)
                    & (col(prev, "ke_hat") != 0.0) & regulating)  # fmt: skip
        known = adv & touching & (c - 2.0 * se > 0.0)
        w = p_rows[:, pn.index("surface_ff")]
        ds = w * ((x - col(prev, "x_prev")) - c * (f - col(prev, "f_prev")))
        surface = known & (w > 0.0) & (col(prev, "u_push") < 0.0) & (ds < -4.0 * noise * c) & (
            f > fd)  # fmt: skip
    kept = cont & ~accepted
    assert np.array_equal(c[kept], col(prev, "c_hat")[kept]), "a refused sample moved c_hat"
    assert np.array_equal(ne[kept], col(prev, "n_eff")[kept]), "a refused sample moved n_eff"
    return {
        "accepted": int(np.count_nonzero(accepted)),
        "dead_zone": int(np.count_nonzero(cont & ~excite)),
        "sign_gate": int(np.count_nonzero(cont & excite & ~sign)),
        "innovation_gate": int(np.count_nonzero(cont & excite & sign & outlier)),
        "projected": int(np.count_nonzero(accepted & ((c == 1.0 / ke_max) | (c == 1.0 / ke_min)))),
        "floor": int(np.count_nonzero(adv & ~freeze & (floor < 0.0) & (up == floor))),
        "limit_ff": int(np.count_nonzero(limit_ff)),
        "surface_ff": int(np.count_nonzero(surface)),
        "known": int(np.count_nonzero(known)),
        "contact_loss": int(np.count_nonzero(adv & ~touching & (col(prev, "in_contact") == 1.0))),
    }


# -- the two loops -----------------------------------------------------------------------


@kernel
def _kernel_run(law, p, s, inputs, reset, outputs, states):
    """The kernels' side: controller_step over ``inputs`` (layout of fict_run)."""
    n = p.shape[0]
    buf = np.empty((8, n))
    out = np.zeros((n, 4))
    for t in range(inputs.shape[0]):
        if reset[t]:
            s[:, :] = 0.0
        for c in range(8):
            for i in range(n):
                buf[c, i] = inputs[t, c, i]
        controller_step(law, p, s, buf[0], buf[1], buf[2], buf[3], buf[4], buf[5], buf[6],
                        buf[7], out)  # fmt: skip
        for i in range(n):
            for c in range(4):
                outputs[t, c, i] = out[i, c]
            for j in range(s.shape[1]):
                states[t, i, j] = s[i, j]


def _both(clib, name, p_rows, s0, inputs, reset):
    """(kernel, C) outputs and states of the same run."""
    ffi, lib = clib
    law = laws.get(name)
    n, n_steps = p_rows.shape[0], inputs.shape[0]
    k = lib.fict_find(name.encode())
    assert k >= 0, f"no C twin of law {name}"
    res = []
    for side in ("kernel", "c"):
        outputs = np.full((n_steps, 4, n), -7.0)
        states = np.full((n_steps, n, s0.shape[1]), -7.0)
        if side == "kernel":
            _kernel_run(law.address, p_rows.copy(), s0.copy(), inputs, reset, outputs, states)
        else:

            def buf(a, kind="double[]"):
                return ffi.from_buffer(kind, np.ascontiguousarray(a))

            rc = lib.fict_run(k, n, buf(p_rows), buf(s0), n_steps, buf(inputs),
                              buf(reset.astype(np.uint8), "unsigned char[]"), buf(outputs),
                              buf(states))  # fmt: skip
            assert rc == 0
        res.append((outputs, states))
    return res


def _assert_same_bits(name, what, a, b, inputs):
    ua, ub = a.view(np.uint64), b.view(np.uint64)
    if not np.array_equal(ua, ub):
        t = int(np.argwhere(ua != ub)[0][0])
        raise AssertionError(f"{name}: the C core's {what} differ from the kernel's first at "
                             f"step {t}:\nkernel {a[t].tolist()}\nC      {b[t].tolist()}\n"
                             f"inputs {inputs[t].tolist()}")  # fmt: skip


# -- the tests -----------------------------------------------------------------------------


def test_ctest_passes_in_both_builds(c_build):
    _, out = c_build
    for test in ("laws", "cpp_wrapper", "laws_asan"):
        assert f" {test} " in out, f"ctest did not run {test}:\n{out}"
    assert "100% tests passed" in out


def test_every_registered_law_is_ported_or_listed(clib):
    ffi, lib = clib
    c_names = {ffi.string(lib.fict_law_name(k)).decode() for k in range(lib.fict_n_laws())}
    assert c_names == set(LAWS)
    assert set(laws.names()) == set(LAWS) | set(NOT_PORTED)


@pytest.mark.parametrize("name", list(LAWS))
def test_records_have_the_python_layout(clib, name):
    """The C per-axis structs hold the Python records' fields in their order (so that a
    packed record is copied in as it is)."""
    ffi, lib = clib
    law = laws.get(name)
    k = lib.fict_find(name.encode())
    for which, dtype in (("params", law.params), ("state", law.state)):
        ctype = ffi.typeof(f"fic_{name}_axis_{which}")
        fields = []
        for fname, field in ctype.fields:
            if field.type.kind == "struct":  # the head
                fields += [(n, field.offset + f.offset) for n, f in field.type.fields]
            else:
                fields.append((fname, field.offset))
        assert [f for f, _ in fields] == list(dtype.names)
        assert [o for _, o in fields] == [8 * j for j in range(len(dtype.names))]
        assert ffi.sizeof(ctype) == 8 * len(dtype.names)
        count = lib.fict_n_params(k) if which == "params" else lib.fict_n_state(k)
        assert count == len(dtype.names)  # as compiled


@functools.cache
def _episodes(setpoint):
    """Random runs' inputs, shared by the laws of one kind (limit or setpoint): a list of
    (n_axes, inputs, resets, max_age) of STEPS_PER_LAW steps in all."""
    rng = np.random.default_rng(2024 + setpoint)
    runs, total = [], 0
    while total < STEPS_PER_LAW:
        n, n_steps = int(rng.integers(1, 7)), int(rng.integers(1500, 6000))
        runs.append((n, _inputs(rng, n_steps, n, setpoint), rng.random(n_steps) < 0.002,
                     float(rng.integers(0, 9))))  # fmt: skip
        total += n_steps
    return runs


@pytest.mark.parametrize("name", list(LAWS))
def test_random_steps_equal_the_kernel_bit_for_bit(clib, name):
    rng = np.random.default_rng(sum(map(ord, name)))
    law = laws.get(name)
    total, axes = 0, set()
    seen = {"faults": 0, "overflow": 0, "clean": 0}
    states_seen = []
    adaptive = name == "force_impedance_adaptive"
    branches: dict[str, int] = {}
    episodes = _contact_episodes() if adaptive else [(*e, None) for e in _episodes(law.setpoint)]
    for n, inputs, reset, max_age, noise in episodes:
        ctrl = _draw_adaptive(rng, n, noise) if adaptive else LAWS[name](rng, n)
        assert ctrl.law is law
        params = ctrl.params.copy()
        params["max_age"] = max_age
        p_rows = params.view(np.float64).reshape(n, -1).copy()
        s0 = np.zeros((n, len(law.state.names)))
        (ko, ks), (co, cs) = _both(clib, name, p_rows, s0, inputs, reset)
        _assert_same_bits(name, "outputs", ko, co, inputs)
        _assert_same_bits(name, "states", ks, cs, inputs)
        if adaptive:
            got = _estimator_branches(law, p_rows, s0, inputs, reset, ko, ks)
            branches = {k: branches.get(k, 0) + v for k, v in got.items()}
        total += inputs.shape[0]
        axes.add(n)
        fault = ko[:, 3].astype(np.int64)
        for bit in (F_INVALID, F_STALE, F_FORCE_SAT, F_ACT_SAT, F_DROPOUT):
            seen[bit] = seen.get(bit, 0) + int(np.count_nonzero(fault & bit))
        valid = np.all(np.isfinite(inputs[:, :6]), axis=1) & (inputs[:, 6] >= 0.0)
        seen["overflow"] += int(np.count_nonzero(valid & ((fault & F_INVALID) != 0)))
        seen["clean"] += int(np.count_nonzero(fault == 0))
        states_seen.append(ks.reshape(-1, ks.shape[2]))
    assert total >= STEPS_PER_LAW
    # the runs went through every branch of the guard and the law's regimes
    assert axes == {1, 2, 3, 4, 5, 6}
    for bit in (F_INVALID, F_STALE, F_FORCE_SAT, F_ACT_SAT, F_DROPOUT):
        assert seen[bit] > 100, (name, bit, seen)
    assert seen["overflow"] > 10, seen
    assert seen["clean"] > 0.5 * total, seen
    st = np.concatenate(states_seen)
    names = law.state.names
    if "u_push" in names:
        assert np.count_nonzero(st[:, names.index("u_push")] < 0.0) > 1000
        assert np.count_nonzero(st[:, names.index("u_pull")] > 0.0) > 1000
    if "engaged" in names:
        e = st[:, names.index("engaged")]
        assert np.count_nonzero(e == 1.0) > 1000 and np.count_nonzero(e == 0.0) > 1000
    if adaptive:  # every branch of the estimate and of the integrators' terms, many times
        for branch, least in ADAPTIVE_BRANCHES_AT_LEAST.items():
            assert branches[branch] >= least, (branch, branches)


@pytest.mark.parametrize("controller", [None, "force_impedance_adaptive"])
@pytest.mark.parametrize("case", ["case1", "case2"])
def test_paper_cases_recorded_inputs_bit_for_bit(clib, rcid_run, case, controller):
    """The paper's RCID cases (section 4, Fig. 6), with their own controller and with the
    adaptive law (``--set controller=force_impedance_adaptive``): the inputs the controller
    received (the observer's pose and twist, the F/T reading, the references, the health
    bits) at every controller step, replayed; the kernel's replay gives the recorded acc_ref
    and law state (which checks the recording), and the C core gives the same bits."""
    from forceimpedance.sim.rcid import AXES, prepare_rcid

    overrides = () if controller is None else (f"controller={controller}",)
    res, run, _ = rcid_run(case, *overrides, metrics=False)
    prep = prepare_rcid(run)
    assert controller is None or prep.law.name == controller
    assert not np.any(prep.inputs.inj)  # no injected faults: every F/T sample is fresh
    n_ctrl = prep.inputs.xd.shape[0]
    ticks = np.arange(n_ctrl) * prep.model.m_ctrl  # recorded every tick, after the step
    inp = np.empty((n_ctrl, 8, 6))
    for i, ax in enumerate(AXES):
        inp[:, 0, i] = getattr(res, f"xhat_{ax}")[ticks]
        inp[:, 1, i] = getattr(res, f"vhat_{ax}")[ticks]
        inp[:, 2, i] = getattr(res, f"fe_meas_{ax}")[ticks]
    inp[:, 3], inp[:, 4], inp[:, 5] = prep.inputs.xd, prep.inputs.vd, prep.inputs.ad
    inp[:, 6] = prep.inputs.fd
    act = (res.fault_any[ticks].astype(np.int64) & F_ACT_SAT) != 0
    sat = np.abs(inp[:, 2]) >= prep.model.ft_range
    sat[:, 3:] = False  # the loop flags the force axes only
    inp[:, 7] = F_FORCE_SAT * sat + F_ACT_SAT * act[:, None]
    reset = np.zeros(n_ctrl, dtype=bool)
    (ko, ks), (co, cs) = _both(clib, prep.law.name, prep.cp, prep.cs, inp, reset)
    names = prep.law.state.names
    for i, ax in enumerate(AXES):
        assert np.array_equal(ko[:, 0, i], getattr(res, f"acc_ref_{ax}")[ticks]), ax
        for sig in prep.law.signals:
            assert np.array_equal(ks[:, i, names.index(sig)], getattr(res, f"{sig}_{ax}")[ticks])
    _assert_same_bits(case, "outputs", ko, co, inp)
    _assert_same_bits(case, "states", ks, cs, inp)
    # the case presses into the force limit: the push integrator worked
    assert np.min(ks[:, 2, names.index("u_push")]) < 0.0
    if controller == "force_impedance_adaptive":  # the estimate left its prior in contact
        ke = ks[:, 2, names.index("ke_hat")]
        assert np.any(ke < 0.5 * prep.cp[2, prep.law.params.names.index("ke_max")])


# -- the C init against the Python pack ----------------------------------------------------


def _dimensionless(c, period, mf):
    """ZOH coefficients (p00, p01, p10, p11, g0, g1) in units of the period and Mf: x [m],
    v [m / T], f [Mf m / T^2] (each of order 1 for a stable, well-sampled axis)."""
    return np.asarray(c) * np.array([1.0, 1.0 / period, period, 1.0, mf / period**2,
                                     mf / period])  # fmt: skip


def _mbk(ffi, imp):
    arr = ffi.new("fic_mbk[]", imp.n_axes)
    for i in range(imp.n_axes):
        arr[i].M, arr[i].B, arr[i].K = imp.M[i], imp.B[i], imp.K[i]
    return arr


def _c_rows(ffi, p, n, n_fields):
    return np.frombuffer(ffi.buffer(p.axis, 8 * n_fields * 6), dtype=np.float64).reshape(
        6, n_fields)[:n]  # fmt: skip


def test_c_init_packs_what_python_packs(clib):
    """Every parameter field of the C init equals the Python pack's bits, but the ZOH
    coefficients, within ZOH_PRACTICAL_BOUND for practical gains."""
    ffi, lib = clib
    rng = np.random.default_rng(7)
    worst = 0.0
    fi_law, pi_law = laws.get("force_impedance"), laws.get("hybrid")
    zoh = [fi_law.params.names.index(f) for f in "p00 p01 p10 p11 g0 g1".split()]
    for _ in range(40):
        n = int(rng.integers(1, 7))
        period = _loguniform(rng, 1e-4, 1e-2)
        m = [_loguniform(rng, 0.1, 1e3) * (1.0 if i < 3 else 1e-2) for i in range(n)]
        w = [_loguniform(rng, 1.0, 1e3) for _ in range(n)]
        z = [_loguniform(rng, 0.1, 10.0) for _ in range(n)]
        free = Impedance(m, [2 * zi * wi * mi for zi, wi, mi in zip(z, w, m, strict=True)],
                         [mi * wi * wi for wi, mi in zip(w, m, strict=True)])  # fmt: skip
        contact = free if rng.random() < 0.5 else _gains(rng, n, [True] * n)
        kf, alpha = _force_loop(rng, n)
        kf[0] = max(kf[0], 1.0)
        ctrl = ForceImpedanceController(period, free, contact, KF=kf, alpha=alpha, max_age=3)
        p = ffi.new("fic_force_impedance_params *")
        kf_c, alpha_c = ffi.new("double[]", kf), ffi.new("double[]", alpha)
        st = lib.fic_force_impedance_init(p, n, period, _mbk(ffi, free), _mbk(ffi, contact),
                                          kf_c, alpha_c, 3)  # fmt: skip
        assert st == 0 and p.n_axes == n
        c = _c_rows(ffi, p, n, len(fi_law.params.names))
        py = ctrl.params.view(np.float64).reshape(n, -1)
        other = [j for j in range(c.shape[1]) if j not in zoh]
        assert np.array_equal(c[:, other].view(np.uint64), py[:, other].view(np.uint64))
        if contact is free:  # practical gains: the bound
            for i in range(n):
                d = _dimensionless(c[i, zoh] - py[i, zoh], period, contact.M[i])
                worst = max(worst, float(np.max(np.abs(d))))
        # the baselines: every field
        kp = [float(rng.uniform(0, 2)) for _ in range(n)]
        ki = [float(rng.uniform(0, 100)) for _ in range(n)]
        sel = [int(rng.random() < 0.5) for _ in range(n)]
        sw = ContactSwitch(f_on=7.0, f_off=2.0, release=3e-3)
        base = HybridController(period, free, force=ForcePI(kp=kp, ki=ki), force_axes=sel,
                                switch=sw)  # fmt: skip
        q = ffi.new("fic_force_pi_params *")
        csw = ffi.new("fic_contact_switch *", [7.0, 2.0, 3e-3])
        kp_c, ki_c, sel_c = ffi.new("double[]", kp), ffi.new("double[]", ki), ffi.new("int[]", sel)
        st = lib.fic_hybrid_init(q, n, period, _mbk(ffi, free), kp_c, ki_c, sel_c, csw, 5)
        assert st == 0
        c = _c_rows(ffi, q, n, len(pi_law.params.names))
        py = base.params.view(np.float64).reshape(n, -1)
        assert np.array_equal(c.view(np.uint64), py.view(np.uint64))
    assert worst <= ZOH_PRACTICAL_BOUND, worst


def _c_adaptation(ffi, a):
    c = ffi.new("fic_stiffness_adaptation *")
    for f in ("bandwidth", "ke_min", "ke_max", "damping_from", "slow_from", "tau_hp", "tau_est",
              "lead"):  # fmt: skip
        setattr(c, f, getattr(a, f))
    c.force_noise = 0.0 if a.force_noise is None else a.force_noise
    c.surface_ff = int(a.surface_ff)
    return c


def test_c_init_packs_what_python_packs_adaptive(clib):
    """The adaptive law's C init from physical gains and a StiffnessAdaptation: every field
    the Python constructor packs (the per-period coefficients hp, forget and m_lag, the gain
    at the prior, the noise's default), bit for bit, but the record's ZOH coefficients
    (scipy's, within ZOH_PRACTICAL_BOUND for practical gains; the step recomputes its own);
    out-of-range adaptations refused as Python refuses them."""
    ffi, lib = clib
    rng = np.random.default_rng(8)
    law = laws.get("force_impedance_adaptive")
    zoh = [law.params.names.index(f) for f in "p00 p01 p10 p11 g0 g1".split()]
    other = [j for j in range(len(law.params.names)) if j not in zoh]
    worst = 0.0
    for _ in range(40):
        n = int(rng.integers(1, 7))
        ctrl = _draw_adaptive(rng, n, None if rng.random() < 0.3 else _loguniform(rng, 1e-3, 10))
        p = ffi.new("fic_force_impedance_adaptive_params *")
        st = lib.fic_force_impedance_adaptive_init(
            p, n, ctrl.period, _mbk(ffi, ctrl.free), _mbk(ffi, ctrl.contact),
            _c_adaptation(ffi, ctrl.adaptation), ffi.new("double[]", list(ctrl.force_loop.alpha)),
            int(ctrl.params["max_age"][0]))  # fmt: skip
        assert st == 0 and p.n_axes == n
        c = _c_rows(ffi, p, n, len(law.params.names))
        py = ctrl.params.view(np.float64).reshape(n, -1)
        assert np.array_equal(c[:, other].view(np.uint64), py[:, other].view(np.uint64))
        for i in range(n):
            w = math.sqrt(ctrl.contact.K[i] / ctrl.contact.M[i])
            z = ctrl.contact.B[i] / (2.0 * w * ctrl.contact.M[i]) if w > 0 else 0.0
            if 1.0 <= w <= 1e3 and 0.1 <= z <= 10.0 and 1e-4 <= ctrl.period <= 1e-2:
                d = _dimensionless(c[i, zoh] - py[i, zoh], ctrl.period, ctrl.contact.M[i])
                worst = max(worst, float(np.max(np.abs(d))))
    assert worst <= ZOH_PRACTICAL_BOUND, worst
    # defaults (a NULL adaptation, contact and alpha) and the refusals
    free = _mbk(ffi, Impedance(200.0, 1.2e4, 1.8e5))
    p = ffi.new("fic_force_impedance_adaptive_params *")
    assert lib.fic_force_impedance_adaptive_init(p, 1, 2e-3, free, ffi.NULL, ffi.NULL, ffi.NULL,
                                                 5) == 0  # fmt: skip
    py = AdaptiveForceImpedanceController(2e-3, Impedance(200.0, 1.2e4, 1.8e5)).params
    c = _c_rows(ffi, p, 1, len(law.params.names))
    assert np.array_equal(c[:, other].view(np.uint64),
                          py.view(np.float64).reshape(1, -1)[:, other].view(
                              np.uint64))  # fmt: skip
    for bad in ({"bandwidth": 2e4}, {"ke_min": 0.5}, {"ke_min": 5e7}, {"ke_max": 2e12},
                {"damping_from": 0.0}, {"slow_from": 1e13}, {"tau_hp": 1e-7}, {"tau_est": 11.0},
                {"force_noise": 1e-10}, {"force_noise": 2e3}, {"lead": 1.5}, {"lead": -0.1},
                {"bandwidth": 1e4, "ke_min": 1.0, "ke_max": 2.0}):  # fmt: skip
        with pytest.raises(ParameterError):
            AdaptiveForceImpedanceController(2e-3, Impedance(200.0, 1.2e4, 1e12),
                                             adaptation=StiffnessAdaptation(**bad))  # fmt: skip
        a = _c_adaptation(ffi, StiffnessAdaptation())
        for k, val in bad.items():
            setattr(a, k, val)
        kbig = _mbk(ffi, Impedance(200.0, 1.2e4, 1e12))
        assert lib.fic_force_impedance_adaptive_init(p, 1, 2e-3, kbig, kbig, a, ffi.NULL, 5) != 0


def _exact_zoh(period, m, b, k):
    """The ZOH coefficients in 50-digit arithmetic, in closed form: the 2x2 exponential
    through its eigenvalues (Sylvester's formula), exp(A T) = (l1 e2 - l2 e1) / (l1 - l2) I
    + (e1 - e2) / (l1 - l2) A, and its integral with phi(l) = (e^{l T} - 1) / l."""
    import mpmath

    with mpmath.workdps(50):
        T, M, B, K = (mpmath.mpf(v) for v in (period, m, b, k))
        disc = mpmath.sqrt(mpmath.mpc(B * B - 4 * K * M)) / M
        l1, l2 = (-B / M + disc) / 2, (-B / M - disc) / 2
        e1, e2 = mpmath.exp(l1 * T), mpmath.exp(l2 * T)

        def phi(lam, e):
            return T if lam == 0 else (e - 1) / lam

        f1, f2 = phi(l1, e1), phi(l2, e2)
        a = [[0, 1], [-K / M, -B / M]]
        c0, c1 = (l1 * e2 - l2 * e1) / (l1 - l2), (e1 - e2) / (l1 - l2)
        i0, i1 = (l1 * f2 - l2 * f1) / (l1 - l2), (f1 - f2) / (l1 - l2)
        ex = [[c0 * (r == q) + c1 * a[r][q] for q in range(2)] for r in range(2)]
        gam = [(i0 * (r == 1) + i1 * a[r][1]) * (-1 / M) for r in range(2)]
        return [mpmath.re(v) for v in (ex[0][0], ex[0][1], ex[1][0], ex[1][1], *gam)]


def test_c_zoh_against_an_exact_reference(clib):
    """Anywhere in the validated ranges (periods 1 us..1 s, stiff, soft, overdamped and
    nearly undamped axes), C's ZOH is within ZOH_REFERENCE_BOUND of the exact exponential
    (closed form, 50 digits); scipy's is not always (an overdamped stiff axis: its p00 can
    be 1, 2e-7 from the exact value, which C gives to the last bit)."""
    import mpmath

    ffi, lib = clib
    rng = np.random.default_rng(11)
    eps = np.finfo(float).eps
    worst = 0.0
    for j in range(600):
        r = GAIN_RANGES[axis_kind(j % 6)]
        period = _loguniform(rng, 1e-6, 1.0)
        m = _loguniform(rng, *r["M"][:2])
        b = _loguniform(rng, 1e-6, r["B"][1])
        k = 0.0 if j % 8 == 7 else _loguniform(rng, 1e-3, r["K"][1])
        c = ffi.new("double[6]")
        lib.fic_zoh(period, m, b, k, c)
        exact = _exact_zoh(period, m, b, k)
        scale = [1.0, 1.0 / period, period, 1.0, m / period**2, m / period]
        with mpmath.workdps(50):
            err = max(abs((mpmath.mpf(c[i]) - exact[i]) * scale[i]) for i in range(6))
            size = max(1, *(abs(exact[i] * scale[i]) for i in range(6)))
            rel = float(err / size)
        nu = max(1.0, math.sqrt(k / m) * period, b * period / m)
        worst = max(worst, rel / (eps * nu**2))
    assert worst <= ZOH_REFERENCE_BOUND, worst


@pytest.mark.parametrize("bad", ["period", "M", "B", "K", "KF", "alpha", "Kf0", "axes"])
def test_c_init_refuses_what_python_refuses(clib, bad):
    ffi, lib = clib
    period, n = 2e-3, 2
    m, b, k, kcontact = [200.0, 200.0], [1.2e4] * 2, [1.8e5] * 2, [1.8e5] * 2
    kf, alpha = [40.0] * 2, [0.25] * 2
    if bad == "period":
        period = 1.5
    elif bad == "M":
        m[1] = 2e6
    elif bad == "B":
        b[0] = 0.0
    elif bad == "K":
        k[1] = 2e12
    elif bad == "KF":
        kf[0] = 2e9
    elif bad == "alpha":
        alpha[1] = -0.1
    elif bad == "Kf0":
        kcontact[0] = 0.0
    elif bad == "axes":
        n = 7
        m, b, k, kf, alpha, kcontact = ([v[0]] * 7 for v in (m, b, k, kf, alpha, kcontact))
    with pytest.raises(ParameterError):
        ForceImpedanceController(period, Impedance(m, b, k), Impedance(m, b, kcontact),
                                 KF=kf, alpha=alpha)  # fmt: skip
    free, contact = ffi.new("fic_mbk[]", n), ffi.new("fic_mbk[]", n)
    for i in range(n):
        free[i].M, free[i].B, free[i].K = m[i], b[i], k[i]
        contact[i].M, contact[i].B, contact[i].K = m[i], b[i], kcontact[i]
    p = ffi.new("fic_force_impedance_params *")
    st = lib.fic_force_impedance_init(p, n, period, free, contact, ffi.new("double[]", kf),
                                      ffi.new("double[]", alpha), 5)  # fmt: skip
    assert st != 0
