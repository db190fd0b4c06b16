#include <gtest/gtest.h>

#include <optional>

#include "../../cpp/src/trajopt_sqp.hpp"
#include "support.hpp"
#include "vgc/errors.hpp"
#include "vgc/inverse_kinematics.hpp"
#include "vgc/kinematics.hpp"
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

namespace {

/// A short trajectory near the table and block (every sample at least 1 mm clear, so signed
/// distances are differentiable), with a pose goal beside the gripper's start pose.
struct NearObstacles {
  std::shared_ptr<const RobotModel> robot = test::fetch();
  CollisionModel model{robot, boxScene()};
  std::vector<int> joints = robot->group("arm_with_torso");
  int n = 6, m = static_cast<int>(joints.size());
  Eigen::VectorXd start = robot->namedConfiguration("ready");
  TrajOptGoal goal;
  TrajOptOptions options;
  std::vector<detail::Sample> samples;
  Eigen::MatrixXd q;

  NearObstacles() {
    Eigen::Isometry3d target = linkPose(*robot, start, robot->linkIndex("gripper_link"));
    target.translation() += Eigen::Vector3d(0.05, 0.1, -0.05);
    goal = TrajOptGoal::poseGoal(robot->linkIndex("gripper_link"), target);
    options.activation_margin = 0.3;  // linearise many pairs, so the test sees them
    options.safety_distance = 0.1;
    for (int k = 1; k < n; ++k) samples.push_back({k, k, 0.0});
    for (int k = 0; k + 1 < n; ++k) samples.push_back({k, k + 1, 0.5});
    std::mt19937_64 generator(3);
    std::normal_distribution<double> noise(0.0, 0.2);
    q.resize(n, m);
    const detail::Problem p = problem();
    for (bool separated = false; !separated;) {
      for (int k = 0; k < n; ++k) {
        for (int j = 0; j < m; ++j) q(k, j) = start[joints[j]] + (k > 0 ? noise(generator) : 0.0);
      }
      separated = true;
      for (const auto& sample : samples) separated &= model.minimumDistance(p.configuration(q, sample), 1.0) > 1e-3;
    }
  }
  detail::Problem problem() const {
    return {model, joints, start, goal, options, n, m, detail::costMatrix(n, options.weights), {}};
  }
};

}  // namespace

TEST(TrajOptSqp, GoalRowsMatchFiniteDifferences) {
  const NearObstacles setup;
  const detail::Problem problem = setup.problem();
  const detail::GoalRows rows = detail::goalRows(problem, setup.q, true);
  ASSERT_EQ(rows.error.size(), 6);
  const double h = 1e-6;
  for (int j = 0; j < setup.m; ++j) {
    Eigen::MatrixXd plus = setup.q, minus = setup.q;
    plus(setup.n - 1, j) += h;
    minus(setup.n - 1, j) -= h;
    const Eigen::VectorXd numeric =
        (detail::goalRows(problem, plus, false).error - detail::goalRows(problem, minus, false).error) / (2 * h);
    EXPECT_LT((rows.jacobian.col(j) - numeric).norm(), 1e-6) << "joint " << j;
  }
}

TEST(TrajOptSqp, CollisionRowsPredictTheSignedDistances) {
  const NearObstacles setup;
  const detail::Problem problem = setup.problem();
  const detail::Linearisation linearisation = detail::linearise(problem, setup.samples, setup.q);
  ASSERT_GT(linearisation.collisions.size(), 10u);
  // A small step dq: each row's value - g . (wa dq_a + wb dq_b) must match the shortfall the
  // collision model measures for the same pair after the step, to second order.
  std::mt19937_64 generator(5);
  std::normal_distribution<double> noise(0.0, 1e-4);
  Eigen::MatrixXd step(setup.n, setup.m);
  for (int k = 0; k < setup.n; ++k) {
    for (int j = 0; j < setup.m; ++j) step(k, j) = k > 0 ? noise(generator) : 0.0;
  }
  const Eigen::MatrixXd moved = setup.q + step;
  for (const auto& row : linearisation.collisions) {
    const auto [wa, wb] = detail::sampleWeights(row.sample);
    const double predicted =
        row.value - row.gradient.dot(wa * step.row(row.sample.a).transpose() + wb * step.row(row.sample.b).transpose());
    const auto after = setup.model.signedDistances(problem.configuration(moved, row.sample), 1.0, false);
    const auto found = std::find_if(after.begin(), after.end(), [&](const SignedDistance& d) {
      return std::abs(problem.requiredClearance(d) - d.distance - predicted) < 1e-6;
    });
    EXPECT_NE(found, after.end()) << "no pair after the step has the predicted shortfall " << predicted;
  }
}

