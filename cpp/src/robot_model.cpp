#include "vgc/robot_model.hpp"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>

#include "vgc/errors.hpp"

namespace vgc {
namespace {

std::string readFile(const std::string& path, const std::string& field) {
  std::ifstream stream(path);
  if (!stream) throw InvalidInput(path, field, "cannot read the file");
  std::stringstream text;
  text << stream.rdbuf();
  return text.str();
}

KDL::Vector toKdl(const urdf::Vector3& v) { return KDL::Vector(v.x, v.y, v.z); }

KDL::Frame toKdl(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  return KDL::Frame(KDL::Rotation::Quaternion(r.x, r.y, r.z, r.w), toKdl(pose.position));
}

Eigen::Isometry3d toEigen(const urdf::Pose& pose) {
  Eigen::Isometry3d result = Eigen::Isometry3d::Identity();
  const urdf::Rotation& r = pose.rotation;
  result.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  result.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return result;
}

bool finite(const urdf::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// Finite, and the position within kMaxExtent of the origin.
bool bounded(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  const urdf::Vector3& p = pose.position;
  return finite(p) && std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) <= kMaxExtent && std::isfinite(r.x) &&
         std::isfinite(r.y) && std::isfinite(r.z) && std::isfinite(r.w);
}

/// Checks the XML structure that urdfdom would only report on the console.
void checkUrdfStructure(const std::string& urdf, const std::string& source) {
  tinyxml2::XMLDocument document;
  if (document.Parse(urdf.c_str(), urdf.size()) != tinyxml2::XML_SUCCESS) {
    throw InvalidInput(source, "xml",
                       std::string("not well-formed XML (line ") + std::to_string(document.ErrorLineNum()) +
                           "): " + document.ErrorStr());
  }
  const tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
  if (robot == nullptr) throw InvalidInput(source, "robot", "no <robot> element");
  std::set<std::string> links;
  for (auto* link = robot->FirstChildElement("link"); link; link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name");
    if (name == nullptr || *name == '\0') throw InvalidInput(source, "link", "a <link> has no name");
    if (!links.insert(name).second) throw InvalidInput(source, std::string("link ") + name, "duplicate link name");
  }
  if (links.empty()) throw InvalidInput(source, "link", "the robot has no links");
  if (links.size() > static_cast<std::size_t>(RobotModel::kMaxLinks)) {
    throw InvalidInput(source, "link",
                       std::to_string(links.size()) + " links, more than " + std::to_string(RobotModel::kMaxLinks));
  }
  std::map<std::string, std::string> parent_of;
  for (auto* joint = robot->FirstChildElement("joint"); joint; joint = joint->NextSiblingElement("joint")) {
    const char* name = joint->Attribute("name");
    if (name == nullptr || *name == '\0') throw InvalidInput(source, "joint", "a <joint> has no name");
    const std::string field = std::string("joint ") + name;
    const auto* parent = joint->FirstChildElement("parent");
    const auto* child = joint->FirstChildElement("child");
    const char* parent_link = parent ? parent->Attribute("link") : nullptr;
    const char* child_link = child ? child->Attribute("link") : nullptr;
    if (parent_link == nullptr) throw InvalidInput(source, field + " parent", "missing parent link");
    if (child_link == nullptr) throw InvalidInput(source, field + " child", "missing child link");
    if (!links.count(parent_link))
      throw InvalidInput(source, field + " parent", std::string("unknown link '") + parent_link + "'");
    if (!links.count(child_link))
      throw InvalidInput(source, field + " child", std::string("unknown link '") + child_link + "'");
    if (!parent_of.emplace(child_link, parent_link).second) {
      throw InvalidInput(source, field + " child", std::string("link '") + child_link + "' has two parent joints");
    }
    if (const auto* axis = joint->FirstChildElement("axis")) {
      std::istringstream values(axis->Attribute("xyz") ? axis->Attribute("xyz") : "");
      double x = 0, y = 0, z = 0;
      if (!(values >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) ||
          std::hypot(x, y, z) < 1e-9) {
        throw InvalidInput(source, field + " axis", "the axis must be three finite numbers, not all zero");
      }
    }
  }
  // Every link has at most one parent: following parents from a link reaches a root or comes back
  // to a link on the same walk (a cycle). Links known to reach a root are not walked again.
  enum class Walk { Unseen, Current, ReachesRoot };
  std::map<std::string, Walk> walked;
  for (const std::string& start : links) {
    std::vector<const std::string*> walk;
    for (const std::string* link = &start;;) {
      Walk& state = walked[*link];
      if (state == Walk::ReachesRoot) break;
      if (state == Walk::Current) throw InvalidInput(source, "link " + *link, "the joints form a cycle");
      state = Walk::Current;
      walk.push_back(link);
      auto up = parent_of.find(*link);
      if (up == parent_of.end()) break;
      link = &up->second;
    }
    for (const std::string* link : walk) walked[*link] = Walk::ReachesRoot;
  }
  std::size_t roots = 0;
  for (const auto& link : links) roots += parent_of.count(link) == 0;
  if (roots != 1) throw InvalidInput(source, "link", "the links form " + std::to_string(roots) + " trees, not one");
}

/// While alive, collects what urdfdom reports (on the console otherwise); one at a time, as
/// console_bridge's output handler is global. urdfdom reports some errors without failing, such
/// as a collision element it could not read and then left out.
class UrdfdomMessages : public console_bridge::OutputHandler {
 public:
  UrdfdomMessages() : lock_(mutex()) { console_bridge::useOutputHandler(this); }
  ~UrdfdomMessages() override { console_bridge::restorePreviousOutputHandler(); }
  UrdfdomMessages(const UrdfdomMessages&) = delete;
  UrdfdomMessages& operator=(const UrdfdomMessages&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    text_ += (text_.empty() ? "" : "; ") + text;
  }
  /// True when urdfdom reported an error.
  bool any() const { return !text_.empty(); }
  /// Everything reported, or a default when urdfdom said nothing.
  std::string text() const { return text_.empty() ? "urdfdom could not read the description" : text_; }
  /// "joint NAME" or "link NAME" for the first element urdfdom names ("... for joint [NAME]"), else "robot".
  std::string field() const {
    std::string lower = text_;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    std::size_t first = std::string::npos;
    std::string kind;
    for (const std::string element : {"joint", "link"}) {
      const std::size_t at = lower.find(element + " [");
      if (at < first) first = at, kind = element;
    }
    if (first == std::string::npos) return "robot";
    const std::size_t name = first + kind.size() + 2;
    return kind + " " + text_.substr(name, text_.find(']', name) - name);
  }

