#include "vgc/rrt_connect.hpp"

#include <ompl/base/DiscreteMotionValidator.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsGNATNoThreadSafety.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <thread>
#include <utility>

#include "dynamic_domain_rrt_connect.hpp"
#include "vgc/errors.hpp"
#include "vgc/trajectory_check.hpp"
#include "vgc/trajopt.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace vgc {
namespace {

/// Search i of a race is seeded with seed + i * this (mod 2^32): the golden-ratio stride, so that
/// the searches of nearby seeds do not share generators.
constexpr std::uint32_t kSearchSeedStride = 0x9E3779B9u;

/// A uniform sampler whose generator is seeded per query (OMPL's global seed is per process),
/// counting its uniform samples (both RRT-Connects draw one per iteration, and no other kind).
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed, std::shared_ptr<std::int64_t> samples)
      : ob::RealVectorStateSampler(space), samples_(std::move(samples)) {
    rng_.setLocalSeed(seed);
  }
  void sampleUniform(ob::State* state) override {
    ++*samples_;
    ob::RealVectorStateSampler::sampleUniform(state);
  }

 private:
  std::shared_ptr<std::int64_t> samples_;
};

/// OMPL's simplifier with a seeded generator.
class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

/// Discrete checks at the planning resolution, and, once `certifyAll(true)`, vgc's certified check
/// (conservative advancement) of every motion that passes them.
class CertifiedMotionValidator : public ob::DiscreteMotionValidator {
 public:
  CertifiedMotionValidator(const ob::SpaceInformationPtr& si,
                           std::function<bool(const ob::State*, const ob::State*)> certify)
      : ob::DiscreteMotionValidator(si), certify_(std::move(certify)) {}
  void certifyAll(bool certify_all) { certify_all_ = certify_all; }
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    return ob::DiscreteMotionValidator::checkMotion(s1, s2) && (!certify_all_ || certify_(s1, s2));
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    if (!ob::DiscreteMotionValidator::checkMotion(s1, s2, last_valid)) return false;
    if (!certify_all_ || certify_(s1, s2)) return true;
    if (last_valid.first != nullptr) si_->copyState(last_valid.first, s1);
    last_valid.second = 0.0;
    return false;
  }

 private:
  std::function<bool(const ob::State*, const ob::State*)> certify_;
  bool certify_all_ = false;
};

void checkOptions(const RrtConnectOptions& options) {
  auto fail = [](const char* field, const std::string& problem) {
    throw InvalidInput("RrtConnectOptions", field, problem);
  };
  // OMPL turns the time limit into integer nanoseconds: far larger ones overflow.
  if (!(options.time_limit > 0.0 && options.time_limit <= 1e6)) {
    fail("time_limit", "must be positive and at most 1e6 s, got " + numberText(options.time_limit));
  }
  if (options.max_samples < 0) fail("max_samples", "must not be negative, got " + std::to_string(options.max_samples));
  if (!(options.range >= 0.0 && std::isfinite(options.range))) {
    fail("range", "must be finite and not negative, got " + numberText(options.range));
  }
  // Each motion check takes up to 1 / resolution collision checks, with no time check between them.
  if (!(options.resolution >= 1e-4 && options.resolution < 1.0)) {
    fail("resolution", "must be at least 1e-4 and less than 1, got " + numberText(options.resolution));
  }
  if (options.searches < 1 || options.searches > kMaxRrtSearches) {
    fail("searches",
         "must be from 1 to " + std::to_string(kMaxRrtSearches) + ", got " + std::to_string(options.searches));
  }
  if (options.waypoints < 2 || options.waypoints > kMaxRrtWaypoints) {
    fail("waypoints",
         "must be from 2 to " + std::to_string(kMaxRrtWaypoints) + ", got " + std::to_string(options.waypoints));
  }
}

/// The answer where every joint of the group is held to one value (its limits are equal): nothing
/// to search (OMPL's spaces need room), only whether that configuration is valid and a goal.
RrtConnectResult stationary(const CollisionModel& model, const std::vector<int>& joints, const Eigen::VectorXd& start,
                            const std::vector<Eigen::VectorXd>& goals, const RrtConnectOptions& options) {
  const RobotModel& robot = model.robot();
  RrtConnectResult result;
  if (!robot.withinLimits(start) || model.inCollision(start)) {
    result.status = "invalid_start";
    return result;
  }
  const Eigen::VectorXd here = start(joints);
  for (std::size_t g = 0; g < goals.size() && result.goal_index < 0; ++g) {
    if (goals[g] == here) result.goal_index = static_cast<int>(g);
  }
  if (result.goal_index < 0) {  // a goal elsewhere lies beyond a limit (the bounds hold every other)
    result.status = "invalid_goal";
    return result;
  }
  result.path = here.transpose().replicate(2, 1);
  result.trajectory = here.transpose().replicate(options.waypoints, 1);
  result.success = checkTrajectory(model, start.transpose().replicate(options.waypoints, 1)).valid;
  result.status =
      result.success ? ob::PlannerStatus(ob::PlannerStatus::EXACT_SOLUTION).asString() : "dense_check_failed";
  return result;
}