TEST(TrajOptSqp, SubproblemIsTheLinearisedPenaltyModel) {
  const NearObstacles setup;
  const detail::Problem problem = setup.problem();
  const detail::Linearisation linearisation = detail::linearise(problem, setup.samples, setup.q);
  const double penalty = 7.0, trust = 0.05;
  Ipopt::SmartPtr<detail::ConvexSubproblem> qp =
      new detail::ConvexSubproblem(problem, linearisation, setup.q, penalty, trust);
  Ipopt::Index nx, ng, nnz_jac, nnz_h;
  Ipopt::TNLP::IndexStyleEnum style;
  qp->get_nlp_info(nx, ng, nnz_jac, nnz_h, style);
  std::vector<double> x(nx), x_l(nx), x_u(nx), g_l(ng), g_u(ng), g(ng), jac(nnz_jac), hess(nnz_h);
  std::vector<Ipopt::Index> rows(nnz_jac), cols(nnz_jac), h_rows(nnz_h), h_cols(nnz_h);
  qp->get_bounds_info(nx, x_l.data(), x_u.data(), ng, g_l.data(), g_u.data());
  qp->get_starting_point(nx, true, x.data(), false, nullptr, nullptr, ng, false, nullptr);
  // The trust region bounds every waypoint variable around the linearisation point.
  const int waypoint_variables = (setup.n - 1) * setup.m;
  for (int i = 0; i < waypoint_variables; ++i) {
    const double centre = setup.q(1 + i / setup.m, i % setup.m);
    EXPECT_GE(x_l[i], centre - trust - 1e-12);
    EXPECT_LE(x_u[i], centre + trust + 1e-12);
  }
  // Minimising each slack subject to its rows gives max(0, linearised violation): at the
  // linearisation point, the model's value is the cost plus the penalty on today's violations.
  qp->eval_g(nx, x.data(), true, ng, g.data());
  qp->eval_jac_g(nx, x.data(), true, ng, nnz_jac, rows.data(), cols.data(), nullptr);
  qp->eval_jac_g(nx, x.data(), false, ng, nnz_jac, nullptr, nullptr, jac.data());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(ng, nx);
  for (Ipopt::Index i = 0; i < nnz_jac; ++i) a(rows[i], cols[i]) += jac[i];
  double model_value = (setup.q.transpose() * problem.cost_matrix * setup.q).trace();
  for (int slack = waypoint_variables; slack < nx; ++slack) {
    double smallest = 0.0;  // the least slack every row it appears in allows
    for (Ipopt::Index r = 0; r < ng; ++r) {
      if (a(r, slack) != 0.0) smallest = std::max(smallest, (g[r] + x[slack] * 1.0 - g_u[r]));
    }
    model_value += penalty * smallest;
  }
  const detail::Violation violation = detail::violation(problem, setup.samples, setup.q);
  EXPECT_NEAR(model_value, detail::merit(problem, setup.q, violation, penalty), 1e-9);
  // The rows are linear in x, and the Hessian is the cost's constant one.
  qp->eval_h(nx, x.data(), true, 1.0, ng, nullptr, false, nnz_h, h_rows.data(), h_cols.data(), nullptr);
  qp->eval_h(nx, x.data(), true, 1.0, ng, nullptr, false, nnz_h, nullptr, nullptr, hess.data());
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(nx, nx);
  for (Ipopt::Index i = 0; i < nnz_h; ++i) {
    hessian(h_rows[i], h_cols[i]) += hess[i];
    if (h_rows[i] != h_cols[i]) hessian(h_cols[i], h_rows[i]) += hess[i];
  }
  const double h = 1e-5;
  std::vector<double> g_plus(ng), g_minus(ng), grad_plus(nx), grad_minus(nx);
  for (Ipopt::Index i = 0; i < nx; ++i) {
    std::vector<double> plus = x, minus = x;
    plus[i] += h;
    minus[i] -= h;
    qp->eval_g(nx, plus.data(), true, ng, g_plus.data());
    qp->eval_g(nx, minus.data(), true, ng, g_minus.data());
    for (Ipopt::Index r = 0; r < ng; ++r) EXPECT_NEAR(a(r, i), (g_plus[r] - g_minus[r]) / (2 * h), 1e-7);
    qp->eval_grad_f(nx, plus.data(), true, grad_plus.data());
    qp->eval_grad_f(nx, minus.data(), true, grad_minus.data());
    for (Ipopt::Index r = 0; r < nx; ++r) EXPECT_NEAR(hessian(r, i), (grad_plus[r] - grad_minus[r]) / (2 * h), 1e-6);
  }
}

