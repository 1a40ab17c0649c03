/* Eigen baseline stage solvers (bench_eigen.cpp), callable from C. */
#ifndef BENCH_EIGEN_H
#define BENCH_EIGEN_H
#ifdef __cplusplus
extern "C" {
#endif
void *bl_eigen_dense_new(void);
void bl_eigen_dense_free(void *ctx);
int bl_eigen_dense_solve(void *ctx, int dim, const int *Ap, const int *Ai, const double *Ax, double *rhs);
void *bl_eigen_sparselu_new(void);
void bl_eigen_sparselu_free(void *ctx);
int bl_eigen_sparselu_solve(void *ctx, int dim, const int *Ap, const int *Ai, const double *Ax, double *rhs);
#ifdef __cplusplus
}
#endif
#endif