/// One seeded search: OMPL's SimpleSetup over the group's joint space, its own planner and
/// generators, so that searches run side by side. `stop(draws)` ends it early (a race lost).
RrtConnectResult search(const CollisionModel& model, const std::vector<int>& joints, const Eigen::VectorXd& start,
                        const std::vector<Eigen::VectorXd>& goals, const RrtConnectOptions& options, std::uint32_t seed,
                        const std::function<bool(std::int64_t)>& stop, const std::function<double()>& elapsed) {
  const RobotModel& robot = model.robot();
  const int m = static_cast<int>(joints.size());
  auto toFull = [&](const ob::State* state) {
    Eigen::VectorXd q = start;
    const auto* values = state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int j = 0; j < m; ++j) q[joints[j]] = values[j];
    return q;
  };
  auto withinLimits = [&](const Eigen::VectorXd& group) {
    Eigen::VectorXd q = start;
    for (int j = 0; j < m; ++j) q[joints[j]] = group[j];
    return robot.withinLimits(q);
  };
  auto space = std::make_shared<ob::RealVectorStateSpace>(m);
  ob::RealVectorBounds bounds(m);
  for (int j = 0; j < m; ++j) {
    const Joint& joint = robot.joints()[joints[j]];
    double lower = std::isfinite(joint.lower) ? joint.lower : -M_PI;
    double upper = std::isfinite(joint.upper) ? joint.upper : M_PI;
    lower = std::min(lower, start[joints[j]]), upper = std::max(upper, start[joints[j]]);
    // A continuous joint's start or goal may lie outside the [-pi, pi] it is sampled in. A goal
    // beyond a limit is invalid, and does not widen the box.
    for (const auto& goal : goals) {
      if (withinLimits(goal)) lower = std::min(lower, goal[j]), upper = std::max(upper, goal[j]);
    }
    bounds.setLow(j, lower);
    bounds.setHigh(j, upper);
  }
  space->setBounds(bounds);
  if (space->getMaximumExtent() <= 0.0) return stationary(model, joints, start, goals, options);
  // Each extension of the trees goes one range at a time, with no time check between steps: a range
  // far below the motion-check step would take millions of steps per extension.
  const double check_step = options.resolution * space->getMaximumExtent();
  if (options.range > 0.0 && options.range < check_step) {
    throw InvalidInput("RrtConnectOptions", "range",
                       "must be 0 (the default) or at least the motion-check step (resolution x the space's extent, " +
                           numberText(check_step) + "), got " + numberText(options.range));
  }
  auto samples = std::make_shared<std::int64_t>(0);
  space->setStateSamplerAllocator(
      [seed, samples](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed, samples); });
  og::SimpleSetup setup(space);
  const ob::SpaceInformationPtr si = setup.getSpaceInformation();
  setup.setStateValidityChecker([&](const ob::State* state) {
    const Eigen::VectorXd q = toFull(state);
    return robot.withinLimits(q) && !model.inCollision(q);
  });
  si->setStateValidityCheckingResolution(options.resolution);
  auto certifyMotion = [&](const ob::State* a, const ob::State* b) {
    Eigen::MatrixXd segment(2, robot.dof());
    segment.row(0) = toFull(a).transpose();
    segment.row(1) = toFull(b).transpose();
    return checkTrajectory(model, segment).valid;
  };
  auto validator = std::make_shared<CertifiedMotionValidator>(si, certifyMotion);
  si->setMotionValidator(validator);
  si->setup();

  RrtConnectResult result;
  ob::ScopedState<> start_state(space);
  for (int j = 0; j < m; ++j) start_state[j] = start[joints[j]];
  if (!si->isValid(start_state.get())) {
    result.status = "invalid_start";
    return result;
  }
  auto goal_states = std::make_shared<ob::GoalStates>(si);
  std::vector<int> goal_indices;
  for (std::size_t g = 0; g < goals.size(); ++g) {
    ob::ScopedState<> state(space);
    for (int j = 0; j < m; ++j) state[j] = goals[g][j];
    if (si->isValid(state.get())) goal_states->addState(state), goal_indices.push_back(static_cast<int>(g));
  }
  if (goal_indices.empty()) {
    result.status = "invalid_goal";
    return result;
  }
  setup.setStartState(start_state);
  setup.setGoal(goal_states);
  std::shared_ptr<detail::DynamicDomainRRTConnect> dynamic_domain;
  if (options.dynamic_domain) {
    detail::DynamicDomainSettings settings;
    settings.range = options.range;
    dynamic_domain = std::make_shared<detail::DynamicDomainRRTConnect>(si, settings);
    setup.setPlanner(dynamic_domain);
  } else {
    auto planner = std::make_shared<og::RRTConnect>(si);
    // GNAT's pivots come from an unseeded generator, but its nearest neighbours are exact (the same
    // as a linear scan, unlike the approximate structures), so seeded queries still repeat.
    planner->setNearestNeighbors<ompl::NearestNeighborsGNATNoThreadSafety>();
    if (options.range > 0.0) planner->setRange(options.range);
    setup.setPlanner(planner);
  }
  // OMPL's set-up draws samples of its own (a hundred, in its checks of the space): the budget and
  // the race count the search's alone.
  setup.setup();
  *samples = 0;
  // The budget counts the samples that cost a check: not those the variant drops unchecked.
  auto checkedSamples = [&] { return *samples - (dynamic_domain ? dynamic_domain->droppedSamples() : 0); };
  const ob::PlannerTerminationCondition out_of_samples(
      [&] { return options.max_samples > 0 && checkedSamples() >= options.max_samples; });
  const ob::PlannerTerminationCondition race_lost([&] { return stop(*samples); });
  auto toMatrix = [&](const og::PathGeometric& p) {
    Eigen::MatrixXd out(p.getStateCount(), m);
    for (std::size_t i = 0; i < p.getStateCount(); ++i) {
      const auto* values = p.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
      for (int j = 0; j < m; ++j) out(static_cast<Eigen::Index>(i), j) = values[j];
    }
    return out;
  };
  // Tree edges pass the discrete checks only: certifying every tree edge took three quarters of
  // the search time on MotionBenchMaker's bookshelf problems. The answer is certified once, by the
  // dense check of the resampled path. Should it fail, the search is repaired within the budget
  // left: vgc's variant goes on with its trees, certifying the edges of each path it finds and
  // cutting those that fail; OMPL's reruns with every edge certified.
  ob::PlannerStatus status = ob::PlannerStatus::UNKNOWN;
  for (const bool repair : {false, true}) {
    if (repair && dynamic_domain) {
      dynamic_domain->certifyPaths(certifyMotion);
      setup.getProblemDefinition()->clearSolutionPaths();
    } else {
      setup.clear();  // the planner's trees and the paths found
    }
    validator->certifyAll(repair && !dynamic_domain);
    status = setup.solve(ob::plannerOrTerminationCondition(
        ob::plannerOrTerminationCondition(
            ob::timedPlannerTerminationCondition(std::max(0.0, options.time_limit - elapsed())), out_of_samples),
        race_lost));
    if (status != ob::PlannerStatus::EXACT_SOLUTION) break;
    const og::PathGeometric found = setup.getSolutionPath();
    // The simplifier's shortcuts are first made on the discrete checks alone, and the answer is
    // certified once. Only where that fails are they made again, each one certified: the seeded
    // simplifier then repeats every other decision, so the answer is the one it would have been.
    for (const bool certify_shortcuts : {false, true}) {
      validator->certifyAll(certify_shortcuts);
      og::PathGeometric path = found;
      if (options.simplify) {
        // One bounded pass (not simplifyMax, whose repeated passes cost more than the planning).
        SeededSimplifier simplifier(si, seed);
        simplifier.reduceVertices(path);
        simplifier.shortcutPath(path);
      }
      result.path = toMatrix(path);
      path.interpolate(static_cast<unsigned int>(options.waypoints));  // keeps every vertex
      result.trajectory = toMatrix(path);
      Eigen::MatrixXd full = start.transpose().replicate(result.trajectory.rows(), 1);
      for (int j = 0; j < m; ++j) full.col(joints[j]) = result.trajectory.col(j);
      result.success = checkTrajectory(model, full).valid;
      if (result.success || !options.simplify) break;
    }
    if (result.success || repair) break;
    status = ob::PlannerStatus::UNKNOWN;
  }
  result.samples = checkedSamples();
  result.draws = *samples;
  // OMPL reports any early stop as a timeout (or an approximate solution): a spent budget is told apart.
  result.status = status != ob::PlannerStatus::EXACT_SOLUTION && out_of_samples() ? "sample_limit" : status.asString();
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    result.success = false;
    result.path.resize(0, 0);
    result.trajectory.resize(0, 0);
    return result;
  }
  // Which goal: the nearest to the path's end.
  double nearest = INFINITY;
  for (int g : goal_indices) {
    const double d = (goals[g] - result.path.bottomRows(1).transpose()).norm();
    if (d < nearest) nearest = d, result.goal_index = g;
  }
  result.cost = trajectoryCost(result.trajectory);
  if (!result.success) result.status = "dense_check_failed";
  return result;
}

}  // namespace

