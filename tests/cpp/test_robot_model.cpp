#include <gtest/gtest.h>

#include "support.hpp"
#include "vgc/errors.hpp"

using namespace vgc;

namespace {

std::string twoLinkUrdf(const std::string& joint_extra, const std::string& link_extra = "") {
  return R"(<robot name="r"><link name="a"/><link name="b">)" + link_extra +
         R"(</link><joint name="j" type="revolute"><parent link="a"/><child link="b"/>)" + joint_extra +
         R"(<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
}

/// Loading `urdf` and `srdf` raises InvalidInput from `source` on a field holding `field_part`.
void expectRejected(const std::string& urdf, const std::string& srdf, const std::string& source,
                    const std::string& field_part) {
  try {
    RobotModel::fromUrdf(urdf, srdf, "test.urdf");
    FAIL() << "accepted: " << urdf << srdf;
  } catch (const InvalidInput& error) {
    EXPECT_EQ(error.source(), source);
    EXPECT_NE(error.field().find(field_part), std::string::npos) << error.what();
  }
}

void expectInvalid(const std::string& urdf, const std::string& field_part) {
  expectRejected(urdf, "", "test.urdf", field_part);
}

}  // namespace

TEST(RobotModel, FetchJointsGroupsAndNamedConfigurations) {
  const auto robot = test::fetch();
  EXPECT_EQ(robot->dof(), 8);
  EXPECT_EQ(robot->group("arm").size(), 7u);
  EXPECT_EQ(robot->group("arm_with_torso").size(), 8u);
  EXPECT_EQ(robot->joints()[robot->jointIndex("torso_lift_joint")].type, JointType::Prismatic);
  for (const char* roll : {"upperarm_roll_joint", "forearm_roll_joint", "wrist_roll_joint"}) {
    // MotionBenchMaker's Fetch bounds the rolls (the physical robot's turn without end).
    const Joint& joint = robot->joints()[robot->jointIndex(roll)];
    EXPECT_EQ(joint.type, JointType::Revolute) << roll;
    EXPECT_EQ(joint.lower, -3.14159) << roll;
    EXPECT_EQ(joint.upper, 3.14159) << roll;
  }
  EXPECT_NO_THROW(robot->linkIndex("gripper_link"));
  const Eigen::VectorXd tuck = robot->namedConfiguration("tuck");
  EXPECT_DOUBLE_EQ(tuck[robot->jointIndex("torso_lift_joint")], 0.1);
  EXPECT_DOUBLE_EQ(tuck[robot->jointIndex("elbow_flex_joint")], 1.72);
  EXPECT_TRUE(robot->withinLimits(tuck));
  EXPECT_TRUE(robot->knowsJoint("l_wheel_joint"));   // passive joint of the SRDF
  EXPECT_TRUE(robot->knowsJoint("head_pan_joint"));  // fixed in this model
  EXPECT_FALSE(robot->knowsJoint("no_such_joint"));
}

TEST(RobotModel, AdjacentLinksAreAllowed) {
  const auto robot = test::fetch();
  EXPECT_TRUE(robot->isCollisionAllowed(robot->linkIndex("wrist_roll_link"), robot->linkIndex("gripper_link")));
  EXPECT_TRUE(robot->isCollisionAllowed(robot->linkIndex("shoulder_pan_link"), robot->linkIndex("torso_lift_link")));
}

TEST(RobotModel, EveryMeshLinkHasPrimitives) {
  const auto robot = test::fetch();
  for (const char* name : {"base_link", "torso_lift_link", "shoulder_pan_link", "shoulder_lift_link",
                           "upperarm_roll_link", "elbow_flex_link", "forearm_roll_link", "wrist_flex_link",
                           "wrist_roll_link", "gripper_link", "l_gripper_finger_link", "r_gripper_finger_link"}) {
    EXPECT_FALSE(robot->links()[robot->linkIndex(name)].collision.empty()) << name;
  }
}

TEST(RobotModel, BadUrdfNamesTheField) {
  expectInvalid("<robot name='r'><link name='a'>", "xml");
  expectInvalid(
      "<robot name='r'><link name='a'/><joint name='j' type='fixed'><parent link='a'/><child "
      "link='zz'/></joint></robot>",
      "joint j child");
  expectInvalid(twoLinkUrdf("<axis xyz='0 0 0'/>"), "joint j axis");
  expectInvalid(twoLinkUrdf("", "<collision><geometry><mesh filename='x.stl'/></geometry></collision>"),
                "link b collision 0");
  expectInvalid(twoLinkUrdf("", "<collision><geometry><sphere radius='-1'/></geometry></collision>"),
                "link b collision 0");
  expectInvalid(
      "<robot name='r'><link name='a'/><link name='b'/>"
      "<joint name='j1' type='fixed'><parent link='a'/><child link='b'/></joint>"
      "<joint name='j2' type='fixed'><parent link='b'/><child link='a'/></joint></robot>",
      "link");
}