 private:
  static std::mutex& mutex() {
    static std::mutex instance;
    return instance;
  }
  std::lock_guard<std::mutex> lock_;
  std::string text_;
};

Shape shapeFromUrdf(const urdf::Geometry& geometry, const std::string& source, const std::string& field) {
  Shape shape;
  switch (geometry.type) {
    case urdf::Geometry::SPHERE:
      shape = Shape::sphere(static_cast<const urdf::Sphere&>(geometry).radius);
      break;
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(geometry);
      shape = Shape::box(box.dim.x, box.dim.y, box.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
      shape = Shape::cylinder(cylinder.radius, cylinder.length);
      break;
    }
    default:
      throw InvalidInput(source, field, "mesh collision geometry is not supported: use box, sphere or cylinder");
  }
  shape.validate(source, field);
  return shape;
}

}  // namespace

/// Builds a RobotModel from parsed URDF and SRDF (a friend, so RobotModel keeps no parsing code).
class RobotModelReader {
 public:
  static RobotModel read(const std::string& urdf, const std::string& srdf, const std::string& source,
                         const std::string& srdf_source) {
    checkUrdfStructure(urdf, source);
    urdf::ModelInterfaceSharedPtr parsed;
    {
      UrdfdomMessages messages;
      parsed = urdf::parseURDF(urdf);
      if (!parsed || messages.any()) throw InvalidInput(source, messages.field(), messages.text());
    }
    RobotModel model;
    model.name_ = parsed->getName();
    model.tree_ = KDL::Tree(parsed->getRoot()->name);
    // Depth first with an explicit stack (no recursion on deep trees): parents before children,
    // children in URDF order.
    std::vector<std::pair<const urdf::Link*, int>> pending = {{parsed->getRoot().get(), -1}};
    while (!pending.empty()) {
      const auto [link, parent] = pending.back();
      pending.pop_back();
      const int index = addLink(model, *link, parent, source);
      for (auto child = link->child_links.rbegin(); child != link->child_links.rend(); ++child) {
        pending.emplace_back(child->get(), index);
      }
    }
    for (const auto& [name, joint] : parsed->joints_) {
      if (joint->type == urdf::Joint::FIXED) model.fixed_joints_.insert(name);
    }
    addAdjacentPairs(model);
    if (!srdf.empty()) readSrdf(model, srdf, srdf_source);
    if (model.groups_.empty()) {
      std::vector<int> all(model.joints_.size());
      for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
      model.groups_["all"] = all;
    }
    return model;
  }

