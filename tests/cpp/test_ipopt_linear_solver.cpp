#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "../../cpp/src/ipopt_linear_solver.hpp"

extern "C" {
#include <ldl.h>
}

// Ipopt's MA27 entry points (libipopt's wrappers around the routines LSL_setMA27 installs), called
// here exactly as Ipopt's Ma27TSolverInterface calls them.
extern "C" {
void ma27id_(int* icntl, double* cntl);
void ma27ad_(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep, int* iw1, int* nsteps,
             int* iflag, int* icntl, double* cntl, int* info, double* ops);
void ma27bd_(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw, int* ikeep,
             int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
void ma27cd_(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs, int* iw1, int* nsteps,
             int* icntl, double* cntl);
}

namespace {

/// A symmetric matrix as Ipopt hands it over: 1-based triplets from either triangle, some split
/// into duplicates that the solver must sum.
struct Triplets {
  int n = 0;
  std::vector<int> rows, columns;
  std::vector<double> values;
};

Triplets toTriplets(const Eigen::MatrixXd& matrix, std::mt19937_64& generator) {
  Triplets t;
  t.n = static_cast<int>(matrix.rows());
  std::bernoulli_distribution coin(0.5);
  for (int c = 0; c < t.n; ++c) {
    for (int r = c; r < t.n; ++r) {
      if (matrix(r, c) == 0.0 && r != c) continue;
      const bool upper = coin(generator);
      const bool split = coin(generator);
      for (const double part : split ? std::vector<double>{0.25, 0.75} : std::vector<double>{1.0}) {
        t.rows.push_back((upper ? c : r) + 1);
        t.columns.push_back((upper ? r : c) + 1);
        t.values.push_back(part * matrix(r, c));
      }
    }
  }
  return t;
}

/// The analysis, factorisation and solve, with Ipopt's workspace protocol.
struct Factorisation {
  int info_analysis[20] = {}, info[20] = {};
  int icntl[30] = {};
  double cntl[5] = {};
  int nsteps = 0, maxfrt = 0, la = 0, liw = 0;
  std::vector<int> ikeep, iw;
  std::vector<double> a;

  void analyse(Triplets& t) {
    vgc::detail::useLdlLinearSolver();
    ma27id_(icntl, cntl);
    ikeep.assign(3 * t.n, 0);
    std::vector<int> iw_analysis(2 * (2 * t.values.size() + 3 * t.n + 1)), iw1(2 * t.n);
    int nz = static_cast<int>(t.values.size()), liw_analysis = static_cast<int>(iw_analysis.size()), iflag = 0;
    double ops = 0.0;
    ma27ad_(&t.n, &nz, t.rows.data(), t.columns.data(), iw_analysis.data(), &liw_analysis, ikeep.data(), iw1.data(),
            &nsteps, &iflag, icntl, cntl, info_analysis, &ops);
    la = std::max(nz, info_analysis[4]);
    liw = info_analysis[5];
  }

  void factorise(Triplets& t) {
    a.assign(std::max<std::size_t>(la, t.values.size()), 0.0);
    std::copy(t.values.begin(), t.values.end(), a.begin());
    iw.assign(liw, 0);
    std::vector<int> iw1(2 * t.n);
    int nz = static_cast<int>(t.values.size());
    ma27bd_(&t.n, &nz, t.rows.data(), t.columns.data(), a.data(), &la, iw.data(), &liw, ikeep.data(), &nsteps, &maxfrt,
            iw1.data(), icntl, cntl, info);
  }

  Eigen::VectorXd solve(int n, const Eigen::VectorXd& rhs) {
    Eigen::VectorXd x = rhs;
    std::vector<double> w(maxfrt);
    std::vector<int> iw1(nsteps);
    ma27cd_(&n, a.data(), &la, iw.data(), &liw, w.data(), &maxfrt, x.data(), iw1.data(), &nsteps, icntl, cntl);
    return x;
  }
};

/// [H J^T; J -C]: H positive definite and banded (a trajectory's cost), J sparse, C >= 0 diagonal.
Eigen::MatrixXd kktMatrix(int variables, int rows, double regularisation, std::mt19937_64& generator) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::uniform_int_distribution<int> column(0, variables - 1);
  Eigen::MatrixXd matrix = Eigen::MatrixXd::Zero(variables + rows, variables + rows);
  for (int i = 0; i < variables; ++i) {
    matrix(i, i) = 4.0 + uniform(generator);
    for (int j = i + 1; j < std::min(variables, i + 3); ++j) matrix(i, j) = matrix(j, i) = 0.5 * uniform(generator);
  }
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < 3; ++k) {
      const int c = column(generator);
      matrix(variables + r, c) = matrix(c, variables + r) = uniform(generator);
    }
    matrix(variables + r, variables + r) = -regularisation * (1.0 + 0.5 * uniform(generator));
  }
  return matrix;
}

