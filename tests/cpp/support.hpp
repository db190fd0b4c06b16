#pragma once
// Shared helpers of the C++ tests: the shipped Fetch model and random configurations.

#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "vgc/robot_model.hpp"

namespace vgc::test {

inline std::shared_ptr<const RobotModel> fetch() {
  static auto robot = std::make_shared<const RobotModel>(
      RobotModel::fromFiles(VGC_DATA_DIR "/fetch/fetch.urdf", VGC_DATA_DIR "/fetch/fetch.srdf"));
  return robot;
}

/// The shipped Fetch with its three roll joints continuous, as on the physical robot (the shipped
/// model keeps the reference's +-3.14159 limits): for what vgc does with continuous joints.
inline std::shared_ptr<const RobotModel> fetchWithTurningRolls() {
  static auto robot = [] {
    std::ifstream file(VGC_DATA_DIR "/fetch/fetch.urdf");
    std::stringstream text;
    text << file.rdbuf();
    std::string urdf = text.str();
    for (const std::string roll : {"upperarm_roll_joint", "forearm_roll_joint", "wrist_roll_joint"}) {
      const std::string revolute = "<joint name=\"" + roll + "\" type=\"revolute\">";
      const std::size_t at = urdf.find(revolute);
      if (at == std::string::npos) throw std::runtime_error("no revolute " + roll + " in the shipped URDF");
      urdf.replace(at, revolute.size(), "<joint name=\"" + roll + "\" type=\"continuous\">");
    }
    std::ifstream srdf_file(VGC_DATA_DIR "/fetch/fetch.srdf");
    std::stringstream srdf;
    srdf << srdf_file.rdbuf();
    return std::make_shared<const RobotModel>(RobotModel::fromUrdf(urdf, srdf.str(), "fetch with turning rolls"));
  }();
  return robot;
}

/// A robot with one prismatic joint along x (limits +-2 m) carrying a sphere of radius 0.1.
inline std::shared_ptr<const RobotModel> slider() {
  static auto robot = std::make_shared<const RobotModel>(RobotModel::fromUrdf(R"(
    <robot name="slider"><link name="base"/>
      <link name="ball"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
      <joint name="x" type="prismatic"><parent link="base"/><child link="ball"/><axis xyz="1 0 0"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>)"));
  return robot;
}

/// A robot with prismatic joints along x and y (limits +-2 m) carrying a sphere of radius 0.1.
inline std::shared_ptr<const RobotModel> planarSlider() {
  static auto robot = std::make_shared<const RobotModel>(RobotModel::fromUrdf(R"(
    <robot name="planar_slider"><link name="base"/><link name="carriage"/>
      <link name="ball"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
      <joint name="x" type="prismatic"><parent link="base"/><child link="carriage"/><axis xyz="1 0 0"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <joint name="y" type="prismatic"><parent link="carriage"/><child link="ball"/><axis xyz="0 1 0"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>)"));
  return robot;
}

/// The entries of a full configuration for the given joints.
inline Eigen::VectorXd groupOf(const Eigen::VectorXd& full, const std::vector<int>& joints) {
  Eigen::VectorXd group(joints.size());
  for (std::size_t j = 0; j < joints.size(); ++j) group[j] = full[joints[j]];
  return group;
}

/// Uniform within the limits; continuous joints within [-pi, pi].
inline Eigen::VectorXd randomConfiguration(const RobotModel& robot, std::mt19937_64& generator) {
  Eigen::VectorXd q(robot.dof());
  for (int i = 0; i < robot.dof(); ++i) {
    const Joint& joint = robot.joints()[i];
    const double lower = std::isfinite(joint.lower) ? joint.lower : -M_PI;
    const double upper = std::isfinite(joint.upper) ? joint.upper : M_PI;
    q[i] = std::uniform_real_distribution<double>(lower, upper)(generator);
  }
  return q;
}

}  // namespace vgc::test
