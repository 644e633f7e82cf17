/*
 * Internal: the structured family's shared update (the C twin of advance and commit in
 * src/forceimpedance/laws/force_impedance.py), used by the force-impedance and the
 * impedance laws.
 */
#ifndef FORCEIMPEDANCE_STRUCTURED_H
#define FORCEIMPEDANCE_STRUCTURED_H

#include "forceimpedance/force_impedance.h"
#include "internal.h"

/* Write the outputs and next state, or nothing (1) when a value is not finite. */
static inline int fic__structured_commit(fic_force_impedance_axis_state *s, double acc,
                                         double xc, double vc, double xn, double vn, double up,
                                         double ul, double *o_acc, double *o_x, double *o_v)
{
    if (!(isfinite(acc) && isfinite(xc) && isfinite(vc) && isfinite(xn) && isfinite(vn) &&
          isfinite(up) && isfinite(ul))) {
        return 1;
    }
    *o_acc = acc;
    *o_x = xc;
    *o_v = vc;
    s->x_delta = xn;
    s->v_delta = vn;
    s->u_push = up;
    s->u_pull = ul;
    return 0;
}

/* The exact ZOH of the admittance (eq. 5), the limited integrators (eq. 8), the commit. */
static inline int fic__structured_advance(const fic_force_impedance_axis_params *p,
                                          fic_force_impedance_axis_state *s, double f,
                                          double fd, int freeze, double acc, double xc,
                                          double vc, double *o_acc, double *o_x, double *o_v)
{
    double x_d = s->x_delta;
    double v_d = s->v_delta;
    double xn = p->p00 * x_d + p->p01 * v_d + p->g0 * f;
    double vn = p->p10 * x_d + p->p11 * v_d + p->g1 * f;
    double up, ul;
    if (freeze) {
        up = s->u_push;
        ul = s->u_pull;
    } else {
        up = fic__min(0.0, s->u_push + p->gi * (fd - f));
        ul = fic__max(0.0, s->u_pull + p->gi * (-p->alpha * fd - f));
    }
    return fic__structured_commit(s, acc, xc, vc, xn, vn, up, ul, o_acc, o_x, o_v);
}

#endif /* FORCEIMPEDANCE_STRUCTURED_H */
