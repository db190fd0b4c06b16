#include "vgc/kinematics.hpp"

#include <cmath>

#include "link_pose.hpp"
#include "vgc/errors.hpp"

namespace vgc {

namespace {

const Eigen::Isometry3d kBase = Eigen::Isometry3d::Identity();

// Places `link` after its ancestors (root first).
void placeWithAncestors(const std::vector<Link>& links, int link, const Eigen::VectorXd& q,
                        std::vector<Eigen::Isometry3d>& poses) {
  const int parent = links[link].parent;
  if (parent >= 0) placeWithAncestors(links, parent, q, poses);
  detail::placeLink(links[link], parent >= 0 ? poses[parent] : kBase, q, poses[link]);
}

}  // namespace

void linkPoses(const RobotModel& robot, const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& poses,
               std::string_view function) {
  robot.checkConfiguration(q, function);
  const auto& links = robot.links();
  poses.resize(links.size());
  for (std::size_t i = 0; i < links.size(); ++i) {
    detail::placeLink(links[i], links[i].parent >= 0 ? poses[links[i].parent] : kBase, q, poses[i]);
  }
}

void linkPosesTo(const RobotModel& robot, const Eigen::VectorXd& q, int link, std::vector<Eigen::Isometry3d>& poses) {
  robot.checkConfiguration(q, "linkPosesTo");
  robot.checkLink(link, "linkPosesTo");
  poses.resize(robot.links().size());
  placeWithAncestors(robot.links(), link, q, poses);
}

std::vector<Eigen::Isometry3d> linkPoses(const RobotModel& robot, const Eigen::VectorXd& q, std::string_view function) {
  std::vector<Eigen::Isometry3d> poses;
  linkPoses(robot, q, poses, function);
  return poses;
}

Eigen::Isometry3d linkPose(const RobotModel& robot, const Eigen::VectorXd& q, int link) {
  robot.checkLink(link, "linkPose");
  return linkPoses(robot, q, "linkPose")[link];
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
  const auto poses = linkPoses(robot, q, "jacobian");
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
