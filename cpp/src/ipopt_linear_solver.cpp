#include "ipopt_linear_solver.hpp"

#include <HSLLoader.h>
#include <amd.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numeric>
#include <vector>

extern "C" {
#include <ldl.h>
}

namespace vgc::detail {

namespace {

// The MA27 calling convention, as Ipopt's Ma27TSolverInterface uses it: the analysis gets the
// pattern (1-based triplets, either triangle, duplicates summed) and keeps the pivot order in IKEEP;
// each factorisation gets the values in A(1:NZ) and leaves the factors in A and IW, which Ipopt
// sizes from INFO(5) and INFO(6) of the analysis and hands to every solve. Only IKEEP (3n), A and
// IW live from one call to the next.
//
// IKEEP after the analysis: the AMD order P, the elimination tree's parents, L's column counts.
// IW after a factorisation: n, nnz(L), Lp (n + 1), Li (nnz(L)), P (n). A: Lx (nnz(L)), D (n).
constexpr int kHeader = 2;

int integersNeeded(int n, int nnz_l) { return kHeader + (n + 1) + nnz_l + n; }
int realsNeeded(int n, int nnz_l) { return nnz_l + n; }

/// The full symmetric matrix (both triangles, duplicates kept: LDL sums them) in compressed columns.
struct Columns {
  std::vector<int> p, i;
  std::vector<double> x;
};

/// Work arrays of a thread's factorisations, kept between calls: an SQP makes thousands of them.
struct Scratch {
  Columns matrix;
  std::vector<int> next, pinv, pattern, flag, fill;
  std::vector<double> y;
};

Scratch& scratch() {
  thread_local Scratch instance;
  return instance;
}

/// Columns of the triplets (1-based); false when an index is out of range.
bool assemble(int n, int nz, const int* irn, const int* icn, const double* values, Columns& out,
              std::vector<int>& next) {
  out.p.assign(n + 1, 0);
  for (int e = 0; e < nz; ++e) {
    const int r = irn[e] - 1, c = icn[e] - 1;
    if (r < 0 || r >= n || c < 0 || c >= n) return false;
    ++out.p[c + 1];
    if (r != c) ++out.p[r + 1];
  }
  for (int k = 0; k < n; ++k) out.p[k + 1] += out.p[k];
  next.assign(out.p.begin(), out.p.end() - 1);
  out.i.resize(out.p[n]);
  out.x.resize(values != nullptr ? out.p[n] : 0);
  for (int e = 0; e < nz; ++e) {
    const int r = irn[e] - 1, c = icn[e] - 1;
    for (const auto& [row, column] : {std::pair{r, c}, std::pair{c, r}}) {
      const int slot = next[column]++;
      out.i[slot] = row;
      if (values != nullptr) out.x[slot] = values[e];
      if (r == c) break;
    }
  }
  return true;
}

void ma27id(int* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
}

void ma27ad(int* n_in, int* nz_in, const int* irn, const int* icn, int*, int*, int* ikeep, int*, int* nsteps, int*,
            int*, double*, int* info, double* ops) {
  const int n = *n_in, nz = *nz_in;
  std::fill(info, info + 20, 0);
  *nsteps = 1;
  *ops = 0.0;
  Scratch& work = scratch();
  Columns& a = work.matrix;
  if (!assemble(n, nz, irn, icn, nullptr, a, work.next)) {
    info[0] = 1;  // MA27's flag for an index out of range
    return;
  }
  double control[AMD_CONTROL], statistics[AMD_INFO];
  amd_defaults(control);
  const int status = amd_order(n, a.p.data(), a.i.data(), ikeep, control, statistics);
  if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED) {
    info[0] = -1;
    return;
  }
  int* const parent = ikeep + n;
  int* const counts = ikeep + 2 * n;
  std::vector<int> lp(n + 1);
  work.flag.resize(n), work.pinv.resize(n);
  ldl_symbolic(n, a.p.data(), a.i.data(), lp.data(), parent, counts, work.flag.data(), ikeep, work.pinv.data());
  const int nnz_l = lp[n];
  *ops = statistics[AMD_NMULTSUBS_LDL];
  info[4] = realsNeeded(n, nnz_l);
  info[5] = integersNeeded(n, nnz_l);
}

void ma27bd(int* n_in, int* nz_in, const int* irn, const int* icn, double* a_io, int* la, int* iw, int* liw, int* ikeep,
            int*, int* maxfrt, int*, int*, double*, int* info) {
  const int n = *n_in, nz = *nz_in;
  std::fill(info, info + 20, 0);
  Scratch& work = scratch();
  Columns& a = work.matrix;
  if (!assemble(n, nz, irn, icn, a_io, a, work.next)) {
    info[0] = 1;
    return;
  }
  const int* const counts = ikeep + 2 * n;
  const int nnz_l = std::accumulate(counts, counts + n, 0);
  if (*liw < integersNeeded(n, nnz_l)) {
    info[0] = -3, info[1] = integersNeeded(n, nnz_l);
    return;
  }
  if (*la < realsNeeded(n, nnz_l)) {
    info[0] = -4, info[1] = realsNeeded(n, nnz_l);
    return;
  }
  iw[0] = n, iw[1] = nnz_l;
  int* const lp = iw + kHeader;
  int* const li = lp + n + 1;
  int* const perm = li + nnz_l;
  work.pinv.resize(n);
  lp[0] = 0;
  for (int k = 0; k < n; ++k) lp[k + 1] = lp[k] + counts[k], work.pinv[ikeep[k]] = k;
  std::copy(ikeep, ikeep + n, perm);
  double* const lx = a_io;
  double* const d = a_io + nnz_l;
  work.y.resize(n), work.pattern.resize(n), work.flag.resize(n), work.fill.resize(n);
  const int rank = ldl_numeric(n, a.p.data(), a.i.data(), a.x.data(), lp, ikeep + n, work.fill.data(), li, lx, d,
                               work.y.data(), work.pattern.data(), work.flag.data(), perm, work.pinv.data());
  *maxfrt = n;  // the solve's work array W: one vector
  // A zero pivot, or one that overflowed, is a singular matrix to Ipopt, which then perturbs it.
  if (rank < n || !std::all_of(d, d + n, [](double v) { return std::isfinite(v); })) {
    info[0] = 3, info[1] = rank;
    return;
  }
  info[14] = static_cast<int>(std::count_if(d, d + n, [](double v) { return v < 0.0; }));
}

void ma27cd(int* n_in, double* a, int*, int* iw, int*, double* w, int*, double* rhs, int*, int*, int*, double*) {
  const int n = *n_in;
  const int nnz_l = iw[1];
  int* const lp = iw + kHeader;
  int* const li = lp + n + 1;
  int* const perm = li + nnz_l;
  const double* const d = a + nnz_l;
  ldl_perm(n, w, rhs, perm);
  ldl_lsolve(n, w, lp, li, a);
  ldl_dsolve(n, w, const_cast<double*>(d));
  ldl_ltsolve(n, w, lp, li, a);
  ldl_permt(n, rhs, w, perm);
}

}  // namespace

void useLdlLinearSolver() {
  static std::once_flag installed;
  std::call_once(installed, [] { LSL_setMA27(ma27ad, ma27bd, ma27cd, ma27id); });
}

}  // namespace vgc::detail