 private:
  /// Appends `link` below `parent` (a link index, -1 for the root) and returns its index.
  static int addLink(RobotModel& model, const urdf::Link& link, int parent, const std::string& source) {
    const int index = static_cast<int>(model.links_.size());
    Link entry;
    entry.name = link.name;
    entry.parent = parent;
    std::vector<int> chain = parent >= 0 ? model.chains_[parent] : std::vector<int>{};
    KDL::Joint kdl_joint(link.name + "_root", KDL::Joint::None);
    KDL::Frame origin = KDL::Frame::Identity();
    if (const auto& joint = link.parent_joint) {
      const std::string field = "joint " + joint->name;
      entry.parent_joint = joint->name;
      // A mimic joint read as a joint of its own would move on its own.
      if (joint->mimic) throw InvalidInput(source, field + " mimic", "mimic joints are not supported");
      if (!bounded(joint->parent_to_joint_origin_transform)) {
        throw InvalidInput(source, field + " origin", "must be finite and within " + numberText(kMaxExtent) + " m");
      }
      origin = toKdl(joint->parent_to_joint_origin_transform);
      const KDL::Vector axis = origin.M * toKdl(joint->axis);
      switch (joint->type) {
        case urdf::Joint::FIXED:
          kdl_joint = KDL::Joint(joint->name, KDL::Joint::None);
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
        case urdf::Joint::PRISMATIC: {
          const bool prismatic = joint->type == urdf::Joint::PRISMATIC;
          kdl_joint = KDL::Joint(joint->name, origin.p, axis, prismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
          Joint movable;
          movable.name = joint->name;
          movable.child_link = index;
          if (joint->type == urdf::Joint::CONTINUOUS) {
            movable.type = JointType::Continuous;
            movable.lower = -std::numeric_limits<double>::infinity();
            movable.upper = std::numeric_limits<double>::infinity();
          } else {
            movable.type = prismatic ? JointType::Prismatic : JointType::Revolute;
            if (!joint->limits)
              throw InvalidInput(source, field + " limit", "a revolute or prismatic joint needs limits");
            movable.lower = joint->limits->lower;
            movable.upper = joint->limits->upper;
            if (!(std::abs(movable.lower) <= kMaxExtent && std::abs(movable.upper) <= kMaxExtent &&
                  movable.lower <= movable.upper)) {
              throw InvalidInput(source, field + " limit",
                                 "lower and upper must be within +-" + numberText(kMaxExtent) + " with lower <= upper");
            }
          }
          if (joint->limits) {
            movable.max_velocity = joint->limits->velocity;
            if (!(movable.max_velocity >= 0.0 && std::isfinite(movable.max_velocity))) {
              throw InvalidInput(source, field + " limit", "velocity must be finite and not negative");
            }
          }
          entry.joint = static_cast<int>(model.joints_.size());
          chain.push_back(entry.joint);
          model.joint_index_[movable.name] = entry.joint;
          model.joints_.push_back(movable);
          break;
        }
        default:
          throw InvalidInput(source, field, "floating and planar joints are not supported");
      }
    }
    entry.origin = origin;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) entry.origin_pose.linear()(r, c) = origin.M(r, c);
      entry.origin_pose.translation()[r] = origin.p[r];
    }
    entry.origin_rotated = entry.origin_pose.linear() != Eigen::Matrix3d::Identity();
    if (entry.joint >= 0) {
      const KDL::Vector axis = kdl_joint.JointAxis();  // KDL's unit axis, so both models agree
      entry.axis = Eigen::Vector3d(axis.x(), axis.y(), axis.z());
      entry.prismatic = kdl_joint.getType() == KDL::Joint::TransAxis;
      for (int k = 0; k < 3 && !entry.prismatic; ++k) {
        if (entry.axis == Eigen::Vector3d::Unit(k)) entry.axis_index = k;
      }
    }
    if (parent >= 0) model.tree_.addSegment(KDL::Segment(link.name, kdl_joint, origin), model.links_[parent].name);
    for (std::size_t i = 0; i < link.collision_array.size(); ++i) {
      const auto& collision = link.collision_array[i];
      const std::string field = "link " + link.name + " collision " + std::to_string(i);
      if (!collision->geometry) throw InvalidInput(source, field, "no geometry");
      if (!bounded(collision->origin)) {
        throw InvalidInput(source, field + " origin", "must be finite and within " + numberText(kMaxExtent) + " m");
      }
      entry.collision.push_back({shapeFromUrdf(*collision->geometry, source, field), toEigen(collision->origin)});
    }
    model.link_index_[link.name] = index;
    model.links_.push_back(std::move(entry));
    model.chains_.push_back(chain);
    return index;
  }

