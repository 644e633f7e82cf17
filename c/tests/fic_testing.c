/* Test and benchmark support: see fic_testing.h. Not part of the core (it allocates and
 * reads the clock). */
#define _POSIX_C_SOURCE 199309L

#include "fic_testing.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "forceimpedance/forceimpedance.h"

/* A law of the table: its records and its step, through void pointers. */
typedef struct {
    const char *name;
    size_t p_size, s_size; /* bytes of one axis's records */
    size_t p_axis;         /* offset of the axis records in the parameter struct */
    unsigned (*step)(const void *p, void *s, const fic_input *in, fic_output *out);
    void (*reset)(void *s);
} fict_law;

/* Room for any law's records. */
typedef union {
    fic_force_impedance_params force_impedance;
    fic_force_pi_params force_pi;
    fic_force_impedance_adaptive_params force_impedance_adaptive;
} fict_params;
typedef union {
    fic_force_impedance_state force_impedance;
    fic_force_pi_state force_pi;
    fic_force_impedance_adaptive_state force_impedance_adaptive;
} fict_state;

#define FICT_WRAP(law)                                                                     \
    static unsigned law##_step(const void *p, void *s, const fic_input *in, fic_output *out) \
    {                                                                                      \
        return fic_##law##_step((const fic_##law##_params *)p, (fic_##law##_state *)s, in,  \
                                out);                                                      \
    }                                                                                      \
    static void law##_reset(void *s) { fic_##law##_reset((fic_##law##_state *)s); }

#define FICT_ENTRY(law)                                                                    \
    {                                                                                      \
        #law, sizeof(fic_##law##_axis_params), sizeof(fic_##law##_axis_state),             \
            offsetof(fic_##law##_params, axis), law##_step, law##_reset                     \
    }

/* One line each per law (a new law: its FICT_WRAP and its FICT_ENTRY). */
FICT_WRAP(force_impedance)
FICT_WRAP(impedance)
FICT_WRAP(hybrid)
FICT_WRAP(parallel)
FICT_WRAP(force_tracking)
FICT_WRAP(force_impedance_adaptive)

static const fict_law LAWS[] = {
    FICT_ENTRY(force_impedance), FICT_ENTRY(impedance), FICT_ENTRY(hybrid),
    FICT_ENTRY(parallel),        FICT_ENTRY(force_tracking), FICT_ENTRY(force_impedance_adaptive),
};

#define N_LAWS ((int)(sizeof LAWS / sizeof LAWS[0]))

int fict_n_laws(void) { return N_LAWS; }
const char *fict_law_name(int k) { return (k >= 0 && k < N_LAWS) ? LAWS[k].name : NULL; }
int fict_n_params(int k) { return (k >= 0 && k < N_LAWS) ? (int)(LAWS[k].p_size / 8) : -1; }
int fict_n_state(int k) { return (k >= 0 && k < N_LAWS) ? (int)(LAWS[k].s_size / 8) : -1; }

int fict_find(const char *name)
{
    int k;
    for (k = 0; k < N_LAWS; ++k) {
        if (strcmp(LAWS[k].name, name) == 0) {
            return k;
        }
    }
    return -1;
}

/* The parameter struct of law k from Python's rows (n_axes first, then the axis records:
 * every law's parameter struct starts with its int n_axes). */
static int load(int k, int n_axes, const double *params, fict_params *p)
{
    if (k < 0 || k >= N_LAWS || n_axes < 1 || n_axes > FIC_MAX_AXES) {
        return -1;
    }
    memset(p, 0, sizeof *p);
    memcpy(p, &n_axes, sizeof n_axes);
    memcpy((char *)p + LAWS[k].p_axis, params, (size_t)n_axes * LAWS[k].p_size);
    return 0;
}

static void to_input(const double *row, int n, fic_input *in)
{
    int i;
    fic_input_init(in);
    for (i = 0; i < n; ++i) {
        in->x[i] = row[0 * n + i];
        in->v[i] = row[1 * n + i];
        in->fe[i] = row[2 * n + i];
        in->xd[i] = row[3 * n + i];
        in->vd[i] = row[4 * n + i];
        in->ad[i] = row[5 * n + i];
        in->fd[i] = row[6 * n + i];
        in->health[i] = (unsigned)row[7 * n + i];
    }
}

int fict_run(int k, int n_axes, const double *params, const double *state0, long n_steps,
             const double *inputs, const unsigned char *reset, double *outputs,
             double *states)
{
    fict_params p;
    fict_state s;
    fic_input in;
    fic_output out;
    const fict_law *law;
    size_t s_bytes;
    long t;
    int i;
    if (load(k, n_axes, params, &p) != 0) {
        return -1;
    }
    law = &LAWS[k];
    s_bytes = (size_t)n_axes * law->s_size;
    memset(&s, 0, sizeof s);
    memcpy(&s, state0, s_bytes); /* every state struct is its axis array */
    fic_output_init(&out);
    for (t = 0; t < n_steps; ++t) {
        double *o = outputs + t * 4 * n_axes;
        if (reset[t]) {
            law->reset(&s);
        }
        to_input(inputs + t * 8 * n_axes, n_axes, &in);
        law->step(&p, &s, &in, &out);
        for (i = 0; i < n_axes; ++i) {
            o[0 * n_axes + i] = out.acc_ref[i];
            o[1 * n_axes + i] = out.x_ref[i];
            o[2 * n_axes + i] = out.v_ref[i];
            o[3 * n_axes + i] = (double)out.fault[i];
        }
        memcpy(states + t * (long)(s_bytes / 8), &s, s_bytes);
    }
    return 0;
}

static double now_ns(clockid_t clock)
{
    struct timespec ts;
    clock_gettime(clock, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int bench(clockid_t clock, int k, int n_axes, const double *params, long n_inputs,
                 const double *inputs, long n_blocks, long block_len, double *block_ns)
{
    fict_params p;
    fict_state s;
    fic_output out;
    fic_input *in;
    const fict_law *law;
    long b, j, c = 0;
    volatile unsigned sink = 0u;
    if (load(k, n_axes, params, &p) != 0 || n_inputs < 1) {
        return -1;
    }
    law = &LAWS[k];
    in = (fic_input *)malloc((size_t)n_inputs * sizeof *in);
    if (in == NULL) {
        return -1;
    }
    for (j = 0; j < n_inputs; ++j) {
        to_input(inputs + j * 8 * n_axes, n_axes, &in[j]);
    }
    memset(&s, 0, sizeof s);
    law->reset(&s);
    fic_output_init(&out);
    for (b = 0; b < n_blocks; ++b) {
        unsigned acc = 0u;
        double t0 = now_ns(clock);
        for (j = 0; j < block_len; ++j) {
            acc |= law->step(&p, &s, &in[c], &out);
            c = (c + 1 == n_inputs) ? 0 : c + 1;
        }
        block_ns[b] = (now_ns(clock) - t0) / (double)block_len;
        sink |= acc;
    }
    free(in);
    (void)sink;
    return 0;
}

int fict_bench(int k, int n_axes, const double *params, long n_inputs, const double *inputs,
               long n_blocks, long block_len, double *block_ns)
{
    return bench(CLOCK_MONOTONIC, k, n_axes, params, n_inputs, inputs, n_blocks, block_len,
                 block_ns);
}

int fict_bench_cpu(int k, int n_axes, const double *params, long n_inputs, const double *inputs,
                   long n_blocks, long block_len, double *block_ns)
{
    return bench(CLOCK_THREAD_CPUTIME_ID, k, n_axes, params, n_inputs, inputs, n_blocks,
                 block_len, block_ns);
}
