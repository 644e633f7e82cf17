/* Parallel force/position control (Chiaverini & Sciavicco): the C twin of
 * forceimpedance.laws.parallel.step. */
#include "forceimpedance/parallel.h"
#include "force_pi_impl.h"

static int parallel_axis(const void *pv, void *sv, double x, double v, double f, double xd,
                     double vd, double ad, double fd, int freeze, double *o_acc, double *o_x,
                     double *o_v)
{
    const fic_parallel_axis_params *p = (const fic_parallel_axis_params *)pv;
    fic_parallel_axis_state *s = (fic_parallel_axis_state *)sv;
    double engaged, integral, ef, pi_out, acc;
    fic__force_pi_switch(p, s, x, f, xd, fd, &engaged, &integral);
    ef = fd - f;
    pi_out = engaged != 0.0 ? p->kp * ef + integral : 0.0;
    /* Mx (a - ad) = Bx (vd - v) + Kx (xd - x) + kp ef + I */
    acc = ad + (p->head.Bx * (vd - v) + p->Kx * (xd - x) + pi_out) / p->head.Mx;
    return fic__force_pi_finish(p, s, ef, engaged, integral, freeze, acc, xd + pi_out / p->Kx,
                                vd, o_acc, o_x, o_v);
}

unsigned fic_parallel_step(const fic_parallel_params *p, fic_parallel_state *s,
                           const fic_input *in, fic_output *out)
{
    return FIC__FORCE_PI_STEP(p, s, in, out, parallel_axis);
}

void fic_parallel_reset(fic_parallel_state *s) { fic_force_pi_reset(s); }

fic_status fic_parallel_init(fic_parallel_params *p, int n_axes, double period,
                             const fic_mbk *position, const double *kp, const double *ki,
                             const int *force_axis, const fic_contact_switch *sw, int max_age)
{
    return fic_force_pi_init(p, n_axes, period, position, kp, ki, force_axis, sw, max_age);
}