  /// Each link with geometry is adjacent to its nearest ancestor with geometry.
  static void addAdjacentPairs(RobotModel& model) {
    for (int i = 0; i < static_cast<int>(model.links_.size()); ++i) {
      if (model.links_[i].collision.empty()) continue;
      int ancestor = model.links_[i].parent;
      while (ancestor >= 0 && model.links_[ancestor].collision.empty()) ancestor = model.links_[ancestor].parent;
      if (ancestor >= 0) model.allowed_.insert({std::min(i, ancestor), std::max(i, ancestor)});
    }
  }

  static void readSrdf(RobotModel& model, const std::string& srdf, const std::string& source) {
    tinyxml2::XMLDocument document;
    if (document.Parse(srdf.c_str(), srdf.size()) != tinyxml2::XML_SUCCESS) {
      throw InvalidInput(source, "xml",
                         std::string("not well-formed XML (line ") + std::to_string(document.ErrorLineNum()) +
                             "): " + document.ErrorStr());
    }
    const tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
    if (robot == nullptr) throw InvalidInput(source, "robot", "no <robot> element");
    // SRDF's elements; those vgc has no use for (end effectors, virtual joints, sphere
    // approximations, joint properties) are read past. Any other is an error: a URDF given for the
    // SRDF would otherwise load as a robot without groups.
    static const std::set<std::string> kElements = {"group",
                                                    "group_state",
                                                    "disable_collisions",
                                                    "enable_collisions",
                                                    "disable_default_collisions",
                                                    "passive_joint",
                                                    "end_effector",
                                                    "virtual_joint",
                                                    "link_sphere_approximation",
                                                    "joint_property"};
    for (auto* element = robot->FirstChildElement(); element; element = element->NextSiblingElement()) {
      if (!kElements.count(element->Name())) {
        throw InvalidInput(source, element->Name(), std::string("not an SRDF element: <") + element->Name() + ">");
      }
    }
    auto attribute = [&](const tinyxml2::XMLElement* element, const char* key, const std::string& field) {
      const char* value = element->Attribute(key);
      if (value == nullptr) throw InvalidInput(source, field, std::string("missing attribute '") + key + "'");
      return std::string(value);
    };
    auto indexOf = [&](const std::map<std::string, int>& index, const std::string& name, const std::string& field) {
      auto found = index.find(name);
      if (found == index.end()) throw InvalidInput(source, field, "unknown or fixed name '" + name + "'");
      return found->second;
    };
    for (auto* passive = robot->FirstChildElement("passive_joint"); passive;
         passive = passive->NextSiblingElement("passive_joint")) {
      // Not necessarily a joint of this URDF: a name joint states may give, to be ignored (the
      // wheels of a mobile base the model leaves out).
      model.passive_joints_.insert(attribute(passive, "name", "passive_joint"));
    }
    readGroups(model, robot, source, attribute, indexOf);
    std::map<std::string, std::set<std::string>> state_groups;  // each group state's groups
    for (auto* state = robot->FirstChildElement("group_state"); state;
         state = state->NextSiblingElement("group_state")) {
      const std::string name = attribute(state, "name", "group_state");
      const std::string group = attribute(state, "group", "group_state " + name);
      if (!model.groups_.count(group) && !model.groups_without_joints_.count(group)) {
        throw InvalidInput(source, "group_state " + name + " group", "unknown group '" + group + "'");
      }
      // One name may serve several groups (a `home` for the arm and one for the gripper): their
      // values together make the named configuration, and no joint may take two different ones.
      if (!state_groups[name].insert(group).second) {
        throw InvalidInput(source, "group_state " + name,
                           "a second group_state of that name for group '" + group + "'");
      }
      std::vector<std::pair<int, double>>& values = model.named_configurations_[name];
      std::set<int> given;
      for (auto* joint = state->FirstChildElement("joint"); joint; joint = joint->NextSiblingElement("joint")) {
        const std::string field = "group_state " + name + " joint";
        const std::string joint_name = attribute(joint, "name", field);
        const int index = indexOf(model.joint_index_, joint_name, field);
        if (!given.insert(index).second) throw InvalidInput(source, field + " " + joint_name, "given twice");
        const std::string text = attribute(joint, "value", field + " " + joint_name);
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !std::isfinite(value)) {
          throw InvalidInput(source, field + " " + joint_name, "value must be one finite number, got '" + text + "'");
        }
        const Joint& limits = model.joints_[index];
        if (value < limits.lower - 1e-9 || value > limits.upper + 1e-9) {
          throw InvalidInput(source, field + " " + joint_name,
                             "value " + numberText(value) + " is outside the joint limits [" +
                                 numberText(limits.lower) + ", " + numberText(limits.upper) + "]");
        }
        const auto earlier =
            std::find_if(values.begin(), values.end(), [&](const auto& v) { return v.first == index; });
        if (earlier == values.end()) {
          values.emplace_back(index, value);
        } else if (earlier->second != value) {
          throw InvalidInput(source, field + " " + joint_name,
                             "another group_state of that name gives it " + numberText(earlier->second));
        }
      }
    }
    auto pairOf = [&](const tinyxml2::XMLElement* pair, const std::string& kind) {
      const int a = indexOf(model.link_index_, attribute(pair, "link1", kind), kind + " link1");
      const int b = indexOf(model.link_index_, attribute(pair, "link2", kind), kind + " link2");
      return std::pair{std::min(a, b), std::max(a, b)};
    };
    for (auto* pair = robot->FirstChildElement("disable_default_collisions"); pair;
         pair = pair->NextSiblingElement("disable_default_collisions")) {
      const int link = indexOf(model.link_index_, attribute(pair, "link", "disable_default_collisions"),
                               "disable_default_collisions link");
      for (int other = 0; other < static_cast<int>(model.links_.size()); ++other) {
        if (other != link) model.allowed_.insert({std::min(link, other), std::max(link, other)});
      }
    }
    // As MoveIt builds its matrix: defaults, then enabled pairs (checked again, even adjacent
    // links, which vgc allows by itself), then disabled pairs last.
    for (auto* pair = robot->FirstChildElement("enable_collisions"); pair;
         pair = pair->NextSiblingElement("enable_collisions")) {
      model.allowed_.erase(pairOf(pair, "enable_collisions"));
    }
    for (auto* pair = robot->FirstChildElement("disable_collisions"); pair;
         pair = pair->NextSiblingElement("disable_collisions")) {
      model.allowed_.insert(pairOf(pair, "disable_collisions"));
    }
  }

  /// The SRDF's groups: a group's joints are those it lists, those of its chains (base_link down to
  /// tip_link), the parent joints of its links and its subgroups' joints, each once, in the order
  /// listed, fixed ones left out. A group left with no joint to move is kept by name only.
  template <typename Attribute, typename IndexOf>
  static void readGroups(RobotModel& model, const tinyxml2::XMLElement* robot, const std::string& source,
                         const Attribute& attribute, const IndexOf& indexOf) {
    std::map<std::string, const tinyxml2::XMLElement*> elements;
    for (auto* group = robot->FirstChildElement("group"); group; group = group->NextSiblingElement("group")) {
      const std::string name = attribute(group, "name", "group");
      if (!elements.emplace(name, group).second) {
        throw InvalidInput(source, "group " + name, "a second group of that name");
      }
      // Subgroups are read recursively: as many groups as links bounds the depth (and the stack).
      if (elements.size() > static_cast<std::size_t>(RobotModel::kMaxLinks)) {
        throw InvalidInput(source, "group", "more than " + std::to_string(RobotModel::kMaxLinks) + " groups");
      }
    }
    std::map<std::string, std::vector<int>> resolved;
    std::set<std::string> resolving;  // the groups being read, to refuse a group that contains itself
    auto add = [](std::vector<int>& joints, int joint) {
      if (std::find(joints.begin(), joints.end(), joint) == joints.end()) joints.push_back(joint);
    };
    std::function<const std::vector<int>&(const std::string&, const std::string&)> read =
        [&](const std::string& name, const std::string& field) -> const std::vector<int>& {
      if (auto done = resolved.find(name); done != resolved.end()) return done->second;
      const auto element = elements.find(name);
      if (element == elements.end()) throw InvalidInput(source, field, "unknown group '" + name + "'");
      if (!resolving.insert(name).second) throw InvalidInput(source, field, "group '" + name + "' contains itself");
      std::vector<int> joints;
      for (auto* child = element->second->FirstChildElement(); child; child = child->NextSiblingElement()) {
        const std::string kind = child->Name();
        const std::string where = "group " + name + " " + kind;
        if (kind == "joint") {
          const std::string joint_name = attribute(child, "name", where);
          if (!model.fixed_joints_.count(joint_name)) add(joints, indexOf(model.joint_index_, joint_name, where));
        } else if (kind == "link") {
          const int link = indexOf(model.link_index_, attribute(child, "name", where), where);
          if (model.links_[link].joint >= 0) add(joints, model.links_[link].joint);
        } else if (kind == "chain") {
          const int base = indexOf(model.link_index_, attribute(child, "base_link", where), where + " base_link");
          const int tip = indexOf(model.link_index_, attribute(child, "tip_link", where), where + " tip_link");
          int ancestor = model.links_[tip].parent;
          while (ancestor >= 0 && ancestor != base) ancestor = model.links_[ancestor].parent;
          if (ancestor != base) {
            throw InvalidInput(
                source, where,
                "tip_link '" + model.links_[tip].name + "' is not below base_link '" + model.links_[base].name + "'");
          }
          const auto& base_chain = model.chains_[base];
          for (int joint : model.chains_[tip]) {
            if (std::find(base_chain.begin(), base_chain.end(), joint) == base_chain.end()) add(joints, joint);
          }
        } else if (kind == "group") {
          for (int joint : read(attribute(child, "name", where), where)) add(joints, joint);
        } else {
          throw InvalidInput(source, where, "a group holds joints, links, chains and groups, not <" + kind + ">");
        }
      }
      resolving.erase(name);
      return resolved[name] = joints;
    };
    for (const auto& [name, element] : elements) {
      const std::vector<int>& joints = read(name, "group " + name);
      if (joints.empty()) {
        model.groups_without_joints_.insert(name);
      } else {
        model.groups_[name] = joints;
      }
    }
  }
};