TEST(IpoptLinearSolver, SolvesQuasiDefiniteSystemsAndCountsTheirNegativeEigenvalues) {
  std::mt19937_64 generator(7);
  for (const auto& [variables, rows] : {std::pair{12, 5}, std::pair{60, 40}, std::pair{200, 150}}) {
    const Eigen::MatrixXd matrix = kktMatrix(variables, rows, 1e-3, generator);
    Triplets triplets = toTriplets(matrix, generator);
    Factorisation factorisation;
    factorisation.analyse(triplets);
    ASSERT_EQ(factorisation.info_analysis[0], 0);
    factorisation.factorise(triplets);
    ASSERT_EQ(factorisation.info[0], 0);
    // Sylvester's law of inertia: as many negative pivots as the matrix has negative eigenvalues.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(matrix);
    EXPECT_EQ(factorisation.info[14], (eigen.eigenvalues().array() < 0.0).count());
    const Eigen::VectorXd rhs = Eigen::VectorXd::Random(variables + rows);
    const Eigen::VectorXd x = factorisation.solve(variables + rows, rhs);
    EXPECT_LT((matrix * x - rhs).norm(), 1e-10 * rhs.norm()) << variables << " variables";
    // Refactorising other values on the same pattern reuses the analysis.
    Triplets scaled = triplets;
    for (double& v : scaled.values) v *= 2.0;
    factorisation.factorise(scaled);
    ASSERT_EQ(factorisation.info[0], 0);
    EXPECT_LT((2.0 * matrix * factorisation.solve(variables + rows, rhs) - rhs).norm(), 1e-10 * rhs.norm());
  }
}

TEST(IpoptLinearSolver, TheFactorsAreLdlNumericsToTheLastBit) {
  std::mt19937_64 generator(11);
  for (const auto& [variables, rows] : {std::pair{60, 40}, std::pair{200, 150}}) {
    Triplets t = toTriplets(kktMatrix(variables, rows, 1e-3, generator), generator);
    Factorisation factorisation;
    factorisation.analyse(t);
    factorisation.factorise(t);
    ASSERT_EQ(factorisation.info[0], 0);
    // SuiteSparse's own ldl_numeric on P A P' (P: the analysis's order in IKEEP), its upper triangle
    // in compressed columns with each triplet in its own slot, in the order given.
    const int n = t.n, nz = static_cast<int>(t.values.size());
    std::vector<int> pinv(n);
    for (int k = 0; k < n; ++k) pinv[factorisation.ikeep[k]] = k;
    std::vector<int> ap(n + 1, 0), ai(nz);
    std::vector<double> ax(nz);
    for (int e = 0; e < nz; ++e) ++ap[std::max(pinv[t.rows[e] - 1], pinv[t.columns[e] - 1]) + 1];
    for (int k = 0; k < n; ++k) ap[k + 1] += ap[k];
    std::vector<int> next(ap.begin(), ap.end() - 1);
    for (int e = 0; e < nz; ++e) {
      const int r = pinv[t.rows[e] - 1], c = pinv[t.columns[e] - 1];
      ai[next[std::max(r, c)]] = std::min(r, c);
      ax[next[std::max(r, c)]++] = t.values[e];
    }
    std::vector<int> lp(n + 1), parent(n), lnz(n), flag(n), pattern(n);
    ldl_symbolic(n, ap.data(), ai.data(), lp.data(), parent.data(), lnz.data(), flag.data(), nullptr, nullptr);
    const int nnz_l = lp[n];
    std::vector<int> li(nnz_l);
    std::vector<double> lx(nnz_l), d(n), y(n);
    ASSERT_EQ(ldl_numeric(n, ap.data(), ai.data(), ax.data(), lp.data(), parent.data(), lnz.data(), li.data(),
                          lx.data(), d.data(), y.data(), pattern.data(), flag.data(), nullptr, nullptr),
              n);
    // The factors as vgc leaves them: IW = n, nnz(L), Lp, Li, P; A = Lx, D.
    ASSERT_EQ(factorisation.iw[1], nnz_l);
    const int* vgc_li = factorisation.iw.data() + 2 + n + 1;
    EXPECT_TRUE(std::equal(li.begin(), li.end(), vgc_li));
    EXPECT_TRUE(std::equal(lx.begin(), lx.end(), factorisation.a.begin())) << variables << " variables";
    EXPECT_TRUE(std::equal(d.begin(), d.end(), factorisation.a.begin() + nnz_l)) << variables << " variables";
  }
}