TEST(RobotModel, UrdfWithoutSrdfGetsOneGroupOfAllJoints) {
  const RobotModel robot = RobotModel::fromUrdf(twoLinkUrdf("<axis xyz='0 0 1'/>"));
  EXPECT_EQ(robot.group("all").size(), 1u);
  EXPECT_THROW(robot.group("arm"), InvalidInput);
  const auto rejected = [&](const Eigen::VectorXd& q) {
    try {
      robot.checkConfiguration(q, "f", "q");
    } catch (const InvalidInput& error) {
      return error.source() + " " + error.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(rejected(Eigen::VectorXd::Constant(1, NAN)), "f q.j");  // the function, the argument, the joint
  EXPECT_EQ(rejected(Eigen::VectorXd::Constant(1, 2e4)), "f q.j");
  EXPECT_EQ(rejected(Eigen::VectorXd::Zero(2)), "f q");
  EXPECT_EQ(rejected(Eigen::VectorXd::Zero(1)), "accepted");
}

TEST(RobotModel, HostileInputRaisesInsteadOfCrashing) {
  const auto robot = test::fetch();
  EXPECT_THROW(robot->chain(1000000), InvalidInput);                   // read past the end (segfault)
  EXPECT_THROW(robot->withinLimits(Eigen::VectorXd()), InvalidInput);  // read an empty vector (segfault)
  EXPECT_FALSE(robot->withinLimits(Eigen::VectorXd::Constant(robot->dof(), NAN)));
  EXPECT_FALSE(robot->withinLimits(Eigen::VectorXd::Constant(robot->dof(), INFINITY)));
  EXPECT_FALSE(test::fetchWithTurningRolls()->withinLimits(Eigen::VectorXd::Constant(robot->dof(), INFINITY)));
  EXPECT_THROW(robot->isCollisionAllowed(-1, 0), InvalidInput);
  EXPECT_THROW(robot->checkConfiguration(Eigen::VectorXd::Constant(robot->dof(), 1e300), "f"), InvalidInput);
  // A chain of links deeper than the stack allowed (addLink recursed) and quadratic cycle checks.
  std::string chain = "<robot name='c'>";
  for (int i = 0; i <= RobotModel::kMaxLinks; ++i) chain += "<link name='l" + std::to_string(i) + "'/>";
  for (int i = 0; i < RobotModel::kMaxLinks; ++i) {
    chain += "<joint name='j" + std::to_string(i) + "' type='fixed'><parent link='l" + std::to_string(i) +
             "'/><child link='l" + std::to_string(i + 1) + "'/></joint>";
  }
  expectInvalid(chain + "</robot>", "link");
  // urdfdom leaves out a collision element it cannot read, reporting it only on the console.
  expectInvalid(twoLinkUrdf("",
                            "<collision><origin rpy='0 inf 0'/><geometry><sphere radius='1'/></geometry>"
                            "</collision>"),
                "link b");
  expectInvalid(twoLinkUrdf("<origin xyz='1e300 0 0'/>"), "joint j origin");
}

namespace {

/// base -a- l1 -b- l2 -c- l3, and a tool fixed to l3; every link a small sphere.
std::string chainUrdf() {
  std::string urdf = "<robot name='chain'>";
  for (const char* link : {"base", "l1", "l2", "l3", "tool"}) {
    urdf += std::string("<link name='") + link +
            "'><collision><geometry><sphere radius='0.01'/></geometry></collision></link>";
  }
  const char* joints[][3] = {{"a", "base", "l1"}, {"b", "l1", "l2"}, {"c", "l2", "l3"}};
  for (const auto& [name, parent, child] : joints) {
    urdf +=
        std::string("<joint name='") + name + "' type='revolute'><parent link='" + parent + "'/><child link='" + child +
        "'/><origin xyz='0 0 0.1'/><axis xyz='0 1 0'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>";
  }
  return urdf + "<joint name='f' type='fixed'><parent link='l3'/><child link='tool'/></joint></robot>";
}

std::string srdf(const std::string& body) { return "<robot name='chain'>" + body + "</robot>"; }

RobotModel chainWithSrdf(const std::string& body) { return RobotModel::fromUrdf(chainUrdf(), srdf(body), "test.urdf"); }

void expectSrdfInvalid(const std::string& body, const std::string& field_part) {
  expectRejected(chainUrdf(), srdf(body), "test.urdf (srdf)", field_part);
}

}  // namespace

TEST(RobotModel, SrdfGroupsAndPairsAreReadAsMoveItReadsThem) {
  const RobotModel robot = chainWithSrdf(
      "<group name='nested'><group name='middle'/><joint name='c'/></group>"  // a subgroup defined later
      "<group name='middle'><link name='l2'/></group>"                        // a link brings its parent joint
      "<group name='whole'><chain base_link='base' tip_link='l3'/></group>"
      "<group name='tool'><link name='tool'/><joint name='f'/></group>"  // fixed joints only
      "<disable_default_collisions link='l3'/>"
      "<enable_collisions link1='l1' link2='l3'/>"
      "<enable_collisions link1='l1' link2='l2'/>"  // adjacent, checked all the same
      "<enable_collisions link1='base' link2='l2'/><disable_collisions link1='base' link2='l2'/>"  // disabled last
      "<group_state name='home' group='middle'><joint name='b' value='0.5'/></group_state>"
      "<group_state name='home' group='whole'><joint name='a' value='0.25'/><joint name='b' value='0.5'/></group_state>"
      "<end_effector name='hand' parent_link='l3' group='tool'/>"
      "<joint_property joint_name='a' property_name='angular_distance_weight' value='0.5'/>");
  const auto joint = [&](const char* name) { return robot.jointIndex(name); };
  EXPECT_EQ(robot.group("middle"), (std::vector<int>{joint("b")}));
  EXPECT_EQ(robot.group("nested"), (std::vector<int>{joint("b"), joint("c")}));
  EXPECT_EQ(robot.group("whole"), (std::vector<int>{joint("a"), joint("b"), joint("c")}));
  EXPECT_EQ(robot.groupsWithoutJoints(), (std::vector<std::string>{"tool"}));
  try {
    robot.group("tool");
    FAIL() << "a group without joints to move";
  } catch (const InvalidInput& error) {
    EXPECT_NE(std::string(error.what()).find("no joint to move"), std::string::npos) << error.what();
  }
  const auto link = [&](const char* name) { return robot.linkIndex(name); };
  EXPECT_TRUE(robot.isCollisionAllowed(link("base"), link("l3")));  // by default
  EXPECT_TRUE(robot.isCollisionAllowed(link("l3"), link("tool")));
  EXPECT_FALSE(robot.isCollisionAllowed(link("l1"), link("l3")));  // enabled again
  EXPECT_FALSE(robot.isCollisionAllowed(link("l1"), link("l2")));
  EXPECT_TRUE(robot.isCollisionAllowed(link("base"), link("l1")));  // adjacent
  EXPECT_TRUE(robot.isCollisionAllowed(link("base"), link("l2")));
  EXPECT_FALSE(robot.isCollisionAllowed(link("l2"), link("tool")));
  // One name for two groups: their values together.
  const Eigen::VectorXd home = robot.namedConfiguration("home");
  EXPECT_EQ(home[joint("a")], 0.25);
  EXPECT_EQ(home[joint("b")], 0.5);
  EXPECT_EQ(home[joint("c")], 0.0);
}

TEST(RobotModel, SrdfThatWouldBeMisreadNamesTheField) {
  expectSrdfInvalid("<group name='g'><chain base_link='l3' tip_link='base'/></group>", "group g chain");
  expectSrdfInvalid("<group name='g'><joint name='a'/></group><group name='g'><joint name='b'/></group>", "group g");
  expectSrdfInvalid("<group name='g'><group name='h'/></group><group name='h'><group name='g'/></group>", "group");
  expectSrdfInvalid("<group name='g'><group name='nope'/></group>", "group g group");
  expectSrdfInvalid("<group name='g'><subgroup name='a'/></group>", "group g subgroup");
  expectSrdfInvalid("<link name='base'/>", "link");  // a URDF given for the SRDF
  const std::string group = "<group name='g'><joint name='a'/><joint name='b'/></group>";
  expectSrdfInvalid(group + "<group_state name='s' group='g'><joint name='a' value='0.5 0.6'/></group_state>",
                    "group_state s joint a");
  expectSrdfInvalid(group +
                        "<group_state name='s' group='g'><joint name='a' value='0.5'/>"
                        "<joint name='a' value='0.6'/></group_state>",
                    "group_state s joint a");
  expectSrdfInvalid(group +
                        "<group_state name='s' group='g'><joint name='a' value='0'/></group_state>"
                        "<group_state name='s' group='g'><joint name='b' value='0'/></group_state>",
                    "group_state s");
  expectSrdfInvalid(group + "<group_state name='s' group='arm'><joint name='a' value='0'/></group_state>",
                    "group_state s group");
  expectSrdfInvalid(group +
                        "<group name='h'><joint name='b'/></group>"
                        "<group_state name='s' group='g'><joint name='b' value='0.1'/></group_state>"
                        "<group_state name='s' group='h'><joint name='b' value='0.2'/></group_state>",
                    "group_state s joint b");
  std::string many;
  for (int i = 0; i <= RobotModel::kMaxLinks; ++i)
    many += "<group name='g" + std::to_string(i) + "'><joint name='a'/></group>";
  expectSrdfInvalid(many, "group");
  expectSrdfInvalid("<enable_collisions link1='l1' link2='nope'/>", "enable_collisions link2");
  expectInvalid(twoLinkUrdf("<axis xyz='0 0 1'/><mimic joint='j'/>"), "joint j mimic");
}
