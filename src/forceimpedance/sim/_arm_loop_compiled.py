"""The arm's loop compiled (:func:`loop`, the torque interface): the ticks of
:func:`forceimpedance.sim._arm_loop._loop` in one numba kernel
(:func:`forceimpedance.kernels.arm_loop.torque_loop`) that calls MuJoCo's C functions
(``mj_step1``, ``mj_step2``, ``mj_step``, ``mj_jacSite``, ``mj_jacDot``, ``mj_solveM``,
``mju_cholFactor``, ``mju_cholSolve``, ``mj_fullM``) by their addresses in the shared
library of MuJoCo's Python package, the one its bindings run: no Python between the calls.

This module finds the addresses (:func:`functions`), the byte offsets of the ``mjData`` and
``mjContact`` fields whose place changes during a run (:func:`offsets`, from the struct
declarations MuJoCo's package ships in ``mujoco.introspect``, checked against the bindings'
own views of a data), hands the kernel the numpy views of MuJoCo's arrays and turns its
exit status into the errors of the Python loop. The record is finished as the Python loop
finishes it (:func:`forceimpedance.sim._arm_loop._task_frame`).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import glob
import os

import numpy as np

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels import arm_loop as k
from forceimpedance.plants.arm import model as am_
from forceimpedance.sim._arm_loop import (
    MIN_PIVOT,
    S_SIGNAL,
    _actuator_limits,
    _Setup,
    _task_frame,
    layout,
)

_FUNCTIONS = ("mj_step", "mj_step1", "mj_step2", "mj_jacSite", "mj_jacDot", "mj_solveM",
              "mju_cholFactor", "mju_cholSolve", "mj_fullM")  # fmt: skip


@functools.cache
def _library() -> ctypes.CDLL:
    """MuJoCo's shared library, the one in its Python package (already loaded by the
    bindings: the same code and global state)."""
    mj = am_._mujoco()
    found = sorted(glob.glob(os.path.join(os.path.dirname(mj.__file__), "libmujoco.so*")))
    if not found:
        raise ParameterError("the compiled arm loop needs MuJoCo's shared library "
                             "(libmujoco.so in the mujoco package), not found")  # fmt: skip
    return ctypes.CDLL(found[0])


@functools.cache
def functions() -> np.ndarray:
    """The addresses of the loop's C functions, in the order of ``kernels.arm_loop.FN_*``
    (MuJoCo's, then ``clock_gettime``).

    Returns
    -------
    np.ndarray
        int64, shape (N_FN,).
    """
    lib = _library()
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    addr = [ctypes.cast(getattr(lib, name), ctypes.c_void_p).value for name in _FUNCTIONS]
    addr.append(ctypes.cast(libc.clock_gettime, ctypes.c_void_p).value)
    return np.array(addr, dtype=np.int64)


_SCALAR = {"int": ctypes.c_int, "mjtNum": ctypes.c_double, "mjtSize": ctypes.c_int64,
           "size_t": ctypes.c_size_t, "uintptr_t": ctypes.c_size_t, "mjtBool": ctypes.c_ubyte,
           "mjtByte": ctypes.c_ubyte, "uint64_t": ctypes.c_uint64, "float": ctypes.c_float,
           "mjtFloat": ctypes.c_float, "char": ctypes.c_char}  # fmt: skip


def _ctype(t, made: dict):
    from mujoco.introspect import ast_nodes

    if isinstance(t, ast_nodes.PointerType):
        return ctypes.c_void_p
    if isinstance(t, ast_nodes.ArrayType):
        c = _ctype(t.inner_type, made)
        for e in reversed(t.extents):
            c = c * int(e)
        return c
    if t.name in _SCALAR:
        return _SCALAR[t.name]
    if t.name.startswith("mjt"):  # an enum
        return ctypes.c_int
    return _struct(t.name, made)


def _struct(name: str, made: dict):
    from mujoco.introspect import structs

    if name not in made:
        fields = [(f.name, _ctype(f.type, made)) for f in structs.STRUCTS[name].fields]
        made[name] = type(name, (ctypes.Structure,), {"_fields_": fields})
    return made[name]


@functools.cache
def offsets() -> np.ndarray:
    """The byte offsets the kernel reads (``kernels.arm_loop.D_*``, ``C_*``): ``mjData``'s
    ``ncon``, ``nefc``, ``contact``, ``efc_pos``, ``efc_force``; ``mjContact``'s size,
    ``frame`` and ``efc_address``. Laid out by ctypes from MuJoCo's own declarations
    (``mujoco.introspect``) and checked on a data in contact against the bindings' views.

    Returns
    -------
    np.ndarray
        int64, shape (N_OFFS,).

    Raises
    ------
    ParameterError
        When the layout does not match this MuJoCo's (the compiled loop is then not
        available).
    """
    made: dict = {}
    d_t, c_t = _struct("mjData", made), _struct("mjContact", made)
    offs = np.zeros(k.N_OFFS, dtype=np.int64)
    offs[k.D_NCON], offs[k.D_NEFC] = d_t.ncon.offset, d_t.nefc.offset
    offs[k.D_CONTACT], offs[k.D_EFC_POS] = d_t.contact.offset, d_t.efc_pos.offset
    offs[k.D_EFC_FORCE] = d_t.efc_force.offset
    offs[k.C_SIZE], offs[k.C_FRAME] = ctypes.sizeof(c_t), c_t.frame.offset
    offs[k.C_EFC_ADDRESS] = c_t.efc_address.offset
    _check_offsets(offs, d_t)
    return offs


def _check_offsets(offs: np.ndarray, d_t) -> None:
    """The offsets read on a small model in contact (a box on a plane, 4 contacts) equal
    the bindings' values."""
    mj = am_._mujoco()
    m = mj.MjModel.from_xml_string(
        '<mujoco><worldbody><geom type="plane" size="1 1 .1"/><body pos="0 0 .09">'
        '<freejoint/><geom type="box" size=".1 .1 .1"/></body></worldbody></mujoco>'
    )
    d = mj.MjData(m)
    mj.mj_forward(m, d)
    base = d._address

    def i32(off):
        return ctypes.c_int.from_address(base + int(off)).value

    def ptr(off):
        return ctypes.c_void_p.from_address(base + int(off)).value

    ok = (d.ncon >= 2 and i32(offs[k.D_NCON]) == d.ncon and i32(offs[k.D_NEFC]) == d.nefc
          and ptr(offs[k.D_EFC_POS]) == d.efc_pos.ctypes.data
          and ptr(offs[k.D_EFC_FORCE]) == d.efc_force.ctypes.data
          and ptr(d_t.qpos.offset) == d.qpos.ctypes.data
          and ptr(d_t.qvel.offset) == d.qvel.ctypes.data)  # fmt: skip
    if ok:
        c0 = ptr(offs[k.D_CONTACT])
        frame = d.contact.frame
        ok = (frame.ctypes.data == c0 + offs[k.C_FRAME]
              and (d.ncon < 2 or frame.strides[0] == offs[k.C_SIZE]))  # fmt: skip
        for c in range(d.ncon):
            at = c0 + c * int(offs[k.C_SIZE]) + int(offs[k.C_EFC_ADDRESS])
            ok = ok and ctypes.c_int.from_address(at).value == d.contact.efc_address[c]
    if not ok:
        raise ParameterError(f"the compiled arm loop does not know this MuJoCo's data "
                             f"layout (mujoco {mj.__version__}); use the Python loop")  # fmt: skip


