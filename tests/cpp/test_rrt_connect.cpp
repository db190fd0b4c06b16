#include <gtest/gtest.h>

#include <set>

#include "support.hpp"
#include "vgc/errors.hpp"
#include "vgc/rrt_connect.hpp"
#include "vgc/trajectory_check.hpp"

using namespace vgc;

namespace {

std::vector<WorldObject> shelfScene() {
  WorldObject shelf{"shelf", Shape::box(0.5, 1.0, 0.03), Eigen::Isometry3d::Identity()};
  shelf.pose.translation() = Eigen::Vector3d(0.85, 0.0, 1.25);
  return {shelf};
}

/// Fetch from `tuck` to `ready`, past a shelf in the way.
struct ShelfProblem {
  std::shared_ptr<const RobotModel> robot = test::fetch();
  CollisionModel model{robot, shelfScene()};
  std::vector<int> joints = robot->group("arm_with_torso");
  Eigen::VectorXd start = robot->namedConfiguration("tuck");
  Eigen::VectorXd goal = test::groupOf(robot->namedConfiguration("ready"), joints);
};

/// Each behaviour holds for OMPL's RRTConnect (false) and vgc's dynamic-domain variant (true).
class RrtConnectPlanners : public ::testing::TestWithParam<bool> {
 protected:
  RrtConnectOptions options() const {
    RrtConnectOptions options;
    options.dynamic_domain = GetParam();
    return options;
  }
};

}  // namespace

TEST_P(RrtConnectPlanners, FindsACertifiedPathAndRepeatsWithTheSeed) {
  const ShelfProblem problem;
  const auto& [robot, model, joints, start, goal] = problem;
  RrtConnectOptions options = this->options();
  options.seed = 42;
  options.time_limit = 60.0;  // a repeat must take the same samples: the clock must not stop either search
  const RrtConnectResult a = planRrtConnect(model, joints, start, {goal}, options);
  ASSERT_TRUE(a.success) << a.status;
  EXPECT_LT((a.trajectory.row(0).transpose() - test::groupOf(start, joints)).norm(), 1e-12);
  EXPECT_LT((a.trajectory.bottomRows(1).transpose() - goal).norm(), 1e-12);
  EXPECT_GE(a.trajectory.rows(), options.waypoints);
  Eigen::MatrixXd full = start.transpose().replicate(a.trajectory.rows(), 1);
  for (std::size_t j = 0; j < joints.size(); ++j) full.col(joints[j]) = a.trajectory.col(j);
  EXPECT_TRUE(checkTrajectory(model, full).valid);
  const RrtConnectResult b = planRrtConnect(model, joints, start, {goal}, options);
  ASSERT_TRUE(b.success);
  EXPECT_EQ(a.trajectory, b.trajectory);
}

TEST_P(RrtConnectPlanners, ASampleBudgetEndsTheSearchExactlyWhenItRunsOut) {
  const ShelfProblem problem;
  const auto& [robot, model, joints, start, goal] = problem;
  RrtConnectOptions options = this->options();
  options.seed = 7;
  options.time_limit = 60.0;  // the sample budget, not the clock, must end the second search
  options.max_samples = 20000;
  const RrtConnectResult found = planRrtConnect(model, joints, start, {goal}, options);
  ASSERT_TRUE(found.success) << found.status;
  ASSERT_GE(found.samples, 2);  // the shelf is in the way: no path from the first sample
  EXPECT_LE(found.samples, options.max_samples);
  // One sample fewer: the same tree, stopped just before the sample that joined the trees.
  options.max_samples = found.samples - 1;
  const RrtConnectResult stopped = planRrtConnect(model, joints, start, {goal}, options);
  EXPECT_FALSE(stopped.success);
  EXPECT_EQ(stopped.status, "sample_limit");
  EXPECT_EQ(stopped.samples, options.max_samples);
  // Below the hundred samples OMPL's set-up draws, too: only the search's own count.
  options.max_samples = 1;
  const RrtConnectResult first = planRrtConnect(model, joints, start, {goal}, options);
  EXPECT_EQ(first.status, "sample_limit");
  EXPECT_EQ(first.samples, 1);
}

TEST_P(RrtConnectPlanners, ARaceReturnsTheSearchThatDrewFewestSamplesWhateverTheTiming) {
  const ShelfProblem problem;
  const auto& [robot, model, joints, start, goal] = problem;
  RrtConnectOptions options = this->options();
  options.seed = 11;
  options.time_limit = 60.0;  // the samples, not the clock, decide each search
  options.max_samples = 20000;
  // Each search alone, seeded as the header says; the fewest draws (then the lowest index) wins.
  constexpr int kSearches = 4;
  std::vector<RrtConnectResult> alone;
  std::set<std::int64_t> counts;
  int winner = -1;
  for (int i = 0; i < kSearches; ++i) {
    RrtConnectOptions one = options;
    one.seed = options.seed + static_cast<std::uint32_t>(i) * 0x9E3779B9u;
    alone.push_back(planRrtConnect(model, joints, start, {goal}, one));
    if (!alone[i].success) continue;
    counts.insert(alone[i].draws);
    if (winner < 0 || alone[i].draws < alone[winner].draws) winner = i;
  }
  ASSERT_GE(winner, 0);
  ASSERT_GT(counts.size(), 1u);  // the searches differ, so which one wins matters
  options.searches = kSearches;
  for (int repeat = 0; repeat < 3; ++repeat) {
    const RrtConnectResult race = planRrtConnect(model, joints, start, {goal}, options);
    ASSERT_TRUE(race.success) << race.status;
    EXPECT_EQ(race.draws, alone[winner].draws);
    EXPECT_EQ(race.samples, alone[winner].samples);
    EXPECT_EQ(race.trajectory, alone[winner].trajectory);
  }
}

