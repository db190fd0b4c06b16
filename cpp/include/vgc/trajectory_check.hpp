#pragma once
/// @file trajectory_check.hpp
/// @brief The dense validity check every reported success passes: limits, and collision between waypoints.

#include <Eigen/Core>
#include <string>

#include "vgc/collision.hpp"

namespace vgc {

/// @brief Options of checkTrajectory.
struct TrajectoryCheckOptions {
  double min_clearance = 1e-4;    ///< Each measured gap needs this (m); half of it is certified everywhere.
  double query_cutoff = 0.1;      ///< Pairs are measured exactly up to at most this gap (m), beyond by a lower bound.
  double limit_tolerance = 1e-6;  ///< Allowed joint-limit excess (rad or m) at waypoints.
  int max_queries_per_segment = 20000;  ///< Give up (invalid) after this many distance queries on a segment.
};

/// @brief What checkTrajectory found.
struct TrajectoryCheck {
  bool valid = false;          ///< Every waypoint within limits and every segment certified collision-free.
  std::string reason;          ///< Why not, when invalid.
  int segment = -1;            ///< First failing segment (waypoint index of its start), or -1.
  double min_clearance = 0.0;  ///< Smallest gap (m) measured, capped at the cutoff; may be a lower bound.
  int queries = 0;             ///< Configurations measured (the pairs whose certificates ran out at each).
};

/// @brief Checks a trajectory (waypoints x dof, full configurations, joint-space straight segments).
///
/// Conservative advancement, pair by pair: a pair measured with gap d stays beyond min_clearance / 2
/// for (d - min_clearance / 2) / (its closing bound) of a segment, by CollisionModel::pairMotionBounds
/// (a pair closes by at most its robot primitive's motion bound, a self pair by both primitives').
/// Only a pair whose certificate runs out is measured again, and certificates carry over from segment
/// to segment. A pair the broad phase places beyond the gap its certificate needs is measured by that
/// bound instead of its distance. The check cannot miss a thin obstacle between waypoints.
TrajectoryCheck checkTrajectory(const CollisionModel& model, const Eigen::MatrixXd& trajectory,
                                const TrajectoryCheckOptions& options = {});

}  // namespace vgc
