/* Force-tracking impedance with an adapted reference (after Seraji & Colbaugh): the C twin
 * of forceimpedance.laws.force_tracking.step. */
#include "forceimpedance/force_tracking.h"
#include "force_pi_impl.h"

static int force_tracking_axis(const void *pv, void *sv, double x, double v, double f, double xd,
                     double vd, double ad, double fd, int freeze, double *o_acc, double *o_x,
                     double *o_v)
{
    const fic_force_tracking_axis_params *p = (const fic_force_tracking_axis_params *)pv;
    fic_force_tracking_axis_state *s = (fic_force_tracking_axis_state *)sv;
    double engaged, integral, ef, pi_out, acc;
    fic__force_pi_switch(p, s, x, f, xd, fd, &engaged, &integral);
    ef = fd - f;
    pi_out = engaged != 0.0 ? p->kp * ef + integral : 0.0;
    /* Md (a - ad) = -fe + Bd (vd - v) + Kd (xd + rho - x), Kd rho = kp ef + I */
    acc = ad + (-f + p->head.Bx * (vd - v) + p->Kx * (xd - x) + pi_out) / p->head.Mx;
    return fic__force_pi_finish(p, s, ef, engaged, integral, freeze, acc, xd + pi_out / p->Kx,
                                vd, o_acc, o_x, o_v);
}

unsigned fic_force_tracking_step(const fic_force_tracking_params *p,
                                 fic_force_tracking_state *s, const fic_input *in,
                                 fic_output *out)
{
    return FIC__FORCE_PI_STEP(p, s, in, out, force_tracking_axis);
}

void fic_force_tracking_reset(fic_force_tracking_state *s) { fic_force_pi_reset(s); }

fic_status fic_force_tracking_init(fic_force_tracking_params *p, int n_axes, double period,
                                   const fic_mbk *position, const double *kp,
                                   const double *ki, const int *force_axis,
                                   const fic_contact_switch *sw, int max_age)
{
    return fic_force_pi_init(p, n_axes, period, position, kp, ki, force_axis, sw, max_age);
}
