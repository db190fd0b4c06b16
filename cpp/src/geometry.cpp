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
    if (!std::isfinite(value) || value <= 0.0) {
      throw InvalidInput(source, field,
                         std::string(what) + " must be finite and positive, got " + std::to_string(value));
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