RobotModel RobotModel::fromUrdf(const std::string& urdf, const std::string& srdf, const std::string& source) {
  return RobotModelReader::read(urdf, srdf, source, source + " (srdf)");
}

RobotModel RobotModel::fromFiles(const std::string& urdf_path, const std::string& srdf_path) {
  const std::string urdf = readFile(urdf_path, "urdf");
  const std::string srdf = srdf_path.empty() ? std::string() : readFile(srdf_path, "srdf");
  // An empty text means no SRDF to the reader: a file given empty is a mistake, not "none".
  if (!srdf_path.empty() && srdf.empty()) throw InvalidInput(srdf_path, "srdf", "the file is empty");
  return RobotModelReader::read(urdf, srdf, urdf_path, srdf_path);
}

int RobotModel::linkIndex(const std::string& name, const std::string& field) const {
  auto found = link_index_.find(name);
  if (found == link_index_.end()) throw InvalidInput(name_, field, "unknown link '" + name + "'");
  return found->second;
}

int RobotModel::jointIndex(const std::string& name, const std::string& field) const {
  auto found = joint_index_.find(name);
  if (found == joint_index_.end()) throw InvalidInput(name_, field, "unknown or fixed joint '" + name + "'");
  return found->second;
}

bool RobotModel::knowsJoint(const std::string& name) const {
  return joint_index_.count(name) || fixed_joints_.count(name) || passive_joints_.count(name);
}

