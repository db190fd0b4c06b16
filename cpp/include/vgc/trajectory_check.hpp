#pragma once
/// @file trajectory_check.hpp
/// @brief The dense validity check every reported success passes: limits, and collision between waypoints.

#include <Eigen/Core>
#include <string>

#include "vgc/collision.hpp"

namespace vgc {

/// @brief Options of checkTrajectory.
struct TrajectoryCheckOptions {
  double min_clearance = 1e-4;          ///< Certified clearance (m) needed everywhere; closer counts as contact.
  double query_cutoff = 0.1;            ///< Signed distances are computed up to this distance (m).
  double limit_tolerance = 1e-6;        ///< Allowed joint-limit excess (rad or m) at waypoints.
  int max_queries_per_segment = 20000;  ///< Give up (invalid) after this many distance queries on a segment.
};

/// @brief What checkTrajectory found.
struct TrajectoryCheck {
  bool valid = false;          ///< Every waypoint within limits and every segment certified collision-free.
  std::string reason;          ///< Why not, when invalid.
  int segment = -1;            ///< First failing segment (waypoint index of its start), or -1.
  double min_clearance = 0.0;  ///< Smallest clearance (m) seen at the queried configurations (capped at the cutoff).
  int queries = 0;             ///< Distance queries made (of every pair within the cutoff, or of the pairs due).
};

/// @brief Checks a trajectory (waypoints x dof, full configurations, joint-space straight segments).
///
/// Conservative advancement, pair by pair: a pair measured with gap d is clear for d / (its closing
/// bound) of the segment, by CollisionModel::linkMotionBounds (a link/obstacle pair closes by at
/// most the link's bound, a self pair by both links' bounds). Only a pair whose certificate runs out
/// is measured again; the pairs beyond the cutoff, when any of them could have closed it. The check
/// cannot miss a thin obstacle between waypoints.
TrajectoryCheck checkTrajectory(const CollisionModel& model, const Eigen::MatrixXd& trajectory,
                                const TrajectoryCheckOptions& options = {});

}  // namespace vgc
