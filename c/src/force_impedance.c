/* The force-impedance controller (Fig. 4, eqs. 5-8): the C twin of
 * forceimpedance.laws.force_impedance.step. */
#include "forceimpedance/force_impedance.h"
#include "internal.h"
#include "structured.h"

static int force_impedance_axis(const void *pv, void *sv, double x, double v, double f, double xd,
                     double vd, double ad, double fd, int freeze, double *o_acc, double *o_x,
                     double *o_v)
{
    const fic_force_impedance_axis_params *p = (const fic_force_impedance_axis_params *)pv;
    fic_force_impedance_axis_state *s = (fic_force_impedance_axis_state *)sv;
    double x_d = s->x_delta;
    double v_d = s->v_delta;
    double u = s->u_push + s->u_pull;
    /* eq. 5 (Fig. 2): contact admittance driven by the force */
    double a_d = (-f - p->Bf * v_d - p->Kf * x_d) / p->Mf;
    /* eq. 6 with the force loop (Fig. 4, eq. 7): track xd + xD, u through Kx only */
    double acc = ad + a_d + (p->head.Bx * (vd + v_d - v) + p->Kx * (xd + x_d + u - x)) /
                                p->head.Mx;
    return fic__structured_advance(p, s, f, fd, freeze, acc, xd + x_d + u, vd + v_d, o_acc,
                                   o_x, o_v);
}

unsigned fic_force_impedance_step(const fic_force_impedance_params *p,
                                  fic_force_impedance_state *s, const fic_input *in,
                                  fic_output *out)
{
    return fic__guard(p->n_axes, p->axis, sizeof p->axis[0], s->axis, sizeof s->axis[0], in,
                      out, force_impedance_axis);
}

void fic_force_impedance_reset(fic_force_impedance_state *s)
{
    int i;
    for (i = 0; i < FIC_MAX_AXES; ++i) {
        fic_force_impedance_axis_state *a = &s->axis[i];
        a->head.age = a->x_delta = a->v_delta = a->u_push = a->u_pull = 0.0;
    }
}

fic_status fic_force_impedance_init(fic_force_impedance_params *p, int n_axes, double period,
                                    const fic_mbk *free, const fic_mbk *contact,
                                    const double *KF, const double *alpha, int max_age)
{
    fic_status st;
    int i;
    if (p == NULL || free == NULL || contact == NULL) {
        return FIC_E_NULL;
    }
    st = fic__check_common(n_axes, period, max_age);
    if (st != FIC_OK) {
        return st;
    }
    p->n_axes = n_axes;
    for (i = 0; i < FIC_MAX_AXES; ++i) {
        fic_force_impedance_axis_params *r = &p->axis[i];
        double kf_gain = (KF != NULL && i < n_axes) ? KF[i] : 0.0;
        double a = 0.0, c[6];
        if (i >= n_axes) { /* unused axes: a harmless copy of axis 0's records */
            *r = p->axis[0];
            continue;
        }
        if (KF != NULL) {
            a = alpha != NULL ? alpha[i] : 0.25;
        }
        if (!fic__mbk_ok(&free[i], i) || !fic__mbk_ok(&contact[i], i) ||
            !(kf_gain >= 0.0 && kf_gain <= 1e9) || !(a >= 0.0 && isfinite(a))) {
            return FIC_E_GAIN;
        }
        /* a force limit acts through Kx (Fig. 4) and integrates fe / Kf (eq. 8) */
        if (kf_gain > 0.0 &&
            !(fic__force_loop_k_ok(free[i].K) && fic__force_loop_k_ok(contact[i].K))) {
            return FIC_E_GAIN;
        }
        r->head.max_age = (double)max_age;
        r->head.Mx = free[i].M;
        r->head.Bx = free[i].B;
        r->Kx = free[i].K;
        r->Mf = contact[i].M;
        r->Bf = contact[i].B;
        r->Kf = contact[i].K;
        r->gi = kf_gain > 0.0 ? period * kf_gain / contact[i].K : 0.0;
        r->alpha = a;
        fic_zoh(period, contact[i].M, contact[i].B, contact[i].K, c);
        r->p00 = c[0];
        r->p01 = c[1];
        r->p10 = c[2];
        r->p11 = c[3];
        r->g0 = c[4];
        r->g1 = c[5];
    }
    return FIC_OK;
}
