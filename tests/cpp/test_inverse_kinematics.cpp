#include <gtest/gtest.h>

#include <cmath>

#include "support.hpp"
#include "vgc/errors.hpp"
#include "vgc/inverse_kinematics.hpp"
#include "vgc/kinematics.hpp"

using namespace vgc;

TEST(InverseKinematics, ReachesReachablePosesWithinLimitsAndDistinct) {
  const auto robot = test::fetch();
  const int gripper = robot->linkIndex("gripper_link");
  const auto& joints = robot->group("arm_with_torso");
  std::mt19937_64 generator(3);
  IkOptions options;
  options.seed = 11;
  options.time_limit = 60.0;  // the attempt count bounds the work; slow (sanitizer) builds must not time out
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd truth = test::randomConfiguration(*robot, generator);
    const Eigen::Isometry3d target = linkPose(*robot, truth, gripper);
    const IkResult result = solveIk(*robot, joints, gripper, target, robot->namedConfiguration("tuck"), options);
    ASSERT_TRUE(result.success()) << "trial " << trial;
    for (std::size_t i = 0; i < result.solutions.size(); ++i) {
      const auto& q = result.solutions[i];
      const auto error = poseError(linkPose(*robot, q, gripper), target);
      EXPECT_LT(error.head<3>().norm(), options.position_tolerance);
      EXPECT_LT(error.tail<3>().norm(), options.orientation_tolerance);
      EXPECT_TRUE(robot->withinLimits(q, 1e-12));
      for (std::size_t k = 0; k < i; ++k) {
        EXPECT_GE((q - result.solutions[k]).cwiseAbs().maxCoeff(), options.distinct_tolerance);
      }
    }
  }
}

TEST(InverseKinematics, ContinuousJointsTakeTheAngleNearestTheSeed) {
  const auto robot = test::fetchWithTurningRolls();
  const int gripper = robot->linkIndex("gripper_link");
  const auto& joints = robot->group("arm_with_torso");
  std::mt19937_64 generator(7);
  IkOptions options;
  options.seed = 2;
  options.max_solutions = 2;
  options.time_limit = 60.0;  // the attempt count bounds the work
  int continuous_checked = 0;
  for (int trial = 0; trial < 10; ++trial) {
    // Random seeds put the roll joints anywhere in [-pi, pi], often near a half turn.
    const Eigen::VectorXd seed = test::randomConfiguration(*robot, generator);
    const Eigen::Isometry3d target = linkPose(*robot, test::randomConfiguration(*robot, generator), gripper);
    const IkResult result = solveIk(*robot, joints, gripper, target, seed, options);
    ASSERT_TRUE(result.success()) << "trial " << trial;
    for (const auto& q : result.solutions) {
      EXPECT_LT(poseError(linkPose(*robot, q, gripper), target).head<3>().norm(), options.position_tolerance);
      for (int joint : joints) {
        if (robot->joints()[joint].type != JointType::Continuous) continue;
        EXPECT_LE(std::abs(q[joint] - seed[joint]), M_PI + 1e-12) << robot->joints()[joint].name;
        ++continuous_checked;
      }
    }
  }
  EXPECT_GT(continuous_checked, 0);
}

TEST(InverseKinematics, RollsLimitedToAFullTurnTurnWithinTheirLimits) {
  // The shipped Fetch bounds its rolls at +-3.14159. A search that clamps them there stops at the
  // limit (most solutions then had a roll pinned at +-pi), so they search as continuous joints,
  // and only a solution beyond a limit is brought back within. Where none is, the solutions are
  // those of the same Fetch with continuous rolls.
  const auto robot = test::fetch();
  const auto turning = test::fetchWithTurningRolls();
  const int gripper = robot->linkIndex("gripper_link");
  const auto& joints = robot->group("arm_with_torso");
  std::mt19937_64 generator(11);
  IkOptions options;
  options.time_limit = 60.0;  // the attempt count bounds the work
  int solutions = 0, as_if_continuous = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Eigen::VectorXd seed = test::randomConfiguration(*robot, generator);
    // Odd trials seed the rolls near 0, where a continuous roll's angles nearest the seed (within
    // half a turn of it) mostly lie within +-3.14159 too.
    if (trial % 2) {
      for (const char* roll : {"upperarm_roll_joint", "forearm_roll_joint", "wrist_roll_joint"}) {
        seed[robot->jointIndex(roll)] = std::uniform_real_distribution<double>(-0.3, 0.3)(generator);
      }
    }
    const Eigen::Isometry3d target = linkPose(*robot, test::randomConfiguration(*robot, generator), gripper);
    const IkResult limited = solveIk(*robot, joints, gripper, target, seed, options);
    const IkResult free = solveIk(*turning, joints, gripper, target, seed, options);
    ASSERT_TRUE(limited.success()) << "trial " << trial;
    for (const auto& q : limited.solutions) {
      ++solutions;
      EXPECT_TRUE(robot->withinLimits(q)) << "trial " << trial;
      EXPECT_LT(poseError(linkPose(*robot, q, gripper), target).head<3>().norm(), options.position_tolerance);
    }
    // Where no solution of the turning model leaves the limits, the searches find the same ones.
    bool inside = true;
    for (const auto& q : free.solutions) inside &= robot->withinLimits(q);
    if (!inside) continue;
    ++as_if_continuous;
    ASSERT_EQ(free.solutions.size(), limited.solutions.size()) << "trial " << trial;
    for (std::size_t k = 0; k < free.solutions.size(); ++k) {
      // The restarts' ranges differ by 5e-6, so the searches end a little apart.
      EXPECT_LT((free.solutions[k] - limited.solutions[k]).cwiseAbs().maxCoeff(), 1e-3) << "trial " << trial;
    }
  }
  EXPECT_GE(solutions, 24);
  EXPECT_GE(as_if_continuous, 3);
}

