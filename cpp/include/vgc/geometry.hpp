#pragma once
/// @file geometry.hpp
/// @brief Primitive collision shapes and their placement.

#include <Eigen/Geometry>
#include <string>

namespace vgc {

/// @brief The largest size, coordinate or joint value (m or rad) vgc accepts: FCL's distances lose
/// their precision far beyond it, and overflow to inf or NaN for huge values.
constexpr double kMaxExtent = 1e4;

/// @brief The primitive shape kinds vgc collides.
enum class ShapeType {
  Box,       ///< A cuboid: `box_size`.
  Sphere,    ///< A ball: `radius`.
  Cylinder,  ///< A cylinder along z: `radius` and `length`.
  Capsule    ///< A segment along z swept by a sphere: `radius` and `length`.
};

/// @brief A primitive centred at its frame's origin; cylinders and capsules lie along z.
struct Shape {
  ShapeType type = ShapeType::Sphere;                  ///< Which primitive.
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();  ///< Box: full extents along x, y, z (m).
  double radius = 0.0;                                 ///< Sphere, cylinder, capsule: radius (m).
  double length = 0.0;                                 ///< Cylinder: height; capsule: length of its core segment (m).

  /// @brief A box with full extents x, y, z.
  static Shape box(double x, double y, double z);
  /// @brief A sphere.
  static Shape sphere(double radius);
  /// @brief A cylinder of the given radius and height along z.
  static Shape cylinder(double radius, double length);
  /// @brief A capsule: a segment of `length` along z swept by a sphere of `radius`.
  static Shape capsule(double radius, double length);

  /// @brief Radius of the smallest sphere about the shape's origin that holds it.
  double boundingRadius() const;
  /// @brief Throws InvalidInput (naming `source` and `field`) unless all sizes are positive and at most kMaxExtent.
  void validate(const std::string& source, const std::string& field) const;
};

/// @brief The lower-case name of a shape type ("box", "sphere", "cylinder", "capsule").
std::string shapeTypeName(ShapeType type);

/// @brief Throws InvalidInput (naming `source` and `field`) unless `pose` is a rigid transform (rotation
/// orthonormal to 1e-6, bottom row 0 0 0 1) whose translation is within kMaxExtent of the origin.
void validatePose(const Eigen::Isometry3d& pose, const std::string& source, const std::string& field);

/// @brief A shape placed in a frame (a link frame or the robot base frame).
struct Primitive {
  Shape shape;                                             ///< The shape.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< Shape frame in the parent frame.
};

}  // namespace vgc
