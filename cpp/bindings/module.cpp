// Thin pybind11 bindings: names follow the C++ API, py::arg names follow the C++ parameters.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "vgc/collision.hpp"
#include "vgc/errors.hpp"
#include "vgc/geometry.hpp"
#include "vgc/inverse_kinematics.hpp"
#include "vgc/kinematics.hpp"
#include "vgc/robot_model.hpp"

namespace py = pybind11;
using namespace vgc;

namespace {

Eigen::Matrix4d toMatrix(const Eigen::Isometry3d& pose) { return pose.matrix(); }

Eigen::Isometry3d fromMatrix(const Eigen::Matrix4d& matrix) {
  Eigen::Isometry3d pose;
  pose.matrix() = matrix;
  return pose;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "vgc C++ core: robot model, kinematics, collision";

  // vgc.errors.InvalidInputError carries source and field; raise it for vgc::InvalidInput.
  py::register_exception_translator([](std::exception_ptr pointer) {
    try {
      if (pointer) std::rethrow_exception(pointer);
    } catch (const InvalidInput& error) {
      py::object type = py::module_::import("vgc.errors").attr("InvalidInputError");
      PyErr_SetObject(type.ptr(), type(error.what(), error.source(), error.field()).ptr());
    }
  });

  py::enum_<ShapeType>(m, "ShapeType")
      .value("Box", ShapeType::Box)
      .value("Sphere", ShapeType::Sphere)
      .value("Cylinder", ShapeType::Cylinder)
      .value("Capsule", ShapeType::Capsule);

  py::class_<Shape>(m, "Shape")
      .def_readonly("type", &Shape::type)
      .def_readonly("box_size", &Shape::box_size)
      .def_readonly("radius", &Shape::radius)
      .def_readonly("length", &Shape::length)
      .def_static("box", &Shape::box, py::arg("x"), py::arg("y"), py::arg("z"))
      .def_static("sphere", &Shape::sphere, py::arg("radius"))
      .def_static("cylinder", &Shape::cylinder, py::arg("radius"), py::arg("length"))
      .def_static("capsule", &Shape::capsule, py::arg("radius"), py::arg("length"))
      .def("validate", &Shape::validate, py::arg("source"), py::arg("field"));

  py::class_<Primitive>(m, "Primitive")
      .def(py::init([](const Shape& shape, const Eigen::Matrix4d& pose) { return Primitive{shape, fromMatrix(pose)}; }),
           py::arg("shape"), py::arg("pose"))
      .def_readonly("shape", &Primitive::shape)
      .def_property_readonly("pose", [](const Primitive& p) { return toMatrix(p.pose); });

  py::enum_<JointType>(m, "JointType")
      .value("Revolute", JointType::Revolute)
      .value("Continuous", JointType::Continuous)
      .value("Prismatic", JointType::Prismatic);

  py::class_<Joint>(m, "Joint")
      .def_readonly("name", &Joint::name)
      .def_readonly("type", &Joint::type)
      .def_readonly("lower", &Joint::lower)
      .def_readonly("upper", &Joint::upper)
      .def_readonly("max_velocity", &Joint::max_velocity)
      .def_readonly("child_link", &Joint::child_link);

  py::class_<Link>(m, "Link")
      .def_readonly("name", &Link::name)
      .def_readonly("parent", &Link::parent)
      .def_readonly("joint", &Link::joint)
      .def_readonly("parent_joint", &Link::parent_joint)
      .def_readonly("collision", &Link::collision);

  py::class_<RobotModel, std::shared_ptr<RobotModel>>(m, "RobotModel")
      .def_static("fromUrdf", &RobotModel::fromUrdf, py::arg("urdf"), py::arg("srdf") = "", py::arg("source") = "urdf")
      .def_static("fromFiles", &RobotModel::fromFiles, py::arg("urdf_path"), py::arg("srdf_path") = "")
      .def_property_readonly("name", &RobotModel::name)
      .def_property_readonly("links", &RobotModel::links)
      .def_property_readonly("joints", &RobotModel::joints)
      .def_property_readonly("dof", &RobotModel::dof)
      .def("linkIndex", &RobotModel::linkIndex, py::arg("name"), py::arg("field") = "link")
      .def("jointIndex", &RobotModel::jointIndex, py::arg("name"), py::arg("field") = "joint")
      .def("knowsJoint", &RobotModel::knowsJoint, py::arg("name"))
      .def("groupNames", &RobotModel::groupNames)
      .def("group", &RobotModel::group, py::arg("name"))
      .def("namedConfigurationNames", &RobotModel::namedConfigurationNames)
      .def("namedConfiguration", &RobotModel::namedConfiguration, py::arg("name"))
      .def("defaultConfiguration", &RobotModel::defaultConfiguration)
      .def("lowerLimits", &RobotModel::lowerLimits)
      .def("upperLimits", &RobotModel::upperLimits)
      .def("withinLimits", &RobotModel::withinLimits, py::arg("q"), py::arg("tolerance") = 0.0)
      .def("checkConfiguration", &RobotModel::checkConfiguration, py::arg("q"), py::arg("source") = "q")
      .def("isCollisionAllowed", &RobotModel::isCollisionAllowed, py::arg("link_a"), py::arg("link_b"))
      .def("allowedCollisions", &RobotModel::allowedCollisions)
      .def("chain", &RobotModel::chain, py::arg("link"));

  m.def(
      "linkPoses",
      [](const RobotModel& robot, const Eigen::VectorXd& q) {
        std::vector<Eigen::Matrix4d> poses;
        for (const auto& pose : linkPoses(robot, q)) poses.push_back(pose.matrix());
        return poses;
      },
      py::arg("robot"), py::arg("q"));
  m.def(
      "linkPose",
      [](const RobotModel& robot, const Eigen::VectorXd& q, int link) { return toMatrix(linkPose(robot, q, link)); },
      py::arg("robot"), py::arg("q"), py::arg("link"));
  m.def("jacobian", &jacobian, py::arg("robot"), py::arg("q"), py::arg("link"),
        py::arg("point_in_link") = Eigen::Vector3d::Zero());

  py::class_<IkOptions>(m, "IkOptions")
      .def(py::init<>())
      .def_readwrite("max_solutions", &IkOptions::max_solutions)
      .def_readwrite("max_attempts", &IkOptions::max_attempts)
      .def_readwrite("max_iterations", &IkOptions::max_iterations)
      .def_readwrite("position_tolerance", &IkOptions::position_tolerance)
      .def_readwrite("orientation_tolerance", &IkOptions::orientation_tolerance)
      .def_readwrite("distinct_tolerance", &IkOptions::distinct_tolerance)
      .def_readwrite("time_limit", &IkOptions::time_limit)
      .def_readwrite("seed", &IkOptions::seed);

  py::class_<IkResult>(m, "IkResult")
      .def_readonly("solutions", &IkResult::solutions)
      .def_readonly("attempts", &IkResult::attempts)
      .def_readonly("iterations", &IkResult::iterations)
      .def_readonly("solve_time", &IkResult::solve_time)
      .def_property_readonly("success", &IkResult::success);

  m.def(
      "solveIk",
      [](const RobotModel& robot, const std::vector<int>& joints, int link, const Eigen::Matrix4d& target,
         const Eigen::VectorXd& seed_configuration, const IkOptions& options) {
        py::gil_scoped_release release;
        return solveIk(robot, joints, link, fromMatrix(target), seed_configuration, options);
      },
      py::arg("robot"), py::arg("joints"), py::arg("link"), py::arg("target"), py::arg("seed_configuration"),
      py::arg("options") = IkOptions());

  py::class_<WorldObject>(m, "WorldObject")
      .def(py::init([](const std::string& id, const Shape& shape, const Eigen::Matrix4d& pose) {
             return WorldObject{id, shape, fromMatrix(pose)};
           }),
           py::arg("id"), py::arg("shape"), py::arg("pose"))
      .def_readonly("id", &WorldObject::id)
      .def_readonly("shape", &WorldObject::shape)
      .def_property_readonly("pose", [](const WorldObject& o) { return toMatrix(o.pose); });

  py::class_<SignedDistance>(m, "SignedDistance")
      .def_readonly("link", &SignedDistance::link)
      .def_readonly("object", &SignedDistance::object)
      .def_readonly("other_link", &SignedDistance::other_link)
      .def_readonly("primitive", &SignedDistance::primitive)
      .def_readonly("other_primitive", &SignedDistance::other_primitive)
      .def_readonly("distance", &SignedDistance::distance)
      .def_readonly("point", &SignedDistance::point)
      .def_readonly("other_point", &SignedDistance::other_point)
      .def_readonly("normal", &SignedDistance::normal)
      .def_readonly("gradient", &SignedDistance::gradient);

  py::class_<CollisionModel, std::shared_ptr<CollisionModel>>(m, "CollisionModel")
      .def(py::init<std::shared_ptr<const RobotModel>, std::vector<WorldObject>>(), py::arg("robot"),
           py::arg("objects"))
      .def_property_readonly("robot", &CollisionModel::robotPtr)
      .def_property_readonly("objects", &CollisionModel::objects)
      .def("objectIndex", &CollisionModel::objectIndex, py::arg("id"))
      .def("inCollision", &CollisionModel::inCollision, py::arg("q"), py::call_guard<py::gil_scoped_release>())
      .def("signedDistances", &CollisionModel::signedDistances, py::arg("q"), py::arg("cutoff"),
           py::arg("with_gradients") = true, py::call_guard<py::gil_scoped_release>())
      .def("minimumDistance", &CollisionModel::minimumDistance, py::arg("q"), py::arg("cutoff") = 1.0,
           py::call_guard<py::gil_scoped_release>())
      .def("inCollisionBatch", &CollisionModel::inCollisionBatch, py::arg("trajectory"),
           py::call_guard<py::gil_scoped_release>())
      .def("signedDistancesBatch", &CollisionModel::signedDistancesBatch, py::arg("trajectory"), py::arg("cutoff"),
           py::arg("with_gradients") = true, py::call_guard<py::gil_scoped_release>());

  m.def(
      "primitiveSignedDistance",
      [](const Primitive& a, const Primitive& b) {
        Eigen::Vector3d point_a, point_b;
        const double distance = primitiveSignedDistance(a, b, &point_a, &point_b);
        return py::make_tuple(distance, point_a, point_b);
      },
      py::arg("a"), py::arg("b"));
}
