// Eigen baselines for bench_ptdyn: stage solvers with the ptd_bench_solve_fn signature.
// C++17, used only by bench/.  Each solver receives the CSC augmented matrix K of the current
// active set (borrowed from the model; constant while the set does not change) and solves
// K x = rhs in place.
//
//   dense:    Eigen::PartialPivLU factor + solve at every stage.  The dense copy of K is made
//             only when the active set (the CSC arrays) changes, so the baseline is charged the
//             LU and the solve, not the CSC -> dense conversion (favourable to the baseline).
//   sparselu: Eigen::SparseLU (COLAMD): analyzePattern once per pattern, factorize + solve at
//             every stage.
#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <cstdio>
#include <new>

#include "bench_eigen.h"

namespace {

struct DenseCtx {
    const int *key_ap = nullptr;
    const double *key_ax = nullptr;
    int dim = 0;
    Eigen::MatrixXd K;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu;
    Eigen::VectorXd x;
};

struct SparseCtx {
    const int *key_ap = nullptr;
    const int *key_ai = nullptr;
    const double *key_ax = nullptr;
    int dim = 0;
    Eigen::SparseMatrix<double, Eigen::ColMajor, int> K;
    Eigen::SparseLU<Eigen::SparseMatrix<double, Eigen::ColMajor, int>, Eigen::COLAMDOrdering<int>> lu;
    Eigen::VectorXd x;
};

}  // namespace

extern "C" void *bl_eigen_dense_new(void) { return new (std::nothrow) DenseCtx; }
extern "C" void bl_eigen_dense_free(void *ctx) { delete static_cast<DenseCtx *>(ctx); }

extern "C" int bl_eigen_dense_solve(void *ctx, int dim, const int *Ap, const int *Ai, const double *Ax, double *rhs)
{
    DenseCtx *d = static_cast<DenseCtx *>(ctx);
    if (d->key_ap != Ap || d->key_ax != Ax || d->dim != dim) {
        d->K.setZero(dim, dim);
        for (int j = 0; j < dim; ++j)
            for (int p = Ap[j]; p < Ap[j + 1]; ++p) d->K(Ai[p], j) = Ax[p];
        d->lu = Eigen::PartialPivLU<Eigen::MatrixXd>(dim);
        d->x.resize(dim);
        d->key_ap = Ap;
        d->key_ax = Ax;
        d->dim = dim;
    }
    d->lu.compute(d->K);
    Eigen::Map<Eigen::VectorXd> b(rhs, dim);
    d->x.noalias() = d->lu.solve(b);
    b = d->x;
    return 0;
}

extern "C" void *bl_eigen_sparselu_new(void) { return new (std::nothrow) SparseCtx; }
extern "C" void bl_eigen_sparselu_free(void *ctx) { delete static_cast<SparseCtx *>(ctx); }

extern "C" int bl_eigen_sparselu_solve(void *ctx, int dim, const int *Ap, const int *Ai, const double *Ax, double *rhs)
{
    SparseCtx *s = static_cast<SparseCtx *>(ctx);
    if (s->key_ap != Ap || s->key_ai != Ai || s->key_ax != Ax || s->dim != dim) {
        Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int>> map(dim, dim, Ap[dim], Ap, Ai, Ax);
        s->K = map;
        s->K.makeCompressed();
        s->lu.analyzePattern(s->K);
        s->x.resize(dim);
        s->key_ap = Ap;
        s->key_ai = Ai;
        s->key_ax = Ax;
        s->dim = dim;
    }
    s->lu.factorize(s->K);
    if (s->lu.info() != Eigen::Success) return -1;
    Eigen::Map<Eigen::VectorXd> b(rhs, dim);
    s->x = s->lu.solve(b);
    b = s->x;
    return 0;
}
