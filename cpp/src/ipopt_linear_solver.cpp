#include "ipopt_linear_solver.hpp"

#include <HSLLoader.h>
#include <amd.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <vector>

extern "C" {
#include <ldl.h>
}

namespace vgc::detail {

namespace {

// The MA27 calling convention, as Ipopt's Ma27TSolverInterface uses it: the analysis gets the
// pattern (1-based triplets, either triangle, duplicates summed) and keeps the pivot order in IKEEP;
// each factorisation gets the values in A(1:NZ) and leaves the factors in A and IW, which Ipopt
// sizes from INFO(5) and INFO(6) of the analysis and hands to every solve.
//
// IKEEP after the analysis: the AMD order P (MA27's pivot order; Ipopt only keeps it).
// IW after a factorisation: n, nnz(L), Lp (n + 1), Li (nnz(L)), P (n). A: Lx (nnz(L)), D (n).
constexpr int kHeader = 2;

int integersNeeded(int n, int nnz_l) { return kHeader + (n + 1) + nnz_l + n; }
int realsNeeded(int n, int nnz_l) { return nnz_l + n; }

/// The analysis of one pattern, and where each of its triplets goes in the permuted matrix P A P'
/// (upper triangle, compressed columns, duplicates in slots of their own: LDL sums them).
///
/// A thread keeps the last one it made: the SQP's consecutive QPs, and every factorisation of one
/// QP, mostly share their pattern, and then neither the ordering nor the permutation is redone.
struct Analysis {
  int n = -1;
  std::vector<int> rows, columns;  // the pattern as given (1-based)
  std::vector<int> order;          // P: the AMD order
  std::vector<int> parent, lp;     // elimination tree, L's column starts
  std::vector<int> li;             // L's row indices, column by column
  std::vector<int> row_p, row_i;   // each row of L: its columns, in the order LDL eliminates them
  std::vector<int> permuted_p, permuted_i, slot;
  double ops = 0.0;
  int nnzL() const { return lp[n]; }
};

/// Work arrays of a thread's factorisations, kept between calls: an SQP makes thousands of them.
struct Scratch {
  Analysis analysis;
  std::vector<int> both_p, both_i, next, pinv, pattern, flag, fill;
  std::vector<double> x, y;
};

Scratch& scratch() {
  thread_local Scratch instance;
  return instance;
}

/// The structure of ldl_numeric's up-looking factorisation, which depends on the pattern alone:
/// for each row k of L, the columns that row k's elimination visits (the elimination tree's reach
/// of A's column k, in the order ldl_numeric finds them), and where each entry of L lands. The
/// numeric factorisation then repeats only the arithmetic, which ldl_numeric interleaves with
/// finding the pattern again each time: on the SQP's KKT systems (order 670, 5,800 entries in L,
/// 52,000 multiply-adds) that took a sixth of its instructions.
void recordRows(int n, Analysis& a, Scratch& work) {
  a.li.resize(a.lp[n]);
  a.row_p.assign(n + 1, 0);
  a.row_i.resize(a.lp[n]);
  work.flag.assign(n, -1);
  work.fill.assign(n, 0);  // entries of each column so far
  work.pattern.resize(n);
  int entries = 0;
  for (int k = 0; k < n; ++k) {
    int top = n;
    work.flag[k] = k;
    for (int p = a.permuted_p[k]; p < a.permuted_p[k + 1]; ++p) {
      int i = a.permuted_i[p];
      int length = 0;
      for (; work.flag[i] != k; i = a.parent[i]) {
        work.pattern[length++] = i;
        work.flag[i] = k;
      }
      while (length > 0) work.pattern[--top] = work.pattern[--length];
    }
    for (; top < n; ++top) {
      const int i = work.pattern[top];
      a.row_i[entries++] = i;
      a.li[a.lp[i] + work.fill[i]++] = k;
    }
    a.row_p[k + 1] = entries;
  }
}

/// ldl_numeric's arithmetic, operation for operation, on the recorded rows (x: P A P' in its
/// columns, y: n zeros, left so). Returns the rank: n, or the row of the first zero pivot.
int factorise(const Analysis& a, const double* x, double* lx, double* d, double* y, int* filled) {
  const int n = a.n;
  std::fill(filled, filled + n, 0);
  for (int k = 0; k < n; ++k) {
    y[k] = 0.0;
    for (int p = a.permuted_p[k]; p < a.permuted_p[k + 1]; ++p) y[a.permuted_i[p]] += x[p];
    d[k] = y[k];
    y[k] = 0.0;
    for (int t = a.row_p[k]; t < a.row_p[k + 1]; ++t) {
      const int i = a.row_i[t];
      const double yi = y[i];
      y[i] = 0.0;
      const int end = a.lp[i] + filled[i];
      for (int p = a.lp[i]; p < end; ++p) y[a.li[p]] -= lx[p] * yi;
      const double l_ki = yi / d[i];
      d[k] -= l_ki * yi;
      lx[end] = l_ki;
      ++filled[i];
    }
    if (d[k] == 0.0) return k;
  }
  return n;
}

/// The thread's analysis of the pattern, made now unless it is the last one. Returns 0, or MA27's
/// INFO(1) for the failure: 1 for an index out of range, -1 when AMD fails.
int analyse(int n, int nz, const int* irn, const int* icn, Scratch& work) {
  Analysis& a = work.analysis;
  if (a.n == n && static_cast<int>(a.rows.size()) == nz && std::equal(irn, irn + nz, a.rows.begin()) &&
      std::equal(icn, icn + nz, a.columns.begin())) {
    return 0;
  }
  a.n = -1;  // until the analysis below is complete
  // Both triangles, which AMD orders best.
  work.both_p.assign(n + 1, 0);
  for (int e = 0; e < nz; ++e) {
    const int r = irn[e] - 1, c = icn[e] - 1;
    if (r < 0 || r >= n || c < 0 || c >= n) return 1;
    ++work.both_p[c + 1];
    if (r != c) ++work.both_p[r + 1];
  }
  for (int k = 0; k < n; ++k) work.both_p[k + 1] += work.both_p[k];
  work.next.assign(work.both_p.begin(), work.both_p.end() - 1);
  work.both_i.resize(work.both_p[n]);
  for (int e = 0; e < nz; ++e) {
    const int r = irn[e] - 1, c = icn[e] - 1;
    work.both_i[work.next[c]++] = r;
    if (r != c) work.both_i[work.next[r]++] = c;
  }
  a.order.resize(n);
  double control[AMD_CONTROL], statistics[AMD_INFO];
  amd_defaults(control);
  const int status = amd_order(n, work.both_p.data(), work.both_i.data(), a.order.data(), control, statistics);
  if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED) return -1;
  a.ops = statistics[AMD_NMULTSUBS_LDL];
  // P A P', upper triangle: triplet (r, c) lands in column max(P'r, P'c).
  work.pinv.resize(n);
  for (int k = 0; k < n; ++k) work.pinv[a.order[k]] = k;
  a.permuted_p.assign(n + 1, 0);
  a.slot.resize(nz);
  for (int e = 0; e < nz; ++e) {
    const int r = work.pinv[irn[e] - 1], c = work.pinv[icn[e] - 1];
    ++a.permuted_p[std::max(r, c) + 1];
  }
  for (int k = 0; k < n; ++k) a.permuted_p[k + 1] += a.permuted_p[k];
  work.next.assign(a.permuted_p.begin(), a.permuted_p.end() - 1);
  a.permuted_i.resize(nz);
  for (int e = 0; e < nz; ++e) {
    const int r = work.pinv[irn[e] - 1], c = work.pinv[icn[e] - 1];
    a.slot[e] = work.next[std::max(r, c)]++;
    a.permuted_i[a.slot[e]] = std::min(r, c);
  }
  a.parent.resize(n), a.lp.resize(n + 1);
  work.flag.resize(n), work.fill.resize(n);
  ldl_symbolic(n, a.permuted_p.data(), a.permuted_i.data(), a.lp.data(), a.parent.data(), work.fill.data(),
               work.flag.data(), nullptr, nullptr);
  recordRows(n, a, work);
  a.rows.assign(irn, irn + nz);
  a.columns.assign(icn, icn + nz);
  a.n = n;
  return 0;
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
  info[0] = analyse(n, nz, irn, icn, work);
  if (info[0] != 0) return;
  const Analysis& a = work.analysis;
  std::copy(a.order.begin(), a.order.end(), ikeep);
  *ops = a.ops;
  info[4] = realsNeeded(n, a.nnzL());
  info[5] = integersNeeded(n, a.nnzL());
}

void ma27bd(int* n_in, int* nz_in, const int* irn, const int* icn, double* a_io, int* la, int* iw, int* liw, int*, int*,
            int* maxfrt, int*, int*, double*, int* info) {
  const int n = *n_in, nz = *nz_in;
  std::fill(info, info + 20, 0);
  Scratch& work = scratch();
  // Ipopt factorises the pattern it analysed: the thread's last analysis, unless another solve
  // on this thread analysed a different one since.
  info[0] = analyse(n, nz, irn, icn, work);
  if (info[0] != 0) return;
  Analysis& a = work.analysis;  // LDL's arguments are not const
  const int nnz_l = a.nnzL();
  if (*liw < integersNeeded(n, nnz_l)) {
    info[0] = -3, info[1] = integersNeeded(n, nnz_l);
    return;
  }
  if (*la < realsNeeded(n, nnz_l)) {
    info[0] = -4, info[1] = realsNeeded(n, nnz_l);
    return;
  }
  work.x.resize(nz);
  for (int e = 0; e < nz; ++e) work.x[a.slot[e]] = a_io[e];  // before the factors overwrite A
  iw[0] = n, iw[1] = nnz_l;
  int* const lp = iw + kHeader;
  int* const li = lp + n + 1;
  int* const perm = li + nnz_l;
  std::copy(a.lp.begin(), a.lp.end(), lp);
  std::copy(a.li.begin(), a.li.end(), li);
  std::copy(a.order.begin(), a.order.end(), perm);
  double* const lx = a_io;
  double* const d = a_io + nnz_l;
  work.y.assign(n, 0.0), work.fill.resize(n);
  const int rank = factorise(a, work.x.data(), lx, d, work.y.data(), work.fill.data());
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
