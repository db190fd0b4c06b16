#pragma once
// Internal to vgc_core (and its tests): the sequential convex optimisation behind solveTrajOpt.

#include <IpOptionsList.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <vector>

#include "vgc/collision.hpp"
#include "vgc/kinematics.hpp"
#include "vgc/trajopt.hpp"

namespace vgc::detail {

using Ipopt::Index;
using Ipopt::Number;
constexpr double kInfinity = 1e19;        // Ipopt's default "no bound"
constexpr std::size_t kMaxQpRows = 2000;  // collision rows per QP (see ConvexSubproblem)

/// Sets Ipopt up for ConvexSubproblem (vgc's linear solver included; the caller initialises the
/// application). False when Ipopt rejects a setting.
bool setQpOptions(Ipopt::OptionsList& options, int print_level);

/// N x N matrix P with cost = sum over joints of q^T P q (q: one joint's column of waypoints).
inline Eigen::MatrixXd costMatrix(int n, const CostWeights& weights) {
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(n, n);
  const std::vector<std::pair<double, std::vector<double>>> stencils = {
      {weights.velocity, {-1, 1}}, {weights.acceleration, {1, -2, 1}}, {weights.jerk, {-1, 3, -3, 1}}};
  for (const auto& [weight, stencil] : stencils) {
    const int width = static_cast<int>(stencil.size());
    for (int row = 0; row + width <= n; ++row) {
      for (int a = 0; a < width; ++a) {
        for (int b = 0; b < width; ++b) p(row + a, row + b) += weight * stencil[a] * stencil[b];
      }
    }
  }
  return p;
}

/// Inverse of the right Jacobian of SO(3) at rotation vector e (d log(R exp(d)) = Jr^-1(e) d).
inline Eigen::Matrix3d rightJacobianInverse(const Eigen::Vector3d& e) {
  const double theta = e.norm();
  Eigen::Matrix3d hat;
  hat << 0, -e.z(), e.y(), e.z(), 0, -e.x(), -e.y(), e.x(), 0;
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * hat + hat * hat / 12.0;
  const double coefficient = 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() + 0.5 * hat + coefficient * hat * hat;
}

inline Eigen::Vector3d rotationError(const Eigen::Matrix3d& rotation, const Eigen::Matrix3d& target) {
  const Eigen::AngleAxisd error(target.transpose() * rotation);
  return error.angle() * error.axis();
}

/// A point where collision constraints are imposed: (1 - t) waypoint a + t waypoint b.
struct Sample {
  int a = 0;
  int b = 0;
  double t = 0.0;
};

struct Problem {
  const CollisionModel& model;
  const std::vector<int>& joints;
  Eigen::VectorXd start;  // full configuration
  const TrajOptGoal& goal;
  const TrajOptOptions& options;
  int n = 0;  // waypoints
  int m = 0;  // group joints
  Eigen::MatrixXd cost_matrix;
  std::map<int, double> end_clearance;  // pairs closer than d_safe at the start or the joint goal

  /// The clearance a pair must keep: d_safe (or the object's own, see object_safety_distance), or
  /// half what it has at the start or the joint goal when that is less.
  double requiredClearance(const SignedDistance& entry) const {
    double clearance = options.safety_distance;
    if (entry.object >= 0) {
      auto own = options.object_safety_distance.find(entry.object);
      if (own != options.object_safety_distance.end()) clearance = own->second;
    }
    auto found = end_clearance.find(entry.pair);
    return found == end_clearance.end() ? clearance : std::min(clearance, 0.5 * std::max(found->second, 0.0));
  }

  /// Distances matter up to the largest safety distance plus the activation margin.
  double cutoff() const {
    double largest = options.safety_distance;
    for (const auto& [object, distance] : options.object_safety_distance) largest = std::max(largest, distance);
    return largest + options.activation_margin;
  }

