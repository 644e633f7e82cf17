"""A law of a user's own, outside the package (registered by tests/test_own_law.py): the
paper's force-impedance law (Fig. 4, eqs. 5-8) written again from the equations, with its
own record layout (fields in another order, one more state field). Stepped through the
plug-in path it must give the package law's numbers bit for bit (the same IEEE operations
in the same order)."""

import math

import numpy as np

from forceimpedance import laws
from forceimpedance.controllers import Controller
from forceimpedance.kernels.controller import DEFAULT_MAX_AGE, O_ACC, O_VREF, O_XREF
from forceimpedance.kernels.jit import law_kernel
from forceimpedance.laws.force_impedance import zoh_coefficients

NAME = "own_force_impedance"
PARAMS, STATE = laws.layout(
    NAME,
    params=("g1", "g0", "p11", "p10", "p01", "p00", "alpha", "gi", "Kf", "Bf", "Mf", "Kx"),
    state=("steps", "u_pull", "u_push", "v_delta", "x_delta"),
)
MX, BX, KX, MF, BF, KF = laws.index_of(PARAMS, "Mx Bx Kx Mf Bf Kf")
GI, ALPHA, P00, P01, P10, P11, G0, G1 = laws.index_of(PARAMS, "gi alpha p00 p01 p10 p11 g0 g1")
XD, VD, UP, UL, STEPS = laws.index_of(STATE, "x_delta v_delta u_push u_pull steps")


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
    x_d = s[i, XD]
    v_d = s[i, VD]
    u = s[i, UP] + s[i, UL]
    a_d = (-f - p[i, BF] * v_d - p[i, KF] * x_d) / p[i, MF]  # eq. 5
    # eq. 6-7
    acc = ad + a_d + (p[i, BX] * (vd + v_d - v) + p[i, KX] * (xd + x_d + u - x)) / p[i, MX]
    xc = xd + x_d + u
    vc = vd + v_d
    xn = p[i, P00] * x_d + p[i, P01] * v_d + p[i, G0] * f  # exact ZOH of eq. 5
    vn = p[i, P10] * x_d + p[i, P11] * v_d + p[i, G1] * f
    if freeze:
        up = s[i, UP]
        ul = s[i, UL]
    else:  # eq. 8
        up = min(0.0, s[i, UP] + p[i, GI] * (fd - f))
        ul = max(0.0, s[i, UL] + p[i, GI] * (-p[i, ALPHA] * fd - f))
    if not (math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc)
            and math.isfinite(xn) and math.isfinite(vn) and math.isfinite(up)
            and math.isfinite(ul)):  # fmt: skip
        return 1
    out[i, O_ACC] = acc
    out[i, O_XREF] = xc
    out[i, O_VREF] = vc
    s[i, XD] = xn
    s[i, VD] = vn
    s[i, UP] = up
    s[i, UL] = ul
    s[i, STEPS] += 1.0
    return 0


class OwnForceImpedance(Controller):
    """The user's controller: free and contact impedances, KF [1/s], alpha [-]."""

    def __init__(self, period, free, contact=None, KF=40.0, alpha=0.25):
        contact = free if contact is None else contact
        n = max(free.n_axes, contact.n_axes)
        free, contact = free.broadcast(n), contact.broadcast(n)
        kf_loop = np.broadcast_to(np.asarray(KF, dtype=float), (n,))
        p = np.zeros(n, dtype=PARAMS)
        p["max_age"] = DEFAULT_MAX_AGE
        p["Mx"], p["Bx"], p["Kx"] = free.M, free.B, free.K
        p["Mf"], p["Bf"], p["Kf"] = contact.M, contact.B, contact.K
        p["gi"] = period * kf_loop / contact.K
        p["alpha"] = alpha
        for i in range(n):
            (p["p00"][i], p["p01"][i], p["p10"][i], p["p11"][i], p["g0"][i],
             p["g1"][i]) = zoh_coefficients(period, contact.M[i], contact.B[i], contact.K[i])
        super().__init__(period, LAW, p)


def build(period, free, contact, options):
    return OwnForceImpedance(period, free, contact, **dict(options))


LAW = laws.register(laws.Law(
    name=NAME, description="the paper's law, written again outside the package",
    params=PARAMS, state=STATE, step=step, build=build, options=("KF", "alpha"),
    signals=("x_delta", "u_push", "u_pull", "steps"),
    units={"x_delta": "m", "u_push": "m", "u_pull": "m", "steps": "1"},
    linear=laws.LinearRegime(state=("x_delta", "v_delta", "u_push"),
                             base_state={"u_push": -1.0}, base_inputs={"fe": 1e3}),
    module=__name__,
))  # fmt: skip
