#include "vgc/trajectory_check.hpp"

#include <algorithm>
#include <cmath>

#include "vgc/errors.hpp"

namespace vgc {

TrajectoryCheck checkTrajectory(const CollisionModel& model, const Eigen::MatrixXd& trajectory,
                                const TrajectoryCheckOptions& options) {
  const RobotModel& robot = model.robot();
  if (trajectory.rows() < 1) throw InvalidInput("checkTrajectory", "trajectory", "no waypoints");
  robot.checkConfigurations(trajectory, "checkTrajectory");
  if (!(options.query_cutoff > 0.0 && std::isfinite(options.query_cutoff))) {
    throw InvalidInput("TrajectoryCheckOptions", "query_cutoff",
                       "must be positive and finite, got " + numberText(options.query_cutoff));
  }
  if (!(options.min_clearance >= 0.0 && options.min_clearance < options.query_cutoff)) {
    throw InvalidInput("TrajectoryCheckOptions", "min_clearance",
                       "must be at least 0 and less than query_cutoff (" + numberText(options.query_cutoff) +
                           "), got " + numberText(options.min_clearance));
  }
  if (!(options.limit_tolerance >= 0.0 && std::isfinite(options.limit_tolerance))) {
    throw InvalidInput("TrajectoryCheckOptions", "limit_tolerance",
                       "must be finite and not negative, got " + numberText(options.limit_tolerance));
  }
  if (options.max_queries_per_segment < 1) {
    throw InvalidInput("TrajectoryCheckOptions", "max_queries_per_segment",
                       "must be at least 1, got " + std::to_string(options.max_queries_per_segment));
  }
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
  for (Eigen::Index row = 0; row < trajectory.rows(); ++row) {
    const Eigen::VectorXd start = trajectory.row(row).transpose();
    const Eigen::VectorXd motion = row + 1 < trajectory.rows()
                                       ? Eigen::VectorXd(trajectory.row(row + 1).transpose() - start)
                                       : Eigen::VectorXd::Zero(robot.dof());
    // How far each link can move over the whole segment; obstacles stay put, self pairs add up.
    const Eigen::VectorXd bounds = model.linkMotionBounds(motion);
    const double largest = bounds.maxCoeff();
    // The fraction of the rest of the segment that is safe from configuration q: no pair can
    // close its gap before it (pairs beyond the cutoff are at least the cutoff apart).
    auto safeFraction = [&](const Eigen::VectorXd& q, double& closest) {
      ++result.queries;
      closest = options.query_cutoff;
      double fraction = largest > 0.0 ? options.query_cutoff / (2.0 * largest) : INFINITY;
      for (const auto& entry : model.signedDistances(q, options.query_cutoff, false)) {
        closest = std::min(closest, entry.distance);
        const double closing = bounds[entry.link] + (entry.other_link >= 0 ? bounds[entry.other_link] : 0.0);
        if (closing > 0.0) fraction = std::min(fraction, entry.distance / closing);
      }
      result.min_clearance = std::min(result.min_clearance, closest);
      return fraction;
    };
    double closest = 0.0;
    double step = safeFraction(start, closest);
    if (closest < options.min_clearance) {
      return fail(static_cast<int>(row), "waypoint " + std::to_string(row) + " is in collision");
    }
    if (row + 1 == trajectory.rows()) break;
    double t = 0.0;
    int queries = 0;
    while (t + step < 1.0) {
      t += 0.999 * step;
      step = safeFraction(start + t * motion, closest);
      if (closest < options.min_clearance) {
        return fail(static_cast<int>(row),
                    "collision between waypoints " + std::to_string(row) + " and " + std::to_string(row + 1));
      }
      if (++queries > options.max_queries_per_segment) {
        return fail(static_cast<int>(row), "clearance too small to certify between waypoints " + std::to_string(row) +
                                               " and " + std::to_string(row + 1));
      }
    }
  }
  result.valid = true;
  return result;
}

}  // namespace vgc