@functools.cache
def _ready() -> None:
    k.install()


def loop(setup: _Setup, rec_every: int) -> tuple[np.ndarray, float, float]:
    """The torque interface's ticks compiled: what
    :func:`forceimpedance.sim._arm_loop._loop` returns (the record, the loop's wall time
    and the part of it inside MuJoCo's step functions [s]), from the same setup.

    Parameters
    ----------
    setup : _Setup
        The prepared run (``forceimpedance.sim.arm._prepare``), torque interface.
    rec_every : int
        Record every ``rec_every``-th tick [-], >= 1.

    Returns
    -------
    rec : np.ndarray
        The recorded rows (the columns of ``layout(n_joints)``).
    wall, t_mj : float
        The loop's wall time and its part inside ``mj_step1``, ``mj_step2``, ``mj_step``
        [s].

    Raises
    ------
    ParameterError
        A position-interface run (not compiled), or no compiled loop here.
    SimulationError
        As the Python loop: MuJoCo's warning, a non-finite state, the penetration limit,
        a singular tcp Jacobian; and an orientation error beyond 2.94 rad, which the
        compiled loop does not take (the Python loop's scipy branch).
    """
    run, amod, data, ctrl = setup.run, setup.amod, setup.data, setup.ctrl
    if run.arm.interface != "torque":
        raise ParameterError("the compiled arm loop runs the torque interface only, got "
                             f"arm.interface={run.arm.interface!r}")  # fmt: skip
    fn, offs = functions(), offsets()
    _ready()
    m = amod.model
    nv = m.nv
    dt = run.rates.inner_dt
    lay = layout(amod.robot.n_joints)
    ticks = np.arange(0, setup.n_inner, rec_every)
    rec = np.zeros((ticks.size, len(lay.rec)))
    rec_ctrl = np.zeros((setup.n_ctrl, len(lay.rec)))
    lo, hi = _actuator_limits(m)
    jac, jdot = np.zeros((6, nv)), np.zeros((6, nv))
    minv_jt_t, lam_inv = np.zeros((6, nv)), np.zeros((6, 6))
    a_b, lam_y, mass = np.zeros(6), np.zeros(6), np.zeros((nv, nv))
    ts = np.zeros(2, dtype=np.int64)
    p_tcp = data.site_xpos[amod.tcp]
    buf_addr = np.array([a.ctypes.data for a in (jac, jdot, minv_jt_t, lam_inv, a_b, lam_y,
                                                 mass, p_tcp, ts)], dtype=np.int64)  # fmt: skip
    views = (data.qpos, data.qvel, data.qacc, data.ctrl, data.sensordata[:6],
             data.site_xpos, data.site_xmat, data.qfrc_bias)  # fmt: skip
    gain = float(run.arm.posture_gain)
    ints = np.array([nv, setup.n_inner, setup.m_plant, setup.m_ctrl, rec_every, amod.tcp,
                     amod.tool_body, amod.ft_site, setup.inject is not None,
                     nv > 6 and gain > 0.0], dtype=np.int64)  # fmt: skip
    ft = setup.ft
    ftp = np.zeros(k.N_FTP)
    ftp[k.FTP_RANGE], ftp[k.FTP_ALPHA] = ft.force_range, ft.alpha
    if ft.payload is not None:
        pl = ft.payload
        ftp[k.FTP_PAYLOAD], ftp[k.FTP_WEIGHT] = 1.0, pl.weight
        ftp[k.FTP_COM : k.FTP_COM + 3], ftp[k.FTP_BIAS : k.FTP_BIAS + 6] = pl.com, pl.bias
    held = np.array(data.sensordata[:6]) + setup.bias
    y = np.zeros(7)  # the filter's output, y[6] = 0: not started
    law = ctrl.law
    names = ctrl.state_array.dtype.names
    sig_cols = np.array([names.index(s) for s in law.signals], dtype=np.int64)
    # the controller's own tables (the state advances in the controller, as step() does)
    cp, cs, co = ctrl._p_rows, ctrl._s_rows, ctrl._o_rows
    refs = np.ascontiguousarray(np.stack([setup.xd, setup.vd, setup.ad, setup.fd]))
    inject = (np.zeros((1, 6)) if setup.inject is None
              else np.ascontiguousarray(setup.inject, dtype=float))  # fmt: skip
    geo = np.r_[amod.origin, run.penetration_limit, gain, MIN_PIVOT]
    q_post = setup.q0.astype(float).copy()
    col = lay.col
    cols = np.array([col["tip_x"], col["fe_x"], col["penetration"], col["fe_meas_x"],
                     lay.q.start, lay.tau.start, lay.tip_acc.start, col["tip_vx"],
                     col["rot_x"], col["fault_z"], col["fault_any"], col["acc_ref_x"],
                     col["x_ref_x"], *(s.start for s in S_SIGNAL)], dtype=np.int64)  # fmt: skip
    status = np.zeros(2, dtype=np.int64)
    keep = (law,)  # the law's code stays alive while its address is called
    mjv = k.MjViews(*views, data.warning.number)
    work = k.Work(jac, jdot, minv_jt_t, lam_inv, a_b, lam_y, mass, buf_addr, ts, held, y)
    const = k.ArmConst(ints, ftp, geo, lo, hi, q_post, cols)
    inputs = k.ArmInputs(setup.bias, np.ascontiguousarray(setup.noise),
                         np.ascontiguousarray(setup.inj, dtype=np.int64), refs, inject)  # fmt: skip
    ctl = k.ArmCtrl(law.address, cp, cs, co, sig_cols)
    wall, t_mj = k.torque_loop(fn, m._address, data._address, offs, mjv, work, const, inputs,
                               ctl, rec, rec_ctrl, status)  # fmt: skip
    del keep
    code, tick = int(status[0]), int(status[1])
    when = f"arm run stopped at t={tick * dt:.4f} s"
    if code == k.ST_WARNING:
        am_.check_warnings(data, when)
    elif code == k.ST_NONFINITE:
        raise SimulationError(f"{when}: the plant state became non-finite")
    elif code == k.ST_PENETRATION:
        raise SimulationError(f"{when}: the penetration exceeded "
                              f"{run.penetration_limit * 1e3:g} mm")  # fmt: skip
    elif code == k.ST_SINGULAR:
        raise SimulationError(f"{when}: the tcp Jacobian is singular (the arm is at a "
                              "singularity)")  # fmt: skip
    elif code == k.ST_ORIENTATION:
        raise SimulationError(f"{when}: the tool's orientation error passed 2.94 rad, "
                              "which the compiled loop does not take (compiled=False)")  # fmt: skip
    _task_frame(rec, rec_ctrl, ticks, setup, lay)
    return rec, wall, t_mj


def checked_loop(run):
    """:func:`loop`, once the run and this installation are known to take it (before the
    run's preparation).

    Parameters
    ----------
    run : ArmRun
        The run.

    Returns
    -------
    callable
        :func:`loop`.

    Raises
    ------
    ParameterError
        On the position interface, without numba, or with a MuJoCo whose library or data
        layout the loop does not know.
    """
    if run.arm.interface != "torque":
        raise ParameterError("compiled=True runs the torque interface only, got "
                             f"arm.interface={run.arm.interface!r}")  # fmt: skip
    if not k.HAVE_NUMBA:
        raise ParameterError("compiled=True needs numba (the 'fast' extra; "
                             "FORCEIMPEDANCE_NO_JIT unset)")  # fmt: skip
    functions()
    offsets()
    _ready()
    return loop
