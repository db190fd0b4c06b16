#pragma once
/// @file dynamic_domain_rrt_connect.hpp
/// @brief RRT-Connect with dynamic domains, balanced trees and half steps, on OMPL's planner classes.

#include <ompl/base/Planner.h>
#include <ompl/base/StateSampler.h>
#include <ompl/datastructures/NearestNeighbors.h>

#include <cstdint>
#include <functional>
#include <memory>

namespace vgc::detail {

/// @brief Settings of DynamicDomainRRTConnect; radii are in units of the range.
struct DynamicDomainSettings {
  double range = 0.0;              ///< Largest tree extension (joint-space norm); 0 = a fifth of the space's extent.
  double radius = 2.0;             ///< A node's domain after its first failed extension (ranges).
  double min_radius = 0.5;         ///< Smallest domain repeated failures shrink a node's to (ranges).
  double alpha = 1e-4;             ///< Relative growth (success) or shrinkage (failure) of a bounded domain.
  double tree_ratio = 1.0;         ///< Grow the smaller tree alone while the other exceeds it by this share.
  double partial_step = 0.5;       ///< A failed extension tries this share of its step instead (0: none).
  double min_partial_step = 0.05;  ///< ... when that share is at least this long (ranges).
};

/// @brief RRT-Connect (Kuffner and LaValle) whose samples are rejected, before any collision
/// check, when farther from their nearest node than that node's domain: a node on an obstacle's
/// boundary stops drawing the Voronoi-biased samples it cannot extend towards (Yershova et al.,
/// dynamic-domain RRTs, 2005). The smaller tree grows alone until the two are balanced, and an
/// extension that meets an obstacle tries a step half as long, so a tree stuck in a pocket (a goal
/// between shelf boards) gets the samples and the small steps that can take it out.
/// One uniform sample per iteration, from the space information's sampler.
class DynamicDomainRRTConnect : public ompl::base::Planner {
 public:
  DynamicDomainRRTConnect(const ompl::base::SpaceInformationPtr& si, const DynamicDomainSettings& settings);
  ~DynamicDomainRRTConnect() override;

  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  void clear() override;
  void setup() override;
  /// @brief Samples dropped outside their nearest node's domain, before any check, since construction.
  std::int64_t droppedSamples() const { return dropped_samples_; }
  /// @brief From the next solve on, a path joins the trees only once `certify` passes each of its
  /// edges; an edge that fails is cut from its tree with every node below it, and the search goes
  /// on with the trees it has. The next solve first puts the last path found to that test.
  void certifyPaths(std::function<bool(const ompl::base::State*, const ompl::base::State*)> certify) {
    certify_ = std::move(certify);
  }

 private:
  struct Motion {
    ompl::base::State* state = nullptr;
    Motion* parent = nullptr;
    double radius = 0.0;     ///< The dynamic domain (infinite until an extension from here fails).
    bool certified = false;  ///< The edge to `parent` has passed certifyPaths' test.
  };
  using Tree = std::shared_ptr<ompl::NearestNeighbors<Motion*>>;

  Motion* addMotion(Tree& tree, const ompl::base::State* state, Motion* parent);
  /// Steps from the nearest node of `tree` towards `target`, one range at a time (`step` holds
  /// each), adding every valid step; true once `target` itself is reached.
  bool connect(Tree& tree, const ompl::base::State* target, ompl::base::State* step, Motion*& reached);
  /// Certifies the path through the trees' nodes `start_meet` and `goal_meet` (the same state),
  /// cutting each edge that fails with the nodes below it; true if every edge passed.
  bool certifyPath(Motion* start_meet, Motion* goal_meet);
  /// Removes `cut` and every node below it from `tree`.
  void cutBelow(Tree& tree, Motion* cut);
  void freeMemory();

  DynamicDomainSettings settings_;
  double range_ = 0.0;
  ompl::base::StateSamplerPtr sampler_;
  Tree start_tree_;
  Tree goal_tree_;
  std::int64_t dropped_samples_ = 0;
  std::function<bool(const ompl::base::State*, const ompl::base::State*)> certify_;
  Motion* start_meet_ = nullptr;  // where the last path found joined the trees
  Motion* goal_meet_ = nullptr;
};

}  // namespace vgc::detail
