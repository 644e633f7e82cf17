/* Hybrid force/position control (Raibert & Craig): the C twin of
 * forceimpedance.laws.hybrid.step. */
#include "forceimpedance/hybrid.h"
#include "force_pi_impl.h"

static int hybrid_axis(const void *pv, void *sv, double x, double v, double f, double xd,
                     double vd, double ad, double fd, int freeze, double *o_acc, double *o_x,
                     double *o_v)
{
    const fic_hybrid_axis_params *p = (const fic_hybrid_axis_params *)pv;
    fic_hybrid_axis_state *s = (fic_hybrid_axis_state *)sv;
    double engaged, integral, ef, pi_out, acc, xc, vc;
    fic__force_pi_switch(p, s, x, f, xd, fd, &engaged, &integral);
    ef = fd - f;
    pi_out = engaged != 0.0 ? p->kp * ef + integral : 0.0;
    if (engaged != 0.0) {
        /* force control on the selected axis: Mx a = kp ef + I - Bx v */
        acc = (pi_out - p->head.Bx * v) / p->head.Mx;
        xc = x + pi_out / p->Kx;
        vc = 0.0;
    } else {
        /* position control: Mx (a - ad) = Bx (vd - v) + Kx (xd - x) */
        acc = ad + (p->head.Bx * (vd - v) + p->Kx * (xd - x)) / p->head.Mx;
        xc = xd;
        vc = vd;
    }
    return fic__force_pi_finish(p, s, ef, engaged, integral, freeze, acc, xc, vc, o_acc, o_x,
                                o_v);
}

unsigned fic_hybrid_step(const fic_hybrid_params *p, fic_hybrid_state *s, const fic_input *in,
                         fic_output *out)
{
    return FIC__FORCE_PI_STEP(p, s, in, out, hybrid_axis);
}

void fic_hybrid_reset(fic_hybrid_state *s) { fic_force_pi_reset(s); }

fic_status fic_hybrid_init(fic_hybrid_params *p, int n_axes, double period,
                           const fic_mbk *position, const double *kp, const double *ki,
                           const int *force_axis, const fic_contact_switch *sw, int max_age)
{
    return fic_force_pi_init(p, n_axes, period, position, kp, ki, force_axis, sw, max_age);
}
