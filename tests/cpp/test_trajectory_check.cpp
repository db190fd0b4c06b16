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
