#pragma once
/// @file kinematics.hpp
/// @brief Forward kinematics and geometric Jacobians over the link frames a RobotModel takes from its KDL tree.

#include <Eigen/Geometry>
#include <vector>

#include "vgc/robot_model.hpp"

namespace vgc {

/// @brief A 6 x dof geometric Jacobian: rows 0-2 linear velocity, rows 3-5 angular velocity (base frame).
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// @brief Poses of every link in the robot base frame, in `links()` order; a bad `q` is named as
/// `function`'s (the caller's, so that it checks `q` once).
std::vector<Eigen::Isometry3d> linkPoses(const RobotModel& robot, const Eigen::VectorXd& q,
                                         std::string_view function = "linkPoses");

/// @brief linkPoses into `poses`, reusing its storage (no allocation once it holds every link).
void linkPoses(const RobotModel& robot, const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& poses,
               std::string_view function = "linkPoses");

/// @brief linkPoses of `link` and its ancestors only, into `poses` (sized to every link; the other
/// entries keep what they held): all that pointJacobian and poseError need for that link.
void linkPosesTo(const RobotModel& robot, const Eigen::VectorXd& q, int link, std::vector<Eigen::Isometry3d>& poses);

/// @brief Pose of one link in the robot base frame.
Eigen::Isometry3d linkPose(const RobotModel& robot, const Eigen::VectorXd& q, int link);

/// @brief Jacobian of the point `point` (base frame) rigidly attached to `link`, given link poses.
Jacobian pointJacobian(const RobotModel& robot, const std::vector<Eigen::Isometry3d>& poses, int link,
                       const Eigen::Vector3d& point);

/// @brief Jacobian of the point `point_in_link` (link frame) on `link` at configuration q.
Jacobian jacobian(const RobotModel& robot, const Eigen::VectorXd& q, int link,
                  const Eigen::Vector3d& point_in_link = Eigen::Vector3d::Zero());

/// @brief Position error (m) and rotation angle error (rad) from `pose` to `target`.
Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& pose, const Eigen::Isometry3d& target);

}  // namespace vgc