namespace {

/// A 2 cm board level with the gripper, and the torso heights that put the whole robot 5 mm from it
/// just above and just below: lifting the torso from one to the other takes the gripper through it.
struct ThinBoard {
  std::shared_ptr<const RobotModel> robot = test::fetch();
  std::vector<int> joints = robot->group("arm_with_torso");
  int torso = robot->jointIndex("torso_lift_joint");
  Eigen::VectorXd middle = robot->namedConfiguration("ready");
  std::optional<CollisionModel> model;
  double above = 0.0, below = 0.0;  // torso heights

  ThinBoard() {
    middle[torso] = 0.2;
    WorldObject board{"board", Shape::box(0.2, 0.2, 0.02), Eigen::Isometry3d::Identity()};
    board.pose.translation() = linkPose(*robot, middle, robot->linkIndex("gripper_link")).translation();
    model.emplace(robot, std::vector<WorldObject>{board});
    auto clearance = [&](double torso_height) { return model->minimumDistance(at(torso_height), 1.0); };
    for (above = middle[torso]; clearance(above) < 0.005 && above < 0.38;) above += 0.001;
    for (below = middle[torso]; clearance(below) < 0.005 && below > 0.0;) below -= 0.001;
  }
  Eigen::VectorXd at(double torso_height) const {
    Eigen::VectorXd q = middle;
    q[torso] = torso_height;
    return q;
  }
  /// Waypoints (group order) at these torso heights.
  Eigen::MatrixXd trajectory(const std::vector<double>& heights) const {
    Eigen::MatrixXd q(heights.size(), joints.size());
    for (std::size_t k = 0; k < heights.size(); ++k) {
      for (std::size_t j = 0; j < joints.size(); ++j) q(k, j) = at(heights[k])[joints[j]];
    }
    return q;
  }
  detail::Linearisation linearise(const Eigen::MatrixXd& q, const std::vector<detail::Sample>& samples) const {
    const TrajOptOptions options;
    const TrajOptGoal goal = TrajOptGoal::jointGoal(q.bottomRows(1).transpose());
    const int n = static_cast<int>(q.rows()), m = static_cast<int>(joints.size());
    const detail::Problem problem{
        *model, joints, at(q(0, 0)), goal, options, n, m, detail::costMatrix(n, options.weights), {}};
    return detail::linearise(problem, samples, q);
  }
  std::vector<int> straddled(const Eigen::MatrixXd& q, const std::vector<detail::Sample>& samples) const {
    return detail::straddledSegments(samples, linearise(q, samples));
  }
};

}  // namespace

TEST(TrajOptSqp, AStraddleIsWhereALinkPassesThroughABodyBetweenTwoSamples) {
  const ThinBoard board;
  ASSERT_LT(board.above, 0.38);
  ASSERT_GT(board.below, 0.0);
  ASSERT_GT(board.above - board.below, 0.02);  // the gripper is thicker than the board
  const std::vector<detail::Sample> at_waypoints = {{1, 1, 0.0}, {2, 2, 0.0}, {3, 3, 0.0}};
  // Waypoints 1 and 2 are both 5 mm from the board, on either side: only the segment between them crosses.
  const Eigen::MatrixXd crossing = board.trajectory({board.above + 0.05, board.above, board.below, board.below - 0.01});
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(checkTrajectory(*board.model, crossing.middleRows(k, 2)).valid, k != 1) << "segment " << k;
  }
  EXPECT_EQ(board.straddled(crossing, at_waypoints), std::vector<int>{1});
  // On one side throughout, nothing is straddled.
  const Eigen::MatrixXd above = board.trajectory({board.above + 0.05, board.above, board.above + 0.01, board.above});
  EXPECT_TRUE(board.straddled(above, at_waypoints).empty());
  // A sample inside the board between them sees the crossing itself: its rows overlap.
  const std::vector<detail::Sample> with_middle = {{1, 1, 0.0}, {2, 2, 0.0}, {3, 3, 0.0}, {1, 2, 0.5}};
  const detail::Linearisation linearisation = board.linearise(crossing, with_middle);
  EXPECT_TRUE(std::any_of(linearisation.collisions.begin(), linearisation.collisions.end(),
                          [](const auto& row) { return row.sample.t == 0.5 && row.overlap > 0.0; }));
  EXPECT_TRUE(detail::straddledSegments(with_middle, linearisation).empty());
}

