#include "vgc/trajopt.hpp"

#include <IpIpoptApplication.hpp>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>

#include "ipopt_clock.hpp"
#include "ipopt_linear_solver.hpp"
#include "trajopt_sqp.hpp"
#include "vgc/errors.hpp"
#include "vgc/inverse_kinematics.hpp"
#include "vgc/kinematics.hpp"
#include "vgc/trajectory_check.hpp"

namespace vgc {

namespace detail {

bool setQpOptions(Ipopt::OptionsList& options, int print_level) {
  // Every setting must take: an option this Ipopt does not know would otherwise be ignored.
  bool set = true;
  set &= options.SetStringValue("sb", "yes");
  set &= options.SetIntegerValue("print_level", std::max(0, print_level - 1));
  set &= options.SetStringValue("option_file_name", "");  // no ipopt.opt from the working directory
  // Consecutive QPs of the SQP start near their solution: a small initial barrier parameter
  // (Ipopt's default is 0.1) with the monotone update halves the interior-point iterations;
  // measured on the TrajOpt runs of the paper's scenes: 2.4x less solve time than Mehrotra's
  // predictor-corrector, at the same success and costs within 1% (median).
  set &= options.SetStringValue("mehrotra_algorithm", "no");
  set &= options.SetNumericValue("mu_init", 1e-3);
  useLdlLinearSolver();
  set &= options.SetStringValue("linear_solver", kLdlLinearSolver);
  set &= options.SetNumericValue("ma27_la_init_factor", 1.0);  // the analysis asks for exactly what it needs
  set &= options.SetNumericValue("ma27_liw_init_factor", 1.0);
  // Neither Ipopt's least-squares multiplier estimate nor a compulsory refinement step per solve:
  // the same outcomes and, with vgc's solver, times within the noise (with MUMPS: 21-32% less).
  set &= options.SetNumericValue("constr_mult_init_max", 0.0);
  set &= options.SetIntegerValue("min_refinement_steps", 0);
  set &= options.SetStringValue("hessian_constant", "yes");
  set &= options.SetStringValue("jac_c_constant", "yes");
  set &= options.SetStringValue("jac_d_constant", "yes");
  set &= options.SetNumericValue("tol", 1e-4);
  set &= options.SetIntegerValue("max_iter", 200);
  return set;
}

}  // namespace detail

namespace {

/// Guards setting up and tearing down Ipopt applications, which Ipopt 3.11 does not document as
/// thread-safe (it is cheap: once per solveTrajOpt call). The solves themselves run concurrently:
/// with vgc's linear solver (ipopt_linear_solver.hpp) each one's state is its own.
std::mutex ipopt_mutex;

using detail::ConvexSubproblem;
using detail::costMatrix;
using detail::Linearisation;
using detail::Problem;
using detail::rotationError;
using detail::Sample;
using detail::setQpOptions;
using detail::useWallClockForIpopt;
using detail::Violation;

/// Ipopt set up for the convex subproblems (created and destroyed under the mutex).
class QpSolver {
 public:
  QpSolver(int print_level) {
    const std::lock_guard<std::mutex> lock(ipopt_mutex);
    useWallClockForIpopt();
    app_ = IpoptApplicationFactory();
    ready_ = setQpOptions(*app_->Options(), print_level) && app_->Initialize() == Ipopt::Solve_Succeeded;
  }
  ~QpSolver() {
    const std::lock_guard<std::mutex> lock(ipopt_mutex);
    app_ = nullptr;
  }
  QpSolver(const QpSolver&) = delete;
  QpSolver& operator=(const QpSolver&) = delete;

  bool ready() const { return ready_; }
  /// One QP within `seconds`. Debian 12's Ipopt (3.11) knows no wall-clock limit, only
  /// `max_cpu_time`, which is one with its timers on the wall clock (ipopt_clock.hpp). Where that
  /// does not take, it is the CPU time of the process (all its threads), which still bounds the
  /// wall time unless other processes take the cores.
  Ipopt::ApplicationReturnStatus solve(const Ipopt::SmartPtr<Ipopt::TNLP>& qp, double seconds) {
    app_->Options()->SetNumericValue("max_cpu_time", std::max(seconds, 1e-3));
    return app_->OptimizeTNLP(qp);
  }

