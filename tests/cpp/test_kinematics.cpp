#include <gtest/gtest.h>

#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treejnttojacsolver.hpp>
#include <thread>

#include "support.hpp"
#include "vgc/errors.hpp"
#include "vgc/kinematics.hpp"

using namespace vgc;

TEST(Kinematics, ZeroConfigurationMatchesTheSummedOffsets) {
  const auto robot = test::fetch();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(robot->dof());
  const double torso = 0.2;
  q[robot->jointIndex("torso_lift_joint")] = torso;
  const Eigen::Isometry3d gripper = linkPose(*robot, q, robot->linkIndex("gripper_link"));
  // At zero the arm is straight along x: the joint offsets of the reference URDF add up.
  const double x = -0.086875 + 0.119525 + 0.117 + 0.219 + 0.133 + 0.197 + 0.1245 + 0.1385 + 0.16645;
  const double z = 0.37743 + torso + 0.34858 + 0.06;
  EXPECT_NEAR(gripper.translation().x(), x, 1e-9);
  EXPECT_NEAR(gripper.translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(gripper.translation().z(), z, 1e-9);
  EXPECT_TRUE(gripper.linear().isIdentity(1e-9));
}

namespace {

/// linkPoses against KDL's own tree solver at random configurations.
void expectKdlPoses(const RobotModel& robot, std::uint64_t seed) {
  KDL::TreeFkSolverPos_recursive solver(robot.tree());
  std::mt19937_64 generator(seed);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = test::randomConfiguration(robot, generator);
    const auto poses = linkPoses(robot, q);
    // KDL orders tree joints by its own traversal: map them by the segment's joint name.
    KDL::JntArray kdl_q(robot.tree().getNrOfJoints());
    for (const auto& [name, element] : robot.tree().getSegments()) {
      const auto& segment = element.segment;
      if (segment.getJoint().getType() == KDL::Joint::None) continue;
      kdl_q(element.q_nr) = q[robot.jointIndex(segment.getJoint().getName())];
    }
    for (std::size_t i = 1; i < robot.links().size(); ++i) {
      KDL::Frame frame;
      ASSERT_GE(solver.JntToCart(kdl_q, frame, robot.links()[i].name), 0);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(poses[i].translation()[r], frame.p[r], 1e-12) << robot.links()[i].name;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(poses[i].linear()(r, c), frame.M(r, c), 1e-12) << robot.links()[i].name;
      }
    }
  }
}

}  // namespace

TEST(Kinematics, MatchesKdlTreeSolver) { expectKdlPoses(*test::fetch(), 1); }

TEST(Kinematics, TiltedAxesAndTurnedOriginsMatchKdlTreeSolver) {
  // Fetch turns about +x, +y and +z from unrotated origins; this chain has every other case:
  // tilted and negative axes, turned origins, a tilted slide and a turned fixed joint.
  const auto robot = RobotModel::fromUrdf(R"(
    <robot name="tilted"><link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <link name="e"/><link name="f"/>
      <joint name="tilted" type="revolute"><parent link="base"/><child link="a"/>
        <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0.6 0 0.8"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="negative" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/>
        <origin xyz="0 0.1 0" rpy="-0.4 0.1 0.2"/><axis xyz="0 0.6 0.8"/>
        <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
      <joint name="turned" type="fixed"><parent link="c"/><child link="d"/>
        <origin xyz="0.2 0 0.1" rpy="1.0 0.5 -0.7"/></joint>
      <joint name="about_z" type="continuous"><parent link="d"/><child link="e"/>
        <origin xyz="0 0 0.3" rpy="0.2 0.3 0.4"/><axis xyz="0 0 1"/></joint>
      <joint name="about_x" type="revolute"><parent link="e"/><child link="f"/>
        <origin xyz="0.1 0 0"/><axis xyz="1 0 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>)");
  expectKdlPoses(robot, 2);
}

