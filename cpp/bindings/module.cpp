// Thin pybind11 bindings: names follow the C++ API, py::arg names follow the C++ parameters.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <functional>
#include <limits>

#include "checked.hpp"
#include "vgc/collision.hpp"
#include "vgc/errors.hpp"
#include "vgc/geometry.hpp"
#include "vgc/inverse_kinematics.hpp"
#include "vgc/kinematics.hpp"
#include "vgc/robot_model.hpp"
#include "vgc/rrt_connect.hpp"
#include "vgc/trajectory_check.hpp"
#include "vgc/trajopt.hpp"

namespace py = pybind11;
using namespace vgc;
using bindings::Class;

namespace {

Eigen::Matrix4d toMatrix(const Eigen::Isometry3d& pose) { return pose.matrix(); }

Eigen::Isometry3d fromMatrix(const Eigen::Matrix4d& matrix) {
  Eigen::Isometry3d pose;
  pose.matrix() = matrix;
  return pose;
}

/// What a long solve polls for Ctrl-C. A signal reaches Python only between bytecodes, and only on
/// the main thread, where Python handles signals: there the solve polls for one, and its binding
/// raises it (KeyboardInterrupt). Elsewhere nothing (the caller's thread sees the signal later).
std::function<bool()> signalCheck() {
  const py::object threading = py::module_::import("threading");
  if (!threading.attr("current_thread")().is(threading.attr("main_thread")())) return {};
  return [] {
    py::gil_scoped_acquire gil;
    return PyErr_CheckSignals() != 0;  // leaves the handler's exception set
  };
}

}  // namespace

