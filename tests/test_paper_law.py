"""The force-impedance controller's step against the paper's law, eqs. 5-8, written out here
from /work/shared/PAPER.md without the kernel or controllers.linear (the analysis modules
read the law off the kernel, so this is the one check of the law itself):

    eq. 5   Mf xD'' + Bf xD' + Kf xD = -fe                      (contact admittance)
    eq. 7   xr'' = xd'' + xD'' + (Bx (xd' + xD' - x') + Kx (xd + xD + u - x)) / Mx
    eq. 8   u_push' = (KF/Kf) (fd - fe),  u_push <= 0;  u_pull' = (KF/Kf) (-alpha fd - fe),
            u_pull >= 0;  u = u_push + u_pull

discretised as the controller documents (kernels/controller.py): at sample k the outputs use
the state at k and the measurement at k; the admittance advances by its exact zero-order-hold
map over T (matrix exponential), each integrator by the rectangle rule, then is clamped to
its side. Outputs: the acceleration reference, and the compliant references xd + xD + u and
xd' + xD'.
"""

import numpy as np
from scipy.linalg import expm

import forceimpedance as fi

T = 2e-3


class PaperLaw:
    """Eqs. 5-8 per axis, discretised as above."""

    def __init__(self, free, contact, KF, alpha, period):
        self.mx, self.bx, self.kx = (np.asarray(a, float) for a in (free.M, free.B, free.K))
        self.mf, self.bf, self.kf = (np.asarray(a, float) for a in (contact.M, contact.B,
                                                                   contact.K))  # fmt: skip
        n = self.mx.size
        self.g = period * np.asarray(KF, float) / self.kf  # T KF / Kf
        self.alpha = alpha
        # exact ZOH of [xD, vD]' = A [xD, vD] + b (-fe): expm of the augmented matrix
        self.phi = np.empty((n, 2, 2))
        self.gam = np.empty((n, 2))
        for i in range(n):
            aug = np.zeros((3, 3))
            aug[:2, :2] = [[0.0, 1.0], [-self.kf[i] / self.mf[i], -self.bf[i] / self.mf[i]]]
            aug[1, 2] = 1.0 / self.mf[i]
            e = expm(aug * period)
            self.phi[i], self.gam[i] = e[:2, :2], e[:2, 2]
        self.xD = np.zeros(n)
        self.vD = np.zeros(n)
        self.up = np.zeros(n)
        self.ul = np.zeros(n)

    def step(self, x, v, fe, xd, vd, ad, fd):
        u = self.up + self.ul
        aD = (-fe - self.bf * self.vD - self.kf * self.xD) / self.mf  # eq. 5
        acc = ad + aD + (self.bx * (vd + self.vD - v) + self.kx * (xd + self.xD + u - x)) / self.mx
        x_ref, v_ref = xd + self.xD + u, vd + self.vD
        z = np.einsum("nij,nj->ni", self.phi, np.stack([self.xD, self.vD], axis=1))
        z += self.gam * (-fe)[:, None]
        self.xD, self.vD = z[:, 0], z[:, 1]
        self.up = np.minimum(0.0, self.up + self.g * (fd - fe))  # eq. 8, pushing limit
        self.ul = np.maximum(0.0, self.ul + self.g * (-self.alpha * fd - fe))  # pulling limit
        return acc, x_ref, v_ref


def test_step_outputs_follow_eqs_5_to_8(rng):
    """Three axes with different free-space and contact dynamics and gains, 600 steps of
    random measurements and references that drive both integrators to and off their
    clamps. Tolerance: rounding only, 1e-10 of each signal's scale: the expressions may be
    evaluated in another order, or the admittance map by another exact method (closed
    form instead of expm), each ~1e-16 relative per step. Measured: identical bits."""
    free = fi.Impedance([100.0, 200.0, 50.0], [8e3, 1.2e4, 6e3], [2.5e5, 1.8e5, 3e5])
    contact = fi.Impedance([200.0, 300.0, 150.0], [1.2e4, 9e3, 1e4], [1.8e5, 1e5, 2e5])
    KF, alpha = [30.0, 40.0, 60.0], 0.3
    ctrl = fi.ForceImpedanceController(T, free, contact, KF=KF, alpha=alpha)
    law = PaperLaw(free, contact, KF, alpha, T)
    n_steps, n = 600, 3
    seq = dict(
        x=rng.normal(0.0, 2e-3, (n_steps, n)),
        v=rng.normal(0.0, 2e-2, (n_steps, n)),
        fe=rng.normal(40.0, 150.0, (n_steps, n)),
        xd=rng.normal(1e-3, 2e-3, (n_steps, n)),
        vd=rng.normal(0.0, 1e-2, (n_steps, n)),
        ad=rng.normal(0.0, 1e-1, (n_steps, n)),
        fd=rng.uniform(0.0, 150.0, (n_steps, n)),
    )
    got, want, ctrl_state, law_state = [], [], [], []
    for k in range(n_steps):
        args = [seq[name][k] for name in ("x", "v", "fe", "xd", "vd", "ad", "fd")]
        o = ctrl.step(*args)
        got.append(np.stack([o.acc_ref, o.x_ref, o.v_ref]).copy())
        want.append(np.stack(law.step(*args)))
        st = ctrl.state
        ctrl_state.append(np.stack([st.x_delta, st.v_delta, st.u_push, st.u_pull]))
        law_state.append(np.stack([law.xD, law.vD, law.up, law.ul]))
    got, want = np.array(got), np.array(want)
    ctrl_state, law_state = np.array(ctrl_state), np.array(law_state)
    for j, name in enumerate(("acc_ref", "x_ref", "v_ref")):
        scale = np.abs(want[:, j]).max()
        np.testing.assert_allclose(got[:, j], want[:, j], rtol=0, atol=1e-10 * scale,
                                   err_msg=name)  # fmt: skip
    for j, name in enumerate(("x_delta", "v_delta", "u_push", "u_pull")):
        scale = np.abs(law_state[:, j]).max()
        np.testing.assert_allclose(ctrl_state[:, j], law_state[:, j], rtol=0,
                                   atol=1e-10 * scale, err_msg=name)  # fmt: skip
    # the sequence exercised both integrators on every axis: active and clamped at rest
    up, ul = law_state[:, 2], law_state[:, 3]
    assert np.all((up < 0.0).any(axis=0)) and np.all((up == 0.0).any(axis=0))
    assert np.all((ul > 0.0).any(axis=0)) and np.all((ul == 0.0).any(axis=0))
