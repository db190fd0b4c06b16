#pragma once
/// @file link_pose.hpp
/// @brief One link's pose from its parent's: forward kinematics' step, shared by kinematics.cpp and
/// the collision check, which places links lazily.

#include <Eigen/Geometry>
#include <cmath>

#include "vgc/robot_model.hpp"

namespace vgc::detail {

/// A link's frame: its parent's (`parent`), moved to the link's origin, turned about (or slid along)
/// the joint axis, which passes through the origin and is given in the parent's frame; `q` unchecked.
/// Not KDL::Segment::pose: KDL::Joint caches its last rotation in mutable members, a data race when
/// threads share a robot (seen: wrong poses under two threads).
[[gnu::always_inline]] inline void placeLink(const Link& link, const Eigen::Isometry3d& parent,
                                             const Eigen::VectorXd& q, Eigen::Isometry3d& pose) {
  Eigen::Vector3d translation = link.origin_pose.translation();
  const bool turns = link.joint >= 0 && !link.prismatic;
  if (link.joint >= 0 && link.prismatic) translation += q[link.joint] * link.axis;
  pose.translation().noalias() = parent.linear() * translation;
  pose.translation() += parent.translation();
  if (turns && link.axis_index >= 0) {
    // About a coordinate axis only two of the parent's axes mix.
    const int k1 = (link.axis_index + 1) % 3, k2 = (link.axis_index + 2) % 3;
    const double c = std::cos(q[link.joint]), s = std::sin(q[link.joint]);
    pose.linear().col(link.axis_index) = parent.linear().col(link.axis_index);
    pose.linear().col(k1) = c * parent.linear().col(k1) + s * parent.linear().col(k2);
    pose.linear().col(k2) = c * parent.linear().col(k2) - s * parent.linear().col(k1);
  } else if (turns) {
    pose.linear().noalias() = parent.linear() * Eigen::AngleAxisd(q[link.joint], link.axis).toRotationMatrix();
  } else {
    pose.linear() = parent.linear();
  }
  if (link.origin_rotated) pose.linear() = pose.linear() * link.origin_pose.linear();
  pose.makeAffine();
}

}  // namespace vgc::detail