  Eigen::VectorXd configuration(const Eigen::MatrixXd& q, const Sample& sample) const {
    Eigen::VectorXd full = start;
    const Eigen::VectorXd group =
        (1.0 - sample.t) * q.row(sample.a).transpose() + sample.t * q.row(sample.b).transpose();
    for (int j = 0; j < m; ++j) full[joints[j]] = group[j];
    return full;
  }
  Eigen::VectorXd groupGradient(const Eigen::VectorXd& full) const {
    Eigen::VectorXd gradient(m);
    for (int j = 0; j < m; ++j) gradient[j] = full[joints[j]];
    return gradient;
  }
};

/// Pose goal rows: error beyond a dead zone of +-tolerance per row (position, then log-map rotation).
struct GoalRows {
  Eigen::VectorXd error;      // rows
  Eigen::MatrixXd jacobian;   // rows x m, with respect to the last waypoint
  Eigen::VectorXd tolerance;  // rows
};

/// A linearised collision shortfall at a sample: value - gradient . (wa dq_a + wb dq_b), penalised above 0.
struct CollisionRow {
  Sample sample;
  double value = 0.0;        // required clearance minus signed distance at the linearisation point
  double overlap = 0.0;      // how deep the pair overlaps there (m), 0 where it is apart
  Eigen::VectorXd gradient;  // d signed distance / d group joints
  int pair = -1;             // the model's primitive pair (SignedDistance::pair)
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // moves the link away from the other body there
};

/// Every constraint the penalty covers, linearised at one trajectory.
struct Linearisation {
  std::vector<CollisionRow> collisions;
  GoalRows goal;
};

/// Weights with which a sample point moves with its two waypoints.
inline std::pair<double, double> sampleWeights(const Sample& sample) {
  return sample.a == sample.b ? std::pair{1.0, 0.0} : std::pair{1.0 - sample.t, sample.t};
}

/// The pose goal's error rows and their Jacobian at the last waypoint (none for a joint goal).
inline GoalRows goalRows(const Problem& p, const Eigen::MatrixXd& q, bool with_jacobian) {
  GoalRows rows;
  if (p.goal.kind != TrajOptGoal::Kind::Pose) return rows;
  Eigen::VectorXd full = p.start;
  for (int j = 0; j < p.m; ++j) full[p.joints[j]] = q(p.n - 1, j);
  const auto poses = linkPoses(p.model.robot(), full);
  const Eigen::Isometry3d& pose = poses[p.goal.link];
  const Eigen::Vector3d rotation = rotationError(pose.linear(), p.goal.pose.linear());
  rows.error.resize(6);
  rows.error << pose.translation() - p.goal.pose.translation(), rotation;
  rows.tolerance.resize(6);
  rows.tolerance << Eigen::Vector3d::Constant(p.options.position_tolerance),
      Eigen::Vector3d::Constant(p.options.orientation_tolerance);
  if (!with_jacobian) return rows;
  const Jacobian jac = pointJacobian(p.model.robot(), poses, p.goal.link, pose.translation());
  const Eigen::Matrix3d map = rightJacobianInverse(rotation) * pose.linear().transpose();
  rows.jacobian.resize(6, p.m);
  for (int j = 0; j < p.m; ++j) {
    rows.jacobian.block<3, 1>(0, j) = jac.block<3, 1>(0, p.joints[j]);
    rows.jacobian.block<3, 1>(3, j) = map * jac.block<3, 1>(3, p.joints[j]);
  }
  return rows;
}

/// Collision shortfalls (and their linearisation) of every pair within the cutoff at every sample.
inline Linearisation linearise(const Problem& p, const std::vector<Sample>& samples, const Eigen::MatrixXd& q) {
  Linearisation result;
  for (const auto& sample : samples) {
    for (const auto& entry : p.model.signedDistances(p.configuration(q, sample), p.cutoff(), true)) {
      result.collisions.push_back({sample, p.requiredClearance(entry) - entry.distance, std::max(0.0, -entry.distance),
                                   p.groupGradient(entry.gradient), entry.pair, entry.normal});
    }
  }
  result.goal = goalRows(p, q, true);
  return result;
}

/// The segments (k: from waypoint k to k + 1) where a pair is apart at two consecutive samples but on
/// opposite sides of the other body (normals more than 120 degrees apart): the link passes through
/// it between them, unseen by either sample's row, as a forearm on both sides of a shelf board.
inline std::vector<int> straddledSegments(const std::vector<Sample>& samples, const Linearisation& linearisation) {
  std::vector<double> times;  // of the samples along the trajectory: waypoint a + t
  for (const auto& sample : samples) times.push_back(sample.a + sample.t);
  std::sort(times.begin(), times.end());
  auto place = [&](const Sample& sample) {
    return std::lower_bound(times.begin(), times.end(), sample.a + sample.t) - times.begin();
  };
  std::map<int, std::vector<std::pair<std::ptrdiff_t, const CollisionRow*>>> by_pair;
  for (const auto& row : linearisation.collisions) {
    if (row.overlap == 0.0) by_pair[row.pair].push_back({place(row.sample), &row});
  }
  std::vector<int> segments;
  for (auto& [pair, rows] : by_pair) {
    std::sort(rows.begin(), rows.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
      const bool consecutive = rows[i + 1].first == rows[i].first + 1;
      if (consecutive && rows[i].second->normal.dot(rows[i + 1].second->normal) < -0.5) {
        segments.push_back(static_cast<int>(std::floor(times[rows[i].first])));
      }
    }
  }
  std::sort(segments.begin(), segments.end());
  segments.erase(std::unique(segments.begin(), segments.end()), segments.end());
  return segments;
}

/// How far a trajectory is from feasible: sums (for the merit) and maxima (for the tolerance), and
/// the deepest overlap of a pair, which the dense check rejects whatever the tolerance.
struct Violation {
  double collision_sum = 0.0, collision_max = 0.0;
  double goal_sum = 0.0, goal_max = 0.0;
  double overlap_max = 0.0;

