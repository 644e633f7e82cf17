/*
 * Test and benchmark support (not part of the core): a law table, a batch loop for the
 * equivalence tests (tests/test_c_core.py) and a timing loop for the benchmark
 * (benchmarks/bench_c_core.py, fic rt-check). Built into the fic_testing shared library only.
 *
 * Arrays are row-major doubles:
 *   params  (n_axes, n_params)  the Python PARAMS rows, copied into the law's struct;
 *   state0  (n_axes, n_state)   the initial state rows;
 *   inputs  (n_steps, 8, n_axes): x, v, fe, xd, vd, ad, fd, health (an integer >= 0);
 *   reset   (n_steps,)          nonzero: the law's reset before that step;
 *   outputs (n_steps, 4, n_axes): acc_ref, x_ref, v_ref, fault, after each step;
 *   states  (n_steps, n_axes, n_state): the state after each step.
 */
#ifndef FIC_TESTING_H
#define FIC_TESTING_H

/* The number of laws in the table, and law k's name and record sizes (in doubles). */
int fict_n_laws(void);
const char *fict_law_name(int k);
int fict_n_params(int k);
int fict_n_state(int k);
/* The law's index in the table, or -1. */
int fict_find(const char *name);

/* Run n_steps steps of law k from the given parameters and state (outputs zero at the
 * start); returns 0, or -1 for a bad law or axis count. */
int fict_run(int k, int n_axes, const double *params, const double *state0, long n_steps,
             const double *inputs, const unsigned char *reset, double *outputs,
             double *states);

/* The C step's time: n_blocks blocks of block_len steps, each timed with clock_gettime
 * (CLOCK_MONOTONIC), cycling over n_inputs input rows (layout of fict_run's inputs);
 * block_ns[b] = the block's time per step [ns]. Returns 0, or -1 (bad law, axes). */
int fict_bench(int k, int n_axes, const double *params, long n_inputs, const double *inputs,
               long n_blocks, long block_len, double *block_ns);

/* The same with the thread's CPU time (CLOCK_THREAD_CPUTIME_ID): fic rt-check's C column. */
int fict_bench_cpu(int k, int n_axes, const double *params, long n_inputs, const double *inputs,
                   long n_blocks, long block_len, double *block_ns);

#endif /* FIC_TESTING_H */
