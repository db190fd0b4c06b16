#include "vgc/kinematics.hpp"

#include "vgc/errors.hpp"

namespace vgc {
namespace {

Eigen::Isometry3d toEigen(const KDL::Frame& frame) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pose.linear()(r, c) = frame.M(r, c);
    pose.translation()[r] = frame.p[r];
  }
  return pose;
}

Eigen::Vector3d toEigen(const KDL::Vector& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

/// A link's pose in its parent's frame. Not KDL::Segment::pose: KDL::Joint caches its last rotation
/// in mutable members, a data race when threads share a robot (seen: wrong poses under two threads).
KDL::Frame localPose(const Link& link, double position) {
  const KDL::Joint& joint = link.segment.getJoint();
  switch (joint.getType()) {
    case KDL::Joint::RotAxis:
      return KDL::Frame(KDL::Rotation::Rot2(joint.JointAxis(), position) * link.origin.M, link.origin.p);
    case KDL::Joint::TransAxis:
      return KDL::Frame(link.origin.M, link.origin.p + joint.JointAxis() * position);
    default:
      return link.origin;
  }
}

}  // namespace

std::vector<Eigen::Isometry3d> linkPoses(const RobotModel& robot, const Eigen::VectorXd& q) {
  robot.checkConfiguration(q);
  const auto& links = robot.links();
  std::vector<Eigen::Isometry3d> poses(links.size());
  for (std::size_t i = 0; i < links.size(); ++i) {
    const Link& link = links[i];
    const double position = link.joint >= 0 ? q[link.joint] : 0.0;
    const Eigen::Isometry3d local = toEigen(localPose(link, position));
    poses[i] = link.parent >= 0 ? poses[link.parent] * local : local;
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
    const KDL::Joint& kdl_joint = child.segment.getJoint();
    const Eigen::Vector3d axis = parent.linear() * toEigen(kdl_joint.JointAxis());
    if (robot.joints()[joint].type == JointType::Prismatic) {
      result.block<3, 1>(0, joint) = axis;
    } else {
      const Eigen::Vector3d origin = parent * toEigen(kdl_joint.JointOrigin());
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