 private:
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  bool ready_ = false;
};

/// Samples: every waypoint after the start, and `steps[k]` points inside each segment k.
std::vector<Sample> makeSamples(int n, const std::vector<int>& steps) {
  std::vector<Sample> samples;
  for (int k = 1; k < n; ++k) samples.push_back({k, k, 0.0});
  for (int k = 0; k + 1 < n; ++k) {
    for (int i = 1; i <= steps[k]; ++i) samples.push_back({k, k + 1, static_cast<double>(i) / (steps[k] + 1)});
  }
  return samples;
}

/// The links rigidly attached to the goal link have known poses at the goal, so an obstacle they hit
/// there rules the goal out before any optimisation (inputs already checked).
std::string goalLinksClash(const CollisionModel& model, const Eigen::VectorXd& start, const TrajOptGoal& goal,
                           const TrajOptOptions& options, double tolerance) {
  const RobotModel& robot = model.robot();
  const auto& links = robot.links();
  std::vector<int> component(links.size());
  std::iota(component.begin(), component.end(), 0);
  // Links are stored parents first, so a fixed child joins its parent's component in one pass.
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (links[l].parent >= 0 && links[l].joint < 0) component[l] = component[links[l].parent];
  }
  const auto poses = linkPoses(robot, start);
  const Eigen::Isometry3d to_goal = goal.pose * poses[goal.link].inverse();
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (component[l] != component[goal.link]) continue;
    for (const auto& primitive : links[l].collision) {
      const Primitive placed{primitive.shape, to_goal * poses[l] * primitive.pose};
      for (std::size_t o = 0; o < model.objects().size(); ++o) {
        const WorldObject& object = model.objects()[o];
        auto own = options.object_safety_distance.find(static_cast<int>(o));
        const double required = own == options.object_safety_distance.end() ? options.safety_distance : own->second;
        const double distance = primitiveSignedDistance(placed, Primitive{object.shape, object.pose});
        if (distance < std::max(1e-4, required - tolerance)) {
          return "at the goal pose " + links[l].name + " is " + std::to_string(distance) + " m from '" + object.id +
                 "' (needs " + std::to_string(required) + ")";
        }
      }
    }
  }
  return "";
}

void checkWeights(const CostWeights& weights, const std::string& source) {
  for (const auto& [weight, name] : {std::pair<double, const char*>{weights.velocity, "weights.velocity"},
                                     {weights.acceleration, "weights.acceleration"},
                                     {weights.jerk, "weights.jerk"}}) {
    if (!(weight >= 0.0 && weight <= 1e6))
      throw InvalidInput(source, name, "must be in [0, 1e6], got " + numberText(weight));
  }
}

/// Collision samples inside one segment, at most: a few hundred per segment make QPs of thousands of
/// rows, whose factorisations cannot be interrupted (with MUMPS: minutes, or a crash of Ipopt).
constexpr int kMaxSegmentSamples = 64;

