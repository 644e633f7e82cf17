/* Conventional impedance control (Fig. 1, eq. 2), the force loop through Kd (Fig. 5): the C
 * twin of forceimpedance.laws.impedance.step. */
#include "forceimpedance/impedance.h"
#include "internal.h"
#include "structured.h"

static int impedance_axis(const void *pv, void *sv, double x, double v, double f, double xd,
                     double vd, double ad, double fd, int freeze, double *o_acc, double *o_x,
                     double *o_v)
{
    const fic_impedance_axis_params *p = (const fic_impedance_axis_params *)pv;
    fic_impedance_axis_state *s = (fic_impedance_axis_state *)sv;
    double u = s->u_push + s->u_pull;
    /* eq. 2 plus the force-loop output through Kd (Fig. 5) */
    double acc = ad + (-f + p->head.Bx * (vd - v) + p->Kx * (xd + u - x)) / p->head.Mx;
    return fic__structured_advance(p, s, f, fd, freeze, acc, xd + s->x_delta + u,
                                   vd + s->v_delta, o_acc, o_x, o_v);
}

unsigned fic_impedance_step(const fic_impedance_params *p, fic_impedance_state *s,
                            const fic_input *in, fic_output *out)
{
    return fic__guard(p->n_axes, p->axis, sizeof p->axis[0], s->axis, sizeof s->axis[0], in,
                      out, impedance_axis);
}

void fic_impedance_reset(fic_impedance_state *s) { fic_force_impedance_reset(s); }

fic_status fic_impedance_init(fic_impedance_params *p, int n_axes, double period,
                              const fic_mbk *imp, const double *KF, const double *alpha,
                              int max_age)
{
    return fic_force_impedance_init(p, n_axes, period, imp, imp, KF, alpha, max_age);
}
