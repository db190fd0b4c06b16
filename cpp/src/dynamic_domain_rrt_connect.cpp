#include "dynamic_domain_rrt_connect.hpp"

#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/datastructures/NearestNeighborsGNATNoThreadSafety.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/tools/config/SelfConfig.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <utility>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace vgc::detail {

DynamicDomainRRTConnect::DynamicDomainRRTConnect(const ob::SpaceInformationPtr& si,
                                                 const DynamicDomainSettings& settings)
    : ob::Planner(si, "DynamicDomainRRTConnect"), settings_(settings) {
  specs_.recognizedGoal = ob::GOAL_SAMPLEABLE_REGION;
  specs_.directed = true;
}

DynamicDomainRRTConnect::~DynamicDomainRRTConnect() { freeMemory(); }

void DynamicDomainRRTConnect::setup() {
  ob::Planner::setup();
  range_ = settings_.range;
  if (range_ <= 0.0) ompl::tools::SelfConfig(si_, getName()).configurePlannerRange(range_);
  for (Tree* tree : {&start_tree_, &goal_tree_}) {
    // GNAT's nearest neighbours are exact, so seeded queries repeat (its pivots are unseeded).
    if (!*tree) *tree = std::make_shared<ompl::NearestNeighborsGNATNoThreadSafety<Motion*>>();
    (*tree)->setDistanceFunction(
        [this](const Motion* a, const Motion* b) { return si_->distance(a->state, b->state); });
  }
}

void DynamicDomainRRTConnect::freeMemory() {
  std::vector<Motion*> motions;
  for (Tree* tree : {&start_tree_, &goal_tree_}) {
    if (!*tree) continue;
    (*tree)->list(motions);
    for (Motion* motion : motions) {
      si_->freeState(motion->state);
      delete motion;
    }
    (*tree)->clear();
  }
}

void DynamicDomainRRTConnect::clear() {
  ob::Planner::clear();
  sampler_.reset();
  freeMemory();
  start_meet_ = goal_meet_ = nullptr;
}

DynamicDomainRRTConnect::Motion* DynamicDomainRRTConnect::addMotion(Tree& tree, const ob::State* state,
                                                                    Motion* parent) {
  auto* motion = new Motion;
  motion->state = si_->cloneState(state);
  motion->parent = parent;
  motion->radius = std::numeric_limits<double>::infinity();
  tree->add(motion);
  return motion;
}

bool DynamicDomainRRTConnect::connect(Tree& tree, const ob::State* target, ob::State* step, Motion*& reached) {
  Motion query;
  query.state = const_cast<ob::State*>(target);
  reached = tree->nearest(&query);
  bool arrived = false;
  while (!arrived) {
    const double distance = si_->distance(reached->state, target);
    arrived = distance <= range_;
    if (!arrived) si_->getStateSpace()->interpolate(reached->state, target, range_ / distance, step);
    const ob::State* next = arrived ? target : step;
    if (!si_->checkMotion(reached->state, next)) {
      arrived = false;
      break;
    }
    reached = addMotion(tree, next, reached);
  }
  return arrived;
}

bool DynamicDomainRRTConnect::certifyPath(Motion* start_meet, Motion* goal_meet) {
  bool certified = true;
  for (auto [tree, meet] : {std::pair{&start_tree_, start_meet}, std::pair{&goal_tree_, goal_meet}}) {
    std::vector<Motion*> edges;  // each node with an edge to its parent, from the root's side
    for (Motion* motion = meet; motion->parent != nullptr; motion = motion->parent) edges.push_back(motion);
    std::reverse(edges.begin(), edges.end());
    for (Motion* motion : edges) {
      if (motion->certified) continue;
      motion->certified = certify_(motion->parent->state, motion->state);
      if (!motion->certified) {
        cutBelow(*tree, motion);
        certified = false;
        break;
      }
    }
  }
  return certified;
}

void DynamicDomainRRTConnect::cutBelow(Tree& tree, Motion* cut) {
  std::vector<Motion*> motions;
  tree->list(motions);
  // Whether a node is `cut` or below it, found once per node along each walk to the root.
  std::unordered_map<const Motion*, bool> below{{cut, true}};
  std::vector<const Motion*> walked;
  std::vector<Motion*> kept;
  std::vector<Motion*> removed;
  for (Motion* motion : motions) {
    walked.clear();
    bool is_below = false;
    for (const Motion* node = motion; node != nullptr; node = node->parent) {
      const auto known = below.find(node);
      if (known != below.end()) {
        is_below = known->second;
        break;
      }
      walked.push_back(node);
    }
    for (const Motion* node : walked) below.emplace(node, is_below);
    (is_below ? removed : kept).push_back(motion);
  }
  tree->clear();
  tree->add(kept);
  for (Motion* motion : removed) {
    if (motion == start_meet_ || motion == goal_meet_) start_meet_ = goal_meet_ = nullptr;
    si_->freeState(motion->state);
    delete motion;
  }
}

