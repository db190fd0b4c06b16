#include "vgc/trajopt.hpp"

#include <IpIpoptApplication.hpp>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "trajopt_nlp.hpp"
#include "vgc/errors.hpp"
#include "vgc/inverse_kinematics.hpp"
#include "vgc/kinematics.hpp"
#include "vgc/trajectory_check.hpp"

namespace vgc {

namespace {

/// Debian's Ipopt solves its linear systems with sequential MUMPS, whose global state makes
/// concurrent solves crash (seen: "Attempt to DEALLOCATE unallocated 'load_flops'"), so TrajOpt
/// solves run one at a time in a process; run processes for parallel TrajOpt.
std::mutex ipopt_mutex;

using detail::costMatrix;
using detail::Problem;
using detail::rotationError;
using detail::Sample;
using detail::TrajOptNlp;

std::string statusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "solved";
    case Ipopt::Solved_To_Acceptable_Level:
      return "solved_to_acceptable_level";
    case Ipopt::Infeasible_Problem_Detected:
      return "infeasible";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "max_iterations";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "time_limit";
    case Ipopt::Restoration_Failed:
      return "restoration_failed";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "search_direction_too_small";
    case Ipopt::Diverging_Iterates:
      return "diverging";
    default:
      return "ipopt_error_" + std::to_string(static_cast<int>(status));
  }
}

/// Samples: every waypoint after the start, and `steps[k]` points inside each segment k.
std::vector<Sample> makeSamples(int n, const std::vector<int>& steps) {
  std::vector<Sample> samples;
  for (int k = 1; k < n; ++k) samples.push_back({k, k, 0.0});
  for (int k = 0; k + 1 < n; ++k) {
    for (int i = 1; i <= steps[k]; ++i) samples.push_back({k, k + 1, static_cast<double>(i) / (steps[k] + 1)});
  }
  return samples;
}

}  // namespace

