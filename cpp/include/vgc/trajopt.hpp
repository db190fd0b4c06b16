#pragma once
/// @file trajopt.hpp
/// @brief TrajOpt's sequential convex optimisation (QPs solved by Ipopt): smooth, collision-free, reaching a goal.

#include <Eigen/Geometry>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "vgc/collision.hpp"

namespace vgc {

/// @brief Weights of the trajectory cost: sums of squared first, second and third differences.
struct CostWeights {
  double velocity = 1.0;      ///< Weight of squared joint velocity (first differences).
  double acceleration = 1.0;  ///< Weight of squared joint acceleration (second differences).
  double jerk = 1.0;          ///< Weight of squared joint jerk (third differences).
};

/// @brief The paper's trajectory cost of a waypoints x joints array (unit time step).
double trajectoryCost(const Eigen::MatrixXd& trajectory, const CostWeights& weights = {});

/// @brief Where the trajectory must end: a joint configuration of the group, or a link pose.
struct TrajOptGoal {
  /// @brief The two kinds of goal.
  enum class Kind {
    Joints,  ///< A configuration of the group: `joints`.
    Pose     ///< A pose of `link`: `pose`.
  };
  Kind kind = Kind::Joints;                                ///< Which kind of goal.
  Eigen::VectorXd joints;                                  ///< Joint goal, in group order.
  int link = -1;                                           ///< Pose goal: the link that must reach `pose`.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< Pose goal in the robot base frame.

  /// @brief A joint-configuration goal (group order).
  static TrajOptGoal jointGoal(const Eigen::VectorXd& joints);
  /// @brief A 6-D pose goal for `link`.
  static TrajOptGoal poseGoal(int link, const Eigen::Isometry3d& pose);
};

/// @brief The most waypoints solveTrajOpt optimises.
constexpr int kMaxTrajOptWaypoints = 1000;

/// @brief Options of solveTrajOpt; out-of-range values throw InvalidInput naming the field.
struct TrajOptOptions {
  CostWeights weights;                           ///< Cost weights (the reported cost always uses 1, 1, 1).
  double safety_distance = 0.01;                 ///< d_safe: every pair keeps at least this signed distance (m).
  std::map<int, double> object_safety_distance;  ///< d_safe per world object index (e.g. a grasp target);
                                                 ///< default empty: every object takes `safety_distance`.
  double activation_margin = 0.03;               ///< Distances are computed up to d_safe plus this (m).
  int interpolation_steps = 2;                   ///< Collision constraints at this many points between waypoints.
  double position_tolerance = 1e-3;              ///< Pose goal: allowed position error (m, per axis).
  double orientation_tolerance = 1e-2;           ///< Pose goal: allowed rotation error (rad, per axis of the log map).
  double penalty = 10.0;                         ///< Initial l1 penalty per metre (or radian) of violation.
  double penalty_growth = 10.0;                  ///< Factor on the penalty while a violation exceeds the tolerance.
  int max_penalty_increases = 4;                 ///< Penalty increases per round of samples before giving up.
  double trust_region = 0.2;                     ///< Initial trust region: largest change of a joint per SQP step.
  double min_improvement = 0.005;                ///< SQP converged: a step promises less than this share of the merit.
  bool stop_at_tolerance = false;  ///< Stop once every violation is within the tolerance (no cost polish).
  double max_joint_step = 0.0;     ///< Largest joint change between waypoints (rad or m); 0 = none.
  bool require_free_ik = false;    ///< Pose goal, no initial trajectory: reject it when every IK solution collides.
  int max_iterations = 100;        ///< SQP iterations (convexifications) over the whole call.
  int max_refinements = 3;         ///< Rounds with denser collision samples where the dense check fails.
  bool refine_after_stall = true;  ///< Denser samples also where the penalties left a collision at the samples.
  bool densify_straddles = true;   ///< Denser samples at once where a pair is on opposite sides at consecutive ones.
  double time_limit = 10.0;        ///< Wall-clock budget of the whole call (s).
  int print_level = 0;             ///< 0 silent; 1 one line per SQP step (stderr); more: Ipopt's level + 1.
};

/// @brief What solveTrajOpt found. Violations are maxima over the whole trajectory.
struct TrajOptResult {
  bool success = false;  ///< Violations within the tolerance and the dense check passed.
  std::string status;    ///< converged; max_iterations or time_limit; violation_above_tolerance or dense_check_failed
                         ///< (converged to a point that fails); interrupted; or why it stopped before optimising.
  std::string message;   ///< Why it failed (empty on success).
  Eigen::MatrixXd trajectory;           ///< N x joints, group order; row 0 is the start.
  double cost = 0.0;                    ///< trajectoryCost with unit weights.
  int iterations = 0;                   ///< SQP iterations (each linearises the constraints once).
  int solves = 0;                       ///< Convex subproblems solved (Ipopt QP solves).
  double solve_time = 0.0;              ///< Wall-clock time (s).
  double collision_violation = 0.0;     ///< Largest shortfall of a signed distance from its required clearance
                                        ///< at the sampled points (m): d_safe or the object's own, capped at
                                        ///< half the pair's clearance at the start or goal.
  double goal_position_error = 0.0;     ///< Pose goal: final position error (m); joint goal: max joint error.
  double goal_orientation_error = 0.0;  ///< Pose goal: final rotation error (rad).
  double joint_limit_violation = 0.0;   ///< Largest joint-limit excess.
  double step_violation = 0.0;          ///< Largest excess over max_joint_step.
  double constraint_violation = 0.0;    ///< Largest of the above, goal errors measured beyond their tolerances.
  bool dense_check_passed = false;      ///< checkTrajectory passed (not run when time ran out beyond tolerance).
};

/// @brief Why no trajectory can reach the pose goal `goal` from `start`, or empty: the links rigidly
/// attached to the goal link would hit an obstacle there (closer than their safety distance, less
/// `tolerance`). solveTrajOpt rejects such a goal (status invalid_goal) before any IK or QP; this
/// is the same screen, for a caller about to spend time on an initial trajectory.
std::string poseGoalClash(const CollisionModel& model, const Eigen::VectorXd& start, const TrajOptGoal& goal,
                          double tolerance, const TrajOptOptions& options = {});

/// @brief Optimises a trajectory for the group `joints` from `start` (full configuration) to `goal`.
///
/// The paper's five inputs: start, goal, initial trajectory (N x joints; empty: straight line
/// in joint space to the joint goal, or to the IK solution nearest the start for a pose goal),
/// constraint tolerance `tolerance` (mu), and number of waypoints `waypoints` (N).
///
/// `interrupted`, if given, is polled on the calling thread before each convex subproblem (for a
/// signal, as Ctrl-C); once it returns true the call stops, a failure with status "interrupted"
/// and its last iterate, unchecked. What it throws leaves the call.
TrajOptResult solveTrajOpt(const CollisionModel& model, const std::vector<int>& joints, const Eigen::VectorXd& start,
                           const TrajOptGoal& goal, const Eigen::MatrixXd& initial_trajectory, double tolerance,
                           int waypoints, const TrajOptOptions& options = {},
                           const std::function<bool()>& interrupted = {});

}  // namespace vgc
