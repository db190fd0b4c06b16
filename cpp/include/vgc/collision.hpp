#pragma once
/// @file collision.hpp
/// @brief Collision checking and signed distances between a robot and a world of primitives (FCL).

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "vgc/geometry.hpp"
#include "vgc/robot_model.hpp"

namespace vgc {

/// @brief An obstacle of the world, posed in the robot base frame.
struct WorldObject {
  std::string id;                                          ///< Unique name.
  Shape shape;                                             ///< Its primitive.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< Shape frame in the robot base frame.
};

/// @brief The signed distance between a robot primitive and an obstacle or another robot primitive.
struct SignedDistance {
  int link = -1;            ///< Robot link.
  int object = -1;          ///< Obstacle index, or -1 for a self pair.
  int other_link = -1;      ///< Other robot link of a self pair, or -1.
  int primitive = 0;        ///< Index of the primitive within `link`'s collision geometry.
  int other_primitive = 0;  ///< Index of the primitive within `other_link` (self pairs).
  int pair = -1;            ///< Index of this primitive pair among the model's `pairCount()` pairs.
  double distance = 0.0;    ///< Signed distance (m): negative in penetration.
  Eigen::Vector3d point = Eigen::Vector3d::Zero();        ///< Witness point on `link` (base frame).
  Eigen::Vector3d other_point = Eigen::Vector3d::Zero();  ///< Witness point on the other body.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();      ///< Unit direction moving `link` away from the other body.
  Eigen::VectorXd gradient;  ///< d distance / d q over all joints (empty when not asked for).
};

/// @brief Collision queries of one robot in one static world; thread-safe for concurrent queries.
class CollisionModel {
 public:
  /// @brief A world of `objects`; throws InvalidInput on duplicate ids or bad shapes.
  CollisionModel(std::shared_ptr<const RobotModel> robot, std::vector<WorldObject> objects);
  /// @brief Defined where FCL's types are complete.
  ~CollisionModel();
  CollisionModel(const CollisionModel&) = delete;
  CollisionModel& operator=(const CollisionModel&) = delete;

  /// @brief The robot.
  const RobotModel& robot() const { return *robot_; }
  /// @brief The robot, shared.
  std::shared_ptr<const RobotModel> robotPtr() const { return robot_; }
  /// @brief The obstacles.
  const std::vector<WorldObject>& objects() const { return objects_; }
  /// @brief Index of an obstacle; throws InvalidInput when unknown.
  int objectIndex(const std::string& id) const;

  /// @brief Number of checked primitive pairs (robot x obstacle, then non-allowed self pairs).
  int pairCount() const;
  /// @brief An upper bound (m) on how far any point of the robot moves along a straight joint-space
  /// motion of |dq| = `joint_motion` (absolute joint displacements, all joints), whatever the start.
  double motionBound(const Eigen::VectorXd& joint_motion) const;
  /// @brief For each pair (SignedDistance::pair order), a bound (m) on how much its gap can close along
  /// that motion: its robot primitive's motion bound; for a self pair, that bound over the joints that
  /// move one primitive without the other (those above both move the pair rigidly).
  Eigen::VectorXd pairMotionBounds(const Eigen::VectorXd& joint_motion) const;

  /// @brief True when any robot primitive touches an obstacle or a non-allowed robot primitive.
  bool inCollision(const Eigen::VectorXd& q) const;
  /// @brief All robot/obstacle and non-allowed self pairs closer than `cutoff` (m, >= 0), with gradients.
  std::vector<SignedDistance> signedDistances(const Eigen::VectorXd& q, double cutoff,
                                              bool with_gradients = true) const;
  /// @brief The signed distances (m) of the given pairs (SignedDistance::pair indices) at `q`: what
  /// signedDistances reports for them, without the other pairs' queries. A pair the broad phase proves
  /// farther apart than `cutoff` (m, >= 0) gets its proof instead, a lower bound beyond the cutoff.
  std::vector<double> pairDistances(const Eigen::VectorXd& q, const std::vector<int>& pairs,
                                    double cutoff = INFINITY) const;
  /// @brief The smallest signed distance over all pairs, or `cutoff` when none is closer.
  double minimumDistance(const Eigen::VectorXd& q, double cutoff = 1.0) const;
  /// @brief inCollision for each row of `trajectory` (waypoints x dof).
  std::vector<bool> inCollisionBatch(const Eigen::MatrixXd& trajectory) const;
  /// @brief signedDistances for each row of `trajectory` (waypoints x dof).
  std::vector<std::vector<SignedDistance>> signedDistancesBatch(const Eigen::MatrixXd& trajectory, double cutoff,
                                                                bool with_gradients = true) const;

 private:
  void computeReach();
  struct Impl;
  std::shared_ptr<const RobotModel> robot_;
  std::vector<WorldObject> objects_;
  std::unique_ptr<Impl> impl_;
};

/// @brief The deepest overlap at `q`, as "<link> and <obstacle or link> overlap by X mm"; empty when none.
std::string describeCollision(const CollisionModel& model, const Eigen::VectorXd& q);

/// @brief Signed distance between two posed primitives (m, negative in penetration), with witness points.
///
/// Separated pairs use FCL's GJK distance; overlapping pairs FCL's penetration contact
/// (see docs/collision.md for the FCL 0.7 solver paths this avoids).
double primitiveSignedDistance(const Primitive& a, const Primitive& b, Eigen::Vector3d* point_a = nullptr,
                               Eigen::Vector3d* point_b = nullptr);

/// @brief A lower bound on the distance between two posed primitives (m; 0 where it proves nothing):
/// the widest gap between the oriented boxes enclosing them, along the 15 axes that separate any two
/// disjoint boxes. Cheap (no FCL call), so distance queries skip the pairs it places beyond their cutoff.
double separationLowerBound(const Primitive& a, const Primitive& b);

}  // namespace vgc
