"""The arm's torque-interface tick loop, compiled, calling MuJoCo's C functions directly.

The loop of :func:`forceimpedance.sim._arm_loop._loop` on the torque interface (the F/T
chain, the controller through its law's address, operational-space control with the
redundant arm's null-space term, the actuators' limits, MuJoCo's steps, the checks and
the record), in one kernel: no Python between MuJoCo's calls. MuJoCo's functions are
called through their addresses (``ctypes`` on the shared library MuJoCo's Python package
ships; :mod:`forceimpedance.sim._arm_loop_compiled` finds them, the ``mjData`` fields the
loop reads and their offsets), so that the kernel compiles once and caches like any other;
the MuJoCo arrays of fixed place (``qpos``, ``qvel``, ...) come in as the numpy views of
MuJoCo's memory, the ones that move at every step (contacts, constraint forces) are read
through ``mjData``'s pointers at the offsets ``offs`` (:data:`D_NCON` ...).

Nothing here imports MuJoCo or the rest of the package (the kernels are the lowest layer):
the addresses and offsets are integers handed in.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from forceimpedance.kernels.controller import (
    F_ACT_SAT,
    F_FORCE_SAT,
    F_STALE,
    O_ACC,
    O_FAULT,
    O_XREF,
    controller_step,
)
from forceimpedance.kernels.faults import INJ_FORCE_DROPOUT, INJ_FORCE_INF, INJ_FORCE_NAN
from forceimpedance.kernels.jit import HAVE_NUMBA, dispatcher, kernel

# the MuJoCo functions' addresses, by index in the loop's ``fn`` array
FN_STEP, FN_STEP1, FN_STEP2, FN_JAC_SITE, FN_JAC_DOT, FN_SOLVE_M = 0, 1, 2, 3, 4, 5
FN_CHOL_FACTOR, FN_CHOL_SOLVE, FN_FULL_M, FN_CLOCK = 6, 7, 8, 9
N_FN = 10
# byte offsets in ``offs``: mjData's ncon, nefc, contact, efc_pos, efc_force; mjContact's
# size, frame and efc_address
D_NCON, D_NEFC, D_CONTACT, D_EFC_POS, D_EFC_FORCE = 0, 1, 2, 3, 4
C_SIZE, C_FRAME, C_EFC_ADDRESS = 5, 6, 7
N_OFFS = 8

# the loop's exit status (``status[0]``; ``status[1]`` the tick it stopped at)
ST_OK, ST_WARNING, ST_NONFINITE, ST_PENETRATION, ST_SINGULAR, ST_ORIENTATION = 0, 1, 2, 3, 4, 5

# record columns the loop writes (``cols``, indices into a row)
(K_TIP, K_FE, K_PEN, K_FE_MEAS, K_Q, K_TAU, K_TIP_ACC, K_TIP_V, K_ROT, K_FAULT_Z,
 K_FAULT_ANY, K_ACC_REF, K_X_REF, K_SIG) = range(14)  # fmt: skip
# ftp: the F/T preprocessor's constants
FTP_RANGE, FTP_ALPHA, FTP_PAYLOAD, FTP_WEIGHT, FTP_COM, FTP_BIAS = 0, 1, 2, 3, 4, 7
N_FTP = 13


# the intrinsics by their names: call_<result>_<arguments>, p a pointer, i a C int, d a
# double (all but d passed as int64); v a void result, i an int one; and the loads of an
# int32, int64 or double at an address
_SPECS = {
    "call_v_pp": ("v", "pp"), "call_v_ppppi": ("v", "ppppi"), "call_v_pppppi": ("v", "pppppi"),
    "call_i_pid": ("i", "pid"), "call_v_pppi": ("v", "pppi"), "call_v_ppp": ("v", "ppp"),
    "call_i_ip": ("i", "ip"),
}  # fmt: skip
_LOADS = {"load_i32": 32, "load_i64": 64, "load_f64": "d"}


def _placeholder(name):
    def f(*args):
        raise RuntimeError(f"{name}: the compiled arm loop needs numba (install() first)")

    f.__name__ = name
    return f


call_v_pp = _placeholder("call_v_pp")
call_v_ppppi = _placeholder("call_v_ppppi")
call_v_pppppi = _placeholder("call_v_pppppi")
call_i_pid = _placeholder("call_i_pid")
call_v_pppi = _placeholder("call_v_pppi")
call_v_ppp = _placeholder("call_v_ppp")
call_i_ip = _placeholder("call_i_ip")
load_i32 = _placeholder("load_i32")
load_i64 = _placeholder("load_i64")
load_f64 = _placeholder("load_f64")
_INSTALLED = False


def _call_intrinsic(numba, ret: str, spec: str):
    """A numba intrinsic ``f(address, *args)`` calling the C function at ``address``
    (``ret`` 'v' void or 'i' int; ``spec`` the arguments' kinds)."""
    from llvmlite import ir
    from numba.core import types

    i8p = ir.IntType(8).as_pointer()
    kinds = {"p": i8p, "i": ir.IntType(32), "d": ir.DoubleType()}
    fnty = ir.FunctionType(ir.VoidType() if ret == "v" else ir.IntType(32),
                           [kinds[c] for c in spec])  # fmt: skip
    nb_args = tuple(types.float64 if c == "d" else types.int64 for c in spec)
    nb_ret = types.void if ret == "v" else types.int64

    def make(typingctx, address, *args):
        sig = nb_ret(types.int64, *nb_args)

        def codegen(context, builder, signature, llargs):
            vals = []
            for c, a, ty, to in zip(spec, llargs[1:], signature.args[1:], nb_args, strict=True):
                a = context.cast(builder, a, ty, to)
                if c == "p":
                    a = builder.inttoptr(a, i8p)
                elif c == "i":
                    a = builder.trunc(a, ir.IntType(32))
                vals.append(a)
            fp = builder.inttoptr(llargs[0], fnty.as_pointer())
            res = builder.call(fp, vals)
            if ret == "v":
                return context.get_dummy_value()
            return builder.sext(res, ir.IntType(64))

        return sig, codegen

    # an intrinsic's typer has fixed arguments (numba lowers no star arguments there)
    names = ", ".join(f"a{i}" for i in range(len(spec)))
    scope = {"make": make}
    exec(
        f"def typer(typingctx, address, {names}):\n    return make(typingctx, address, {names})\n",
        scope,
    )
    typer = scope["typer"]
    return numba.extending.intrinsic(typer)


def _load_intrinsic(numba, kind):
    """A numba intrinsic ``f(address)``: the int32 (as int64), int64 or double there."""
    from llvmlite import ir
    from numba.core import types

    llty = ir.DoubleType() if kind == "d" else ir.IntType(kind)
    nb_ret = types.float64 if kind == "d" else types.int64

    def typer(typingctx, address):
        def codegen(context, builder, signature, llargs):
            val = builder.load(builder.inttoptr(llargs[0], llty.as_pointer()))
            return builder.sext(val, ir.IntType(64)) if kind == 32 else val

        return nb_ret(types.int64), codegen

    return numba.extending.intrinsic(typer)


def install() -> None:
    """Make the C-call and load intrinsics (numba loaded) in place of the placeholders,
    before the loop compiles; idempotent. Raises ``RuntimeError`` without numba."""
    global _INSTALLED
    if _INSTALLED:
        return
    if not HAVE_NUMBA:
        raise RuntimeError("the compiled arm loop needs numba")
    dispatcher(torque_loop)  # loads numba
    import numba
    import numba.extending  # noqa: F401

    g = globals()
    for name, (ret, spec) in _SPECS.items():
        g[name] = _call_intrinsic(numba, ret, spec)
    for name, kind in _LOADS.items():
        g[name] = _load_intrinsic(numba, kind)
    _INSTALLED = True


@kernel
def steps(fn, m, d, n):
    """``n`` calls of MuJoCo's ``mj_step`` on the model and data at the addresses ``m``,
    ``d``, ``fn`` the functions' addresses (``FN_*``): the feasibility check."""
    for _ in range(n):
        call_v_pp(fn[FN_STEP], m, d)


@kernel
def _now(fn, ts_addr, ts):
    """The monotonic clock [s] (``clock_gettime(CLOCK_MONOTONIC)``, which Python's
    ``time.perf_counter`` reads), through ``ts``, an int64 pair at ``ts_addr``."""
    call_i_ip(fn[FN_CLOCK], 1, ts_addr)
    return ts[0] + 1e-9 * ts[1]


#: MuJoCo's arrays of fixed place, the bindings' numpy views of its memory: qpos, qvel,
#: qacc, ctrl, the F/T sensor's 6 readings, site_xpos (nsite, 3), site_xmat (nsite, 9),
#: qfrc_bias; ``warning`` the warnings' counters (int32)
MjViews = namedtuple("MjViews", "qpos qvel qacc ctrl sens site_xpos site_xmat qfrc_bias warning")
#: The loop's scratch: the tcp Jacobian and its rate (6, nv), M^-1 J^T transposed (6, nv),
#: J M^-1 J^T (6, 6), a_b and Lambda's product (6,), the mass matrix (nv, nv); ``addr`` their
#: addresses (jac, jdot, minv_jt_t, lam_inv, a_b, lam_y, mass, the tcp's site_xpos row,
#: ``ts``), ``ts`` the clock's timespec (int64 pair); ``held`` the reading held over a
#: dropout, ``y`` the F/T filter's output (``y[6]`` 0: not started)
Work = namedtuple("Work", "jac jdot minv_jt_t lam_inv a_b lam_y mass addr ts held y")
#: The run's constants: ``ints`` (nv, n_inner, m_plant, m_ctrl, rec_every, tcp,
#: tool_body, ft_site, has_inject, null_space), ``ftp`` (FTP_*: the F/T preprocessor),
#: ``geo`` (origin (3) [m], penetration limit [m], posture gain [1/s^2], the Cholesky
#: factor's smallest pivot), the torque limits ``lo``, ``hi`` [N m], the null-space
#: posture ``q_post`` [rad], the record's columns ``cols`` (K_*)
ArmConst = namedtuple("ArmConst", "ints ftp geo lo hi q_post cols")
#: What the run is fed: the sensor's bias (6,) and the ticks' noise (n_inner, 6)
#: [N, N m], fault codes (n_inner,), ``refs`` (4, n_ctrl, 6) xd, vd, ad, fd per controller
#: step, ``inject`` (n_ctrl, 6) added to the acceleration reference (``has_inject``)
ArmInputs = namedtuple("ArmInputs", "bias noise codes refs inject")
#: The controller: its law's address, its parameter, state and output rows (advanced in
#: place) and the state columns of the law's recorded signals
ArmCtrl = namedtuple("ArmCtrl", "law p s out sig_cols")


@kernel
def torque_loop(fn, m, d, offs, mj, work, const, inputs, ctl, rec, rec_ctrl, status):
    """The torque interface's ticks (:mod:`forceimpedance.sim._arm_loop_compiled` builds
    the arguments); returns the wall time of the loop and the part inside MuJoCo's step
    functions [s].

    Parameters
    ----------
    fn : (N_FN,) int64
        MuJoCo's functions' addresses (``FN_*``) and ``clock_gettime``'s.
    m, d : int
        The ``mjModel`` and ``mjData`` addresses.
    offs : (N_OFFS,) int64
        Byte offsets in ``mjData`` and ``mjContact`` (``D_*``, ``C_*``).
    mj : MjViews
        MuJoCo's arrays.
    work : Work
        The loop's scratch and F/T state.
    const : ArmConst
        The run's constants.
    inputs : ArmInputs
        References, noise, faults, injected accelerations.
    ctl : ArmCtrl
        The controller.
    rec, rec_ctrl : 2-d float64
        The record (per recorded tick, base frame), written, and the controller-step
        rows (``CTRL_REC`` columns), written.
    status : (2,) int64
        Written: the exit status (``ST_*``) and its tick.
    """
    qpos, qvel, qacc, ctrl, sens = mj.qpos, mj.qvel, mj.qacc, mj.ctrl, mj.sens
    site_xpos, site_xmat, qfrc_bias, vint = mj.site_xpos, mj.site_xmat, mj.qfrc_bias, mj.warning
    jac, jdot, minv_jt_t, lam_inv = work.jac, work.jdot, work.minv_jt_t, work.lam_inv
    a_b, lam_y, mass, buf_addr, ts = work.a_b, work.lam_y, work.mass, work.addr, work.ts
    held, y = work.held, work.y
    ints, ftp, geo, lo, hi = const.ints, const.ftp, const.geo, const.lo, const.hi
    q_post, cols = const.q_post, const.cols
    bias, noise, codes, refs, inject = (inputs.bias, inputs.noise, inputs.codes, inputs.refs,
                                        inputs.inject)  # fmt: skip
    law, cp, cs, co, sig_cols = ctl.law, ctl.p, ctl.s, ctl.out, ctl.sig_cols
    nv, n_inner, m_plant, m_ctrl, rec_every = ints[0], ints[1], ints[2], ints[3], ints[4]
    tcp, tool_body, fts, has_inject, null_space = ints[5], ints[6], ints[7], ints[8], ints[9]
    xd_all, vd_all, ad_all, fd_all = refs[0], refs[1], refs[2], refs[3]
    a_jac, a_jdot, a_minv, a_lam, a_ab, a_lamy, a_mass, a_p = (
        buf_addr[0], buf_addr[1], buf_addr[2], buf_addr[3], buf_addr[4], buf_addr[5],
        buf_addr[6], buf_addr[7])  # fmt: skip
    ts_addr = buf_addr[8]
    pen_limit, gain, min_pivot = geo[3], geo[4], geo[5]
    n_sig = sig_cols.shape[0]
    qd = np.zeros(nv)
    tau, clipped = np.zeros(nv), np.zeros(nv)
    x, v, health, acc_t = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    tw, fe_t, fe_b, sample, w = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    r_ts, s_ad, off = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3)
    f_con, g = np.zeros(3), np.zeros(3)
    lam6, u = np.zeros((6, 6)), np.zeros(nv)  # the null-space term's J M^-1 J^T and input
    n_nwarn = vint.shape[0]
    fr, alpha = ftp[FTP_RANGE], ftp[FTP_ALPHA]
    sat = 0
    t_mj = 0.0
    status[0] = ST_OK
    status[1] = 0
    t0 = _now(fn, ts_addr, ts)
    for k in range(n_inner):
        t_a = _now(fn, ts_addr, ts)
        call_v_pp(fn[FN_STEP1], m, d)
        t_mj += _now(fn, ts_addr, ts) - t_a
        call_v_ppppi(fn[FN_JAC_SITE], m, d, a_jac, a_jac + 24 * nv, tcp)
        for j in range(nv):
            qd[j] = qvel[j]
        # the F/T sample, its faults, preprocessed (_FTChain.read)
        code = codes[k]
        stale = 0
        if code & INJ_FORCE_DROPOUT:
            reading = held
            stale = F_STALE
        else:
            reading = sample
            for j in range(6):
                reading[j] = (sens[j] + bias[j]) + noise[k, j]
            if code & INJ_FORCE_NAN:
                reading[:] = np.nan
            elif code & INJ_FORCE_INF:
                reading[2] = np.inf
            held[:] = reading
        total = 0.0
        for j in range(6):
            total += reading[j]
        fe_valid = math.isfinite(total)
        ft_health = stale
        if fe_valid:
            fsat = (F_FORCE_SAT if abs(reading[0]) >= fr or abs(reading[1]) >= fr
                    or abs(reading[2]) >= fr else 0)  # fmt: skip
            for j in range(3):
                w[j] = min(max(reading[j], -fr), fr)
                w[3 + j] = reading[3 + j]
            if ftp[FTP_PAYLOAD] != 0.0:
                wt = ftp[FTP_WEIGHT]
                for j in range(3):
                    g[j] = wt * site_xmat[fts, 6 + j]  # the third row of R_base_sensor
                for j in range(6):
                    w[j] -= ftp[FTP_BIAS + j]
                for j in range(3):
                    w[j] -= g[j]
                c0, c1, c2 = ftp[FTP_COM], ftp[FTP_COM + 1], ftp[FTP_COM + 2]
                w[3] -= c1 * g[2] - c2 * g[1]
                w[4] -= c2 * g[0] - c0 * g[2]
                w[5] -= c0 * g[1] - c1 * g[0]
            started = y[6] != 0.0
            if started:
                for j in range(6):
                    if not math.isfinite(y[j]):
                        started = False
            if not started:
                y[:6] = w
                y[6] = 1.0
            else:
                for j in range(6):
                    y[j] += alpha * (w[j] - y[j])
            # to the task frame about the tcp: R = R_TB r_s (rows 1, 2 negated), off =
            # R_TB (p_s - p); f = R w_f, m = [off]x R w_f + R w_m
            for i in range(3):
                sgn = 1.0 if i == 0 else -1.0
                for j in range(3):
                    r_ts[i, j] = sgn * site_xmat[fts, 3 * i + j]
                off[i] = sgn * (site_xpos[fts, i] - site_xpos[tcp, i])
            # wrench_adjoint's blocks: R and [off]x R, then the 6x6 map on the wrench
            o0, o1, o2 = off[0], off[1], off[2]
            for j in range(3):
                s_ad[0, j] = -o2 * r_ts[1, j] + o1 * r_ts[2, j]
                s_ad[1, j] = o2 * r_ts[0, j] - o0 * r_ts[2, j]
                s_ad[2, j] = -o1 * r_ts[0, j] + o0 * r_ts[1, j]
            for i in range(3):
                fe_t[i] = r_ts[i, 0] * y[0] + r_ts[i, 1] * y[1] + r_ts[i, 2] * y[2]
                fe_t[3 + i] = (
                    s_ad[i, 0] * y[0]
                    + s_ad[i, 1] * y[1]
                    + s_ad[i, 2] * y[2]
                    + r_ts[i, 0] * y[3]
                    + r_ts[i, 1] * y[4]
                    + r_ts[i, 2] * y[5]
                )
            for i in range(6):
                fe_b[i] = fe_t[i] if i % 3 == 0 else -fe_t[i]
            ft_health = stale | fsat
        else:
            fe_t[:] = np.nan
        if k % m_ctrl == 0:
            i_c = k // m_ctrl
            # the controller (_Controller.step): pose and twist in the task frame
            for i in range(3):
                sgn = 1.0 if i == 0 else -1.0
                x[i] = sgn * (site_xpos[tcp, i] - geo[i])
            # orientation_error(R_TB r_tool, I)
            r00 = site_xmat[tcp, 0]
            r11 = -site_xmat[tcp, 4]
            r22 = -site_xmat[tcp, 8]
            r21, r12 = -site_xmat[tcp, 7], -site_xmat[tcp, 5]
            r02, r20 = site_xmat[tcp, 2], -site_xmat[tcp, 6]
            r10, r01 = -site_xmat[tcp, 3], site_xmat[tcp, 1]
            cth = 0.5 * (r00 + r11 + r22 - 1.0)
            if not cth > -0.98:
                status[0] = ST_ORIENTATION
                status[1] = k
                break
            theta = math.acos(min(1.0, cth))
            scale = 0.5 if theta < 1e-6 else 0.5 * theta / math.sin(theta)
            x[3] = scale * (r21 - r12)
            x[4] = scale * (r02 - r20)
            x[5] = scale * (r10 - r01)
            for i in range(6):
                acc = 0.0
                for j in range(nv):
                    acc += jac[i, j] * qd[j]
                tw[i] = acc
            for i in range(6):
                v[i] = tw[i] if i % 3 == 0 else -tw[i]
            health[:] = float(ft_health | sat)
            controller_step(law, cp, cs, x, v, fe_t, xd_all[i_c], vd_all[i_c], ad_all[i_c],
                            fd_all[i_c], health, co)  # fmt: skip
            for i in range(6):
                acc_t[i] = co[i, O_ACC]
                if has_inject:
                    acc_t[i] += inject[i_c, i]
            row = rec_ctrl[i_c]
            for j in range(3):
                row[cols[K_TIP_V] + j] = v[j]
                row[cols[K_ROT] + j] = x[3 + j]
            row[cols[K_FAULT_Z]] = float(np.int64(co[2, O_FAULT]))
            bits = 0
            for i in range(6):
                bits |= np.int64(co[i, O_FAULT])
            row[cols[K_FAULT_ANY]] = float(bits)
            for i in range(6):
                row[cols[K_ACC_REF] + i] = acc_t[i]
                row[cols[K_X_REF] + i] = co[i, O_XREF]
            for s_j in range(n_sig):
                for i in range(6):
                    row[cols[K_SIG + s_j] + i] = cs[i, sig_cols[s_j]]
        call_v_pppppi(fn[FN_JAC_DOT], m, d, a_jdot, a_jdot + 24 * nv, a_p, tool_body)
        # operational-space torque (_OperationalSpace.torque)
        for i in range(6):
            a_b[i] = acc_t[i] if i % 3 == 0 else -acc_t[i]
        call_v_ppppi(fn[FN_SOLVE_M], m, d, a_minv, a_jac, 6)  # M^-1 J^T
        for i in range(6):
            for j in range(6):
                acc = 0.0
                for q in range(nv):
                    acc += jac[i, q] * minv_jt_t[j, q]
                lam_inv[i, j] = acc
        if null_space:  # kept before the factorisation overwrites it in place
            lam6[:, :] = lam_inv
        if call_i_pid(fn[FN_CHOL_FACTOR], a_lam, 6, min_pivot) < 6:
            status[0] = ST_SINGULAR
            status[1] = k
            break
        for i in range(6):
            acc = 0.0
            for j in range(nv):
                acc += jdot[i, j] * qd[j]
            a_b[i] -= acc
        call_v_pppi(fn[FN_CHOL_SOLVE], a_lamy, a_lam, a_ab, 6)  # Lambda (a - Jdot qdot)
        for i in range(6):
            lam_y[i] += fe_b[i]
        for j in range(nv):
            acc = 0.0
            for i in range(6):
                acc += jac[i, j] * lam_y[i]
            tau[j] = acc + qfrc_bias[j]
        if null_space:
            call_v_ppp(fn[FN_FULL_M], m, d, a_mass)
            jbar = minv_jt_t.T @ np.linalg.inv(lam6)
            kd = 2.0 * math.sqrt(gain)
            for j in range(nv):
                u[j] = gain * (q_post[j] - qpos[j]) - kd * qd[j]
            posture = mass @ u
            proj = np.eye(nv) - jac.T @ jbar.T
            tau += proj @ posture
        any_sat = False
        for j in range(nv):
            c = min(max(tau[j], lo[j]), hi[j])
            clipped[j] = c
            if c != tau[j]:
                any_sat = True
            ctrl[j] = c
        sat = F_ACT_SAT if any_sat else 0
        t_a = _now(fn, ts_addr, ts)
        call_v_pp(fn[FN_STEP2], m, d)
        t_mj += _now(fn, ts_addr, ts) - t_a
        recording = k % rec_every == 0
        if recording:
            row = rec[k // rec_every]
            c0 = cols[K_TIP_ACC]
            for i in range(6):
                acc = 0.0
                for j in range(nv):
                    acc += jac[i, j] * qacc[j]
                acc2 = 0.0
                for j in range(nv):
                    acc2 += jdot[i, j] * qd[j]
                row[c0 + i] = acc + acc2
        t_a = _now(fn, ts_addr, ts)
        for _ in range(m_plant - 1):
            call_v_pp(fn[FN_STEP], m, d)
        t_mj += _now(fn, ts_addr, ts) - t_a
        warned = False
        for i in range(n_nwarn):
            if vint[i] != 0:
                warned = True
        if warned:
            status[0] = ST_WARNING
            status[1] = k
            break
        total = 0.0
        for j in range(qpos.shape[0]):
            total += qpos[j]
        if not math.isfinite(total):
            status[0] = ST_NONFINITE
            status[1] = k
            break
        # MuJoCo's deepest contact (negative distance), the divergence check
        nefc = load_i32(d + offs[D_NEFC])
        penetration = 0.0
        if nefc:
            efc_pos = load_i64(d + offs[D_EFC_POS])
            lowest = load_f64(efc_pos)
            for i in range(1, nefc):
                e = load_f64(efc_pos + 8 * i)
                if e < lowest or math.isnan(e):  # numpy's min: NaN wins
                    lowest = e
            penetration = -lowest
        if recording:
            row = rec[k // rec_every]
            for j in range(3):
                row[cols[K_TIP] + j] = site_xpos[tcp, j]
            _contact_force(d, offs, f_con)
            for j in range(3):
                row[cols[K_FE] + j] = f_con[j]
            row[cols[K_PEN]] = penetration
            for j in range(6):
                row[cols[K_FE_MEAS] + j] = fe_t[j] if fe_valid else 0.0
            for j in range(qpos.shape[0]):
                row[cols[K_Q] + j] = qpos[j]
            for j in range(nv):
                row[cols[K_TAU] + j] = clipped[j]
        if penetration > pen_limit:
            status[0] = ST_PENETRATION
            status[1] = k
            break
    return _now(fn, ts_addr, ts) - t0, t_mj


@kernel
def _contact_force(d, offs, f):
    """The true contact force of the tool on the surface [N], base frame, into ``f``
    (:func:`forceimpedance.sim._arm_loop._contact_force`): each contact's normal
    constraint force along its frame's normal turned to point into the surface."""
    f[0] = 0.0
    f[1] = 0.0
    f[2] = 0.0
    ncon = load_i32(d + offs[D_NCON])
    if ncon:
        contact = load_i64(d + offs[D_CONTACT])
        efc_force = load_i64(d + offs[D_EFC_FORCE])
        size = offs[C_SIZE]
        for c in range(ncon):
            frame = contact + c * size + offs[C_FRAME]
            n0, n1, n2 = load_f64(frame), load_f64(frame + 8), load_f64(frame + 16)
            f_n = load_f64(efc_force + 8 * load_i32(contact + c * size + offs[C_EFC_ADDRESS]))
            if n2 < 0.0:
                f[0] += f_n * n0
                f[1] += f_n * n1
                f[2] += f_n * n2
            else:
                f[0] -= f_n * n0
                f[1] -= f_n * n1
                f[2] -= f_n * n2
