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
  // Every pair carries a certificate: how far its gap was beyond half of min_clearance where it was
  // last measured (a lower bound where the broad phase placed it beyond the cutoff), less what the
  // motion since could have closed of it. A measured gap must reach min_clearance, so a segment that
  // closes a gap converges on half of it and is rejected within a few queries (the first collision
  // in time is the one reported, a colliding waypoint included). A pair is measured again only where
  // its certificate runs out, so a pair that cannot close (a link the trajectory does not move,
  // against an obstacle) is measured once.
  const double target = 0.5 * options.min_clearance;
  struct Certificate {
    double at = 0.0;     // fraction of the current segment where it was measured (0: carried over)
    double slack = 0.0;  // 0.999 of the gap's excess over the target then (m), for rounding
  };
  std::vector<int> all(model.pairCount());
  for (int pair = 0; pair < model.pairCount(); ++pair) all[pair] = pair;
  std::vector<Certificate> certificates(all.size());
  // Measures `pairs` at q (fraction t of a segment). A pair's distance is needed only where the broad
  // phase's bound falls short of `needed`, the gap that certifies the segment's rest.
  auto measure = [&](const Eigen::VectorXd& q, double t, const std::vector<int>& pairs, double needed) {
    ++result.queries;
    const std::vector<double> gaps = model.pairDistances(q, pairs, std::min(needed, options.query_cutoff));
    bool clear = true;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      result.min_clearance = std::min(result.min_clearance, gaps[k]);
      certificates[pairs[k]] = {t, 0.999 * (gaps[k] - target)};
      clear &= gaps[k] >= options.min_clearance;
    }
    return clear;
  };
  std::vector<int> due;
  // A single waypoint is one segment that does not move.
  const Eigen::Index segments = std::max<Eigen::Index>(trajectory.rows() - 1, 1);
  for (Eigen::Index row = 0; row < segments; ++row) {
    const Eigen::VectorXd start = trajectory.row(row).transpose();
    const Eigen::Index end = std::min(row + 1, trajectory.rows() - 1);
    const Eigen::VectorXd motion = trajectory.row(end).transpose() - start;
    // How fast (m per unit of the segment) each pair's gap can close; obstacles stay put.
    const Eigen::VectorXd closing = model.pairMotionBounds(motion);
    const double fastest = closing.size() > 0 ? closing.maxCoeff() : 0.0;
    auto neededFrom = [&](double t) { return options.min_clearance + fastest * (1.0 - t) / 0.998; };
    if (row == 0 && !measure(start, 0.0, all, neededFrom(0.0))) {
      return fail(0, "waypoint 0 is in collision");
    }
    auto until = [&](int pair) {
      return closing[pair] > 0.0 ? certificates[pair].at + certificates[pair].slack / closing[pair] : INFINITY;
    };
    for (int queries = 1;; ++queries) {
      double t = INFINITY;
      for (int pair : all) t = std::min(t, until(pair));
      if (t >= 1.0) break;
      if (queries > options.max_queries_per_segment) {
        return fail(static_cast<int>(row), "clearance too small to certify between waypoints " + std::to_string(row) +
                                               " and " + std::to_string(row + 1));
      }
      // With the pairs due, those past half their certificate: measured now, they need no query of
      // their own soon, and each query costs a forward-kinematics pass (without this, the checks of
      // RRT-Connect's cage answers made 10 to 14 times the queries).
      due.clear();
      for (int pair : all) {
        const double expires = until(pair);
        if (expires < INFINITY && expires - t <= 0.5 * (expires - certificates[pair].at)) due.push_back(pair);
      }
      if (!measure(start + t * motion, t, due, neededFrom(t))) {
        return fail(static_cast<int>(row),
                    "collision between waypoints " + std::to_string(row) + " and " + std::to_string(row + 1));
      }
    }
    // Into the next segment with what is left of each certificate at this one's end.
    for (int pair : all) {
      Certificate& certificate = certificates[pair];
      certificate.slack = std::max(0.0, certificate.slack - closing[pair] * (1.0 - certificate.at));
      certificate.at = 0.0;
    }
  }
  result.valid = true;
  return result;
}

}  // namespace vgc
