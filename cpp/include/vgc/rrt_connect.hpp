#pragma once
/// @file rrt_connect.hpp
/// @brief RRT-Connect (OMPL's, or vgc's dynamic-domain variant) in a planning group's joint space, with vgc's collision
/// model.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "vgc/collision.hpp"

namespace vgc {

/// @brief The most waypoints planRrtConnect resamples a path to.
constexpr int kMaxRrtWaypoints = 10000;
/// @brief The most searches planRrtConnect races.
constexpr int kMaxRrtSearches = 64;

/// @brief Options of planRrtConnect; out-of-range values throw InvalidInput naming the field.
struct RrtConnectOptions {
  double time_limit = 1.0;  ///< Planning budget (s), at most 1e6.
  int max_samples = 0;      ///< Budget in `samples` (0: none); unlike time, independent of load: a seeded call repeats.
  double range = 0.0;       ///< Largest tree extension (joint-space norm); 0 = OMPL's default, else >= the check step.
  bool dynamic_domain = false;  ///< vgc's dynamic-domain, balanced RRT-Connect instead of OMPL's RRTConnect.
  double resolution = 0.005;    ///< Motion-check step while planning, as a fraction of the space's extent (>= 1e-4).
  bool simplify = true;         ///< Shortcut and reduce the path (OMPL's PathSimplifier, seeded).
  int waypoints = 30;           ///< Resample the path to at least this many waypoints (2 to kMaxRrtWaypoints).
  std::uint32_t seed = 0;       ///< Seeds the sampler, nearest-neighbour and simplifier generators.
  int searches = 1;  ///< Independent searches raced on their own threads; the success with fewest draws wins.
};

/// @brief What planRrtConnect found.
struct RrtConnectResult {
  bool success = false;        ///< An exact solution that passed the dense check.
  std::string status;          ///< OMPL's planner status, or why the call stopped.
  Eigen::MatrixXd path;        ///< The planner's path (simplified if asked), group order; row 0 = start.
  Eigen::MatrixXd trajectory;  ///< `path` resampled to `waypoints` rows (more if the path has more vertices).
  double cost = 0.0;           ///< trajectoryCost of `trajectory`.
  double planning_time = 0.0;  ///< Wall-clock time of the whole call (s).
  std::int64_t samples = 0;    ///< Samples that cost a check (one per iteration; not the variant's dropped ones),
                               ///< of the search whose answer this is (search 0 when none succeeded).
  std::int64_t draws = 0;      ///< Samples that search drew, the variant's dropped ones included.
  int goal_index = -1;         ///< Which of the goal configurations was reached.
};

/// @brief Plans from `start` (full configuration) to any of `goals` (group configurations).
///
/// With `options.searches` > 1, search i (seeded with seed + i * 0x9E3779B9) runs on its own thread,
/// and a search stops once another has succeeded with fewer draws. The answer is the success with
/// the fewest draws (the lowest index among equals): for a seed and a sample budget it repeats,
/// whatever the threads' timing, and search 0 alone is the call with `searches` = 1.
///
/// `interrupted`, if given, is polled on the calling thread about every kInterruptPollSeconds while
/// searching (for a signal, as Ctrl-C); once it returns true every search stops, and the result is a
/// failure with status "interrupted".
RrtConnectResult planRrtConnect(const CollisionModel& model, const std::vector<int>& joints,
                                const Eigen::VectorXd& start, const std::vector<Eigen::VectorXd>& goals,
                                const RrtConnectOptions& options = {}, const std::function<bool()>& interrupted = {});

/// @brief How often (s) planRrtConnect polls its `interrupted`.
constexpr double kInterruptPollSeconds = 0.02;

}  // namespace vgc