TEST(IpoptLinearSolver, InterleavedPatternsOnOneThreadEachGetTheirOwnFactors) {
  // A thread keeps its last analysis: factorising a pattern analysed before another must not use
  // the other's.
  std::mt19937_64 generator(11);
  const Eigen::MatrixXd first = kktMatrix(40, 25, 1e-3, generator);
  const Eigen::MatrixXd second = kktMatrix(50, 30, 1e-3, generator);
  Triplets first_triplets = toTriplets(first, generator), second_triplets = toTriplets(second, generator);
  Factorisation a, b;
  a.analyse(first_triplets);
  b.analyse(second_triplets);
  for (int round = 0; round < 2; ++round) {
    a.factorise(first_triplets);
    b.factorise(second_triplets);
    ASSERT_EQ(a.info[0], 0);
    ASSERT_EQ(b.info[0], 0);
    const Eigen::VectorXd rhs_a = Eigen::VectorXd::Random(65), rhs_b = Eigen::VectorXd::Random(80);
    EXPECT_LT((first * a.solve(65, rhs_a) - rhs_a).norm(), 1e-10 * rhs_a.norm());
    EXPECT_LT((second * b.solve(80, rhs_b) - rhs_b).norm(), 1e-10 * rhs_b.norm());
  }
}

TEST(IpoptLinearSolver, AZeroPivotIsReportedAsSingular) {
  std::mt19937_64 generator(8);
  Eigen::MatrixXd singular(3, 3);
  singular << 1, 1, 0, 1, 1, 0, 0, 0, 2;
  Triplets triplets = toTriplets(singular, generator);
  Factorisation factorisation;
  factorisation.analyse(triplets);
  factorisation.factorise(triplets);
  EXPECT_EQ(factorisation.info[0], 3);  // MA27's "singular": Ipopt then perturbs the system
  EXPECT_LT(factorisation.info[1], 3);  // the rank reached
}

TEST(IpoptLinearSolver, TooSmallWorkspacesAskForWhatTheyNeed) {
  std::mt19937_64 generator(9);
  Triplets triplets = toTriplets(kktMatrix(30, 20, 1e-3, generator), generator);
  for (const bool integers : {true, false}) {
    Factorisation factorisation;
    factorisation.analyse(triplets);
    const int needed = factorisation.info_analysis[integers ? 5 : 4];
    (integers ? factorisation.liw : factorisation.la) = needed / 2;
    factorisation.factorise(triplets);
    EXPECT_EQ(factorisation.info[0], integers ? -3 : -4);
    EXPECT_EQ(factorisation.info[1], needed);
  }
}

TEST(IpoptLinearSolver, AnIndexOutOfRangeFailsTheAnalysis) {
  Triplets triplets;
  triplets.n = 2;
  triplets.rows = {1, 3};
  triplets.columns = {1, 1};
  triplets.values = {1.0, 1.0};
  Factorisation factorisation;
  factorisation.analyse(triplets);
  EXPECT_NE(factorisation.info_analysis[0], 0);
}

}  // namespace
