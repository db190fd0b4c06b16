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
    const bool last = row + 1 == trajectory.rows();
    const Eigen::VectorXd motion =
        last ? Eigen::VectorXd::Zero(robot.dof()) : Eigen::VectorXd(trajectory.row(row + 1).transpose() - start);
    // How far each link can move over the whole segment; obstacles stay put, self pairs add up.
    const Eigen::VectorXd bounds = model.linkMotionBounds(motion);
    const double largest = bounds.maxCoeff();
    // Each pair within the cutoff is certified from where it was last measured until it could have
    // closed its gap (0.999 of the way, for rounding); the other pairs, at least the cutoff apart at
    // the last full query, until any pair could have closed the cutoff. Only a pair whose
    // certificate runs out is measured again, and all pairs when theirs does.
    struct Tracked {
      int pair;
      double closing;  // bound on how fast (m per unit of the segment) its gap can close
      double until;    // certified collision-free up to this fraction of the segment
    };
    std::vector<Tracked> tracked;
    double rest_until = 0.0;
    auto certify = [&](Tracked& entry, double t, double distance) {
      result.min_clearance = std::min(result.min_clearance, distance);
      entry.until = entry.closing > 0.0 ? t + 0.999 * distance / entry.closing : INFINITY;
      return distance >= options.min_clearance;
    };
    auto queryAll = [&](double t) {
      ++result.queries;
      tracked.clear();
      rest_until = largest > 0.0 ? t + 0.999 * options.query_cutoff / (2.0 * largest) : INFINITY;
      bool clear = true;
      for (const auto& entry : model.signedDistances(start + t * motion, options.query_cutoff, false)) {
        const double closing = bounds[entry.link] + (entry.other_link >= 0 ? bounds[entry.other_link] : 0.0);
        tracked.push_back({entry.pair, closing, 0.0});
        clear &= certify(tracked.back(), t, entry.distance);
      }
      return clear;
    };
    if (!queryAll(0.0)) {
      return fail(static_cast<int>(row), "waypoint " + std::to_string(row) + " is in collision");
    }
    if (last) break;
    std::vector<int> due;  // indices into tracked
    std::vector<int> due_pairs;
    for (int queries = 1;; ++queries) {
      double t = rest_until;
      for (const auto& entry : tracked) t = std::min(t, entry.until);
      if (t >= 1.0) break;
      if (queries > options.max_queries_per_segment) {
        return fail(static_cast<int>(row), "clearance too small to certify between waypoints " + std::to_string(row) +
                                               " and " + std::to_string(row + 1));
      }
      bool clear = true;
      if (t == rest_until) {
        clear = queryAll(t);
      } else {
        ++result.queries;
        due.clear(), due_pairs.clear();
        for (std::size_t k = 0; k < tracked.size(); ++k) {
          if (tracked[k].until <= t) due.push_back(static_cast<int>(k)), due_pairs.push_back(tracked[k].pair);
        }
        const std::vector<double> distances = model.pairDistances(start + t * motion, due_pairs);
        for (std::size_t k = 0; k < due.size(); ++k) clear &= certify(tracked[due[k]], t, distances[k]);
      }
      if (!clear) {
        return fail(static_cast<int>(row),
                    "collision between waypoints " + std::to_string(row) + " and " + std::to_string(row + 1));
      }
    }
  }
  result.valid = true;
  return result;
}

}  // namespace vgc
