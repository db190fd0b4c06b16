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
  EXPECT_NE(check.reason.find("between waypoints 0 and 1"), std::string::npos) << check.reason;
  EXPECT_TRUE(checkTrajectory(open, trajectory).valid);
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
      EXPECT_NE(check.reason.find("between waypoints 0 and 1"), std::string::npos) << check.reason;
      ++rejected_between;
    }
  }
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