/// Throws InvalidInput naming the first field out of range. The upper bounds keep the QPs' numbers
/// far from overflow (Ipopt crashed on a jerk weight of 1e300) and their sizes bounded.
void checkOptions(const TrajOptOptions& options, int objects) {
  auto require = [](bool ok, const char* field, const std::string& range, double value) {
    if (!ok) throw InvalidInput("TrajOptOptions", field, "must be " + range + ", got " + numberText(value));
  };
  checkWeights(options.weights, "TrajOptOptions");
  require(options.safety_distance >= 0.0 && options.safety_distance <= 1.0, "safety_distance", "in [0, 1] m",
          options.safety_distance);
  require(options.activation_margin > 0.0 && options.activation_margin <= 1.0, "activation_margin", "in (0, 1] m",
          options.activation_margin);
  require(options.interpolation_steps >= 0 && options.interpolation_steps <= 10, "interpolation_steps", "from 0 to 10",
          options.interpolation_steps);
  require(options.position_tolerance > 0.0 && std::isfinite(options.position_tolerance), "position_tolerance",
          "positive and finite", options.position_tolerance);
  require(options.orientation_tolerance > 0.0 && std::isfinite(options.orientation_tolerance), "orientation_tolerance",
          "positive and finite", options.orientation_tolerance);
  require(options.penalty > 0.0 && options.penalty <= 1e6, "penalty", "in (0, 1e6]", options.penalty);
  require(options.penalty_growth > 1.0 && options.penalty_growth <= 100.0, "penalty_growth", "in (1, 100]",
          options.penalty_growth);
  require(options.max_penalty_increases >= 0 && options.max_penalty_increases <= 10, "max_penalty_increases",
          "from 0 to 10", options.max_penalty_increases);
  require(options.trust_region > 0.0 && options.trust_region <= 1e3, "trust_region", "in (0, 1e3]",
          options.trust_region);
  require(options.min_improvement >= 0.0 && options.min_improvement <= 1.0, "min_improvement", "in [0, 1]",
          options.min_improvement);
  require(options.max_joint_step >= 0.0 && options.max_joint_step <= kMaxExtent, "max_joint_step",
          "in [0, " + numberText(kMaxExtent) + "]", options.max_joint_step);
  require(options.max_iterations >= 1, "max_iterations", "at least 1", options.max_iterations);
  require(options.max_refinements >= 0 && options.max_refinements <= 5, "max_refinements", "from 0 to 5",
          options.max_refinements);
  require(options.time_limit > 0.0 && std::isfinite(options.time_limit), "time_limit", "positive and finite",
          options.time_limit);
  require(options.print_level >= 0 && options.print_level <= 13, "print_level", "from 0 to 13 (Ipopt's levels + 1)",
          options.print_level);
  for (const auto& [object, distance] : options.object_safety_distance) {
    require(object >= 0 && object < objects, "object_safety_distance", "keyed by world object indices", object);
    require(distance >= 0.0 && distance <= 1.0, "object_safety_distance", "in [0, 1] m", distance);
  }
}

}  // namespace

double trajectoryCost(const Eigen::MatrixXd& trajectory, const CostWeights& weights) {
  if (!trajectory.allFinite() || (trajectory.size() > 0 && trajectory.cwiseAbs().maxCoeff() > kMaxExtent)) {
    throw InvalidInput("trajectoryCost", "trajectory", "values must be finite and within +-" + numberText(kMaxExtent));
  }
  checkWeights(weights, "trajectoryCost");
  // The sums of squared first, second and third differences: costMatrix's quadratic form without
  // its waypoints x waypoints matrix.
  double cost = 0.0;
  Eigen::MatrixXd differences = trajectory;
  for (const double weight : {weights.velocity, weights.acceleration, weights.jerk}) {
    if (differences.rows() < 2) break;
    differences = (differences.bottomRows(differences.rows() - 1) - differences.topRows(differences.rows() - 1)).eval();
    cost += weight * differences.squaredNorm();
  }
  return cost;
}

std::string poseGoalClash(const CollisionModel& model, const Eigen::VectorXd& start, const TrajOptGoal& goal,
                          double tolerance, const TrajOptOptions& options) {
  model.robot().checkConfiguration(start, "poseGoalClash", "start");
  if (goal.kind != TrajOptGoal::Kind::Pose) throw InvalidInput("poseGoalClash", "goal", "must be a pose goal");
  model.robot().checkLink(goal.link, "poseGoalClash", "goal.link");
  validatePose(goal.pose, "poseGoalClash", "goal.pose");
  if (!std::isfinite(tolerance) || tolerance <= 0.0)
    throw InvalidInput("poseGoalClash", "tolerance", "must be positive");
  checkOptions(options, static_cast<int>(model.objects().size()));
  return goalLinksClash(model, start, goal, options, tolerance);
}

TrajOptGoal TrajOptGoal::jointGoal(const Eigen::VectorXd& joints) {
  TrajOptGoal goal;
  goal.kind = Kind::Joints;
  goal.joints = joints;
  return goal;
}

TrajOptGoal TrajOptGoal::poseGoal(int link, const Eigen::Isometry3d& pose) {
  TrajOptGoal goal;
  goal.kind = Kind::Pose;
  goal.link = link;
  goal.pose = pose;
  return goal;
}