TEST_P(RrtConnectPlanners, APathThroughAWallTheDiscreteChecksMissIsNotReturned) {
  // A 1 mm wall across the slider's only way: at a coarse resolution the discrete checks step
  // over it, so only the certified check of the path's edges can see that no path exists.
  const auto robot = test::slider();
  WorldObject wall{"wall", Shape::box(0.001, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  const Eigen::VectorXd start = Eigen::VectorXd::Constant(1, -1.5);
  const Eigen::VectorXd goal = Eigen::VectorXd::Constant(1, 1.5);
  RrtConnectOptions options = this->options();
  options.resolution = 0.2;
  options.max_samples = 500;
  options.time_limit = 60.0;  // the samples, not the clock, end a slow (sanitizer) build's search
  const RrtConnectResult open = planRrtConnect(CollisionModel(robot, {}), {0}, start, {goal}, options);
  ASSERT_TRUE(open.success) << open.status;
  const RrtConnectResult walled = planRrtConnect(CollisionModel(robot, {wall}), {0}, start, {goal}, options);
  EXPECT_FALSE(walled.success);
  EXPECT_EQ(walled.status, "sample_limit");  // the search went on with certified edges
  EXPECT_EQ(walled.samples, options.max_samples);
}

TEST_P(RrtConnectPlanners, APathThroughAWallTheDiscreteChecksMissGivesWayToTheDoorBesideIt) {
  // A 1 mm wall between start and goal, with a door at one end: the discrete checks step over the
  // wall, so the first paths found cross it, and only their repair finds the way through the door.
  const auto robot = test::planarSlider();
  WorldObject wall{"wall", Shape::box(0.001, 3.2, 1.0), Eigen::Isometry3d::Identity()};
  wall.pose.translation() = Eigen::Vector3d(0.0, -0.4, 0.0);  // y from -2 to 1.2; the door above
  const CollisionModel model(robot, {wall});
  const Eigen::VectorXd start = Eigen::Vector2d(-1.5, -1.5);
  const Eigen::VectorXd goal = Eigen::Vector2d(1.5, -1.5);
  RrtConnectOptions options = this->options();
  options.resolution = 0.2;
  options.max_samples = 20000;
  options.time_limit = 60.0;  // the samples, not the clock, end a search that never finds the door
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    options.seed = seed;
    const RrtConnectResult result = planRrtConnect(model, {0, 1}, start, {goal}, options);
    ASSERT_TRUE(result.success) << result.status;
    EXPECT_TRUE(checkTrajectory(model, result.trajectory).valid);
    EXPECT_GT(result.trajectory.col(1).maxCoeff(), 1.2);  // through the door
  }
}

TEST_P(RrtConnectPlanners, AnInterruptStopsEverySearchLongBeforeTheTimeLimit) {
  // A wall as thick as the slider's ball: no path, so only the interrupt ends the searches.
  const auto robot = test::slider();
  const CollisionModel model(robot, {{"wall", Shape::box(0.2, 1.0, 1.0), Eigen::Isometry3d::Identity()}});
  const Eigen::VectorXd start = Eigen::VectorXd::Constant(1, -1.5);
  const Eigen::VectorXd goal = Eigen::VectorXd::Constant(1, 1.5);
  RrtConnectOptions options = this->options();
  options.time_limit = 600.0;
  for (const int searches : {1, 2}) {
    options.searches = searches;
    int polls = 0;
    const RrtConnectResult result = planRrtConnect(model, {0}, start, {goal}, options, [&] { return ++polls == 3; });
    EXPECT_FALSE(result.success);
    EXPECT_EQ(result.status, "interrupted");
    EXPECT_EQ(result.trajectory.size(), 0);
    EXPECT_GE(polls, 3);
    EXPECT_LT(result.planning_time, 60.0);  // a tenth of the limit: the third poll, 2 x 20 ms in
  }
}

TEST_P(RrtConnectPlanners, InvalidGoalsAndStartsAreReported) {
  const auto robot = test::fetch();
  WorldObject block{"block", Shape::box(3.0, 3.0, 3.0), Eigen::Isometry3d::Identity()};
  const CollisionModel blocked(robot, {block});
  const auto& joints = robot->group("arm");
  const Eigen::VectorXd start = robot->namedConfiguration("tuck");
  const RrtConnectResult result = planRrtConnect(blocked, joints, start, {test::groupOf(start, joints)}, options());
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.status, "invalid_start");
  EXPECT_THROW(planRrtConnect(blocked, joints, start, {}), InvalidInput);
  EXPECT_THROW(planRrtConnect(blocked, joints, start, {Eigen::VectorXd::Zero(3)}), InvalidInput);
}

