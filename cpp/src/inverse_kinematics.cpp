#include "vgc/inverse_kinematics.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "vgc/errors.hpp"
#include "vgc/kinematics.hpp"

namespace vgc {
namespace {

/// A revolute joint whose limits span a full turn but for this much (rad) turns like a continuous one
/// within them: MotionBenchMaker's Fetch bounds its rolls at +-3.14159, 5e-6 short of a turn.
constexpr double kFullTurnSlack = 1e-3;

bool turnsFully(const Joint& joint) {
  return joint.type == JointType::Continuous ||
         (joint.type == JointType::Revolute && joint.upper - joint.lower >= 2.0 * M_PI - kFullTurnSlack);
}

/// Keeps a configuration inside the joint limits, but for joints that turn a full turn: those
/// take the angle equivalent to their value that is nearest their value in `seed`, so that a
/// trajectory from the seed turns them at most half a turn, not up to a whole one. For a revolute
/// one that angle may lie beyond its limits (solveIk brings such a solution back within). With
/// `clamp_all`, every joint is clamped to its limits.
void project(const RobotModel& robot, const std::vector<int>& joints, const Eigen::VectorXd& seed, Eigen::VectorXd& q,
             bool clamp_all = false) {
  for (int joint : joints) {
    const Joint& info = robot.joints()[joint];
    q[joint] = turnsFully(info) && !clamp_all ? seed[joint] + std::remainder(q[joint] - seed[joint], 2.0 * M_PI)
                                              : std::clamp(q[joint], info.lower, info.upper);
  }
}

/// Turns each joint of `q` beyond its limits by a whole turn into them (the same pose), clamping what
/// falls in the sliver a limit pair leaves short of a turn. After project, only full-turn revolute
/// joints can be beyond, by less than a turn.
void turnIntoLimits(const RobotModel& robot, const std::vector<int>& joints, Eigen::VectorXd& q) {
  for (int joint : joints) {
    const Joint& info = robot.joints()[joint];
    if (q[joint] > info.upper) q[joint] -= 2.0 * M_PI;
    if (q[joint] < info.lower) q[joint] += 2.0 * M_PI;
    q[joint] = std::clamp(q[joint], info.lower, info.upper);
  }
}

bool isDistinct(const std::vector<Eigen::VectorXd>& solutions, const Eigen::VectorXd& q, double tolerance) {
  for (const auto& other : solutions) {
    if ((other - q).cwiseAbs().maxCoeff() < tolerance) return false;
  }
  return true;
}

void checkOptions(const IkOptions& options) {
  auto atLeastOne = [](int value, const char* field) {
    if (value < 1) throw InvalidInput("IkOptions", field, "must be at least 1, got " + std::to_string(value));
  };
  auto positive = [](double value, const char* field) {
    if (!(value > 0.0 && std::isfinite(value))) {
      throw InvalidInput("IkOptions", field, "must be positive and finite, got " + numberText(value));
    }
  };
  atLeastOne(options.max_solutions, "max_solutions");
  atLeastOne(options.max_attempts, "max_attempts");
  atLeastOne(options.max_attempts_without_solution, "max_attempts_without_solution");
  atLeastOne(options.max_iterations, "max_iterations");
  positive(options.position_tolerance, "position_tolerance");
  positive(options.orientation_tolerance, "orientation_tolerance");
  positive(options.time_limit, "time_limit");
  if (!(options.distinct_tolerance >= 0.0 && std::isfinite(options.distinct_tolerance))) {
    throw InvalidInput("IkOptions", "distinct_tolerance",
                       "must be finite and not negative, got " + numberText(options.distinct_tolerance));
  }
}

}  // namespace

double ReachBall::centreDistance(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d slide = highest - lowest;
  const double length_squared = slide.squaredNorm();
  const double t = length_squared > 0.0 ? std::clamp((point - lowest).dot(slide) / length_squared, 0.0, 1.0) : 0.0;
  return (point - (lowest + t * slide)).norm();
}

ReachBall reachBall(const RobotModel& robot, const std::vector<int>& joints, int link,
                    const Eigen::VectorXd& configuration) {
  robot.checkConfiguration(configuration, "reachBall", "configuration");
  robot.checkLink(link, "reachBall");
  robot.checkJoints(joints, "reachBall");
  const auto poses = linkPoses(robot, configuration);
  std::vector<bool> moving(robot.joints().size(), false);
  for (int joint : joints) moving[joint] = true;
  // The links right below the moving joints, from `link` up to the root, and how many of them
  // lie up to the topmost turning joint: above it only prismatic joints, which slide what is below.
  std::vector<int> below_joints;
  std::size_t turning_part = 0;
  for (int l = link; l >= 0; l = robot.links()[l].parent) {
    const int joint = robot.links()[l].joint;
    if (joint < 0 || !moving[joint]) continue;
    below_joints.push_back(l);
    if (robot.joints()[joint].type != JointType::Prismatic) turning_part = below_joints.size();
  }
  // A revolute joint turns its link about an axis through that link's origin, so only prismatic
  // joints change the distances between consecutive origins.
  ReachBall ball;
  ball.centre = poses[link].translation();
  double travel = 0.0;
  for (std::size_t i = 0; i < turning_part; ++i) {
    const int l = below_joints[i];
    ball.radius += (poses[l].translation() - ball.centre).norm();
    ball.centre = poses[l].translation();
    const Joint& info = robot.joints()[robot.links()[l].joint];
    if (info.type == JointType::Prismatic) travel += info.upper - info.lower;
  }
  ball.lowest = ball.highest = ball.centre;
  for (std::size_t i = turning_part; i < below_joints.size(); ++i) {
    const int l = below_joints[i];
    const int joint = robot.links()[l].joint;
    const Joint& info = robot.joints()[joint];
    if (i > turning_part) {
      travel += info.upper - info.lower;
      continue;
    }
    // No turning joint above it: its axis (in its parent's frame) keeps its direction in the base frame.
    const Eigen::Vector3d axis = poses[robot.links()[l].parent].linear() * robot.links()[l].axis;
    ball.lowest = ball.centre + (info.lower - configuration[joint]) * axis;
    ball.highest = ball.centre + (info.upper - configuration[joint]) * axis;
  }
  ball.radius += travel;
  return ball;
}

IkResult solveIk(const RobotModel& robot, const std::vector<int>& joints, int link, const Eigen::Isometry3d& target,
                 const Eigen::VectorXd& seed_configuration, const IkOptions& options) {
  robot.checkConfiguration(seed_configuration, "solveIk", "seed_configuration");
  robot.checkLink(link, "solveIk");
  robot.checkJoints(joints, "solveIk");
  validatePose(target, "solveIk", "target");
  checkOptions(options);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::mt19937_64 generator(options.seed);
  IkResult result;
  const ReachBall ball = reachBall(robot, joints, link, seed_configuration);
  if (ball.centreDistance(target.translation()) > ball.radius + options.position_tolerance) {
    result.beyond_reach = true;
    result.status = "beyond_reach";
    result.solve_time = elapsed();
    return result;
  }
  const int m = static_cast<int>(joints.size());
  Eigen::VectorXd q = seed_configuration;
  // Storage kept across iterations (about 1.5 heap allocations per iteration remain, measured,
  // most of them pointJacobian's result), which place only `link`'s chain.
  std::vector<Eigen::Isometry3d> poses, candidate_poses;
  Eigen::VectorXd candidate, step(m);
  Eigen::Matrix<double, 6, Eigen::Dynamic> j(6, m);
  Eigen::MatrixXd normal(6, 6);
  Eigen::LDLT<Eigen::MatrixXd> normal_ldlt(6);
  for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
    // A reachable target is nearly always found within a few random restarts (measured on sampled
    // grasps: the first solution came after the 16th attempt for 13 of 1,633), and an unreachable
    // one costs every attempt: most drawn grasps on a bookshelf are unreachable.
    if (result.solutions.empty() && attempt >= options.max_attempts_without_solution) break;
    if (attempt > 0 && elapsed() > options.time_limit) {
      result.timed_out = true;
      break;
    }
    ++result.attempts;
    q = seed_configuration;
    if (attempt > 0) {
      for (int joint : joints) {
        const Joint& info = robot.joints()[joint];
        const double lower = std::isfinite(info.lower) ? info.lower : -M_PI;
        const double upper = std::isfinite(info.upper) ? info.upper : M_PI;
        q[joint] = std::uniform_real_distribution<double>(lower, upper)(generator);
      }
    }
    // Levenberg-Marquardt from q: accept a step only if it reduces the error, else damp harder.
    auto descend = [&](bool clamp_all) {
      project(robot, joints, seed_configuration, q, clamp_all);
      linkPosesTo(robot, q, link, poses);
      double damping = 1e-3;
      for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
        ++result.iterations;
        const Eigen::Matrix<double, 6, 1> error = poseError(poses[link], target);
        if (error.head<3>().norm() < options.position_tolerance &&
            error.tail<3>().norm() < options.orientation_tolerance) {
          return true;
        }
        const Jacobian full = pointJacobian(robot, poses, link, poses[link].translation());
        for (int k = 0; k < m; ++k) j.col(k) = full.col(joints[k]);
        normal.noalias() = j * j.transpose();
        normal.diagonal().array() += damping;
        step.noalias() = j.transpose() * normal_ldlt.compute(normal).solve(error);
        candidate = q;
        for (int k = 0; k < m; ++k) candidate[joints[k]] += step[k];
        project(robot, joints, seed_configuration, candidate, clamp_all);
        linkPosesTo(robot, candidate, link, candidate_poses);
        const double candidate_error = poseError(candidate_poses[link], target).norm();
        if (candidate_error < error.norm()) {
          q.swap(candidate);
          poses.swap(candidate_poses);
          damping = std::max(damping * 0.3, 1e-9);
        } else {
          damping *= 10.0;
          if (damping > 1e3) break;
        }
      }
      return false;
    };
    // Full-turn joints search as if continuous: clamped at a limit, a search stops there (with
    // random restarts most solutions then had a Fetch roll pinned at +-pi). A solution beyond a
    // limit descends again with every joint clamped, the other joints taking up the turn it loses,
    // and failing that turns by a whole turn into its limits (the same pose, the long way round).
    auto inLimits = [&] {
      for (int joint : joints) {
        if (q[joint] < robot.joints()[joint].lower || q[joint] > robot.joints()[joint].upper) return false;
      }
      return true;
    };
    if (!descend(false)) continue;
    if (!inLimits()) {
      const Eigen::VectorXd beyond = q;
      if (!descend(true) || !inLimits()) {
        q = beyond;
        turnIntoLimits(robot, joints, q);
      }
    }
    if (isDistinct(result.solutions, q, options.distinct_tolerance)) result.solutions.push_back(q);
    if (static_cast<int>(result.solutions.size()) >= options.max_solutions) break;
  }
  result.status = result.success() ? "solved" : result.timed_out ? "time_limit" : "no_solution";
  result.solve_time = elapsed();
  return result;
}

}  // namespace vgc
