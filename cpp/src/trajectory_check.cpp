#include "vgc/trajectory_check.hpp"

#include <algorithm>

#include "vgc/errors.hpp"

namespace vgc {

TrajectoryCheck checkTrajectory(const CollisionModel& model, const Eigen::MatrixXd& trajectory,
                                const TrajectoryCheckOptions& options) {
  const RobotModel& robot = model.robot();
  if (trajectory.cols() != robot.dof() || trajectory.rows() < 1) {
    throw InvalidInput("checkTrajectory", "trajectory",
                       "expected a waypoints x " + std::to_string(robot.dof()) + " array");
  }
  if (!trajectory.allFinite()) throw InvalidInput("checkTrajectory", "trajectory", "not finite");
  TrajectoryCheck result;
  result.min_clearance = options.query_cutoff;
  auto fail = [&](int segment, const std::string& reason) {
    result.valid = false;
    result.segment = segment;
    result.reason = reason;
    return result;
  };
  for (Eigen::Index row = 0; row < trajectory.rows(); ++row) {
    if (!robot.withinLimits(trajectory.row(row).transpose(), options.limit_tolerance)) {
      return fail(static_cast<int>(row), "waypoint " + std::to_string(row) + " is outside the joint limits");
    }
  }
  auto clearance = [&](const Eigen::VectorXd& q) {
    ++result.queries;
    const double c = model.minimumDistance(q, options.query_cutoff);
    result.min_clearance = std::min(result.min_clearance, c);
    return c;
  };
  for (Eigen::Index row = 0; row < trajectory.rows(); ++row) {
    const Eigen::VectorXd start = trajectory.row(row).transpose();
    double c = clearance(start);
    if (c < options.min_clearance) {
      return fail(static_cast<int>(row), "waypoint " + std::to_string(row) + " is in collision");
    }
    if (row + 1 == trajectory.rows()) break;
    const Eigen::VectorXd motion = trajectory.row(row + 1).transpose() - start;
    const double reach = 2.0 * model.motionBound(motion);
    double t = 0.0;
    int queries = 0;
    Eigen::VectorXd q = start;
    while (reach * (1.0 - t) >= c) {
      // Nothing can close a gap of c before the fraction c / reach of the segment.
      t += 0.999 * c / reach;
      q = start + t * motion;
      c = clearance(q);
      if (c < options.min_clearance) {
        return fail(static_cast<int>(row), "collision between waypoints " + std::to_string(row) + " and " +
                                               std::to_string(row + 1));
      }
      if (++queries > options.max_queries_per_segment) {
        return fail(static_cast<int>(row), "clearance too small to certify between waypoints " +
                                               std::to_string(row) + " and " + std::to_string(row + 1));
      }
    }
  }
  result.valid = true;
  return result;
}

}  // namespace vgc