TEST(InverseKinematics, AWristHalfATurnOverGoesTheShortWay) {
  const auto robot = test::fetchWithTurningRolls();
  const int gripper = robot->linkIndex("gripper_link");
  const int wrist = robot->jointIndex("wrist_roll_joint");
  Eigen::VectorXd seed = robot->namedConfiguration("ready");
  seed[wrist] = 3.0;
  Eigen::VectorXd turned = seed;
  turned[wrist] = -3.0;  // 0.28 rad on from 3.0 across the half turn
  IkOptions options;
  options.time_limit = 60.0;
  const IkResult result =
      solveIk(*robot, robot->group("arm"), gripper, linkPose(*robot, turned, gripper), seed, options);
  ASSERT_TRUE(result.success());
  // Near 3.28 (the forearm roll may take some of the turn), not at -3.0, six radians back.
  EXPECT_LT(std::abs(result.solutions[0][wrist] - seed[wrist]), 0.5);
}

TEST(InverseKinematics, SameSeedSameSolutions) {
  const auto robot = test::fetch();
  const int gripper = robot->linkIndex("gripper_link");
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = Eigen::Vector3d(0.7, 0.1, 0.9);
  IkOptions options;
  options.seed = 5;
  options.time_limit = 60.0;  // equal results need equal attempts, not a clock
  const auto a = solveIk(*robot, robot->group("arm"), gripper, target, robot->namedConfiguration("tuck"), options);
  const auto b = solveIk(*robot, robot->group("arm"), gripper, target, robot->namedConfiguration("tuck"), options);
  ASSERT_EQ(a.solutions.size(), b.solutions.size());
  for (std::size_t i = 0; i < a.solutions.size(); ++i) EXPECT_EQ(a.solutions[i], b.solutions[i]);
}

TEST(InverseKinematics, UnreachablePoseFails) {
  const auto robot = test::fetch();
  const int gripper = robot->linkIndex("gripper_link");
  const Eigen::VectorXd tuck = robot->namedConfiguration("tuck");
  IkOptions options;
  options.max_attempts = 5;
  options.time_limit = 60.0;  // the attempts, not the clock, end a slow (sanitizer) build's search
  // Beyond the reach ball: no attempt at all.
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(3.0, 0.0, 1.0);
  const auto beyond = solveIk(*robot, robot->group("arm"), gripper, far, tuck, options);
  EXPECT_FALSE(beyond.success());
  EXPECT_TRUE(beyond.beyond_reach);
  EXPECT_EQ(beyond.status, "beyond_reach");
  EXPECT_EQ(beyond.attempts, 0);
  // Inside the ball but below the floor and upside down: every attempt runs and fails.
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = reachBall(*robot, robot->group("arm"), gripper, tuck).centre + Eigen::Vector3d(0, 0, -1.0);
  const auto failed = solveIk(*robot, robot->group("arm"), gripper, inside, tuck, options);
  EXPECT_FALSE(failed.success());
  EXPECT_FALSE(failed.beyond_reach);
  EXPECT_FALSE(failed.timed_out);
  EXPECT_EQ(failed.status, "no_solution");
  EXPECT_EQ(failed.attempts, 5);
}