RrtConnectResult planRrtConnect(const CollisionModel& model, const std::vector<int>& joints,
                                const Eigen::VectorXd& start, const std::vector<Eigen::VectorXd>& goals,
                                const RrtConnectOptions& options, const std::function<bool()>& interrupted) {
  const auto clock_start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count(); };
  const RobotModel& robot = model.robot();
  robot.checkConfiguration(start, "planRrtConnect", "start");
  robot.checkJoints(joints, "planRrtConnect");
  const int m = static_cast<int>(joints.size());
  if (goals.empty()) throw InvalidInput("planRrtConnect", "goals", "no goal configuration");
  for (std::size_t g = 0; g < goals.size(); ++g) {
    const Eigen::VectorXd& goal = goals[g];
    const std::string field = "goals[" + std::to_string(g) + "]";
    if (goal.size() != m || !goal.allFinite()) {
      throw InvalidInput("planRrtConnect", field, "needs " + std::to_string(m) + " finite values");
    }
    if (goal.cwiseAbs().maxCoeff() > kMaxExtent) {
      throw InvalidInput("planRrtConnect", field, "a value is beyond +-" + numberText(kMaxExtent));
    }
  }
  checkOptions(options);
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);

  // The race: search i, after `draws` samples drawn, ranks as draws * searches + i. A search stops
  // once it ranks behind a success, and the answer is the success ranked first: the one that drew
  // the fewest samples (the lowest index among equals), whatever the threads' timing. That search is
  // never stopped, since every success ranks at or behind it. Draws, not checked samples, measure
  // the work: a search of the variant can draw millions that its dynamic domains drop unchecked.
  const int count = options.searches;
  constexpr std::int64_t kNoSuccess = std::numeric_limits<std::int64_t>::max();
  std::atomic<std::int64_t> first_success{kNoSuccess};  // the best rank of a success so far
  auto rankOf = [count](std::int64_t draws, int i) { return draws * count + i; };
  // Polled by search 0 alone, which runs on the calling thread (a signal check must).
  std::atomic<bool> interrupt{false};
  double next_poll = kInterruptPollSeconds;
  auto pollInterrupted = [&] {
    if (interrupted && elapsed() >= next_poll) {
      next_poll = elapsed() + kInterruptPollSeconds;
      if (interrupted()) interrupt = true;
    }
  };
  std::vector<RrtConnectResult> results(count);
  auto run = [&](int i) {
    const std::uint32_t seed = options.seed + static_cast<std::uint32_t>(i) * kSearchSeedStride;
    auto stop = [&, i](std::int64_t draws) {
      if (i == 0) pollInterrupted();
      return interrupt.load() || rankOf(draws, i) > first_success.load();
    };
    results[i] = search(model, joints, start, goals, options, seed, stop, elapsed);
    if (results[i].success) {
      const std::int64_t rank = rankOf(results[i].draws, i);
      for (std::int64_t known = first_success.load(); rank < known;) {
        if (first_success.compare_exchange_weak(known, rank)) break;
      }
    }
  };
  std::vector<std::exception_ptr> errors(count);
  auto guarded = [&](int i) {
    try {
      run(i);
    } catch (...) {
      errors[i] = std::current_exception();
      first_success = -1;  // stops every other search
    }
  };
  std::vector<std::thread> threads;
  try {
    for (int i = 1; i < count; ++i) threads.emplace_back(guarded, i);
  } catch (...) {  // no thread to be had: stop the searches started, then report it
    first_success = -1;
    for (auto& thread : threads) thread.join();
    throw;
  }
  guarded(0);
  for (auto& thread : threads) thread.join();
  for (const auto& error : errors) {
    if (error) std::rethrow_exception(error);
  }
  // The best rank names its search; without a success, search 0 reports why.
  const std::int64_t best = first_success.load();
  RrtConnectResult result = std::move(results[best == kNoSuccess || interrupt ? 0 : best % count]);
  if (interrupt) {
    result.success = false;
    result.status = "interrupted";
    result.path.resize(0, 0);
    result.trajectory.resize(0, 0);
    result.cost = 0.0;
    result.goal_index = -1;
  }
  result.planning_time = elapsed();
  return result;
}

}  // namespace vgc
