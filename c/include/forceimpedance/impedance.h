/*
 * Conventional impedance control (the paper's Fig. 1, eq. 2) and, with the force loop
 * entering through Kd, the force-impedance controller with equal dynamics (Fig. 5,
 * eq. 15). The C twin of forceimpedance.laws.impedance (law "impedance").
 *
 * Md e'' + Bd e' + Kd e = -fe + Kd u, e = x - xd: acc_ref = ad + [-fe + Bd (vd - v)
 * + Kd (xd + u - x)] / Md; the compliant reference integrates the admittance
 * 1 / (Md s^2 + Bd s + Kd) of the force as the force-impedance law does, with the same
 * records (the free and contact dynamics both Md, Bd, Kd).
 */
#ifndef FORCEIMPEDANCE_IMPEDANCE_H
#define FORCEIMPEDANCE_IMPEDANCE_H

#include "forceimpedance/force_impedance.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The force-impedance law's records. */
typedef fic_force_impedance_axis_params fic_impedance_axis_params;
typedef fic_force_impedance_axis_state fic_impedance_axis_state;
typedef fic_force_impedance_params fic_impedance_params;
typedef fic_force_impedance_state fic_impedance_state;

/**
 * Fill the parameters: the impedance imp[i] = (Md, Bd, Kd) of axis i (ranges as
 * fic_force_impedance_init), period T [s]; KF, alpha: the force loop through Kd of Fig. 5
 * (NULL: none, plain impedance control, Python's ImpedanceController); max_age >= 0.
 */
fic_status fic_impedance_init(fic_impedance_params *p, int n_axes, double period,
                              const fic_mbk *imp, const double *KF, const double *alpha,
                              int max_age);

void fic_impedance_reset(fic_impedance_state *s);

unsigned fic_impedance_step(const fic_impedance_params *p, fic_impedance_state *s,
                            const fic_input *in, fic_output *out);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_IMPEDANCE_H */
