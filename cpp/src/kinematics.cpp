#include "vgc/kinematics.hpp"

#include "vgc/errors.hpp"

namespace vgc {

std::vector<Eigen::Isometry3d> linkPoses(const RobotModel& robot, const Eigen::VectorXd& q) {
  robot.checkConfiguration(q);
  const auto& links = robot.links();
  std::vector<Eigen::Isometry3d> poses(links.size());
  // Each link's pose in its parent's frame: its origin, turned about (or slid along) the joint axis,
  // which passes through the origin. Not KDL::Segment::pose: KDL::Joint caches its last rotation in
  // mutable members, a data race when threads share a robot (seen: wrong poses under two threads).
  for (std::size_t i = 0; i < links.size(); ++i) {
    const Link& link = links[i];
    Eigen::Matrix3d rotation = link.origin_pose.linear();
    Eigen::Vector3d translation = link.origin_pose.translation();
    if (link.joint >= 0 && link.prismatic) {
      translation += q[link.joint] * link.axis;
    } else if (link.joint >= 0) {
      rotation = Eigen::AngleAxisd(q[link.joint], link.axis).toRotationMatrix() * rotation;
    }
    Eigen::Isometry3d& pose = poses[i];
    if (link.parent >= 0) {
      const Eigen::Isometry3d& parent = poses[link.parent];
      pose.linear().noalias() = parent.linear() * rotation;
      pose.translation().noalias() = parent.linear() * translation;
      pose.translation() += parent.translation();
    } else {
      pose.linear() = rotation;
      pose.translation() = translation;
    }
    pose.makeAffine();
  }
  return poses;
}

Eigen::Isometry3d linkPose(const RobotModel& robot, const Eigen::VectorXd& q, int link) {
  robot.checkLink(link, "linkPose");
  return linkPoses(robot, q)[link];
}

Jacobian pointJacobian(const RobotModel& robot, const std::vector<Eigen::Isometry3d>& poses, int link,
                       const Eigen::Vector3d& point) {
  robot.checkLink(link, "pointJacobian");
  if (poses.size() != robot.links().size()) {
    throw InvalidInput("pointJacobian", "poses", "expected " + std::to_string(robot.links().size()) + " link poses");
  }
  Jacobian result = Jacobian::Zero(6, robot.dof());
  for (int joint : robot.chain(link)) {
    const Link& child = robot.links()[robot.joints()[joint].child_link];
    const Eigen::Isometry3d& parent = poses[child.parent];
    const Eigen::Vector3d axis = parent.linear() * child.axis;
    if (child.prismatic) {
      result.block<3, 1>(0, joint) = axis;
    } else {
      const Eigen::Vector3d origin = parent * child.origin_pose.translation();
      result.block<3, 1>(0, joint) = axis.cross(point - origin);
      result.block<3, 1>(3, joint) = axis;
    }
  }
  return result;
}

Jacobian jacobian(const RobotModel& robot, const Eigen::VectorXd& q, int link, const Eigen::Vector3d& point_in_link) {
  robot.checkLink(link, "jacobian");
  if (!point_in_link.allFinite() || point_in_link.cwiseAbs().maxCoeff() > kMaxExtent) {
    throw InvalidInput("jacobian", "point_in_link", "must be finite and within " + numberText(kMaxExtent) + " m");
  }
  const auto poses = linkPoses(robot, q);
  return pointJacobian(robot, poses, link, poses[link] * point_in_link);
}

Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& pose, const Eigen::Isometry3d& target) {
  Eigen::Matrix<double, 6, 1> error;
  error.head<3>() = target.translation() - pose.translation();
  const Eigen::AngleAxisd rotation(target.linear() * pose.linear().transpose());
  error.tail<3>() = rotation.angle() * rotation.axis();
  return error;
}

}  // namespace vgc