TEST_P(RrtConnectPlanners, AGoalBeyondALimitIsDroppedAndLeavesTheSearchAsItWas) {
  const ShelfProblem problem;
  const auto& [robot, model, joints, start, goal] = problem;
  RrtConnectOptions options = this->options();
  options.seed = 7;
  options.time_limit = 60.0;  // the same samples: the clock must not stop either search
  Eigen::VectorXd beyond = goal;
  beyond[2] = robot->joints()[joints[2]].upper + 2.0;  // the shoulder lift, which has limits
  const RrtConnectResult alone = planRrtConnect(model, joints, start, {goal}, options);
  const RrtConnectResult both = planRrtConnect(model, joints, start, {beyond, goal}, options);
  ASSERT_TRUE(alone.success) << alone.status;
  ASSERT_TRUE(both.success) << both.status;
  EXPECT_EQ(both.goal_index, 1);
  EXPECT_EQ(both.trajectory, alone.trajectory);  // the sampled box was not widened towards it
  beyond[2] = 1e300;
  try {
    planRrtConnect(model, joints, start, {goal, beyond}, options);
    ADD_FAILURE() << "a goal at 1e300 was accepted";
  } catch (const InvalidInput& error) {
    EXPECT_EQ(error.field(), "goals[1]");
  }
}

INSTANTIATE_TEST_SUITE_P(OmplAndDynamicDomain, RrtConnectPlanners, ::testing::Bool());

TEST_P(RrtConnectPlanners, AGroupHeldToOneConfigurationIsItsOwnAnswer) {
  // Equal limits hold the slider at x = 0.5: OMPL's spaces need room, so nothing is searched.
  const auto robot = std::make_shared<const RobotModel>(RobotModel::fromUrdf(R"(
    <robot name="held"><link name="base"/>
      <link name="ball"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
      <joint name="x" type="prismatic"><parent link="base"/><child link="ball"/><axis xyz="1 0 0"/>
        <limit lower="0.5" upper="0.5" effort="1" velocity="1"/></joint></robot>)"));
  const std::vector<int> joints = robot->group("all");
  const Eigen::VectorXd start = Eigen::VectorXd::Constant(1, 0.5);
  const RrtConnectOptions options = this->options();
  const RrtConnectResult held = planRrtConnect(CollisionModel(robot, {}), joints, start, {start}, options);
  ASSERT_TRUE(held.success) << held.status;
  EXPECT_EQ(held.trajectory, Eigen::MatrixXd::Constant(options.waypoints, 1, 0.5));
  EXPECT_EQ(held.goal_index, 0);
  EXPECT_EQ(held.cost, 0.0);
  EXPECT_EQ(
      planRrtConnect(CollisionModel(robot, {}), joints, start, {Eigen::VectorXd::Constant(1, 0.7)}, options).status,
      "invalid_goal");
  WorldObject wall{"wall", Shape::box(0.1, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  wall.pose.translation().x() = 0.5;
  const RrtConnectResult blocked = planRrtConnect(CollisionModel(robot, {wall}), joints, start, {start}, options);
  EXPECT_FALSE(blocked.success);
  EXPECT_EQ(blocked.status, "invalid_start");
}

TEST(RrtConnect, OutOfRangeOptionsNameTheField) {
  const auto robot = test::fetch();
  const CollisionModel model(robot, {});
  const auto& joints = robot->group("arm");
  const Eigen::VectorXd start = robot->namedConfiguration("tuck");
  auto rejected = [&](auto change) {
    RrtConnectOptions options;
    change(options);
    try {
      planRrtConnect(model, joints, start, {test::groupOf(start, joints)}, options);
    } catch (const InvalidInput& error) {
      return error.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(rejected([](auto& o) { o.time_limit = INFINITY; }), "time_limit");
  EXPECT_EQ(rejected([](auto& o) { o.waypoints = 1 << 30; }), "waypoints");
  EXPECT_EQ(rejected([](auto& o) { o.resolution = 1e-12; }), "resolution");  // 1e12 checks per motion
  EXPECT_EQ(rejected([](auto& o) { o.range = NAN; }), "range");
  // Far below the motion-check step (0.005 of the space's extent, about 0.07 here), an extension
  // would take millions of steps without a look at the clock.
  EXPECT_EQ(rejected([](auto& o) { o.range = 1e-7; }), "range");
  EXPECT_EQ(rejected([](auto& o) { o.range = 0.5; }), "accepted");
  EXPECT_EQ(rejected([](auto& o) { o.max_samples = -1; }), "max_samples");
  EXPECT_EQ(rejected([](auto& o) { o.searches = 0; }), "searches");
  EXPECT_EQ(rejected([](auto& o) { o.searches = kMaxRrtSearches + 1; }), "searches");
}