  /// Within the tolerance at the samples, and no pair overlapping there: a tolerance beyond a
  /// pair's clearance would otherwise accept a trajectory through an obstacle.
  bool feasible(double tolerance) const {
    return collision_max <= tolerance && goal_max <= tolerance && overlap_max <= 0.0;
  }
};

inline void addGoalExcess(const GoalRows& goal, Violation& v) {
  for (int i = 0; i < goal.error.size(); ++i) {
    const double excess = std::max(0.0, std::abs(goal.error[i]) - goal.tolerance[i]);
    v.goal_sum += excess;
    v.goal_max = std::max(v.goal_max, excess);
  }
}

inline void addShortfall(double shortfall, double overlap, Violation& v) {
  v.collision_sum += shortfall;
  v.collision_max = std::max(v.collision_max, shortfall);
  v.overlap_max = std::max(v.overlap_max, overlap);
}

inline Violation violation(const Problem& p, const std::vector<Sample>& samples, const Eigen::MatrixXd& q) {
  Violation v;
  for (const auto& sample : samples) {
    for (const auto& entry : p.model.signedDistances(p.configuration(q, sample), p.cutoff(), false)) {
      addShortfall(std::max(0.0, p.requiredClearance(entry) - entry.distance), std::max(0.0, -entry.distance), v);
    }
  }
  addGoalExcess(goalRows(p, q, false), v);
  return v;
}

/// The same violation, read off a linearisation at q: its rows are the same pairs and values.
inline Violation violation(const Linearisation& linearisation) {
  Violation v;
  for (const auto& row : linearisation.collisions) addShortfall(std::max(0.0, row.value), row.overlap, v);
  addGoalExcess(linearisation.goal, v);
  return v;
}

/// TrajOpt's merit: the trajectory cost plus the l1 penalty on every constraint violation.
inline double merit(const Problem& p, const Eigen::MatrixXd& q, const Violation& v, double penalty) {
  return (q.transpose() * p.cost_matrix * q).trace() + penalty * (v.collision_sum + v.goal_sum);
}

/// One convex subproblem of the SQP, a QP for Ipopt. Variables: waypoints 1..N-1 (row-major by
/// waypoint), then one slack per collision row, then one per goal row. Minimises the exact
/// quadratic cost plus penalty * (sum of slacks), with slacks bounding the linearised violations,
/// joint limits intersected with the trust region as bounds, and the joint-step limits as rows.
class ConvexSubproblem : public Ipopt::TNLP {
 public:
  ConvexSubproblem(const Problem& problem, const Linearisation& linearisation, const Eigen::MatrixXd& around,
                   double penalty, double trust_region)
      : p_(problem), lin_(linearisation), around_(around), penalty_(penalty), trust_(trust_region) {
    nx_ = (p_.n - 1) * p_.m;
    // A row that cannot turn positive anywhere in the trust region adds nothing to the model: leave
    // it out. Past kMaxQpRows, keep the rows that can turn most positive: one factorisation cannot
    // be interrupted, and its time grows with the rows (the merit still sees every pair).
    std::vector<std::pair<double, const CollisionRow*>> candidates;
    for (const auto& row : lin_.collisions) {
      const auto [wa, wb] = sampleWeights(row.sample);
      const double reach = trust_ * row.gradient.lpNorm<1>() * ((row.sample.a >= 1 ? wa : 0.0) + wb);
      if (row.value + reach > 0.0) candidates.emplace_back(row.value + reach, &row);
    }
    if (candidates.size() > kMaxQpRows) {
      std::nth_element(candidates.begin(), candidates.begin() + kMaxQpRows, candidates.end(),
                       [](const auto& x, const auto& y) { return x.first > y.first; });
      candidates.resize(kMaxQpRows);
    }
    for (const auto& [score, row] : candidates) collisions_.push_back(row);
    nc_ = static_cast<int>(collisions_.size());
    ng_ = static_cast<int>(lin_.goal.error.size());
    rows_step_ = p_.options.max_joint_step > 0.0 ? (p_.n - 1) * p_.m : 0;
  }

