/* Benchmark and test hooks (not part of the public API): let bench/ run the very same model and
 * RK4 steps with another linear solver, for side-by-side baselines. */
#ifndef PTDYN_BENCH_H
#define PTDYN_BENCH_H
#include "ptdyn.h"

/** A replacement stage solver: solve K x = rhs in place (K in CSC, dim x dim, borrowed); return 0 on success. */
typedef int (*ptd_bench_solve_fn)(void *ctx, int dim, const int *Ap, const int *Ai, const double *Ax, double *rhs);
/** Route every solve of the model through fn (NULL restores the built-in KLU / dense-operator path). */
void ptd_bench_set_solver(ptd_model *model, ptd_bench_solve_fn fn, void *ctx);
/** The CSC augmented matrix of the current active set (borrowed, owned by the model); 0 on success. */
int ptd_bench_current_matrix(ptd_model *model, int *dim, const int **Ap, const int **Ai, const double **Ax);
/** Number of active sets whose factorization is cached now. */
int ptd_bench_cached_sets(const ptd_model *model);
#endif