double trajectoryCost(const Eigen::MatrixXd& trajectory, const CostWeights& weights) {
  if (!trajectory.allFinite()) throw InvalidInput("trajectoryCost", "trajectory", "not finite");
  const Eigen::MatrixXd p = costMatrix(static_cast<int>(trajectory.rows()), weights);
  return (trajectory.transpose() * p * trajectory).trace();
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
                           int waypoints, const TrajOptOptions& options) {
  const auto clock_start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count(); };
  const RobotModel& robot = model.robot();
  robot.checkConfiguration(start, "start");
  robot.checkJoints(joints, "solveTrajOpt");
  const int m = static_cast<int>(joints.size());
  if (waypoints < 3) throw InvalidInput("solveTrajOpt", "waypoints", "need at least 3 waypoints");
  if (!std::isfinite(tolerance) || tolerance <= 0.0)
    throw InvalidInput("solveTrajOpt", "tolerance", "must be positive");
  if (!(options.safety_distance >= 0.0) || !(options.activation_margin > 0.0) || options.interpolation_steps < 0 ||
      options.max_iterations < 1 || options.max_refinements < 0 || !(options.time_limit > 0.0) ||
      !(options.max_joint_step >= 0.0) || !(options.position_tolerance > 0.0) ||
      !(options.orientation_tolerance > 0.0)) {
    throw InvalidInput("TrajOptOptions", "options", "out of range (see the field documentation)");
  }
  Eigen::VectorXd start_group(m);
  for (int j = 0; j < m; ++j) start_group[j] = start[joints[j]];
  if (goal.kind == TrajOptGoal::Kind::Joints) {
    if (goal.joints.size() != m || !goal.joints.allFinite()) {
      throw InvalidInput("solveTrajOpt", "goal", "joint goal needs " + std::to_string(m) + " finite values");
    }
    Eigen::VectorXd full = start;
    for (int j = 0; j < m; ++j) full[joints[j]] = goal.joints[j];
    if (!robot.withinLimits(full, 1e-9)) throw InvalidInput("solveTrajOpt", "goal", "outside the joint limits");
  } else {
    if (goal.link < 0 || goal.link >= static_cast<int>(robot.links().size())) {
      throw InvalidInput("solveTrajOpt", "goal.link", "index out of range");
    }
    if (!goal.pose.matrix().allFinite()) throw InvalidInput("solveTrajOpt", "goal.pose", "not finite");
  }

  TrajOptResult result;
  // A start or joint goal in collision cannot be fixed by optimising the waypoints between them.
  std::vector<std::pair<std::string, Eigen::VectorXd>> ends = {{"start", start}};
  if (goal.kind == TrajOptGoal::Kind::Joints) {
    ends.emplace_back("goal", start);
    for (int j = 0; j < m; ++j) ends.back().second[joints[j]] = goal.joints[j];
  }
  for (const auto& [name, configuration] : ends) {
    if (model.inCollision(configuration)) {
      result.status = "invalid_" + name;
      result.message = "the " + name + " configuration is in collision";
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
      ik.time_limit = std::max(0.05, 0.2 * options.time_limit);
      const IkResult solutions = solveIk(robot, joints, goal.link, goal.pose, start, ik);
      double best = std::numeric_limits<double>::infinity();
      for (const auto& solution : solutions.solutions) {
        Eigen::VectorXd group(m);
        for (int j = 0; j < m; ++j) group[j] = solution[joints[j]];
        if ((group - start_group).norm() < best) best = (group - start_group).norm(), end = group;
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
    for (const auto& entry : model.signedDistances(end, options.safety_distance, false)) {
      auto [it, inserted] = problem.end_clearance.emplace(entry.pair, entry.distance);
      if (!inserted) it->second = std::min(it->second, entry.distance);
    }
  }
  std::vector<int> steps(waypoints - 1, options.interpolation_steps);
  const double cutoff = options.safety_distance + options.activation_margin;
  auto fullTrajectory = [&](const Eigen::MatrixXd& group) {
    Eigen::MatrixXd full = start.transpose().replicate(waypoints, 1);
    for (int j = 0; j < m; ++j) full.col(joints[j]) = group.col(j);
    return full;
  };
  auto collisionShortfall = [&](const Eigen::MatrixXd& group, const std::vector<Sample>& at) {
    double shortfall = 0.0;
    for (const auto& sample : at) {
      for (const auto& entry : model.signedDistances(problem.configuration(group, sample), cutoff, false)) {
        shortfall = std::max(shortfall, problem.requiredClearance(entry.pair) - entry.distance);
      }
    }
    return shortfall;
  };

  // Held until the end: declared before `app`, so released after MUMPS is torn down with it.
  const std::lock_guard<std::mutex> ipopt_lock(ipopt_mutex);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", options.print_level);
  app->Options()->SetStringValue("hessian_approximation", "exact");
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetNumericValue("tol", 1e-4);
  app->Options()->SetNumericValue("constr_viol_tol", tolerance);
  app->Options()->SetNumericValue("acceptable_constr_viol_tol", tolerance);
  app->Options()->SetNumericValue("acceptable_tol", 1e-2);
  app->Options()->SetIntegerValue("acceptable_iter", 5);
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    result.status = "ipopt_initialisation_failed";
    result.message = "Ipopt could not be initialised";
    return result;
  }

  std::vector<Sample> samples = makeSamples(waypoints, steps);
  double penalty = options.penalty;
  for (int round = 0; round <= options.max_refinements; ++round) {
    const double remaining = options.time_limit - elapsed();
    if (remaining <= 0.0) {
      result.status = "time_limit";
      break;
    }
    app->Options()->SetNumericValue("max_cpu_time", remaining);
    Ipopt::SmartPtr<TrajOptNlp> nlp = new TrajOptNlp(problem, samples, q, penalty);
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
    result.status = statusName(status);
    ++result.solves;
    result.iterations += nlp->iterations();
    if (!nlp->solution().allFinite()) break;
    q = nlp->solution();
    // Refine: a stiffer penalty while pairs stay too close; denser samples where the dense check fails.
    bool refine = false;
    if (collisionShortfall(q, samples) > tolerance) {
      penalty *= options.penalty_growth;
      refine = true;
    }
    const Eigen::MatrixXd full = fullTrajectory(q);
    for (int k = 0; k + 1 < waypoints; ++k) {
      if (!checkTrajectory(model, full.middleRows(k, 2)).valid) {
        steps[k] = 2 * steps[k] + 1;
        refine = true;
      }
    }
    if (!refine || round == options.max_refinements) break;
    samples = makeSamples(waypoints, steps);
  }

  // Measure the result: violations over the final samples (every pair), goal errors, dense check.
  result.trajectory = q;
  result.cost = trajectoryCost(q);
  result.collision_violation = collisionShortfall(q, samples);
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
  const TrajectoryCheck check = checkTrajectory(model, full);
  result.dense_check_passed = check.valid;
  result.success = result.constraint_violation <= tolerance && check.valid;
  if (!result.success) {
    result.message = !check.valid
                         ? "dense check: " + check.reason
                         : "constraint violation " + std::to_string(result.constraint_violation) +
                               " exceeds the tolerance " + std::to_string(tolerance) + " (" + result.status + ")";
  }
  result.solve_time = elapsed();
  return result;
}

}  // namespace vgc
