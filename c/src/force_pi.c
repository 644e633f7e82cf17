/* What the baselines share: their records' init and reset (forceimpedance.laws.force_pi). */
#include "forceimpedance/force_pi.h"
#include "internal.h"

void fic_force_pi_reset(fic_force_pi_state *s)
{
    int i;
    for (i = 0; i < FIC_MAX_AXES; ++i) {
        fic_force_pi_axis_state *a = &s->axis[i];
        a->head.age = a->force_integral = a->engaged = 0.0;
    }
}

fic_status fic_force_pi_init(fic_force_pi_params *p, int n_axes, double period,
                             const fic_mbk *position, const double *kp, const double *ki,
                             const int *force_axis, const fic_contact_switch *sw,
                             int max_age)
{
    fic_contact_switch default_switch;
    fic_status st;
    int i;
    if (p == NULL || position == NULL || kp == NULL || ki == NULL) {
        return FIC_E_NULL;
    }
    st = fic__check_common(n_axes, period, max_age);
    if (st != FIC_OK) {
        return st;
    }
    default_switch.f_on = 5.0;
    default_switch.f_off = 1.0;
    default_switch.release = 1e-3;
    if (sw == NULL) {
        sw = &default_switch;
    }
    /* ContactSwitch: every value finite and > 0, f_off < f_on */
    if (!(sw->f_on > 0.0 && isfinite(sw->f_on) && sw->f_off > 0.0 && sw->f_off < sw->f_on &&
          sw->release > 0.0 && isfinite(sw->release))) {
        return FIC_E_GAIN;
    }
    p->n_axes = n_axes;
    for (i = 0; i < n_axes; ++i) {
        fic_force_pi_axis_params *r = &p->axis[i];
        int sel = force_axis != NULL ? force_axis[i] : 1;
        if (!fic__mbk_ok(&position[i], i) || !(kp[i] >= 0.0 && isfinite(kp[i])) ||
            !(ki[i] >= 0.0 && isfinite(ki[i])) || (sel != 0 && sel != 1)) {
            return FIC_E_GAIN;
        }
        r->head.max_age = (double)max_age;
        r->head.Mx = position[i].M;
        r->head.Bx = position[i].B;
        r->Kx = position[i].K;
        r->kp = kp[i];
        r->ki_T = period * ki[i];
        r->force_axis = sel ? 1.0 : 0.0;
        r->f_on = sw->f_on;
        r->f_off = sw->f_off;
        r->release = sw->release;
    }
    for (; i < FIC_MAX_AXES; ++i) { /* unused axes: a harmless copy of axis 0's records */
        p->axis[i] = p->axis[0];
    }
    return FIC_OK;
}
