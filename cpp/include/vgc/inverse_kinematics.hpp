#pragma once
/// @file inverse_kinematics.hpp
/// @brief 6-D inverse kinematics with joint limits and seeded random restarts.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "vgc/robot_model.hpp"

namespace vgc {

/// @brief Options of solveIk.
struct IkOptions {
  int max_solutions = 4;                   ///< Stop once this many distinct solutions are found.
  int max_attempts = 64;                   ///< Attempts: the first from the seed configuration, the rest random.
  int max_attempts_without_solution = 16;  ///< Give up after this many attempts while none has found a solution.
  int max_iterations = 200;                ///< Damped least-squares iterations per attempt.
  double position_tolerance = 1e-5;        ///< Accepted position error (m).
  double orientation_tolerance = 1e-4;     ///< Accepted rotation error (rad).
  double distinct_tolerance = 1e-2;        ///< Solutions whose joints all differ by less (rad or m) are one.
  double time_limit = 1.0;                 ///< Wall-clock budget (s).
  std::uint64_t seed = 0;                  ///< Seed of the restart generator; equal seeds give equal results
                                           ///< unless `time_limit` cuts the search short.
};

/// @brief What solveIk found.
struct IkResult {
  std::string status;  ///< "solved" (a solution at least), "beyond_reach", "time_limit" or "no_solution".
  std::vector<Eigen::VectorXd> solutions;              ///< Full configurations reaching the target, in order found.
  bool beyond_reach = false;                           ///< The target lies outside reachBall: no attempt was made.
  bool timed_out = false;                              ///< The time limit ended the search before its attempts did.
  int attempts = 0;                                    ///< Attempts made.
  int iterations = 0;                                  ///< Iterations over all attempts.
  double solve_time = 0.0;                             ///< Wall-clock time (s).
  bool success() const { return !solutions.empty(); }  ///< At least one solution.
};

/// @brief A region (base frame) holding every position of a link's origin: a ball whose centre
/// slides along a segment (where a prismatic joint above every turning one moves it, as Fetch's
/// torso does), or stays put.
struct ReachBall {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();   ///< The centre in `configuration`.
  Eigen::Vector3d lowest = Eigen::Vector3d::Zero();   ///< The centre at one end of its slide (`centre` without one).
  Eigen::Vector3d highest = Eigen::Vector3d::Zero();  ///< The centre at the slide's other end.
  double radius = 0.0;                                ///< How far from its centre the link's origin can be (m).

  /// @brief Distance from `point` to the nearest centre the ball can have (a point is within reach
  /// only if this is at most `radius`).
  double centreDistance(const Eigen::Vector3d& point) const;
};

/// @brief Where `link` can reach by moving `joints` (the others as in `configuration`).
///
/// The centre is the frame origin of the topmost turning joint among `joints`, and the radius the
/// sum of the distances between the frame origins of consecutive moving joints from there down to
/// `link`, which no turning joint changes, plus the travel of each prismatic joint among them.
/// The first prismatic joint above every turning one slides the centre along its axis (further
/// ones add their travel to the radius). A bound, not the exact workspace.
ReachBall reachBall(const RobotModel& robot, const std::vector<int>& joints, int link,
                    const Eigen::VectorXd& configuration);

/// @brief Finds configurations placing `link` at `target` (base frame) by moving only `joints`.
///
/// Joints outside `joints` keep their values from `seed_configuration`, which also starts the
/// first attempt. A continuous joint's value is the angle nearest its value in
/// `seed_configuration` (within pi of it), so a trajectory from there turns it the short way; a
/// revolute joint whose limits span a full turn (Fetch's rolls, +-3.14159) takes the nearest such
/// angle within its limits. A target outside reachBall (by more than the position tolerance) fails
/// at once.
IkResult solveIk(const RobotModel& robot, const std::vector<int>& joints, int link, const Eigen::Isometry3d& target,
                 const Eigen::VectorXd& seed_configuration, const IkOptions& options = {});

}  // namespace vgc
