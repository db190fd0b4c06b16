// Ipopt's own cost per interior-point iteration, set up as solveTrajOpt's QPs are (setQpOptions,
// vgc's linear solver and clock): a QP of `n` box-bounded variables,
// min sum (x_i - 0.3)^2 over [-1, 1], solved `repeats` times, once stopped before its first
// iteration (setup alone) and once to convergence. Build with -DVGC_BUILD_BENCHMARKS=ON:
//
//     build/cpp/ipopt_iteration [n=1] [repeats=500]

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "ipopt_clock.hpp"
#include "trajopt_sqp.hpp"

namespace {

using Ipopt::Index;
using Ipopt::Number;

class BoxedQuadratic : public Ipopt::TNLP {
 public:
  explicit BoxedQuadratic(int n) : n_(n) {}
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = n_, m = 0, nnz_jac = 0, nnz_h = n_, style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number*, Number*) override {
    for (int i = 0; i < n_; ++i) x_l[i] = -1.0, x_u[i] = 1.0;
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int i = 0; i < n_; ++i) x[i] = 0.5;
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& value) override {
    value = 0.0;
    for (int i = 0; i < n_; ++i) value += (x[i] - 0.3) * (x[i] - 0.3);
    return true;
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* gradient) override {
    for (int i = 0; i < n_; ++i) gradient[i] = 2.0 * (x[i] - 0.3);
    return true;
  }
  bool eval_g(Index, const Number*, bool, Index, Number*) override { return true; }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index*, Index*, Number*) override { return true; }
  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* rows,
              Index* cols, Number* values) override {
    for (int i = 0; i < n_; ++i) {
      if (rows != nullptr) rows[i] = cols[i] = i;
      if (values != nullptr) values[i] = 2.0 * obj_factor;
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index, const Number*, const Number*, const Number*, Index, const Number*,
                         const Number*, Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {}

 private:
  int n_;
};

/// Seconds per solve and interior-point iterations per solve, over `repeats` solves.
std::pair<double, double> measure(Ipopt::IpoptApplication& app, int n, int repeats) {
  long iterations = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    Ipopt::SmartPtr<Ipopt::TNLP> qp = new BoxedQuadratic(n);
    app.OptimizeTNLP(qp);
    iterations += app.Statistics()->IterationCount();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return {seconds / repeats, static_cast<double>(iterations) / repeats};
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 500;
  if (n < 1 || repeats < 1) {
    std::fprintf(stderr, "usage: ipopt_iteration [n >= 1] [repeats >= 1]\n");
    return 2;
  }
  vgc::detail::useWallClockForIpopt();
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto& options = *app->Options();
  if (!vgc::detail::setQpOptions(options, 0) || app->Initialize() != Ipopt::Solve_Succeeded) return 1;
  options.SetIntegerValue("max_iter", 0);
  const auto [setup, none] = measure(*app, n, repeats);
  options.SetIntegerValue("max_iter", 200);
  const auto [solve, iterations] = measure(*app, n, repeats);
  std::printf("n %d: setup %.3f ms per solve; solve %.3f ms, %.1f iterations; %.3f ms per iteration beyond setup\n", n,
              1e3 * setup, 1e3 * solve, iterations, 1e3 * (solve - setup) / iterations);
  return 0;
}