TrajOptResult solveTrajOpt(const CollisionModel& model, const std::vector<int>& joints, const Eigen::VectorXd& start,
                           const TrajOptGoal& goal, const Eigen::MatrixXd& initial_trajectory, double tolerance,
                           int waypoints, const TrajOptOptions& options, const std::function<bool()>& interrupted) {
  const auto clock_start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count(); };
  const RobotModel& robot = model.robot();
  robot.checkConfiguration(start, "solveTrajOpt", "start");
  robot.checkJoints(joints, "solveTrajOpt");
  const int m = static_cast<int>(joints.size());
  if (waypoints < 3 || waypoints > kMaxTrajOptWaypoints) {
    throw InvalidInput(
        "solveTrajOpt", "waypoints",
        "must be from 3 to " + std::to_string(kMaxTrajOptWaypoints) + ", got " + std::to_string(waypoints));
  }
  if (!std::isfinite(tolerance) || tolerance <= 0.0)
    throw InvalidInput("solveTrajOpt", "tolerance", "must be positive");
  checkOptions(options, static_cast<int>(model.objects().size()));
  Eigen::VectorXd start_group(m);
  for (int j = 0; j < m; ++j) start_group[j] = start[joints[j]];
  auto outsideLimits = [&robot](int joint, double value) {
    const Joint& info = robot.joints()[joint];
    return !(value >= info.lower - 1e-9 && value <= info.upper + 1e-9);
  };
  if (goal.kind == TrajOptGoal::Kind::Joints) {
    if (goal.joints.size() != m || !goal.joints.allFinite()) {
      throw InvalidInput("solveTrajOpt", "goal", "joint goal needs " + std::to_string(m) + " finite values");
    }
    for (int j = 0; j < m; ++j) {
      if (outsideLimits(joints[j], goal.joints[j])) {
        throw InvalidInput("solveTrajOpt", "goal", "outside the joint limits (" + robot.joints()[joints[j]].name + ")");
      }
    }
  } else {
    robot.checkLink(goal.link, "solveTrajOpt", "goal.link");
    validatePose(goal.pose, "solveTrajOpt", "goal.pose");
  }

  TrajOptResult result;
  // The start is the first waypoint and stays fixed: outside its limits no trajectory can be valid.
  for (int i = 0; i < robot.dof(); ++i) {
    if (outsideLimits(i, start[i])) {
      result.status = "invalid_start";
      result.message = "the start configuration is outside the joint limits (" + robot.joints()[i].name + ")";
      result.solve_time = elapsed();
      return result;
    }
  }
  // A start or joint goal in collision cannot be fixed by optimising the waypoints between them.
  std::vector<std::pair<std::string, Eigen::VectorXd>> ends = {{"start", start}};
  if (goal.kind == TrajOptGoal::Kind::Joints) {
    ends.emplace_back("goal", start);
    for (int j = 0; j < m; ++j) ends.back().second[joints[j]] = goal.joints[j];
  }
  for (const auto& [name, configuration] : ends) {
    if (model.inCollision(configuration)) {
      result.status = "invalid_" + name;
      const std::string overlap = describeCollision(model, configuration);
      result.message = "the " + name + " configuration is in collision" + (overlap.empty() ? "" : ": " + overlap);
      result.solve_time = elapsed();
      return result;
    }
  }
  if (goal.kind == TrajOptGoal::Kind::Pose) {
    const std::string clash = goalLinksClash(model, start, goal, options, tolerance);
    if (!clash.empty()) {
      result.status = "invalid_goal";
      result.message = clash;
      result.solve_time = elapsed();
      return result;
    }
  }
  Eigen::MatrixXd q(waypoints, m);
  if (initial_trajectory.size() == 0) {
    Eigen::VectorXd end = start_group;
    if (goal.kind == TrajOptGoal::Kind::Joints) {
      end = goal.joints;
    } else {
      IkOptions ik;
      ik.time_limit = std::min(options.time_limit, std::max(0.05, 0.2 * options.time_limit));
      ik.position_tolerance = 0.5 * options.position_tolerance;
      ik.orientation_tolerance = 0.5 * options.orientation_tolerance;
      const IkResult solutions = solveIk(robot, joints, goal.link, goal.pose, start, ik);
      // The optimiser cannot reach a pose that IK (which ignores obstacles) cannot.
      // IK's share of the budget, or the whole budget, ended the search: whether IK can reach the
      // pose is unknown.
      if (solutions.solutions.empty() && (solutions.timed_out || elapsed() >= options.time_limit)) {
        result.status = "time_limit";
        result.message = "the time limit ran out during IK for the goal pose";
        result.solve_time = elapsed();
        return result;
      }
      if (solutions.solutions.empty()) {
        result.status = "unreachable_goal";
        result.message = solutions.beyond_reach ? "the goal pose is beyond the reach of the planning group"
                                                : "no IK solution for the goal pose in " +
                                                      std::to_string(solutions.attempts) + " attempts";
        result.solve_time = elapsed();
        return result;
      }
      // The nearest solution to the start, preferring collision-free ones.
      double best = std::numeric_limits<double>::infinity();
      bool any_free = false;
      for (const auto& solution : solutions.solutions) {
        Eigen::VectorXd group(m);
        for (int j = 0; j < m; ++j) group[j] = solution[joints[j]];
        const bool collides = model.inCollision(solution);
        any_free |= !collides;
        const double distance = (group - start_group).norm() + (collides ? 1e3 : 0.0);
        if (distance < best) best = distance, end = group;
      }
      if (!any_free && options.require_free_ik) {
        result.status = "goal_in_collision";
        result.message = "each of the " + std::to_string(solutions.solutions.size()) +
                         " IK solutions found for the goal pose is in collision";
        result.solve_time = elapsed();
        return result;
      }
    }
    for (int k = 0; k < waypoints; ++k) {
      q.row(k) = (start_group + (end - start_group) * k / (waypoints - 1.0)).transpose();
    }
  } else {
    if (initial_trajectory.rows() != waypoints || initial_trajectory.cols() != m) {
      throw InvalidInput("solveTrajOpt", "initial_trajectory",
                         "expected " + std::to_string(waypoints) + " x " + std::to_string(m));
    }
    if (!initial_trajectory.allFinite()) throw InvalidInput("solveTrajOpt", "initial_trajectory", "not finite");
    if ((initial_trajectory.row(0).transpose() - start_group).cwiseAbs().maxCoeff() > 1e-6) {
      throw InvalidInput("solveTrajOpt", "initial_trajectory", "row 0 must equal the start");
    }
    q = initial_trajectory;
    q.row(0) = start_group.transpose();
  }

  Problem problem{model, joints, start, goal, options, waypoints, m, costMatrix(waypoints, options.weights), {}};
  for (const auto& [name, end] : ends) {
    for (const auto& entry : model.signedDistances(end, problem.cutoff() - options.activation_margin, false)) {
      auto [it, inserted] = problem.end_clearance.emplace(entry.pair, entry.distance);
      if (!inserted) it->second = std::min(it->second, entry.distance);
    }
  }
  std::vector<int> steps(waypoints - 1, options.interpolation_steps);
  // Twice the samples (and one) inside each of `segments`, up to kMaxSegmentSamples; false when none grew.
  auto densify = [&](const std::vector<int>& segments) {
    bool grown = false;
    for (int k : segments) {
      grown |= steps[k] < kMaxSegmentSamples;
      steps[k] = std::min(2 * steps[k] + 1, kMaxSegmentSamples);
    }
    return grown;
  };
  auto fullTrajectory = [&](const Eigen::MatrixXd& group) {
    Eigen::MatrixXd full = start.transpose().replicate(waypoints, 1);
    for (int j = 0; j < m; ++j) full.col(joints[j]) = group.col(j);
    return full;
  };

  QpSolver qp_solver(options.print_level);
  if (!qp_solver.ready()) {
    result.status = "ipopt_initialisation_failed";
    result.message = "Ipopt could not be initialised";
    result.solve_time = elapsed();
    return result;
  }
  // TrajOpt's sequential convex optimisation: l1 penalties on the violations, a trust region on the
  // steps, the penalty raised until the violations are within the tolerance; then denser collision
  // samples where the dense check still finds a collision between waypoints.
  for (int k = 1; k < waypoints; ++k) {
    for (int j = 0; j < m; ++j) {
      const Joint& joint = robot.joints()[joints[j]];
      q(k, j) = std::clamp(q(k, j), joint.lower, joint.upper);
    }
  }
  double penalty = options.penalty;
  double trust = options.trust_region;
  bool out_of_budget = false;
  bool stopped = false;  // `interrupted` said so
  auto stopRequested = [&] { return stopped || (interrupted && (stopped = interrupted())); };
  bool segments_certified = false;  // the last round's per-segment dense checks all passed on q
  result.status = "converged";
  std::vector<Sample> samples = makeSamples(waypoints, steps);
  // The linearisation of q over `samples`, once a trial step has computed it: an accepted step's
  // trial point is the next linearisation point.
  std::optional<Linearisation> at_q;
  auto violationAtQ = [&] { return at_q ? detail::violation(*at_q) : detail::violation(problem, samples, q); };
  for (int round = 0; round <= options.max_refinements && !out_of_budget; ++round) {
    double previous_remaining = INFINITY;
    bool only_goal_stuck = false;  // stalled with every collision row within the tolerance
    bool collision_left = false;   // the penalties left a collision (beyond the tolerance, or an overlap)
    for (int increase = 0; increase <= options.max_penalty_increases && !out_of_budget; ++increase) {
      for (bool converged = false; !converged;) {
        if (result.iterations >= options.max_iterations || elapsed() >= options.time_limit || stopRequested()) {
          result.status = stopped                                       ? "interrupted"
                          : result.iterations >= options.max_iterations ? "max_iterations"
                                                                        : "time_limit";
          out_of_budget = true;
          break;
        }
        ++result.iterations;
        Linearisation linearisation = at_q ? std::move(*at_q) : detail::linearise(problem, samples, q);
        at_q.reset();
        if (options.densify_straddles && densify(detail::straddledSegments(samples, linearisation))) {
          samples = makeSamples(waypoints, steps);
          linearisation = detail::linearise(problem, samples, q);
          previous_remaining = INFINITY;  // the stall test compares violations over the same samples
        }
        const Violation current = detail::violation(linearisation);
        const double merit = detail::merit(problem, q, current, penalty);
        if (options.print_level > 0) {
          std::fprintf(stderr,
                       "sqp %3d merit %.5g cost %.5g collision %.4g goal %.4g penalty %.3g trust %.3g rows %zu\n",
                       result.iterations, merit, detail::merit(problem, q, {}, 0.0), current.collision_max,
                       current.goal_max, penalty, trust, linearisation.collisions.size());
        }
        // Shrink the trust region until the model's predicted improvement is (mostly) real.
        while (true) {
          Ipopt::SmartPtr<ConvexSubproblem> qp = new ConvexSubproblem(problem, linearisation, q, penalty, trust);
          qp_solver.solve(qp, options.time_limit - elapsed());
          ++result.solves;
          const double predicted = merit - qp->modelValue();
          if (qp->solved() && predicted < std::max(1e-6, options.min_improvement * merit)) {
            converged = true;
            break;
          }
          if (qp->solved()) {
            Linearisation trial = detail::linearise(problem, samples, qp->solution());
            const Violation next = detail::violation(trial);
            const double actual = merit - detail::merit(problem, qp->solution(), next, penalty);
            if (actual > 0.25 * predicted) {
              q = qp->solution();
              at_q = std::move(trial);
              trust = std::min(1.5 * trust, options.trust_region * 10.0);
              converged = options.stop_at_tolerance && next.feasible(tolerance);
              break;
            }
          }
          trust *= 0.25;
          if (trust < 1e-4) {
            converged = true;
            break;
          }
          // The check atop the SQP loop ends the call.
          if (elapsed() >= options.time_limit || stopRequested()) break;
        }
      }
      // Out of budget nothing below can change q: the final measurement covers it.
      if (out_of_budget) break;
      const Violation reached = violationAtQ();
      collision_left = reached.collision_max > tolerance || reached.overlap_max > 0.0;
      if (reached.feasible(tolerance)) break;
      // What keeps q from valid: the worst violation beyond the tolerance, or else an overlap that a
      // tolerance beyond the pair's clearance admits (at the paper's mu0 = 0.1 a Box Shelf run would
      // stop 1-2 cm inside the shelf, and fail the dense check).
      const double worst = std::max(reached.collision_max, reached.goal_max);
      const double remaining = worst > tolerance ? worst : reached.overlap_max;
      // A penalty increase that cut it by less than a tenth met an infeasible stationary point:
      // larger penalties rarely leave it (replayed runs of the paper's scenes took 0-9% less time,
      // with no success lost; one straight-line cage problem of the solver benchmark is lost). A
      // round of denser samples, where the dense check asks for one, may still leave it.
      if (remaining > 0.9 * previous_remaining) {
        only_goal_stuck = !collision_left;
        break;
      }
      previous_remaining = remaining;
      penalty *= options.penalty_growth;
      trust = std::max(trust, 0.1 * options.trust_region);
    }
    if (out_of_budget) break;  // no round can use denser samples; the final dense check decides
    // Denser samples only add collision rows: they cannot bring a goal the penalty failed to reach
    // any nearer (541 recorded runs of ours on Box Shelf and Box Table: 2% fewer SQP iterations).
    // Where the penalties left a collision at the samples themselves, denser samples free the
    // trajectory only now and then (5 of 155 such runs of ours on MotionBenchMaker grasp tasks).
    if (only_goal_stuck || (collision_left && !options.refine_after_stall)) break;
    const Eigen::MatrixXd full = fullTrajectory(q);
    std::vector<int> failed;
    for (int k = 0; k + 1 < waypoints; ++k) {
      if (!checkTrajectory(model, full.middleRows(k, 2)).valid) failed.push_back(k);
    }
    if (failed.empty()) {
      segments_certified = true;
      break;
    }
    densify(failed);
    samples = makeSamples(waypoints, steps);
    at_q.reset();
    trust = std::max(trust, 0.1 * options.trust_region);  // as after a penalty increase: new rows to meet
  }

  result.trajectory = q;
  result.cost = trajectoryCost(q);
  if (stopped) {
    result.message = "interrupted";
    result.solve_time = elapsed();
    return result;
  }
  // Measure the result: violations over the final samples (every pair), goal errors, dense check.
  result.collision_violation = violationAtQ().collision_max;
  const Eigen::MatrixXd full = fullTrajectory(q);
  for (int k = 0; k < waypoints; ++k) {
    for (int j = 0; j < m; ++j) {
      const Joint& joint = robot.joints()[joints[j]];
      result.joint_limit_violation =
          std::max({result.joint_limit_violation, joint.lower - q(k, j), q(k, j) - joint.upper});
      if (k > 0 && options.max_joint_step > 0.0) {
        result.step_violation =
            std::max(result.step_violation, std::abs(q(k, j) - q(k - 1, j)) - options.max_joint_step);
      }
    }
  }
  double goal_excess = 0.0;
  if (goal.kind == TrajOptGoal::Kind::Joints) {
    result.goal_position_error = (q.row(waypoints - 1).transpose() - goal.joints).cwiseAbs().maxCoeff();
    goal_excess = result.goal_position_error;
  } else {
    const Eigen::Isometry3d pose = linkPose(robot, full.row(waypoints - 1).transpose(), goal.link);
    result.goal_position_error = (pose.translation() - goal.pose.translation()).norm();
    const Eigen::Vector3d rotation = rotationError(pose.linear(), goal.pose.linear());
    result.goal_orientation_error = rotation.norm();
    const double position_excess =
        (pose.translation() - goal.pose.translation()).cwiseAbs().maxCoeff() - options.position_tolerance;
    const double rotation_excess = rotation.cwiseAbs().maxCoeff() - options.orientation_tolerance;
    goal_excess = std::max({0.0, position_excess, rotation_excess});
  }
  result.constraint_violation =
      std::max({result.collision_violation, goal_excess, result.joint_limit_violation, result.step_violation, 0.0});
  // The whole-trajectory check is the per-segment checks together: run it only when they did not
  // all pass (its reason names the first failure), and not when time ran out with the violation
  // beyond the tolerance: the call has failed whatever it says, and a trajectory grazing an
  // obstacle can take it thousands of distance queries.
  const bool failed_in_time = result.status == "time_limit" && result.constraint_violation > tolerance;
  TrajectoryCheck check;
  check.valid = segments_certified;
  if (!segments_certified && !failed_in_time) check = checkTrajectory(model, full);
  result.dense_check_passed = check.valid;
  result.success = result.constraint_violation <= tolerance && check.valid;
  // An SQP that converged to a point the tolerance or the dense check rejects has failed: say which.
  if (!result.success && result.status == "converged") {
    result.status = result.constraint_violation > tolerance ? "violation_above_tolerance" : "dense_check_failed";
  }
  // The message names every reason: a violation beyond the tolerance, and what the dense check found.
  if (result.constraint_violation > tolerance) {
    result.message = "constraint violation " + std::to_string(result.constraint_violation) + " exceeds the tolerance " +
                     std::to_string(tolerance) + " (" + result.status + ")";
  }
  if (!check.valid && !failed_in_time) {
    result.message += (result.message.empty() ? "" : "; ") + std::string("dense check: ") + check.reason;
  }
  result.solve_time = elapsed();
  return result;
}

}  // namespace vgc