PYBIND11_MODULE(_core, core) {
  // Bad arguments raise vgc.InvalidInputError naming the argument (checked.hpp).
  bindings::Module m(core);
  m.doc() = "vgc C++ core: robot model, kinematics, collision";
  m.attr("kMaxExtent") = kMaxExtent;
  m.attr("kMaxLinks") = RobotModel::kMaxLinks;
  m.attr("kMaxTrajOptWaypoints") = kMaxTrajOptWaypoints;
  m.attr("kMaxRrtSearches") = kMaxRrtSearches;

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

  Class<Shape>(m, "Shape")
      .def_readonly("type", &Shape::type)
      .def_readonly("box_size", &Shape::box_size)
      .def_readonly("radius", &Shape::radius)
      .def_readonly("length", &Shape::length)
      .def_static("box", &Shape::box, py::arg("x"), py::arg("y"), py::arg("z"))
      .def_static("sphere", &Shape::sphere, py::arg("radius"))
      .def_static("cylinder", &Shape::cylinder, py::arg("radius"), py::arg("length"))
      .def_static("capsule", &Shape::capsule, py::arg("radius"), py::arg("length"))
      .def("boundingRadius", &Shape::boundingRadius)
      .def("validate", &Shape::validate, py::arg("source"), py::arg("field"));

  Class<Primitive>(m, "Primitive")
      .def(py::init([](const Shape& shape, const Eigen::Matrix4d& pose) { return Primitive{shape, fromMatrix(pose)}; }),
           py::arg("shape"), py::arg("pose"))
      .def_readonly("shape", &Primitive::shape)
      .def_property_readonly("pose", [](const Primitive& p) { return toMatrix(p.pose); });

  py::enum_<JointType>(m, "JointType")
      .value("Revolute", JointType::Revolute)
      .value("Continuous", JointType::Continuous)
      .value("Prismatic", JointType::Prismatic);

  Class<Joint>(m, "Joint")
      .def_readonly("name", &Joint::name)
      .def_readonly("type", &Joint::type)
      .def_readonly("lower", &Joint::lower)
      .def_readonly("upper", &Joint::upper)
      .def_readonly("max_velocity", &Joint::max_velocity)
      .def_readonly("child_link", &Joint::child_link);

  Class<Link>(m, "Link")
      .def_readonly("name", &Link::name)
      .def_readonly("parent", &Link::parent)
      .def_readonly("joint", &Link::joint)
      .def_readonly("parent_joint", &Link::parent_joint)
      .def_readonly("collision", &Link::collision);

  Class<RobotModel, std::shared_ptr<RobotModel>>(m, "RobotModel")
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
      .def("groupsWithoutJoints", &RobotModel::groupsWithoutJoints)
      .def("group", &RobotModel::group, py::arg("name"))
      .def("namedConfigurationNames", &RobotModel::namedConfigurationNames)
      .def("namedConfiguration", &RobotModel::namedConfiguration, py::arg("name"))
      .def("defaultConfiguration", &RobotModel::defaultConfiguration)
      .def("lowerLimits", &RobotModel::lowerLimits)
      .def("upperLimits", &RobotModel::upperLimits)
      .def("withinLimits", &RobotModel::withinLimits, py::arg("q"), py::arg("tolerance") = 0.0)
      .def("checkConfiguration", &RobotModel::checkConfiguration, py::arg("q"), py::arg("function"),
           py::arg("argument") = "q")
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

  Class<IkOptions>(m, "IkOptions")
      .def(py::init<>())
      .def_readwrite("max_solutions", &IkOptions::max_solutions)
      .def_readwrite("max_attempts", &IkOptions::max_attempts)
      .def_readwrite("max_attempts_without_solution", &IkOptions::max_attempts_without_solution)
      .def_readwrite("max_iterations", &IkOptions::max_iterations)
      .def_readwrite("position_tolerance", &IkOptions::position_tolerance)
      .def_readwrite("orientation_tolerance", &IkOptions::orientation_tolerance)
      .def_readwrite("distinct_tolerance", &IkOptions::distinct_tolerance)
      .def_readwrite("time_limit", &IkOptions::time_limit)
      .def_readwrite("seed", &IkOptions::seed);

  Class<IkResult>(m, "IkResult")
      .def_readonly("status", &IkResult::status)
      .def_readonly("solutions", &IkResult::solutions)
      .def_readonly("beyond_reach", &IkResult::beyond_reach)
      .def_readonly("timed_out", &IkResult::timed_out)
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

  Class<ReachBall>(m, "ReachBall")
      .def_readonly("centre", &ReachBall::centre)
      .def_readonly("lowest", &ReachBall::lowest)
      .def_readonly("highest", &ReachBall::highest)
      .def_readonly("radius", &ReachBall::radius)
      .def("centreDistance", &ReachBall::centreDistance, py::arg("point"));
  m.def("reachBall", &reachBall, py::arg("robot"), py::arg("joints"), py::arg("link"), py::arg("configuration"));

  Class<WorldObject>(m, "WorldObject")
      .def(py::init([](const std::string& id, const Shape& shape, const Eigen::Matrix4d& pose) {
             return WorldObject{id, shape, fromMatrix(pose)};
           }),
           py::arg("id"), py::arg("shape"), py::arg("pose"))
      .def_readonly("id", &WorldObject::id)
      .def_readonly("shape", &WorldObject::shape)
      .def_property_readonly("pose", [](const WorldObject& o) { return toMatrix(o.pose); });

  Class<SignedDistance>(m, "SignedDistance")
      .def_readonly("link", &SignedDistance::link)
      .def_readonly("object", &SignedDistance::object)
      .def_readonly("other_link", &SignedDistance::other_link)
      .def_readonly("primitive", &SignedDistance::primitive)
      .def_readonly("other_primitive", &SignedDistance::other_primitive)
      .def_readonly("pair", &SignedDistance::pair)
      .def_readonly("distance", &SignedDistance::distance)
      .def_readonly("point", &SignedDistance::point)
      .def_readonly("other_point", &SignedDistance::other_point)
      .def_readonly("normal", &SignedDistance::normal)
      .def_readonly("gradient", &SignedDistance::gradient);

  Class<CollisionModel, std::shared_ptr<CollisionModel>>(m, "CollisionModel")
      .def(py::init<std::shared_ptr<const RobotModel>, std::vector<WorldObject>>(), py::arg("robot"),
           py::arg("objects"))
      .def_property_readonly("robot", &CollisionModel::robotPtr)
      .def_property_readonly("objects", &CollisionModel::objects)
      .def("objectIndex", &CollisionModel::objectIndex, py::arg("id"))
      .def("pairCount", &CollisionModel::pairCount)
      .def("motionBound", &CollisionModel::motionBound, py::arg("joint_motion"))
      .def("inCollision", &CollisionModel::inCollision, py::arg("q"), py::call_guard<py::gil_scoped_release>())
      .def("signedDistances", &CollisionModel::signedDistances, py::arg("q"), py::arg("cutoff"),
           py::arg("with_gradients") = true, py::call_guard<py::gil_scoped_release>())
      .def("pairDistances", &CollisionModel::pairDistances, py::arg("q"), py::arg("pairs"),
           py::arg("cutoff") = std::numeric_limits<double>::infinity(), py::call_guard<py::gil_scoped_release>())
      .def("minimumDistance", &CollisionModel::minimumDistance, py::arg("q"), py::arg("cutoff") = 1.0,
           py::call_guard<py::gil_scoped_release>())
      .def("inCollisionBatch", &CollisionModel::inCollisionBatch, py::arg("trajectory"),
           py::call_guard<py::gil_scoped_release>())
      .def("signedDistancesBatch", &CollisionModel::signedDistancesBatch, py::arg("trajectory"), py::arg("cutoff"),
           py::arg("with_gradients") = true, py::call_guard<py::gil_scoped_release>());

  m.def("describeCollision", &describeCollision, py::arg("model"), py::arg("q"));
  m.def(
      "primitiveSignedDistance",
      [](const Primitive& a, const Primitive& b) {
        Eigen::Vector3d point_a, point_b;
        const double distance = primitiveSignedDistance(a, b, &point_a, &point_b);
        return py::make_tuple(distance, point_a, point_b);
      },
      py::arg("a"), py::arg("b"));

  Class<TrajectoryCheckOptions>(m, "TrajectoryCheckOptions")
      .def(py::init<>())
      .def_readwrite("min_clearance", &TrajectoryCheckOptions::min_clearance)
      .def_readwrite("query_cutoff", &TrajectoryCheckOptions::query_cutoff)
      .def_readwrite("limit_tolerance", &TrajectoryCheckOptions::limit_tolerance)
      .def_readwrite("max_queries_per_segment", &TrajectoryCheckOptions::max_queries_per_segment);

  Class<TrajectoryCheck>(m, "TrajectoryCheck")
      .def_readonly("valid", &TrajectoryCheck::valid)
      .def_readonly("reason", &TrajectoryCheck::reason)
      .def_readonly("segment", &TrajectoryCheck::segment)
      .def_readonly("min_clearance", &TrajectoryCheck::min_clearance)
      .def_readonly("queries", &TrajectoryCheck::queries);

  m.def("checkTrajectory", &checkTrajectory, py::arg("model"), py::arg("trajectory"),
        py::arg("options") = TrajectoryCheckOptions(), py::call_guard<py::gil_scoped_release>());

  Class<CostWeights>(m, "CostWeights")
      .def(py::init<>())
      .def_readwrite("velocity", &CostWeights::velocity)
      .def_readwrite("acceleration", &CostWeights::acceleration)
      .def_readwrite("jerk", &CostWeights::jerk);

  m.def("trajectoryCost", &trajectoryCost, py::arg("trajectory"), py::arg("weights") = CostWeights());

  Class<TrajOptGoal> trajopt_goal(m, "TrajOptGoal");
  py::enum_<TrajOptGoal::Kind>(trajopt_goal, "Kind")
      .value("Joints", TrajOptGoal::Kind::Joints)
      .value("Pose", TrajOptGoal::Kind::Pose);
  trajopt_goal.def_static("jointGoal", &TrajOptGoal::jointGoal, py::arg("joints"))
      .def_static(
          "poseGoal",
          [](int link, const Eigen::Matrix4d& pose) { return TrajOptGoal::poseGoal(link, fromMatrix(pose)); },
          py::arg("link"), py::arg("pose"))
      .def_readonly("kind", &TrajOptGoal::kind)
      .def_readonly("joints", &TrajOptGoal::joints)
      .def_readonly("link", &TrajOptGoal::link)
      .def_property_readonly("pose", [](const TrajOptGoal& g) { return toMatrix(g.pose); });

  Class<TrajOptOptions>(m, "TrajOptOptions")
      .def(py::init<>())
      .def_readwrite("weights", &TrajOptOptions::weights)
      .def_readwrite("safety_distance", &TrajOptOptions::safety_distance)
      .def_readwrite("object_safety_distance", &TrajOptOptions::object_safety_distance)
      .def_readwrite("activation_margin", &TrajOptOptions::activation_margin)
      .def_readwrite("interpolation_steps", &TrajOptOptions::interpolation_steps)
      .def_readwrite("densify_straddles", &TrajOptOptions::densify_straddles)
      .def_readwrite("position_tolerance", &TrajOptOptions::position_tolerance)
      .def_readwrite("orientation_tolerance", &TrajOptOptions::orientation_tolerance)
      .def_readwrite("penalty", &TrajOptOptions::penalty)
      .def_readwrite("penalty_growth", &TrajOptOptions::penalty_growth)
      .def_readwrite("max_penalty_increases", &TrajOptOptions::max_penalty_increases)
      .def_readwrite("trust_region", &TrajOptOptions::trust_region)
      .def_readwrite("min_improvement", &TrajOptOptions::min_improvement)
      .def_readwrite("stop_at_tolerance", &TrajOptOptions::stop_at_tolerance)
      .def_readwrite("max_joint_step", &TrajOptOptions::max_joint_step)
      .def_readwrite("require_free_ik", &TrajOptOptions::require_free_ik)
      .def_readwrite("max_iterations", &TrajOptOptions::max_iterations)
      .def_readwrite("max_refinements", &TrajOptOptions::max_refinements)
      .def_readwrite("refine_after_stall", &TrajOptOptions::refine_after_stall)
      .def_readwrite("time_limit", &TrajOptOptions::time_limit)
      .def_readwrite("print_level", &TrajOptOptions::print_level);

  Class<TrajOptResult>(m, "TrajOptResult")
      .def_readonly("success", &TrajOptResult::success)
      .def_readonly("status", &TrajOptResult::status)
      .def_readonly("message", &TrajOptResult::message)
      .def_readonly("trajectory", &TrajOptResult::trajectory)
      .def_readonly("cost", &TrajOptResult::cost)
      .def_readonly("iterations", &TrajOptResult::iterations)
      .def_readonly("solves", &TrajOptResult::solves)
      .def_readonly("solve_time", &TrajOptResult::solve_time)
      .def_readonly("collision_violation", &TrajOptResult::collision_violation)
      .def_readonly("goal_position_error", &TrajOptResult::goal_position_error)
      .def_readonly("goal_orientation_error", &TrajOptResult::goal_orientation_error)
      .def_readonly("joint_limit_violation", &TrajOptResult::joint_limit_violation)
      .def_readonly("step_violation", &TrajOptResult::step_violation)
      .def_readonly("constraint_violation", &TrajOptResult::constraint_violation)
      .def_readonly("dense_check_passed", &TrajOptResult::dense_check_passed);

  m.def("poseGoalClash", &poseGoalClash, py::arg("model"), py::arg("start"), py::arg("goal"), py::arg("tolerance"),
        py::arg("options") = TrajOptOptions());
  m.def(
      "solveTrajOpt",
      [](const CollisionModel& model, const std::vector<int>& joints, const Eigen::VectorXd& start,
         const TrajOptGoal& goal, const Eigen::MatrixXd& initial_trajectory, double tolerance, int waypoints,
         const TrajOptOptions& options) {
        const std::function<bool()> signalled = signalCheck();
        TrajOptResult result;
        {
          py::gil_scoped_release release;
          result =
              solveTrajOpt(model, joints, start, goal, initial_trajectory, tolerance, waypoints, options, signalled);
        }
        if (result.status == "interrupted") throw py::error_already_set();
        return result;
      },
      py::arg("model"), py::arg("joints"), py::arg("start"), py::arg("goal"), py::arg("initial_trajectory"),
      py::arg("tolerance"), py::arg("waypoints"), py::arg("options") = TrajOptOptions());

  Class<RrtConnectOptions>(m, "RrtConnectOptions")
      .def(py::init<>())
      .def_readwrite("time_limit", &RrtConnectOptions::time_limit)
      .def_readwrite("max_samples", &RrtConnectOptions::max_samples)
      .def_readwrite("range", &RrtConnectOptions::range)
      .def_readwrite("dynamic_domain", &RrtConnectOptions::dynamic_domain)
      .def_readwrite("resolution", &RrtConnectOptions::resolution)
      .def_readwrite("simplify", &RrtConnectOptions::simplify)
      .def_readwrite("waypoints", &RrtConnectOptions::waypoints)
      .def_readwrite("seed", &RrtConnectOptions::seed)
      .def_readwrite("searches", &RrtConnectOptions::searches);

  Class<RrtConnectResult>(m, "RrtConnectResult")
      .def_readonly("success", &RrtConnectResult::success)
      .def_readonly("status", &RrtConnectResult::status)
      .def_readonly("path", &RrtConnectResult::path)
      .def_readonly("trajectory", &RrtConnectResult::trajectory)
      .def_readonly("cost", &RrtConnectResult::cost)
      .def_readonly("planning_time", &RrtConnectResult::planning_time)
      .def_readonly("samples", &RrtConnectResult::samples)
      .def_readonly("draws", &RrtConnectResult::draws)
      .def_readonly("goal_index", &RrtConnectResult::goal_index);

  m.def(
      "planRrtConnect",
      [](const CollisionModel& model, const std::vector<int>& joints, const Eigen::VectorXd& start,
         const std::vector<Eigen::VectorXd>& goals, const RrtConnectOptions& options) {
        const std::function<bool()> signalled = signalCheck();
        RrtConnectResult result;
        {
          py::gil_scoped_release release;
          result = planRrtConnect(model, joints, start, goals, options, signalled);
        }
        if (result.status == "interrupted") throw py::error_already_set();
        return result;
      },
      py::arg("model"), py::arg("joints"), py::arg("start"), py::arg("goals"),
      py::arg("options") = RrtConnectOptions());
}