TEST(TrajOpt, ALinkStraddlingABoardBetweenWaypointsIsFreed) {
  // From above the board to below it, with no samples between waypoints: each waypoint of the
  // straight line that the SQP pushes out of the board leaves the gripper on one side or the
  // other, and only samples between them can see it pass through.
  const ThinBoard board;
  TrajOptOptions options;
  options.interpolation_steps = 0;
  const Eigen::MatrixXd ends = board.trajectory({board.above + 0.02, board.below - 0.02});
  for (const bool densify : {false, true}) {
    options.densify_straddles = densify;
    const TrajOptResult result = solveTrajOpt(*board.model, board.joints, board.at(board.above + 0.02),
                                              TrajOptGoal::jointGoal(ends.row(1).transpose()), {}, 0.01, 6, options);
    if (!densify) {
      EXPECT_FALSE(result.success) << "the problem no longer needs the straddle test";
      continue;
    }
    ASSERT_TRUE(result.success) << result.status << ": " << result.message;
    Eigen::MatrixXd full = board.middle.transpose().replicate(result.trajectory.rows(), 1);
    for (std::size_t j = 0; j < board.joints.size(); ++j) full.col(board.joints[j]) = result.trajectory.col(j);
    EXPECT_TRUE(checkTrajectory(*board.model, full).valid);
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

namespace {

/// Fetch from "ready" to a gripper pose above the table of tableScene(), at gripper level.
struct TableReach {
  std::shared_ptr<const RobotModel> robot = test::fetch();
  CollisionModel model{robot, tableScene()};
  std::vector<int> joints = robot->group("arm_with_torso");
  Eigen::VectorXd start = robot->namedConfiguration("ready");
  TrajOptGoal goal = TrajOptGoal::poseGoal(robot->linkIndex("gripper_link"),
                                           Eigen::Isometry3d(Eigen::Translation3d(0.7, -0.15, 0.85)));
};

}  // namespace

TEST(TrajOpt, PoseGoalIsReachedAroundATable) {
  const TableReach reach;
  TrajOptOptions options;
  const TrajOptResult result =
      solveTrajOpt(reach.model, reach.joints, reach.start, reach.goal, Eigen::MatrixXd(), 1e-3, 20, options);
  ASSERT_TRUE(result.success) << result.message << " " << result.status;
  EXPECT_LE(result.goal_position_error, options.position_tolerance * std::sqrt(3.0) + 1e-3);
  EXPECT_LE(result.goal_orientation_error, options.orientation_tolerance * std::sqrt(3.0) + 1e-3);
  EXPECT_TRUE(result.dense_check_passed);
}

TEST(TrajOpt, AnInterruptStopsTheCallBeforeTheNextSubproblem) {
  const TableReach reach;
  const TrajOptResult whole =
      solveTrajOpt(reach.model, reach.joints, reach.start, reach.goal, Eigen::MatrixXd(), 1e-3, 20);
  ASSERT_TRUE(whole.success) << whole.message;
  ASSERT_GT(whole.solves, 1);
  int polls = 0;
  const TrajOptResult result = solveTrajOpt(reach.model, reach.joints, reach.start, reach.goal, Eigen::MatrixXd(), 1e-3,
                                            20, {}, [&] { return ++polls > 1; });
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.status, "interrupted");
  EXPECT_EQ(result.message, "interrupted");
  EXPECT_EQ(result.solves, 1);  // polled before each subproblem, and stopped at the second poll
  EXPECT_EQ(polls, 2);
  EXPECT_EQ(result.trajectory.rows(), 20);
  EXPECT_FALSE(result.dense_check_passed);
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
  EXPECT_GT(result.constraint_violation, 1e-3);
  // Both reasons: the violation, and where the dense check found the trajectory in the wall.
  EXPECT_NE(result.message.find("exceeds the tolerance"), std::string::npos) << result.message;
  EXPECT_NE(result.message.find("; dense check: "), std::string::npos) << result.message;
}

TEST(TrajOpt, APenaltyThatLeavesACollisionEndsTheCallUnlessDenserSamplesAreAsked) {
  // Steps of at most 0.25 m cannot jump the 0.5 m that the ball cannot enter, so a waypoint stays in
  // the wall: the penalties stall with the collision at the samples.
  auto robot = test::slider();
  WorldObject wall{"wall", Shape::box(0.3, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  const CollisionModel model(robot, {wall});
  auto solve = [&](bool refine_after_stall) {
    TrajOptOptions options;
    options.refine_after_stall = refine_after_stall;
    options.max_joint_step = 0.25;
    return solveTrajOpt(model, {0}, Eigen::VectorXd::Constant(1, -1.0),
                        TrajOptGoal::jointGoal(Eigen::VectorXd::Constant(1, 1.0)), Eigen::MatrixXd(), 1e-3, 10,
                        options);
  };
  const TrajOptResult with_rounds = solve(true);
  const TrajOptResult without = solve(false);
  EXPECT_FALSE(with_rounds.success);
  EXPECT_FALSE(without.success);
  EXPECT_GT(without.collision_violation, 1e-3);
  // The rounds of denser samples cost SQP iterations of their own; without them the call ends there.
  EXPECT_LT(without.iterations, with_rounds.iterations);
  EXPECT_EQ(without.status, "violation_above_tolerance");
}

TEST(TrajOpt, AToleranceBeyondTheClearanceStillKeepsTheTrajectoryOutOfObstacles) {
  // A wall across the straight line, and costly steps: the first penalty leaves the ball a few
  // centimetres into the wall, within a tolerance of 0.1 m. The SQP must not stop there, where the
  // dense check fails whatever the tolerance, but raise the penalty until the wall is left.
  auto robot = test::planarSlider();
  WorldObject wall{"wall", Shape::box(0.4, 0.3, 1.0), Eigen::Isometry3d::Identity()};
  wall.pose.translation().y() = 0.05 - 0.5 * 0.3;  // its edge 5 cm above the line
  const CollisionModel model(robot, {wall});
  TrajOptOptions options;
  options.weights.velocity = options.weights.acceleration = options.weights.jerk = 1000.0;
  options.max_refinements = 0;  // denser samples would add rows, and so penalty, of their own
  Eigen::VectorXd start(2), goal(2);
  start << -1.0, 0.0;
  goal << 1.0, 0.0;
  const TrajOptResult result =
      solveTrajOpt(model, {0, 1}, start, TrajOptGoal::jointGoal(goal), Eigen::MatrixXd(), 0.1, 15, options);
  ASSERT_TRUE(result.success) << result.status << ": " << result.message;
  for (int k = 0; k < result.trajectory.rows(); ++k) {
    EXPECT_GT(model.minimumDistance(result.trajectory.row(k).transpose(), 1.0), 0.0) << k;
  }
}

TEST(TrajOpt, ACallTheTimeLimitEndsSaysSo) {
  // Through a wall with no time to optimise: the call fails as timed out, and the dense check of a
  // trajectory that already violates the constraints is not run.
  auto slider = test::slider();
  WorldObject wall{"wall", Shape::box(0.02, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  TrajOptOptions options;
  options.time_limit = 1e-9;
  const TrajOptResult blocked =
      solveTrajOpt(CollisionModel(slider, {wall}), {0}, Eigen::VectorXd::Constant(1, -1.0),
                   TrajOptGoal::jointGoal(Eigen::VectorXd::Constant(1, 1.0)), Eigen::MatrixXd(), 1e-3, 10, options);
  EXPECT_FALSE(blocked.success);
  EXPECT_EQ(blocked.status, "time_limit");
  EXPECT_EQ(blocked.iterations, 0);
  EXPECT_NE(blocked.message.find("(time_limit)"), std::string::npos) << blocked.message;

  // A reachable pose (the gripper's at `q`) that IK's first attempt from the start misses: the
  // budget, not the robot's reach, ended the search.
  const auto robot = test::fetch();
  const auto& joints = robot->group("arm_with_torso");
  const int gripper = robot->linkIndex("gripper_link");
  const Eigen::VectorXd start = robot->namedConfiguration("ready");
  Eigen::VectorXd q = start;
  const std::vector<double> values = {0.044, 0.735, 1.319, 2.808, -2.185, 2.182, 2.079, 2.743};
  for (std::size_t j = 0; j < joints.size(); ++j) q[joints[j]] = values[j];
  const Eigen::Isometry3d target = linkPose(*robot, q, gripper);
  IkOptions one_attempt;  // as solveTrajOpt asks: half its pose tolerances
  one_attempt.max_attempts = 1;
  one_attempt.position_tolerance = 0.5 * options.position_tolerance;
  one_attempt.orientation_tolerance = 0.5 * options.orientation_tolerance;
  ASSERT_TRUE(solveIk(*robot, joints, gripper, target, start, one_attempt).solutions.empty());
  const TrajOptResult reach =
      solveTrajOpt(CollisionModel(robot, {}), joints, start, TrajOptGoal::poseGoal(gripper, target), Eigen::MatrixXd(),
                   1e-3, 10, options);
  EXPECT_FALSE(reach.success);
  EXPECT_EQ(reach.status, "time_limit");
  EXPECT_NE(reach.message.find("during IK"), std::string::npos) << reach.message;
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

TEST(TrajOpt, StartOutsideTheLimitsFailsBeforeOptimising) {
  // The start is the fixed first waypoint: no trajectory from beyond a limit can be valid.
  const auto robot = test::fetch();
  const CollisionModel model(robot, {});
  const auto& joints = robot->group("arm");
  Eigen::VectorXd start = robot->namedConfiguration("ready");
  const int torso = robot->jointIndex("torso_lift_joint");  // not in the group: held, yet checked
  start[torso] = robot->joints()[torso].upper + 0.05;
  Eigen::VectorXd goal = test::groupOf(robot->namedConfiguration("ready"), joints);
  goal[0] += 0.3;
  const TrajOptResult result =
      solveTrajOpt(model, joints, start, TrajOptGoal::jointGoal(goal), Eigen::MatrixXd(), 1e-3, 10);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.status, "invalid_start");
  EXPECT_EQ(result.iterations, 0);
  EXPECT_NE(result.message.find("torso_lift_joint"), std::string::npos) << result.message;
}

TEST(TrajOpt, PoseGoalInsideAnObstacleFailsBeforeOptimising) {
  // The gripper's pose is the goal itself, so a goal that puts it inside the block is ruled out
  // without a single SQP step, whatever the arm could do.
  const auto robot = test::fetch();
  WorldObject block{"block", Shape::box(0.2, 0.2, 0.2), Eigen::Isometry3d::Identity()};
  block.pose.translation() = Eigen::Vector3d(0.7, -0.5, 0.6);
  const CollisionModel model(robot, {block});
  Eigen::Isometry3d target = block.pose;
  const TrajOptResult result =
      solveTrajOpt(model, robot->group("arm_with_torso"), robot->namedConfiguration("ready"),
                   TrajOptGoal::poseGoal(robot->linkIndex("gripper_link"), target), Eigen::MatrixXd(), 1e-3, 10);
  EXPECT_FALSE(result.success);
  EXPECT_EQ(result.status, "invalid_goal");
  EXPECT_EQ(result.iterations, 0);
  EXPECT_NE(result.message.find("block"), std::string::npos) << result.message;
  // The same screen on its own: its reason is solveTrajOpt's message, and a goal beside the block
  // (the gripper 30 cm off it, so no finger reaches it) passes.
  const TrajOptGoal inside = TrajOptGoal::poseGoal(robot->linkIndex("gripper_link"), target);
  EXPECT_EQ(poseGoalClash(model, robot->namedConfiguration("ready"), inside, 1e-3), result.message);
  Eigen::Isometry3d beside = target;
  beside.translation().z() += 0.4;
  const TrajOptGoal clear = TrajOptGoal::poseGoal(robot->linkIndex("gripper_link"), beside);
  EXPECT_EQ(poseGoalClash(model, robot->namedConfiguration("ready"), clear, 1e-3), "");
  EXPECT_THROW(
      poseGoalClash(model, robot->namedConfiguration("ready"), TrajOptGoal::jointGoal(Eigen::VectorXd()), 1e-3),
      InvalidInput);
  EXPECT_THROW(poseGoalClash(model, robot->namedConfiguration("ready"), inside, NAN), InvalidInput);
}

TEST(TrajOpt, OutOfRangeOptionsNameTheField) {
  const CollisionModel model(test::slider(), {});
  const auto goal = TrajOptGoal::jointGoal(Eigen::VectorXd::Constant(1, 0.5));
  auto rejected = [&](auto change, int waypoints = 5) {
    TrajOptOptions options;
    options.time_limit = 1.0;
    change(options);
    try {
      solveTrajOpt(model, {0}, Eigen::VectorXd::Zero(1), goal, Eigen::MatrixXd(), 1e-3, waypoints, options);
    } catch (const InvalidInput& error) {
      return error.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(rejected([](auto& o) { o.weights.jerk = 1e300; }), "weights.jerk");  // crashed Ipopt
  EXPECT_EQ(rejected([](auto& o) { o.weights.velocity = NAN; }), "weights.velocity");
  EXPECT_EQ(rejected([](auto& o) { o.interpolation_steps = 100; }), "interpolation_steps");  // crashed Ipopt
  EXPECT_EQ(rejected([](auto& o) { o.time_limit = INFINITY; }), "time_limit");
  EXPECT_EQ(rejected([](auto& o) { o.print_level = 14; }), "print_level");
  EXPECT_EQ(rejected([](auto&) {}, kMaxTrajOptWaypoints + 1), "waypoints");
  EXPECT_THROW(trajectoryCost(Eigen::MatrixXd::Constant(3, 1, 1e300)), InvalidInput);
  // A long trajectory's cost needs no waypoints x waypoints matrix.
  EXPECT_NEAR(trajectoryCost(Eigen::VectorXd::LinSpaced(200000, 0.0, 1.0)), 1.0 / 199999, 1e-15);
}

TEST(TrajOpt, GoalWhoseEveryIkSolutionCollidesIsRejectedOnRequest) {
  // A pose goal for the wrist flex link leaves the wrist roll free, but the palm lies on the roll
  // axis: a sphere there, between the wrist roll link and the fingers, collides with it at every IK
  // solution, while the goal link itself is clear (so the goal is not ruled out as invalid_goal).
  const auto robot = test::fetch();
  const Eigen::VectorXd start = robot->namedConfiguration("ready");
  Eigen::VectorXd at_goal = start;
  at_goal[robot->jointIndex("shoulder_pan_joint")] += 0.6;
  at_goal[robot->jointIndex("elbow_flex_joint")] -= 0.4;
  WorldObject sphere{"sphere", Shape::sphere(0.03), Eigen::Isometry3d::Identity()};
  sphere.pose.translation() = 0.5 * (linkPose(*robot, at_goal, robot->linkIndex("gripper_link")).translation() +
                                     linkPose(*robot, at_goal, robot->linkIndex("wrist_roll_link")).translation());
  const CollisionModel model(robot, {sphere});
  ASSERT_FALSE(model.inCollision(start));
  ASSERT_TRUE(model.inCollision(at_goal));
  const int link = robot->linkIndex("wrist_flex_link");
  const auto goal = TrajOptGoal::poseGoal(link, linkPose(*robot, at_goal, link));
  TrajOptOptions options;
  options.max_iterations = 3;
  options.require_free_ik = true;
  const auto joints = robot->group("arm_with_torso");
  const TrajOptResult rejected = solveTrajOpt(model, joints, start, goal, Eigen::MatrixXd(), 1e-3, 10, options);
  EXPECT_FALSE(rejected.success);
  EXPECT_EQ(rejected.status, "goal_in_collision") << rejected.message;
  EXPECT_EQ(rejected.iterations, 0);
  options.require_free_ik = false;  // the default: the optimiser tries anyway
  const TrajOptResult tried = solveTrajOpt(model, joints, start, goal, Eigen::MatrixXd(), 1e-3, 10, options);
  EXPECT_NE(tried.status, "goal_in_collision");
  EXPECT_GT(tried.iterations, 0);
}