std::vector<std::string> RobotModel::groupNames() const {
  std::vector<std::string> names;
  for (const auto& [name, joints] : groups_) names.push_back(name);
  return names;
}

std::vector<std::string> RobotModel::groupsWithoutJoints() const {
  return {groups_without_joints_.begin(), groups_without_joints_.end()};
}

const std::vector<int>& RobotModel::group(const std::string& name) const {
  auto found = groups_.find(name);
  if (found == groups_.end()) {
    throw InvalidInput(name_, "group",
                       groups_without_joints_.count(name) ? "planning group '" + name + "' has no joint to move"
                                                          : "unknown planning group '" + name + "'");
  }
  return found->second;
}

std::vector<std::string> RobotModel::namedConfigurationNames() const {
  std::vector<std::string> names;
  for (const auto& [name, values] : named_configurations_) names.push_back(name);
  return names;
}

Eigen::VectorXd RobotModel::namedConfiguration(const std::string& name) const {
  auto found = named_configurations_.find(name);
  if (found == named_configurations_.end()) {
    throw InvalidInput(name_, "configuration", "unknown named configuration '" + name + "'");
  }
  Eigen::VectorXd q = defaultConfiguration();
  for (const auto& [joint, value] : found->second) q[joint] = value;
  return q;
}

Eigen::VectorXd RobotModel::defaultConfiguration() const {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(dof());
  return q.cwiseMax(lowerLimits()).cwiseMin(upperLimits());
}

