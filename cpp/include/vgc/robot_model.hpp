#pragma once
/// @file robot_model.hpp
/// @brief A robot read from URDF (and optionally SRDF): kinematic tree, joints, groups, collision geometry.

#include <Eigen/Core>
#include <kdl/tree.hpp>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vgc/geometry.hpp"

namespace vgc {

/// @brief The movable joint kinds.
enum class JointType {
  Revolute,    ///< Turns about its axis between limits.
  Continuous,  ///< Turns about its axis without limits.
  Prismatic    ///< Slides along its axis between limits.
};

/// @brief A movable joint; its index is its position in the configuration vector.
struct Joint {
  std::string name;                      ///< URDF name.
  JointType type = JointType::Revolute;  ///< Kind of motion.
  double lower = 0.0;                    ///< Lower position limit (-inf for continuous joints).
  double upper = 0.0;                    ///< Upper position limit (+inf for continuous joints).
  double max_velocity = 0.0;             ///< URDF velocity limit (rad/s or m/s); 0 when not given.
  int child_link = -1;                   ///< Index of the link this joint moves.
};

/// @brief A link of the tree; links are stored parents before children.
struct Link {
  std::string name;          ///< URDF name.
  int parent = -1;           ///< Parent link index (-1 for the root).
  int joint = -1;            ///< Index of the movable joint above this link (-1 if fixed or root).
  std::string parent_joint;  ///< Name of the URDF joint above this link (empty for the root).
  KDL::Frame origin;         ///< This link's frame in its parent's with the joint at zero.
  Eigen::Isometry3d origin_pose = Eigen::Isometry3d::Identity();  ///< `origin` as Eigen (forward kinematics).
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  ///< Movable joint: unit axis, parent frame, through the origin.
  bool prismatic = false;                          ///< Movable joint: slides along `axis` (else turns about it).
  int axis_index = -1;          ///< Turning joint about exactly +x, +y or +z (0-2; -1 otherwise): a cheaper rotation.
  bool origin_rotated = false;  ///< Whether `origin_pose`'s rotation differs from the identity at all.
  std::vector<Primitive> collision;  ///< Collision primitives in the link frame.
};

/// @brief A robot: kinematic tree (KDL, built from urdfdom), joints, planning groups, collision data.
///
/// A configuration is a vector over all movable joints, in `joints()` order.
class RobotModel {
 public:
  /// @brief The most links a robot may have; larger descriptions are rejected (each link keeps its joint chain).
  static constexpr int kMaxLinks = 1000;

  /// @brief Reads a robot from URDF text and optional SRDF text; `source` names them in errors.
  static RobotModel fromUrdf(const std::string& urdf, const std::string& srdf = {}, const std::string& source = "urdf");
  /// @brief Reads a robot from a URDF file and an optional SRDF file.
  static RobotModel fromFiles(const std::string& urdf_path, const std::string& srdf_path = {});

  /// @brief The robot's URDF name.
  const std::string& name() const { return name_; }
  /// @brief All links, parents first.
  const std::vector<Link>& links() const { return links_; }
  /// @brief Movable joints in configuration order.
  const std::vector<Joint>& joints() const { return joints_; }
  /// @brief Number of movable joints (the configuration size).
  int dof() const { return static_cast<int>(joints_.size()); }
  /// @brief The KDL tree built from the URDF, which links() copy their frames and axes from. Not for
  /// threads that share the robot: KDL's joints cache their last rotation (see link_pose.hpp).
  const KDL::Tree& tree() const { return tree_; }

  /// @brief Index of a link; throws InvalidInput naming `field` when unknown.
  int linkIndex(const std::string& name, const std::string& field = "link") const;
  /// @brief Index of a movable joint; throws InvalidInput naming `field` when unknown.
  int jointIndex(const std::string& name, const std::string& field = "joint") const;
  /// @brief True when `name` is a URDF joint of any type, or an SRDF passive joint.
  bool knowsJoint(const std::string& name) const;

  /// @brief Names of the planning groups (from the SRDF).
  std::vector<std::string> groupNames() const;
  /// @brief Names of the SRDF groups without a movable joint (a gripper's links): no planning groups.
  std::vector<std::string> groupsWithoutJoints() const;
  /// @brief Joint indices of a planning group; throws InvalidInput when unknown.
  const std::vector<int>& group(const std::string& name) const;
  /// @brief Names of the named configurations (SRDF group states).
  std::vector<std::string> namedConfigurationNames() const;
  /// @brief A full configuration: `defaultConfiguration()` with the named group state applied.
  Eigen::VectorXd namedConfiguration(const std::string& name) const;
  /// @brief Zero for every joint, moved into its limits.
  Eigen::VectorXd defaultConfiguration() const;

  /// @brief Joint lower limits in configuration order.
  Eigen::VectorXd lowerLimits() const;
  /// @brief Joint upper limits in configuration order.
  Eigen::VectorXd upperLimits() const;
  /// @brief True when every joint lies within its limits (within `tolerance`); false for NaN or infinite values.
  /// Throws InvalidInput unless q has dof() entries.
  bool withinLimits(const Eigen::VectorXd& q, double tolerance = 0.0) const;
  /// @brief Throws InvalidInput unless q has dof() finite entries of at most kMaxExtent; it names
  /// `function` and `argument` (argument.joint for a bad value).
  void checkConfiguration(const Eigen::VectorXd& q, std::string_view function, std::string_view argument = "q") const;
  /// @brief checkConfiguration for each row of `trajectory` (waypoints x dof); errors name argument[row].
  void checkConfigurations(const Eigen::MatrixXd& trajectory, std::string_view function,
                           std::string_view argument = "trajectory") const;
  /// @brief Throws InvalidInput naming `source` and `field` unless `link` is a link index.
  void checkLink(int link, const std::string& source, const std::string& field = "link") const;

  /// @brief Throws InvalidInput naming `source` unless `joints` is a non-empty list of distinct joint indices.
  void checkJoints(const std::vector<int>& joints, const std::string& source) const;

  /// @brief True when collisions between the two links are ignored (adjacent or SRDF-disabled).
  bool isCollisionAllowed(int link_a, int link_b) const;
  /// @brief Every allowed pair (lower index first).
  const std::set<std::pair<int, int>>& allowedCollisions() const { return allowed_; }
  /// @brief Joint indices that move `link`, root first; throws InvalidInput for an unknown index.
  const std::vector<int>& chain(int link) const;

 private:
  std::string name_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  std::vector<std::vector<int>> chains_;
  std::map<std::string, int> link_index_;
  std::map<std::string, int> joint_index_;
  std::set<std::string> fixed_joints_;
  std::set<std::string> passive_joints_;
  std::map<std::string, std::vector<int>> groups_;
  std::set<std::string> groups_without_joints_;  // SRDF groups of fixed joints only (a gripper's links)
  std::map<std::string, std::vector<std::pair<int, double>>> named_configurations_;
  std::set<std::pair<int, int>> allowed_;
  KDL::Tree tree_;

  friend class RobotModelReader;
};

}  // namespace vgc
