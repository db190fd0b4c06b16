#include <gtest/gtest.h>

#include "../../cpp/src/trajopt_nlp.hpp"
#include "support.hpp"
#include "vgc/errors.hpp"
#include "vgc/trajectory_check.hpp"
#include "vgc/trajopt.hpp"

using namespace vgc;

namespace {

/// A table with a can on it.
std::vector<WorldObject> tableScene() {
  WorldObject table{"table", Shape::box(0.8, 1.2, 0.7), Eigen::Isometry3d::Identity()};
  table.pose.translation() = Eigen::Vector3d(1.0, 0.0, 0.35);
  WorldObject can{"can", Shape::cylinder(0.04, 0.15), Eigen::Isometry3d::Identity()};
  can.pose.translation() = Eigen::Vector3d(0.75, 0.2, 0.775);
  return {table, can};
}

/// Boxes only: penetration depths are exact (separating axes), so the penalty is differentiable.
std::vector<WorldObject> boxScene() {
  WorldObject table{"table", Shape::box(0.8, 1.2, 0.7), Eigen::Isometry3d::Identity()};
  table.pose.translation() = Eigen::Vector3d(1.0, 0.0, 0.35);
  WorldObject block{"block", Shape::box(0.1, 0.3, 0.2), Eigen::Isometry3d::Identity()};
  block.pose.translation() = Eigen::Vector3d(0.75, 0.2, 0.8);
  return {table, block};
}

}  // namespace

TEST(TrajectoryCost, SumsSquaredDifferences) {
  Eigen::MatrixXd q(4, 1);
  q << 0.0, 1.0, 3.0, 6.0;  // velocity 1 2 3, acceleration 1 1, jerk 0
  EXPECT_DOUBLE_EQ(trajectoryCost(q), 1 + 4 + 9 + 1 + 1 + 0);
  CostWeights weights;
  weights.velocity = 0.0;
  EXPECT_DOUBLE_EQ(trajectoryCost(q, weights), 2.0);
}

TEST(TrajOptNlp, DerivativesMatchFiniteDifferences) {
  const auto robot = test::fetch();
  const CollisionModel model(robot, boxScene());
  const auto& joints = robot->group("arm_with_torso");
  const int n = 6, m = static_cast<int>(joints.size());
  Eigen::VectorXd start = robot->namedConfiguration("ready");
  Eigen::Isometry3d target = linkPose(*robot, start, robot->linkIndex("gripper_link"));
  target.translation() += Eigen::Vector3d(0.05, 0.1, -0.05);
  const TrajOptGoal goal = TrajOptGoal::poseGoal(robot->linkIndex("gripper_link"), target);
  TrajOptOptions options;
  options.activation_margin = 0.3;  // penalise many pairs, so the test sees them
  options.safety_distance = 0.1;
  detail::Problem problem{model, joints, start, goal, options, n, m, detail::costMatrix(n, options.weights), {}};
  std::vector<detail::Sample> samples;
  for (int k = 1; k < n; ++k) samples.push_back({k, k, 0.0});
  for (int k = 0; k + 1 < n; ++k) samples.push_back({k, k + 1, 0.5});
  // A perturbed trajectory that comes within d_safe of obstacles without penetrating them: the
  // penalty is differentiable there (in penetration the depth's derivative is the contact normal's).
  std::mt19937_64 generator(3);
  std::normal_distribution<double> noise(0.0, 0.2);
  Eigen::MatrixXd initial(n, m);
  for (bool separated = false; !separated;) {
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < m; ++j) initial(k, j) = start[joints[j]] + (k > 0 ? noise(generator) : 0.0);
    }
    separated = true;
    for (const auto& sample : samples)
      separated &= model.minimumDistance(problem.configuration(initial, sample), 1.0) > 1e-3;
  }
  Ipopt::SmartPtr<detail::TrajOptNlp> nlp = new detail::TrajOptNlp(problem, samples, initial, 1e3);
  Ipopt::Index nx, ng, nnz_jac, nnz_h;
  Ipopt::TNLP::IndexStyleEnum style;
  nlp->get_nlp_info(nx, ng, nnz_jac, nnz_h, style);
  std::vector<double> x(nx), gradient(nx), g(ng), g_plus(ng), g_minus(ng), jac(nnz_jac);
  std::vector<Ipopt::Index> rows(nnz_jac), cols(nnz_jac);
  nlp->get_starting_point(nx, true, x.data(), false, nullptr, nullptr, ng, false, nullptr);
  nlp->eval_grad_f(nx, x.data(), true, gradient.data());
  nlp->eval_jac_g(nx, x.data(), true, ng, nnz_jac, rows.data(), cols.data(), nullptr);
  nlp->eval_jac_g(nx, x.data(), false, ng, nnz_jac, nullptr, nullptr, jac.data());
  Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(ng, nx);
  for (Ipopt::Index i = 0; i < nnz_jac; ++i) analytic(rows[i], cols[i]) += jac[i];
  const double h = 1e-6;
  int penalised = 0;
  for (Ipopt::Index i = 0; i < nx; ++i) {
    std::vector<double> plus = x, minus = x;
    plus[i] += h;
    minus[i] -= h;
    double f_plus, f_minus;
    nlp->eval_f(nx, plus.data(), true, f_plus);
    nlp->eval_f(nx, minus.data(), true, f_minus);
    EXPECT_NEAR(gradient[i], (f_plus - f_minus) / (2 * h), 1e-3 * std::max(1.0, std::abs(gradient[i]))) << "x " << i;
    nlp->eval_g(nx, plus.data(), true, ng, g_plus.data());
    nlp->eval_g(nx, minus.data(), true, ng, g_minus.data());
    for (Ipopt::Index r = 0; r < ng; ++r) {
      EXPECT_NEAR(analytic(r, i), (g_plus[r] - g_minus[r]) / (2 * h), 1e-5) << "row " << r << " x " << i;
    }
  }
  double f;
  nlp->eval_f(nx, x.data(), true, f);
  penalised = f > (initial.transpose() * problem.cost_matrix * initial).trace() + 1e-9;
  EXPECT_TRUE(penalised) << "the test trajectory should violate d_safe somewhere";
}

