/*
 * The force-impedance controller (the paper's Fig. 4, eqs. 5-8) and, without its force
 * loop, the new impedance structure (Fig. 2, eqs. 5-6). The C twin of
 * forceimpedance.laws.force_impedance (law "force_impedance").
 *
 * Per axis: the contact admittance Mf xD'' + Bf xD' + Kf xD = -fe (eq. 5, discretised
 * exactly under a zero-order hold of fe), the free-space error dynamics about
 * xd + xD + u through Kx (eq. 6, Fig. 4), u = u_push + u_pull the two one-sided limited
 * integrators u' = (KF/Kf) (limit - fe) of eq. 8 (u_push <= 0 caps the pushing force at
 * fd, u_pull >= 0 the pulling one at alpha fd).
 */
#ifndef FORCEIMPEDANCE_FORCE_IMPEDANCE_H
#define FORCEIMPEDANCE_FORCE_IMPEDANCE_H

#include "forceimpedance/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Per-axis parameters (the fields of the Python PARAMS record, in its order). */
typedef struct {
    fic_params_head head; /* max_age [-], Mx [kg], Bx [N s/m] */
    double Kx;            /* free-space stiffness [N/m] */
    double Mf, Bf, Kf;    /* contact impedance [kg, N s/m, N/m] */
    double gi;            /* the limited integrators' gain per period, T KF / Kf [m/N] */
    double alpha;         /* pull limit factor [-]: the pulling force is capped at alpha fd */
    /* ZOH of the admittance: [xD, vD]+ = [[p00, p01], [p10, p11]] [xD, vD] + [g0, g1] fe */
    double p00, p01, p10, p11, g0, g1;
} fic_force_impedance_axis_params;

/** Per-axis state (the Python STATE record). */
typedef struct {
    fic_state_head head; /* age [periods] */
    double x_delta;      /* contact displacement [m] */
    double v_delta;      /* its rate [m/s] */
    double u_push;       /* push integrator [m], <= 0 */
    double u_pull;       /* pull integrator [m], >= 0 */
} fic_force_impedance_axis_state;

typedef struct {
    int n_axes; /* 1..FIC_MAX_AXES */
    fic_force_impedance_axis_params axis[FIC_MAX_AXES];
} fic_force_impedance_params;

typedef struct {
    fic_force_impedance_axis_state axis[FIC_MAX_AXES];
} fic_force_impedance_state;

/**
 * Fill the parameters from physical gains (what the Python pack computes).
 *
 * period: the controller period T [s], in [1e-6, 1];
 * free[i], contact[i]: Mx, Bx, Kx and Mf, Bf, Kf of axis i, within the Python ranges
 *   (forceimpedance.controllers.gains.GAIN_RANGES: translational M in [1e-3, 1e6] kg,
 *   B in (0, 1e10] N s/m, K in [0, 1e12] N/m; rotational M in [1e-7, 1e4] kg m^2,
 *   B in (0, 1e8], K in [0, 1e10]);
 * KF[i]: force-loop integral gain [1/s] in [0, 1e9] (0: no force loop on that axis; an
 *   axis with KF > 0 needs Kx, Kf >= 1e-100); KF == NULL: no force loop at all, the new
 *   impedance structure (alpha is then ignored and 0);
 * alpha[i]: pull limit factor [-], finite, >= 0 (NULL: 0.25, the Python default);
 * max_age: periods of stale or invalid data ridden through, >= 0.
 * Returns FIC_OK, or the first failed check (p is then left in an unspecified state).
 */
fic_status fic_force_impedance_init(fic_force_impedance_params *p, int n_axes, double period,
                                    const fic_mbk *free, const fic_mbk *contact,
                                    const double *KF, const double *alpha, int max_age);

/** Every state field zero (as before any contact), the age included. */
void fic_force_impedance_reset(fic_force_impedance_state *s);

/**
 * Advance every axis one period: writes out (acc_ref, x_ref, v_ref and the fault bits of
 * every axis: FIC_F_* of common.h; an axis with invalid inputs keeps its outputs) and
 * advances s. Returns the OR of the axes' fault bits.
 */
unsigned fic_force_impedance_step(const fic_force_impedance_params *p,
                                  fic_force_impedance_state *s, const fic_input *in,
                                  fic_output *out);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_FORCE_IMPEDANCE_H */
