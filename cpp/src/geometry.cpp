#include "vgc/geometry.hpp"

#include <cmath>

#include "vgc/errors.hpp"

namespace vgc {

Shape Shape::box(double x, double y, double z) {
  Shape shape;
  shape.type = ShapeType::Box;
  shape.box_size = Eigen::Vector3d(x, y, z);
  return shape;
}

Shape Shape::sphere(double radius) {
  Shape shape;
  shape.type = ShapeType::Sphere;
  shape.radius = radius;
  return shape;
}

Shape Shape::cylinder(double radius, double length) {
  Shape shape;
  shape.type = ShapeType::Cylinder;
  shape.radius = radius;
  shape.length = length;
  return shape;
}

Shape Shape::capsule(double radius, double length) {
  Shape shape = cylinder(radius, length);
  shape.type = ShapeType::Capsule;
  return shape;
}

double Shape::boundingRadius() const {
  switch (type) {
    case ShapeType::Box:
      return 0.5 * box_size.norm();
    case ShapeType::Sphere:
      return radius;
    case ShapeType::Cylinder:
      return std::hypot(radius, 0.5 * length);
    case ShapeType::Capsule:
      return radius + 0.5 * length;
  }
  return 0.0;
}

void Shape::validate(const std::string& source, const std::string& field) const {
  auto require_positive = [&](double value, const char* what) {
    if (!(value > 0.0 && value <= kMaxExtent)) {
      throw InvalidInput(source, field,
                         std::string(what) + " must be positive and at most " + numberText(kMaxExtent) + " m, got " +
                             numberText(value));
    }
  };
  switch (type) {
    case ShapeType::Box:
      require_positive(box_size.x(), "box size x");
      require_positive(box_size.y(), "box size y");
      require_positive(box_size.z(), "box size z");
      break;
    case ShapeType::Sphere:
      require_positive(radius, "sphere radius");
      break;
    case ShapeType::Cylinder:
    case ShapeType::Capsule:
      require_positive(radius, "radius");
      require_positive(length, "length");
      break;
  }
}

void validatePose(const Eigen::Isometry3d& pose, const std::string& source, const std::string& field) {
  const Eigen::Matrix4d& matrix = pose.matrix();
  if (!matrix.allFinite()) throw InvalidInput(source, field, "pose is not finite");
  if ((matrix.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw InvalidInput(source, field, "pose's bottom row must be 0 0 0 1");
  }
  const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
  if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      rotation.determinant() < 0.0) {
    throw InvalidInput(source, field, "pose's rotation is not a rotation matrix (orthonormal, determinant 1)");
  }
  if (matrix.col(3).head<3>().cwiseAbs().maxCoeff() > kMaxExtent) {
    throw InvalidInput(source, field, "pose's position is farther than " + numberText(kMaxExtent) + " m out");
  }
}

std::string shapeTypeName(ShapeType type) {
  switch (type) {
    case ShapeType::Box:
      return "box";
    case ShapeType::Sphere:
      return "sphere";
    case ShapeType::Cylinder:
      return "cylinder";
    case ShapeType::Capsule:
      return "capsule";
  }
  return "unknown";
}

}  // namespace vgc