TEST(TrajOptNlp, HessianIsTheCostsExactlyAwayFromObstacles) {
  const auto robot = test::fetch();
  const CollisionModel model(robot, {});
  const auto& joints = robot->group("arm");
  const int n = 7, m = static_cast<int>(joints.size());
  const Eigen::VectorXd start = robot->namedConfiguration("ready");
  const TrajOptGoal goal = TrajOptGoal::jointGoal(test::groupOf(start, joints));
  TrajOptOptions options;
  detail::Problem problem{model, joints, start, goal, options, n, m, detail::costMatrix(n, options.weights), {}};
  const std::vector<detail::Sample> samples;  // no collision terms: the Hessian is the cost's
  Eigen::MatrixXd initial = test::groupOf(start, joints).transpose().replicate(n, 1);
  Ipopt::SmartPtr<detail::TrajOptNlp> nlp = new detail::TrajOptNlp(problem, samples, initial, 1.0);
  Ipopt::Index nx, ng, nnz_jac, nnz_h;
  Ipopt::TNLP::IndexStyleEnum style;
  nlp->get_nlp_info(nx, ng, nnz_jac, nnz_h, style);
  std::vector<double> x(nx), values(nnz_h);
  std::vector<Ipopt::Index> rows(nnz_h), cols(nnz_h);
  nlp->get_starting_point(nx, true, x.data(), false, nullptr, nullptr, ng, false, nullptr);
  nlp->eval_h(nx, x.data(), true, 1.0, ng, nullptr, false, nnz_h, rows.data(), cols.data(), nullptr);
  nlp->eval_h(nx, x.data(), true, 1.0, ng, nullptr, false, nnz_h, nullptr, nullptr, values.data());
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(nx, nx);
  for (Ipopt::Index i = 0; i < nnz_h; ++i) {
    hessian(rows[i], cols[i]) += values[i];
    if (rows[i] != cols[i]) hessian(cols[i], rows[i]) += values[i];
  }
  const double h = 1e-5;
  std::vector<double> g_plus(nx), g_minus(nx);
  for (Ipopt::Index i = 0; i < nx; ++i) {
    std::vector<double> plus = x, minus = x;
    plus[i] += h;
    minus[i] -= h;
    nlp->eval_grad_f(nx, plus.data(), true, g_plus.data());
    nlp->eval_grad_f(nx, minus.data(), true, g_minus.data());
    for (Ipopt::Index r = 0; r < nx; ++r) EXPECT_NEAR(hessian(r, i), (g_plus[r] - g_minus[r]) / (2 * h), 1e-6);
  }
}