TEST(Kinematics, ThreadsSharingARobotGetTheSerialPoses) {
  const auto robot = test::fetch();
  std::mt19937_64 generator(3);
  std::vector<std::vector<Eigen::VectorXd>> configurations(2);
  for (auto& list : configurations) {
    for (int k = 0; k < 2000; ++k) list.push_back(test::randomConfiguration(*robot, generator));
  }
  auto poses_of = [&](const std::vector<Eigen::VectorXd>& list) {
    std::vector<std::vector<Eigen::Isometry3d>> poses;
    for (const auto& q : list) poses.push_back(linkPoses(*robot, q));
    return poses;
  };
  std::vector<std::vector<std::vector<Eigen::Isometry3d>>> serial, concurrent(2);
  for (const auto& list : configurations) serial.push_back(poses_of(list));
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) threads.emplace_back([&, t] { concurrent[t] = poses_of(configurations[t]); });
  for (auto& thread : threads) thread.join();
  for (int t = 0; t < 2; ++t) {
    for (std::size_t k = 0; k < serial[t].size(); ++k) {
      for (std::size_t i = 0; i < serial[t][k].size(); ++i) {
        ASSERT_TRUE(serial[t][k][i].matrix() == concurrent[t][k][i].matrix()) << "thread " << t << " pose " << k;
      }
    }
  }
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  const auto robot = test::fetch();
  std::mt19937_64 generator(2);
  const Eigen::Vector3d point(0.03, -0.02, 0.05);
  for (const char* name : {"gripper_link", "elbow_flex_link", "l_gripper_finger_link"}) {
    const int link = robot->linkIndex(name);
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd q = test::randomConfiguration(*robot, generator);
      const Jacobian analytic = jacobian(*robot, q, link, point);
      const double h = 1e-6;
      for (int j = 0; j < robot->dof(); ++j) {
        Eigen::VectorXd plus = q, minus = q;
        plus[j] += h;
        minus[j] -= h;
        const Eigen::Isometry3d pp = linkPose(*robot, plus, link), pm = linkPose(*robot, minus, link);
        const Eigen::Vector3d linear = (pp * point - pm * point) / (2 * h);
        const Eigen::AngleAxisd rotation(pp.linear() * pm.linear().transpose());
        const Eigen::Vector3d angular = rotation.angle() * rotation.axis() / (2 * h);
        EXPECT_LT((analytic.block<3, 1>(0, j) - linear).norm(), 1e-7) << name << " joint " << j;
        EXPECT_LT((analytic.block<3, 1>(3, j) - angular).norm(), 1e-7) << name << " joint " << j;
      }
    }
  }
}

TEST(Kinematics, PosesToALinkAreItsChainsPosesAmongAllAndLeaveTheOthersAlone) {
  const auto robot = test::fetch();
  std::mt19937_64 generator(3);
  const Eigen::Isometry3d sentinel = Eigen::Translation3d(7.0, 7.0, 7.0) * Eigen::Isometry3d::Identity();
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::randomConfiguration(*robot, generator);
    const auto all = linkPoses(*robot, q);
    for (int link = 0; link < static_cast<int>(robot->links().size()); ++link) {
      std::vector<bool> on_chain(robot->links().size(), false);
      for (int l = link; l >= 0; l = robot->links()[l].parent) on_chain[l] = true;
      std::vector<Eigen::Isometry3d> poses(robot->links().size(), sentinel);
      linkPosesTo(*robot, q, link, poses);
      for (std::size_t i = 0; i < poses.size(); ++i) {
        // The same arithmetic: equal to the last bit on the chain, untouched off it.
        const Eigen::Isometry3d& expected = on_chain[i] ? all[i] : sentinel;
        EXPECT_EQ(poses[i].matrix(), expected.matrix()) << robot->links()[link].name << " / " << robot->links()[i].name;
      }
    }
  }
  std::vector<Eigen::Isometry3d> poses;
  EXPECT_THROW(linkPosesTo(*robot, robot->defaultConfiguration(), 999, poses), InvalidInput);
}

TEST(Kinematics, BadLinkOrPointRaises) {
  const auto robot = test::fetch();
  const Eigen::VectorXd q = robot->defaultConfiguration();
  EXPECT_THROW(linkPose(*robot, q, -1), InvalidInput);  // std::out_of_range (a bare IndexError in Python)
  EXPECT_THROW(jacobian(*robot, q, 999), InvalidInput);
  EXPECT_THROW(jacobian(*robot, q, 1, Eigen::Vector3d(0, 0, NAN)), InvalidInput);  // maxCoeff skipped the NaN
}