  /// The minimiser (N x m, row 0 the start) and the model's value there (cost + penalty * slacks).
  const Eigen::MatrixXd& solution() const { return solution_; }
  double modelValue() const { return model_value_; }
  bool solved() const { return solved_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = nx_ + nc_ + ng_;
    m = nc_ + 2 * ng_ + rows_step_;
    nnz_jac = 0;
    for (const auto* row : collisions_) nnz_jac += 1 + p_.m * waypointsMoved(row->sample);
    nnz_jac += 2 * ng_ * (p_.m + 1);
    for (int k = 0; k + 1 < p_.n && rows_step_; ++k) nnz_jac += p_.m * (k == 0 ? 1 : 2);
    nnz_h = 0;
    hessian(nullptr, nullptr, nullptr, 0.0, nnz_h);
    style = TNLP::C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    const RobotModel& robot = p_.model.robot();
    for (int k = 1; k < p_.n; ++k) {
      for (int j = 0; j < p_.m; ++j) {
        const Joint& joint = robot.joints()[p_.joints[j]];
        double lower = std::max(std::isfinite(joint.lower) ? joint.lower : -kInfinity, around_(k, j) - trust_);
        double upper = std::min(std::isfinite(joint.upper) ? joint.upper : kInfinity, around_(k, j) + trust_);
        if (k == p_.n - 1 && p_.goal.kind == TrajOptGoal::Kind::Joints) lower = upper = p_.goal.joints[j];
        x_l[var(k, j)] = std::min(lower, upper);
        x_u[var(k, j)] = std::max(lower, upper);
      }
    }
    for (int i = nx_; i < nx_ + nc_ + ng_; ++i) x_l[i] = 0.0, x_u[i] = kInfinity;
    int row = 0;
    // Collision: -g . (wa q_a + wb q_b) - t <= -(value + g . (wa q0_a + wb q0_b)), fixed waypoint 0 folded in.
    for (const auto* row_ptr : collisions_) {
      const CollisionRow& c = *row_ptr;
      const auto [wa, wb] = sampleWeights(c.sample);
      double constant = c.value + wa * c.gradient.dot(around_.row(c.sample.a).transpose()) +
                        wb * c.gradient.dot(around_.row(c.sample.b).transpose());
      if (c.sample.a == 0) constant -= wa * c.gradient.dot(around_.row(0).transpose());
      g_l[row] = -kInfinity;
      g_u[row++] = -constant;
    }
    // Goal: +-(e + J (x - x0)) - u <= tolerance.
    for (int i = 0; i < ng_; ++i) {
      const double offset = lin_.goal.error[i] - lin_.goal.jacobian.row(i).dot(around_.row(p_.n - 1));
      g_l[row] = -kInfinity, g_u[row++] = lin_.goal.tolerance[i] - offset;
      g_l[row] = -kInfinity, g_u[row++] = lin_.goal.tolerance[i] + offset;
    }
    // Steps: |q_{k+1} - q_k| <= max step; the start is a constant in the first.
    for (int i = 0; i < rows_step_; ++i, ++row) {
      const int k = i / p_.m, j = i % p_.m;
      const double offset = k == 0 ? p_.start[p_.joints[j]] : 0.0;
      g_l[row] = offset - p_.options.max_joint_step;
      g_u[row] = offset + p_.options.max_joint_step;
    }
    return true;
  }

  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int k = 1; k < p_.n; ++k) {
      for (int j = 0; j < p_.m; ++j) x[var(k, j)] = around_(k, j);
    }
    for (int i = 0; i < nc_; ++i) x[nx_ + i] = std::max(0.0, collisions_[i]->value) + 1e-3;
    for (int i = 0; i < ng_; ++i)
      x[nx_ + nc_ + i] = std::max(0.0, std::abs(lin_.goal.error[i]) - lin_.goal.tolerance[i]) + 1e-3;
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& value) override {
    const Eigen::MatrixXd q = trajectory(x);
    value = (q.transpose() * p_.cost_matrix * q).trace();
    for (int i = nx_; i < nx_ + nc_ + ng_; ++i) value += penalty_ * x[i];
    return true;
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* gradient) override {
    const Eigen::MatrixXd g = 2.0 * p_.cost_matrix * trajectory(x);
    for (int k = 1; k < p_.n; ++k) {
      for (int j = 0; j < p_.m; ++j) gradient[var(k, j)] = g(k, j);
    }
    for (int i = nx_; i < nx_ + nc_ + ng_; ++i) gradient[i] = penalty_;
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    int row = 0;
    for (int i = 0; i < nc_; ++i) {
      const CollisionRow& c = *collisions_[i];
      const auto [wa, wb] = sampleWeights(c.sample);
      double value = -x[nx_ + i];
      for (int j = 0; j < p_.m; ++j) {
        if (c.sample.a >= 1) value -= wa * c.gradient[j] * x[var(c.sample.a, j)];
        if (wb > 0.0 && c.sample.b >= 1) value -= wb * c.gradient[j] * x[var(c.sample.b, j)];
      }
      g[row++] = value;
    }
    for (int i = 0; i < ng_; ++i) {
      double linear = 0.0;
      for (int j = 0; j < p_.m; ++j) linear += lin_.goal.jacobian(i, j) * x[var(p_.n - 1, j)];
      g[row++] = linear - x[nx_ + nc_ + i];
      g[row++] = -linear - x[nx_ + nc_ + i];
    }
    for (int k = 0; k + 1 < p_.n && rows_step_; ++k) {
      for (int j = 0; j < p_.m; ++j) g[row++] = x[var(k + 1, j)] - (k >= 1 ? x[var(k, j)] : 0.0);
    }
    return true;
  }

  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* rows, Index* cols, Number* values) override {
    Index entry = 0, row = 0;
    auto put = [&](Index column, double value) {
      if (values == nullptr)
        rows[entry] = row, cols[entry] = column;
      else
        values[entry] = value;
      ++entry;
    };
    for (int i = 0; i < nc_; ++i, ++row) {
      const CollisionRow& c = *collisions_[i];
      const auto [wa, wb] = sampleWeights(c.sample);
      if (c.sample.a >= 1) {
        for (int j = 0; j < p_.m; ++j) put(var(c.sample.a, j), -wa * c.gradient[j]);
      }
      if (wb > 0.0 && c.sample.b >= 1) {
        for (int j = 0; j < p_.m; ++j) put(var(c.sample.b, j), -wb * c.gradient[j]);
      }
      put(nx_ + i, -1.0);
    }
    for (int i = 0; i < ng_; ++i) {
      for (const double sign : {1.0, -1.0}) {
        for (int j = 0; j < p_.m; ++j) put(var(p_.n - 1, j), sign * lin_.goal.jacobian(i, j));
        put(nx_ + nc_ + i, -1.0);
        ++row;
      }
    }
    for (int k = 0; k + 1 < p_.n && rows_step_; ++k) {
      for (int j = 0; j < p_.m; ++j, ++row) {
        if (k >= 1) put(var(k, j), -1.0);
        put(var(k + 1, j), 1.0);
      }
    }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* rows,
              Index* cols, Number* values) override {
    Index count = 0;
    hessian(rows, cols, values, obj_factor, count);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number objective, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solved_ = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    solution_ = trajectory(x);
    model_value_ = objective;
  }

 private:
  Index var(int waypoint, int joint) const { return (waypoint - 1) * p_.m + joint; }

  int waypointsMoved(const Sample& sample) const {
    const auto [wa, wb] = sampleWeights(sample);
    return (sample.a >= 1 ? 1 : 0) + (wb > 0.0 && sample.b >= 1 ? 1 : 0);
  }

  /// Lower triangle of the cost's constant Hessian 2P (per joint; waypoints at most 3 apart).
  void hessian(Index* rows, Index* cols, Number* values, double obj_factor, Index& count) const {
    count = 0;
    for (int k = 1; k < p_.n; ++k) {
      for (int l = std::max(1, k - 3); l <= k; ++l) {
        for (int j = 0; j < p_.m; ++j, ++count) {
          if (rows != nullptr) rows[count] = var(k, j), cols[count] = var(l, j);
          if (values != nullptr) values[count] = obj_factor * 2.0 * p_.cost_matrix(k, l);
        }
      }
    }
  }

  Eigen::MatrixXd trajectory(const Number* x) const {
    Eigen::MatrixXd q(p_.n, p_.m);
    q.row(0) = around_.row(0);
    for (int k = 1; k < p_.n; ++k) {
      for (int j = 0; j < p_.m; ++j) q(k, j) = x[var(k, j)];
    }
    return q;
  }

  const Problem& p_;
  const Linearisation& lin_;
  std::vector<const CollisionRow*> collisions_;  // the rows that can matter within the trust region
  const Eigen::MatrixXd& around_;
  double penalty_ = 0.0, trust_ = 0.0;
  int nx_ = 0, nc_ = 0, ng_ = 0, rows_step_ = 0;
  Eigen::MatrixXd solution_;
  double model_value_ = 0.0;
  bool solved_ = false;
};

}  // namespace vgc::detail
