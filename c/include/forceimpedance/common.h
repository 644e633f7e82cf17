/*
 * forceimpedance C99 core: what every law shares.
 *
 * Units are SI throughout: positions [m], velocities [m/s], accelerations [m/s^2],
 * forces [N] on translational axes; [rad], [rad/s], [rad/s^2], [N m] on rotational ones
 * (axes 0..2 translational x, y, z; 3..5 rotational about x, y, z).
 *
 * Every law has a parameter struct and a state struct, each an array of per-axis records
 * (up to FIC_MAX_AXES). A per-axis record is a struct of doubles only, whose fields are in
 * the order of the Python law's PARAMS / STATE record (forceimpedance.laws.*), headed by
 * fic_params_head / fic_state_head: a record packed in Python can be copied into it as it
 * is.
 *
 * The step of every law is wrapped by the same guard as the Python kernels'
 * (src/forceimpedance/kernels/controller.py, controller_step): validity, stale data, the
 * safe stop, the fault bits below. The core allocates nothing, has no global state and does
 * no I/O; it needs only <math.h>.
 */
#ifndef FORCEIMPEDANCE_COMMON_H
#define FORCEIMPEDANCE_COMMON_H

#ifdef __cplusplus
extern "C" {
#endif

/** The most task-space axes a controller has. */
#define FIC_MAX_AXES 6

/* Bits of the health input (set by the sensor and actuator drivers) and of the fault
 * output: the same values as forceimpedance.kernels.controller. */
/** output: a non-finite or out-of-range input this step (outputs held, state not advanced) */
#define FIC_F_INVALID 1u
/** health: the force sensor delivered no new sample (its last one is passed again) */
#define FIC_F_STALE 2u
/** health: the force reading is at the sensor's range (a lower bound of the true force) */
#define FIC_F_FORCE_SAT 4u
/** health: an actuator was at its limit (the integrators are frozen this step) */
#define FIC_F_ACT_SAT 8u
/** output: stale or invalid for more than max_age periods: safe stop */
#define FIC_F_DROPOUT 16u
/** The bits of a health word that are read (the others are ignored). */
#define FIC_HEALTH_BITS (FIC_F_STALE | FIC_F_FORCE_SAT | FIC_F_ACT_SAT)
/** Periods of stale or invalid data ridden through by default (10 ms at 500 Hz). */
#define FIC_DEFAULT_MAX_AGE 5

/** Status of an init function. */
typedef enum {
    FIC_OK = 0,
    FIC_E_AXES = 1,    /* n_axes not in 1..FIC_MAX_AXES */
    FIC_E_PERIOD = 2,  /* period not in [1e-6, 1] s */
    FIC_E_GAIN = 3,    /* a gain outside its validated range (see the law's init) */
    FIC_E_MAX_AGE = 4, /* max_age < 0 */
    FIC_E_NULL = 5     /* a required pointer is NULL */
} fic_status;

/** Second-order dynamics M s^2 + B s + K of one axis [kg, N s/m, N/m] (rotational:
 * [kg m^2, N m s/rad, N m/rad]). */
typedef struct {
    double M, B, K;
} fic_mbk;

/** First fields of every law's per-axis parameter record. */
typedef struct {
    double max_age; /* periods [-] of stale or invalid data ridden through (an integer) */
    double Mx;      /* free-space inertia [kg] the safe stop brakes with */
    double Bx;      /* free-space damping [N s/m] the safe stop brakes with */
} fic_params_head;

/** First field of every law's per-axis state record. */
typedef struct {
    double age; /* periods [-] since the last valid, fresh measurement */
} fic_state_head;

/** One period's inputs, per axis (only the first n_axes entries are read). */
typedef struct {
    double x[FIC_MAX_AXES];  /* measured position [m] */
    double v[FIC_MAX_AXES];  /* measured velocity [m/s] */
    double fe[FIC_MAX_AXES]; /* measured contact force [N], positive pushing back */
    double xd[FIC_MAX_AXES]; /* desired position [m] */
    double vd[FIC_MAX_AXES]; /* desired velocity [m/s] */
    double ad[FIC_MAX_AXES]; /* desired acceleration [m/s^2] */
    /* force limit >= 0 [N] (INFINITY: none); the baselines: the desired force */
    double fd[FIC_MAX_AXES];
    /* health bits from the drivers: FIC_F_STALE, FIC_F_FORCE_SAT, FIC_F_ACT_SAT; a word
     * of 64 or more is read as 0, as the Python kernels read it */
    unsigned health[FIC_MAX_AXES];
} fic_input;

/** One period's outputs, per axis. Keep one fic_output per controller from step to
 * step: an axis whose inputs are invalid keeps its previous outputs in it (zero before any
 * valid step: start from fic_output_init or a zero-initialised struct). */
typedef struct {
    double acc_ref[FIC_MAX_AXES]; /* acceleration reference for the inner loop [m/s^2] */
    double x_ref[FIC_MAX_AXES];   /* compliant position reference [m] */
    double v_ref[FIC_MAX_AXES];   /* compliant velocity reference [m/s] */
    unsigned fault[FIC_MAX_AXES]; /* fault bits (0: none) */
} fic_output;

/** Zero every output (as before any step). */
void fic_output_init(fic_output *out);

/** A neutral input: every measurement and reference 0, fd = +inf (no limit), health 0. */
void fic_input_init(fic_input *in);

/**
 * The exact zero-order-hold discretisation of the contact admittance
 * Mf xD'' + Bf xD' + Kf xD = -fe over one period:
 * [xD, vD]+ = [[c[0], c[1]], [c[2], c[3]]] [xD, vD] + [c[4], c[5]] fe.
 * The exponential of the augmented 3x3 matrix, by scaling and squaring of its Taylor
 * series (not scipy's Pade algorithm: the coefficients agree with
 * forceimpedance.laws.force_impedance.zoh_coefficients to the bound stated in c/README.md,
 * not bit for bit).
 */
void fic_zoh(double period, double mf, double bf, double kf, double c[6]);

#ifdef __cplusplus
}
#endif

#endif /* FORCEIMPEDANCE_COMMON_H */