Eigen::VectorXd RobotModel::lowerLimits() const {
  Eigen::VectorXd limits(dof());
  for (int i = 0; i < dof(); ++i) limits[i] = joints_[i].lower;
  return limits;
}

Eigen::VectorXd RobotModel::upperLimits() const {
  Eigen::VectorXd limits(dof());
  for (int i = 0; i < dof(); ++i) limits[i] = joints_[i].upper;
  return limits;
}

bool RobotModel::withinLimits(const Eigen::VectorXd& q, double tolerance) const {
  if (q.size() != dof()) {
    throw InvalidInput("withinLimits", "q",
                       "expected " + std::to_string(dof()) + " joint values, got " + std::to_string(q.size()));
  }
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(q[i]) || !(q[i] >= joints_[i].lower - tolerance && q[i] <= joints_[i].upper + tolerance)) {
      return false;
    }
  }
  return true;
}

void RobotModel::checkConfiguration(const Eigen::VectorXd& q, std::string_view function,
                                    std::string_view argument) const {
  if (q.size() != dof()) {
    throw InvalidInput(std::string(function), std::string(argument),
                       "expected " + std::to_string(dof()) + " joint values, got " + std::to_string(q.size()));
  }
  for (int i = 0; i < dof(); ++i) {
    if (std::isfinite(q[i]) && std::abs(q[i]) <= kMaxExtent) continue;
    const std::string problem = std::isfinite(q[i])
                                    ? "value " + numberText(q[i]) + " is beyond +-" + numberText(kMaxExtent)
                                    : std::string("value is not finite");
    throw InvalidInput(std::string(function), std::string(argument) + "." + joints_[i].name, problem);
  }
}

void RobotModel::checkConfigurations(const Eigen::MatrixXd& trajectory, std::string_view function,
                                     std::string_view argument) const {
  if (trajectory.cols() != dof()) {
    throw InvalidInput(std::string(function), std::string(argument),
                       "expected a waypoints x " + std::to_string(dof()) + " array, got " +
                           std::to_string(trajectory.rows()) + " x " + std::to_string(trajectory.cols()));
  }
  for (Eigen::Index row = 0; row < trajectory.rows(); ++row) {
    checkConfiguration(trajectory.row(row).transpose(), function,
                       std::string(argument) + "[" + std::to_string(row) + "]");
  }
}

void RobotModel::checkLink(int link, const std::string& source, const std::string& field) const {
  if (link < 0 || link >= static_cast<int>(links_.size())) {
    throw InvalidInput(source, field,
                       "index " + std::to_string(link) + " out of range [0, " + std::to_string(links_.size()) + ")");
  }
}

const std::vector<int>& RobotModel::chain(int link) const {
  checkLink(link, "chain");
  return chains_[link];
}

void RobotModel::checkJoints(const std::vector<int>& joints, const std::string& source) const {
  if (joints.empty()) throw InvalidInput(source, "joints", "no joints to move");
  std::set<int> seen;
  for (int joint : joints) {
    if (joint < 0 || joint >= dof())
      throw InvalidInput(source, "joints", "index " + std::to_string(joint) + " out of range");
    if (!seen.insert(joint).second) throw InvalidInput(source, "joints", "joint " + std::to_string(joint) + " twice");
  }
}

bool RobotModel::isCollisionAllowed(int link_a, int link_b) const {
  checkLink(link_a, "isCollisionAllowed", "link_a");
  checkLink(link_b, "isCollisionAllowed", "link_b");
  return link_a == link_b || allowed_.count({std::min(link_a, link_b), std::max(link_a, link_b)}) > 0;
}

}  // namespace vgc