TEST(TrajOpt, FreeSpaceJointGoalGivesTheStraightLine) {
  const auto robot = test::fetch();
  const CollisionModel model(robot, {});
  const auto& joints = robot->group("arm_with_torso");
  const Eigen::VectorXd start = robot->namedConfiguration("ready");
  Eigen::VectorXd goal = test::groupOf(start, joints);
  goal[1] += 0.4;  // pan
  goal[3] += 0.3;  // upper arm roll
  const int n = 12;
  const TrajOptResult result =
      solveTrajOpt(model, joints, start, TrajOptGoal::jointGoal(goal), Eigen::MatrixXd(), 1e-4, n);
  ASSERT_TRUE(result.success) << result.message;
  // Uniform steps along the line minimise the sum of squared steps and have no acceleration or jerk.
  const double straight = (goal - test::groupOf(start, joints)).squaredNorm() / (n - 1);
  EXPECT_NEAR(result.cost, straight, 1e-6);
  EXPECT_LT((result.trajectory.bottomRows(1).transpose() - goal).norm(), 1e-9);
}

TEST(TrajOpt, PoseGoalIsReachedAroundATable) {
  const auto robot = test::fetch();
  const CollisionModel model(robot, tableScene());
  const auto& joints = robot->group("arm_with_torso");
  const int gripper = robot->linkIndex("gripper_link");
  const Eigen::VectorXd start = robot->namedConfiguration("ready");
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = Eigen::Vector3d(0.7, -0.15, 0.85);  // above the table, gripper level
  TrajOptOptions options;
  const TrajOptResult result =
      solveTrajOpt(model, joints, start, TrajOptGoal::poseGoal(gripper, target), Eigen::MatrixXd(), 1e-3, 20, options);
  ASSERT_TRUE(result.success) << result.message << " " << result.status;
  EXPECT_LE(result.goal_position_error, options.position_tolerance * std::sqrt(3.0) + 1e-3);
  EXPECT_LE(result.goal_orientation_error, options.orientation_tolerance * std::sqrt(3.0) + 1e-3);
  EXPECT_TRUE(result.dense_check_passed);
}

TEST(TrajOpt, ImpossibleProblemFailsWithAReason) {
  // One prismatic joint cannot get past a wall: any answer must be a failure.
  auto robot = test::slider();
  WorldObject wall{"wall", Shape::box(0.02, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  const CollisionModel model(robot, {wall});
  const TrajOptResult result =
      solveTrajOpt(model, {0}, Eigen::VectorXd::Constant(1, -1.0),
                   TrajOptGoal::jointGoal(Eigen::VectorXd::Constant(1, 1.0)), Eigen::MatrixXd(), 1e-3, 10);
  EXPECT_FALSE(result.success);
  EXPECT_FALSE(result.message.empty());
  EXPECT_GT(result.constraint_violation, 1e-3);
}

TEST(TrajOpt, RejectsBadInput) {
  const CollisionModel model(test::slider(), {});
  const auto goal = TrajOptGoal::jointGoal(Eigen::VectorXd::Constant(1, 1.0));
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(solveTrajOpt(model, {0}, start, goal, Eigen::MatrixXd(), 1e-3, 2), InvalidInput);
  EXPECT_THROW(solveTrajOpt(model, {0}, start, goal, Eigen::MatrixXd(), -1.0, 10), InvalidInput);
  EXPECT_THROW(solveTrajOpt(model, {0}, start, TrajOptGoal::jointGoal(Eigen::VectorXd::Constant(1, 5.0)),
                            Eigen::MatrixXd(), 1e-3, 10),
               InvalidInput);
  EXPECT_THROW(solveTrajOpt(model, {0}, start, goal, Eigen::MatrixXd::Zero(3, 1), 1e-3, 10), InvalidInput);
}
