"""Layout of the RCID plant state, and the scratch arrays of the compiled plant kernels.

:class:`Work` holds the scratch of the kernels below the loop, allocated once per run (or
per device object). Each kernel writes only the fields listed for it, so that a kernel never
overwrites the scratch of the one that called it (rk4_step calls plant_derivative, which
calls dynamics_terms; the loop calls all three and forward_kinematics, and keeps its own
state and scratch in :class:`forceimpedance.kernels.rcid_loop.LoopData`):

* :func:`~forceimpedance.kernels.rcid_loop.plant_derivative` (and its sibling
  :func:`~forceimpedance.kernels.rcid_model.forward_dynamics`, which uses the subset
  ``bias`` .. ``ldot``): ``rot`` .. ``acc``;
* :func:`~forceimpedance.kernels.rcid_loop.rk4_step`: ``k2`` .. ``base_acc``;
* :func:`~forceimpedance.kernels.rcid_model.dynamics_terms`: ``leg_r`` .. ``leg_nb``;
* :func:`~forceimpedance.kernels.rcid_model.forward_kinematics`: ``leg_r`` .. ``leg_len``
  (it never calls dynamics_terms, nor the reverse) and ``fk_*``.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from forceimpedance.kernels.jit import kernel

# Plant state y, in the base frame B: platform CoM position c [m], unit quaternion
# (w, x, y, z), CoM velocity v [m/s], angular velocity w [rad/s], actual leg forces [N].
Y_POS, Y_QUAT, Y_VEL, Y_OMEGA, Y_LEGF = 0, 3, 7, 10, 13
N_Y = 19

# name: (shape, what it holds). Frames: B the base, W the surface frame (parallel to B).
WORK_FIELDS = {
    # plant_derivative (forward_dynamics: bias .. ldot)
    "rot": ((3, 3), "platform rotation R (P to B)"),
    "g_eff": (3, "gravity less the base acceleration [m/s^2]"),
    "tool": (3, "tool-tip offset R r_tool in B [m]"),
    "tool_vel": (3, "w x R r_tool [m/s]"),
    "tip": (3, "tool-tip position in W [m]"),
    "tip_vel": (3, "tool-tip velocity in W [m/s]"),
    "torque": (3, "contact torque about the CoM [N m]"),
    "wrench": (6, "contact wrench on the platform at its CoM [N, N m]"),
    "mass": ((6, 6), "mass matrix M"),
    "bias": (6, "bias h (velocity terms)"),
    "grav": (6, "gravity force Q_g"),
    "jac": ((6, 6), "leg Jacobian J"),
    "ldot": (6, "leg rates [m/s]"),
    "acc": (6, "twist rate (v', w')"),
    # rk4_step
    "k2": (N_Y, "RK4 stage derivative 2"),
    "k3": (N_Y, "RK4 stage derivative 3"),
    "k4": (N_Y, "RK4 stage derivative 4"),
    "y_stage": (N_Y, "state at an RK4 stage"),
    "f_tip": (3, "contact force on the tool at a stage [N] (not used)"),
    "leg_force": (6, "leg forces at a stage [N]"),
    "base_pos": (3, "base position in W at a stage [m]"),
    "base_vel": (3, "base velocity [m/s]"),
    "base_acc": (3, "base acceleration [m/s^2]"),
    # dynamics_terms (leg_r .. leg_len also forward/inverse kinematics)
    "leg_r": ((6, 3), "r_i = R p_i [m]"),
    "leg_u": ((6, 3), "unit vectors u_i along the legs"),
    "leg_len": (6, "leg lengths l_i [m]"),
    "leg_inertia": (3, "one leg's inertia force N gamma + N1 beta [N]"),
    "leg_gravity": (3, "one leg's gravity force [N]"),
    "leg_nb": (6, "coefficient nB_i of each leg [kg]"),
    # forward_kinematics
    "fk_rot": ((3, 3), "rotation of the iterate"),
    "fk_jac": ((6, 6), "Jacobian of the iterate (factorised in place)"),
    "fk_residual": (6, "leg length residual, then the Newton step"),
    "fk_quat": (4, "updated quaternion"),
}

Work = namedtuple("Work", list(WORK_FIELDS))


def allocate(cls, fields: dict, n: int | None = None):
    """The namedtuple ``cls`` of zero arrays shaped as ``fields`` says (name: (shape, what
    it holds), in the order of cls's fields); with ``n``, each with a leading axis of n."""
    lead = () if n is None else (n,)
    return cls(*(np.zeros((*lead, *np.atleast_1d(shape))) for shape, _ in fields.values()))


def make_work() -> Work:
    """Scratch for one run (zeros)."""
    return allocate(Work, WORK_FIELDS)


def make_work_stack(n: int) -> Work:
    """Scratch for n batch members: every field with a leading axis of n."""
    return allocate(Work, WORK_FIELDS, n)


def stack_members(members):
    """Stack same-type namedtuples field by field (scalars become arrays (n,), arrays gain a
    leading axis of n), as the batch kernels take them."""
    cls = type(members[0])
    return cls(
        *(np.ascontiguousarray(np.stack([np.asarray(getattr(m, f)) for m in members]))
          for f in cls._fields)
    )  # fmt: skip


@kernel
def member_work(stack, k):
    """Member k's scratch (views into the stacked fields)."""
    return Work(
        rot=stack.rot[k],
        g_eff=stack.g_eff[k],
        tool=stack.tool[k],
        tool_vel=stack.tool_vel[k],
        tip=stack.tip[k],
        tip_vel=stack.tip_vel[k],
        torque=stack.torque[k],
        wrench=stack.wrench[k],
        mass=stack.mass[k],
        bias=stack.bias[k],
        grav=stack.grav[k],
        jac=stack.jac[k],
        ldot=stack.ldot[k],
        acc=stack.acc[k],
        k2=stack.k2[k],
        k3=stack.k3[k],
        k4=stack.k4[k],
        y_stage=stack.y_stage[k],
        f_tip=stack.f_tip[k],
        leg_force=stack.leg_force[k],
        base_pos=stack.base_pos[k],
        base_vel=stack.base_vel[k],
        base_acc=stack.base_acc[k],
        leg_r=stack.leg_r[k],
        leg_u=stack.leg_u[k],
        leg_len=stack.leg_len[k],
        leg_inertia=stack.leg_inertia[k],
        leg_gravity=stack.leg_gravity[k],
        leg_nb=stack.leg_nb[k],
        fk_rot=stack.fk_rot[k],
        fk_jac=stack.fk_jac[k],
        fk_residual=stack.fk_residual[k],
        fk_quat=stack.fk_quat[k],
    )
