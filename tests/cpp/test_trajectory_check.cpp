#include <gtest/gtest.h>

#include "support.hpp"
#include "vgc/errors.hpp"
#include "vgc/kinematics.hpp"
#include "vgc/trajectory_check.hpp"

using namespace vgc;

TEST(TrajectoryCheck, ThinWallBetweenWaypointsIsCaught) {
  auto robot = test::slider();
  WorldObject wall{"wall", Shape::box(0.01, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  const CollisionModel walled(robot, {wall});
  const CollisionModel open(robot, {});
  Eigen::MatrixXd trajectory(2, 1);
  trajectory << -1.0, 1.0;
  EXPECT_FALSE(walled.inCollision(trajectory.row(0).transpose()));
  EXPECT_FALSE(walled.inCollision(trajectory.row(1).transpose()));
  const TrajectoryCheck check = checkTrajectory(walled, trajectory);
  EXPECT_FALSE(check.valid);
  EXPECT_EQ(check.segment, 0);
  EXPECT_NE(check.reason.find("collision between waypoints 0 and 1"), std::string::npos) << check.reason;
  EXPECT_TRUE(checkTrajectory(open, trajectory).valid);
}

TEST(TrajectoryCheck, AThinWallAfterManyShortSegmentsIsCaught) {
  // The slider's ball (radius 0.1) crosses a 1 mm wall at x = 0.125 in 8 segments of 0.25, no
  // waypoint touching it. Its gap closes exactly at its motion bound, so a certificate carried from
  // segment to segment without what each segment used of it would reach past the wall.
  auto robot = test::slider();
  WorldObject wall{"wall", Shape::box(0.001, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  wall.pose.translation().x() = 0.125;
  const CollisionModel walled(robot, {wall});
  Eigen::MatrixXd trajectory(9, 1);
  for (int row = 0; row < 9; ++row) trajectory(row, 0) = -1.0 + 0.25 * row;
  for (int row = 0; row < 9; ++row) ASSERT_FALSE(walled.inCollision(trajectory.row(row).transpose()));
  const TrajectoryCheck check = checkTrajectory(walled, trajectory);
  EXPECT_FALSE(check.valid);
  EXPECT_EQ(check.segment, 4);  // from x = 0 to 0.25: the ball meets the wall at x = 0.0245
  EXPECT_NE(check.reason.find("collision between waypoints 4 and 5"), std::string::npos) << check.reason;
  EXPECT_TRUE(checkTrajectory(CollisionModel(robot, {}), trajectory).valid);
}

TEST(TrajectoryCheck, ACertifiedSegmentIsCollisionFreeAtEverySample) {
  // Fetch reaching among a thin board, a box and a thin post: segments that start and end
  // collision-free, some passing through an obstacle on the way. A certified one must be free at
  // 200 samples; one whose samples collide must be rejected.
  const auto robot = test::fetch();
  WorldObject board{"board", Shape::box(0.4, 1.0, 0.004), Eigen::Isometry3d::Identity()};
  board.pose.translation() = Eigen::Vector3d(0.75, 0.0, 0.9);
  WorldObject box{"box", Shape::box(0.1, 0.1, 0.1), Eigen::Isometry3d::Identity()};
  box.pose.translation() = Eigen::Vector3d(0.6, 0.3, 1.1);
  WorldObject post{"post", Shape::cylinder(0.005, 0.6), Eigen::Isometry3d::Identity()};
  post.pose.translation() = Eigen::Vector3d(0.55, -0.25, 1.2);
  const CollisionModel model(robot, {board, box, post});
  const auto& joints = robot->group("arm_with_torso");
  std::mt19937_64 generator(4);
  std::normal_distribution<double> step(0.0, 0.4);
  int certified = 0, rejected_between = 0;
  for (int trial = 0; certified < 30 || rejected_between < 10; ++trial) {
    ASSERT_LT(trial, 20000) << certified << " certified, " << rejected_between << " rejected";
    const Eigen::VectorXd a = test::randomConfiguration(*robot, generator);
    Eigen::VectorXd b = a;
    for (int joint : joints) b[joint] += step(generator);
    if (!robot->withinLimits(b) || model.inCollision(a) || model.inCollision(b)) continue;
    if (model.minimumDistance(a, 0.2) >= 0.2) continue;  // keep segments that start near an obstacle
    Eigen::MatrixXd segment(2, robot->dof());
    segment.row(0) = a.transpose(), segment.row(1) = b.transpose();
    bool sampled_free = true;
    for (int i = 1; i < 200 && sampled_free; ++i) sampled_free = !model.inCollision(a + (b - a) * (i / 200.0));
    // With a cutoff beyond the scene, every pair is tracked: its own certificate sets each step.
    TrajectoryCheckOptions wide;
    wide.query_cutoff = 10.0;
    const TrajectoryCheck check = checkTrajectory(model, segment, trial % 2 == 0 ? TrajectoryCheckOptions{} : wide);
    if (check.valid) {
      EXPECT_TRUE(sampled_free) << "trial " << trial << ": certified, but a sample collides";
      ++certified;
    } else if (!sampled_free) {
      EXPECT_NE(check.reason.find("collision between waypoints 0 and 1"), std::string::npos) << check.reason;
      ++rejected_between;
    }
  }
}

TEST(TrajectoryCheck, CertificatesCarriedFromSegmentToSegmentHold) {
  // Fetch sweeping along a bent line of 8 waypoints among a thin board and a thin post, starting
  // near one: short segments, so a certificate spans several. A certified trajectory is free at 50
  // samples per segment, and one whose samples collide is rejected at the latest at the first
  // segment where they do.
  const auto robot = test::fetch();
  WorldObject board{"board", Shape::box(0.4, 1.0, 0.004), Eigen::Isometry3d::Identity()};
  board.pose.translation() = Eigen::Vector3d(0.75, 0.0, 0.9);
  WorldObject post{"post", Shape::cylinder(0.005, 0.6), Eigen::Isometry3d::Identity()};
  post.pose.translation() = Eigen::Vector3d(0.55, -0.25, 1.2);
  const CollisionModel model(robot, {board, post});
  const auto& joints = robot->group("arm_with_torso");
  std::mt19937_64 generator(5);
  std::normal_distribution<double> sweep(0.0, 0.8), bend(0.0, 0.03);
  constexpr int kRows = 8, kSamples = 50;
  int certified = 0, rejected_later = 0;
  for (int trial = 0; certified < 20 || rejected_later < 6; ++trial) {
    ASSERT_LT(trial, 20000) << certified << " certified, " << rejected_later << " rejected after segment 0";
    const Eigen::VectorXd start = test::randomConfiguration(*robot, generator);
    Eigen::VectorXd direction = Eigen::VectorXd::Zero(robot->dof());
    for (int joint : joints) direction[joint] = sweep(generator);
    Eigen::MatrixXd trajectory(kRows, robot->dof());
    for (int row = 0; row < kRows; ++row) {
      trajectory.row(row) = (start + direction * (row / (kRows - 1.0))).transpose();
      for (int joint : joints) trajectory(row, joint) += row > 0 ? bend(generator) : 0.0;
    }
    bool usable = true;
    for (int row = 0; row < kRows && usable; ++row) {
      const Eigen::VectorXd q = trajectory.row(row).transpose();
      usable = robot->withinLimits(q) && !model.inCollision(q);
    }
    if (!usable || model.minimumDistance(start, 0.2) >= 0.2) continue;
    int first_colliding = -1;
    for (int row = 0; row + 1 < kRows && first_colliding < 0; ++row) {
      for (int i = 1; i < kSamples && first_colliding < 0; ++i) {
        const Eigen::VectorXd q = trajectory.row(row) + (trajectory.row(row + 1) - trajectory.row(row)) * i / kSamples;
        if (model.inCollision(q)) first_colliding = row;
      }
    }
    const TrajectoryCheck check = checkTrajectory(model, trajectory);
    if (check.valid) {
      EXPECT_EQ(first_colliding, -1) << "trial " << trial << ": certified, but a sample collides";
      ++certified;
    } else if (first_colliding >= 0) {
      // A check may stop at a near miss before the samples' first collision, never after it.
      EXPECT_LE(check.segment, first_colliding) << "trial " << trial << ": " << check.reason;
      rejected_later += first_colliding > 0 && check.segment == first_colliding;
    }
  }
}

TEST(TrajectoryCheck, ATrajectoryThatDoesNotMoveIsMeasuredOnce) {
  // Nothing moves: the one query at the first waypoint certifies the whole trajectory.
  const auto robot = test::fetch();
  WorldObject box{"box", Shape::box(0.1, 0.1, 0.1), Eigen::Isometry3d::Identity()};
  box.pose.translation() = Eigen::Vector3d(0.7, 0.0, 0.8);
  const CollisionModel model(robot, {box});
  const Eigen::MatrixXd still = robot->namedConfiguration("tuck").transpose().replicate(5, 1);
  const TrajectoryCheck check = checkTrajectory(model, still);
  EXPECT_TRUE(check.valid) << check.reason;
  EXPECT_EQ(check.queries, 1);
}

TEST(TrajectoryCheck, ACollisionIsRejectedAtOnceAndInTimeOrder) {
  // The slider's ball runs into a block through segment 1 and stays in it at waypoint 2: the first
  // collision is segment 1's, found by a few queries (conservative advancement converges on half of
  // min_clearance, so a closing gap passes min_clearance), not by the query limit.
  auto robot = test::slider();
  WorldObject block{"block", Shape::box(0.2, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  block.pose.translation().x() = 1.0;
  const CollisionModel model(robot, {block});
  Eigen::MatrixXd trajectory(3, 1);
  trajectory << -1.0, -0.5, 1.0;
  const TrajectoryCheck check = checkTrajectory(model, trajectory);
  EXPECT_FALSE(check.valid);
  EXPECT_EQ(check.segment, 1);
  EXPECT_NE(check.reason.find("collision between waypoints 1 and 2"), std::string::npos) << check.reason;
  EXPECT_LT(check.queries, 30);
  Eigen::MatrixXd inside(2, 1);
  inside << 1.0, -1.0;
  const TrajectoryCheck start_inside = checkTrajectory(model, inside);
  EXPECT_EQ(start_inside.segment, 0);
  EXPECT_NE(start_inside.reason.find("waypoint 0 is in collision"), std::string::npos) << start_inside.reason;
}

TEST(TrajectoryCheck, LimitsAreChecked) {
  const CollisionModel model(test::slider(), {});
  Eigen::MatrixXd trajectory(2, 1);
  trajectory << 0.0, 3.0;  // the slider's limit is 2
  const TrajectoryCheck check = checkTrajectory(model, trajectory);
  EXPECT_FALSE(check.valid);
  EXPECT_NE(check.reason.find("limits"), std::string::npos);
}

TEST(TrajectoryCheck, OutOfRangeOptionsRaise) {
  const CollisionModel model(test::slider(), {});
  const Eigen::MatrixXd trajectory = Eigen::MatrixXd::Zero(2, 1);
  auto rejects = [&](auto change, const std::string& field) {
    TrajectoryCheckOptions options;
    change(options);
    try {
      checkTrajectory(model, trajectory, options);
      ADD_FAILURE() << "accepted a bad " << field;
    } catch (const InvalidInput& error) {
      EXPECT_EQ(error.field(), field);
    }
  };
  rejects([](auto& o) { o.min_clearance = NAN; }, "min_clearance");  // every trajectory passed
  rejects([](auto& o) { o.min_clearance = -1.0; }, "min_clearance");
  rejects([](auto& o) { o.query_cutoff = 0.0; }, "query_cutoff");
  rejects([](auto& o) { o.limit_tolerance = INFINITY; }, "limit_tolerance");
  rejects([](auto& o) { o.max_queries_per_segment = 0; }, "max_queries_per_segment");
}

TEST(TrajectoryCheck, MotionBoundCountsASlideBelowARevoluteJoint) {
  // A ball on a slide of up to 2 m, on a turntable: turning moves it by up to 2.05 m per radian.
  const auto robot = std::make_shared<const RobotModel>(RobotModel::fromUrdf(R"(
    <robot name="boom"><link name="base"/><link name="carriage"/>
      <link name="ball"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
      <joint name="turn" type="revolute"><parent link="base"/><child link="carriage"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="slide" type="prismatic"><parent link="carriage"/><child link="ball"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="2" effort="1" velocity="1"/></joint></robot>)"));
  const CollisionModel model(robot, {});
  const Eigen::Vector2d extended(0.0, 2.0), turn(0.1, 0.0);
  const int ball = robot->linkIndex("ball");
  const Eigen::Vector3d before = linkPoses(*robot, extended)[ball].translation();
  const Eigen::Vector3d after = linkPoses(*robot, Eigen::VectorXd(extended + turn))[ball].translation();
  EXPECT_GT((after - before).norm(), 0.19);
  EXPECT_LE((after - before).norm(), model.motionBound(turn));
  EXPECT_NEAR(model.motionBound(turn), 0.1 * 2.05, 1e-12);
}

TEST(TrajectoryCheck, MotionBoundHoldsForFetch) {
  const auto robot = test::fetch();
  const CollisionModel model(robot, {});
  std::mt19937_64 generator(7);
  std::normal_distribution<double> step(0.0, 0.2);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd a = test::randomConfiguration(*robot, generator);
    Eigen::VectorXd dq(robot->dof());
    for (int j = 0; j < robot->dof(); ++j) dq[j] = step(generator);
    const double bound = model.motionBound(dq);
    // Every primitive's bounding-sphere surface point moves by at most the bound along the motion.
    for (double t : {0.25, 0.5, 1.0}) {
      const auto before = linkPoses(*robot, a);
      const auto after = linkPoses(*robot, Eigen::VectorXd(a + t * dq));
      for (std::size_t link = 0; link < robot->links().size(); ++link) {
        for (const auto& primitive : robot->links()[link].collision) {
          const Eigen::Vector3d moved =
              (after[link] * primitive.pose).translation() - (before[link] * primitive.pose).translation();
          EXPECT_LE(moved.norm(), t * bound + 1e-12);
        }
      }
    }
  }
}