TEST(InverseKinematics, GivesUpOnlyWhileNoAttemptHasFoundASolution) {
  const auto robot = test::fetch();
  const int gripper = robot->linkIndex("gripper_link");
  const auto& joints = robot->group("arm_with_torso");
  const Eigen::VectorXd tuck = robot->namedConfiguration("tuck");
  IkOptions options;
  options.time_limit = 60.0;  // the attempts, not the clock, end the searches
  options.max_attempts = 40;
  options.max_attempts_without_solution = 6;
  // Below the floor and upside down: no attempt can succeed, so the search stops after 6.
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = reachBall(*robot, joints, gripper, tuck).centre + Eigen::Vector3d(0, 0, -1.0);
  const IkResult unreachable = solveIk(*robot, joints, gripper, inside, tuck, options);
  EXPECT_FALSE(unreachable.success());
  EXPECT_FALSE(unreachable.timed_out);
  EXPECT_EQ(unreachable.attempts, 6);
  // A reachable pose, found from the seed: the search goes on for distinct solutions, past 6.
  Eigen::VectorXd q = tuck;
  std::mt19937_64 generator(5);
  const Eigen::VectorXd random = test::randomConfiguration(*robot, generator);
  for (int joint : joints) q[joint] = random[joint];
  options.max_solutions = 1000;
  const IkResult reachable = solveIk(*robot, joints, gripper, linkPose(*robot, q, gripper), q, options);
  ASSERT_TRUE(reachable.success());
  EXPECT_EQ(reachable.status, "solved");
  EXPECT_EQ(reachable.attempts, 40);
  // The clock, not the attempts, ends a search with a budget too small for a second attempt.
  options.time_limit = 1e-9;
  const IkResult out_of_time = solveIk(*robot, joints, gripper, inside, tuck, options);
  EXPECT_TRUE(out_of_time.timed_out);
  EXPECT_EQ(out_of_time.status, "time_limit");
  EXPECT_EQ(out_of_time.attempts, 1);
}

TEST(InverseKinematics, ReachBallHoldsEveryForwardKinematicsPosition) {
  const auto robot = test::fetch();
  const int gripper = robot->linkIndex("gripper_link");
  const Eigen::VectorXd tuck = robot->namedConfiguration("tuck");
  std::mt19937_64 generator(7);
  for (const char* group : {"arm", "arm_with_torso"}) {
    const auto& joints = robot->group(group);
    const ReachBall ball = reachBall(*robot, joints, gripper, tuck);
    ASSERT_TRUE(std::isfinite(ball.radius));
    double farthest = 0.0;
    for (int trial = 0; trial < 2000; ++trial) {
      Eigen::VectorXd q = tuck;
      const Eigen::VectorXd random = test::randomConfiguration(*robot, generator);
      for (int joint : joints) q[joint] = random[joint];
      const double distance = ball.centreDistance(linkPose(*robot, q, gripper).translation());
      EXPECT_LE(distance, ball.radius + 1e-12) << group;
      farthest = std::max(farthest, distance);
    }
    // A bound, but not a loose one: stretched postures come near it.
    EXPECT_GT(farthest, 0.8 * ball.radius) << group;
  }
  // A link no joint of the group moves stays where it is.
  const ReachBall fixed = reachBall(*robot, robot->group("arm"), robot->linkIndex("base_link"), tuck);
  EXPECT_EQ(fixed.radius, 0.0);
  EXPECT_TRUE(fixed.centre.isApprox(linkPose(*robot, tuck, robot->linkIndex("base_link")).translation()));
}

TEST(InverseKinematics, RejectsBadArguments) {
  const auto robot = test::fetch();
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation().x() = NAN;
  EXPECT_THROW(solveIk(*robot, robot->group("arm"), 1, target, robot->defaultConfiguration()), InvalidInput);
  EXPECT_THROW(solveIk(*robot, {}, 1, Eigen::Isometry3d::Identity(), robot->defaultConfiguration()), InvalidInput);
  EXPECT_THROW(solveIk(*robot, robot->group("arm"), -1, Eigen::Isometry3d::Identity(), robot->defaultConfiguration()),
               InvalidInput);
  Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
  scaled.linear() *= 2.0;
  EXPECT_THROW(solveIk(*robot, robot->group("arm"), 1, scaled, robot->defaultConfiguration()), InvalidInput);
  IkOptions options;
  options.position_tolerance = NAN;  // was accepted: no attempt could ever converge
  EXPECT_THROW(
      solveIk(*robot, robot->group("arm"), 1, Eigen::Isometry3d::Identity(), robot->defaultConfiguration(), options),
      InvalidInput);
  options = IkOptions();
  options.max_attempts_without_solution = 0;
  EXPECT_THROW(
      solveIk(*robot, robot->group("arm"), 1, Eigen::Isometry3d::Identity(), robot->defaultConfiguration(), options),
      InvalidInput);
}