ob::PlannerStatus DynamicDomainRRTConnect::solve(const ob::PlannerTerminationCondition& ptc) {
  checkValidity();
  auto* goal = dynamic_cast<ob::GoalSampleableRegion*>(pdef_->getGoal().get());
  if (goal == nullptr) return ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE;
  while (const ob::State* state = pis_.nextStart()) addMotion(start_tree_, state, nullptr);
  if (start_tree_->size() == 0) return ob::PlannerStatus::INVALID_START;
  if (!goal->couldSample()) return ob::PlannerStatus::INVALID_GOAL;
  if (!sampler_) sampler_ = si_->allocStateSampler();

  const double radius = settings_.radius * range_;
  const double min_radius = settings_.min_radius * range_;
  ob::State* sample = si_->allocState();
  ob::State* step = si_->allocState();
  ob::State* partial = si_->allocState();
  Motion query;
  query.state = sample;
  bool grow_start = false;
  // A search resumed to certify its paths first tests the last one it found.
  if (start_meet_ != nullptr && !(certify_ && certifyPath(start_meet_, goal_meet_))) start_meet_ = goal_meet_ = nullptr;
  ob::PlannerStatus status = ob::PlannerStatus::TIMEOUT;
  while (!ptc && start_meet_ == nullptr) {
    // Goals join the goal tree as the goal region yields them, as in OMPL's RRTConnect.
    if (goal_tree_->size() == 0 || pis_.getSampledGoalsCount() < goal_tree_->size() / 2) {
      const ob::State* state = goal_tree_->size() == 0 ? pis_.nextGoal(ptc) : pis_.nextGoal();
      if (state != nullptr) addMotion(goal_tree_, state, nullptr);
      if (goal_tree_->size() == 0) {
        status = ob::PlannerStatus::INVALID_GOAL;
        break;
      }
    }
    // The smaller tree grows alone while the other is more than (1 + tree_ratio) times its size.
    const double start_size = static_cast<double>(start_tree_->size());
    const double goal_size = static_cast<double>(goal_tree_->size());
    if (start_size > (1.0 + settings_.tree_ratio) * goal_size) {
      grow_start = false;
    } else if (goal_size > (1.0 + settings_.tree_ratio) * start_size) {
      grow_start = true;
    } else {
      grow_start = !grow_start;
    }
    Tree& tree = grow_start ? start_tree_ : goal_tree_;
    Tree& other = grow_start ? goal_tree_ : start_tree_;

    sampler_->sampleUniform(sample);
    Motion* nearest = tree->nearest(&query);
    const double distance = si_->distance(nearest->state, sample);
    if (distance > nearest->radius) {  // outside the nearest node's domain: no check spent
      ++dropped_samples_;
      continue;
    }
    const double length = std::min(distance, range_);
    if (distance > range_) si_->getStateSpace()->interpolate(nearest->state, sample, range_ / distance, step);
    const ob::State* next = distance > range_ ? step : sample;
    // OMPL's checks in bisection order: a colliding motion usually fails within a few states.
    if (!si_->checkMotion(nearest->state, next)) {
      nearest->radius =
          std::isinf(nearest->radius) ? radius : std::max(min_radius, nearest->radius * (1.0 - settings_.alpha));
      // A shorter step in the same direction: a node with room to be extended from.
      if (settings_.partial_step * length >= settings_.min_partial_step * range_) {
        si_->getStateSpace()->interpolate(nearest->state, next, settings_.partial_step, partial);
        if (si_->checkMotion(nearest->state, partial)) addMotion(tree, partial, nearest);
      }
      continue;
    }
    if (!std::isinf(nearest->radius)) nearest->radius *= 1.0 + settings_.alpha;
    Motion* added = addMotion(tree, next, nearest);
    Motion* reached = nullptr;
    if (connect(other, added->state, step, reached)) {
      // `reached` repeats `added`'s state in the other tree.
      Motion* start_meet = grow_start ? added : reached;
      Motion* goal_meet = grow_start ? reached : added;
      if (!certify_ || certifyPath(start_meet, goal_meet)) start_meet_ = start_meet, goal_meet_ = goal_meet;
    }
  }
  si_->freeState(sample);
  si_->freeState(step);
  si_->freeState(partial);
  if (start_meet_ == nullptr) return status;

  std::vector<const ob::State*> states;
  for (const Motion* motion = start_meet_; motion != nullptr; motion = motion->parent) states.push_back(motion->state);
  std::reverse(states.begin(), states.end());
  // The goal side starts at the meeting node's parent: the node repeats the start side's last state.
  for (const Motion* motion = goal_meet_->parent; motion != nullptr; motion = motion->parent) {
    states.push_back(motion->state);
  }
  auto path = std::make_shared<og::PathGeometric>(si_);
  for (const ob::State* state : states) path->append(state);
  pdef_->addSolutionPath(path, false, 0.0, getName());
  return ob::PlannerStatus::EXACT_SOLUTION;
}

}  // namespace vgc::detail
