#pragma once
// Internal to vgc_core (and its tests): the Ipopt NLP behind solveTrajOpt.

#include <IpTNLP.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

#include "vgc/collision.hpp"
#include "vgc/kinematics.hpp"
#include "vgc/trajopt.hpp"

namespace vgc::detail {

using Ipopt::Index;
using Ipopt::Number;
constexpr double kInfinity = 1e19;  // Ipopt's default "no bound"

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

  /// The clearance a pair must keep: d_safe, or half what it has at the start or the joint goal
  /// when that is less (a grasp goal holds the target close between the fingers).
  double requiredClearance(int pair) const {
    auto found = end_clearance.find(pair);
    return found == end_clearance.end() ? options.safety_distance
                                        : std::min(options.safety_distance, 0.5 * std::max(found->second, 0.0));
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

/// The Ipopt NLP over waypoints 1..N-1 (waypoint 0 is the start). Collision enters the objective
/// as a penalty rho * sum max(0, required - sd)^2 over every pair within the activation distance
/// at every sample (smooth, with a Gauss-Newton Hessian), so the constraint structure never
/// depends on which pairs are close. Constraints: joint limits (bounds), the pose goal, steps.
class TrajOptNlp : public Ipopt::TNLP {
 public:
  TrajOptNlp(const Problem& problem, const std::vector<Sample>& samples, const Eigen::MatrixXd& initial, double penalty)
      : p_(problem), samples_(samples), initial_(initial), solution_(initial), penalty_(penalty) {
    rows_pose_ = p_.goal.kind == TrajOptGoal::Kind::Pose ? 6 : 0;
    rows_step_ = p_.options.max_joint_step > 0.0 ? (p_.n - 1) * p_.m : 0;
  }

  const Eigen::MatrixXd& solution() const { return solution_; }
  int iterations() const { return iterations_; }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iteration, Number, Number, Number, Number, Number, Number,
                             Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iteration;
    return true;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = (p_.n - 1) * p_.m;
    m = rows_pose_ + rows_step_;
    nnz_jac = rows_pose_ * p_.m;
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
        double lower = std::isfinite(joint.lower) ? joint.lower : -kInfinity;
        double upper = std::isfinite(joint.upper) ? joint.upper : kInfinity;
        if (k == p_.n - 1 && p_.goal.kind == TrajOptGoal::Kind::Joints) lower = upper = p_.goal.joints[j];
        x_l[var(k, j)] = lower;
        x_u[var(k, j)] = upper;
      }
    }
    int row = 0;
    for (int i = 0; i < rows_pose_; ++i, ++row) {
      const double tolerance = i < 3 ? p_.options.position_tolerance : p_.options.orientation_tolerance;
      g_l[row] = -tolerance;
      g_u[row] = tolerance;
    }
    for (int i = 0; i < rows_step_; ++i, ++row)
      g_l[row] = -p_.options.max_joint_step, g_u[row] = p_.options.max_joint_step;
    return true;
  }

  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int k = 1; k < p_.n; ++k) {
      for (int j = 0; j < p_.m; ++j) x[var(k, j)] = initial_(k, j);
    }
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& value) override {
    // Line searches ask for many values and few derivatives: values skip the gradients.
    const Eigen::MatrixXd q = trajectory(x);
    value = (q.transpose() * p_.cost_matrix * q).trace();
    const double cutoff = p_.options.safety_distance + p_.options.activation_margin;
    for (const auto& sample : samples_) {
      for (const auto& entry : p_.model.signedDistances(p_.configuration(q, sample), cutoff, false)) {
        const double shortfall = p_.requiredClearance(entry.pair) - entry.distance;
        if (shortfall > 0.0) value += penalty_ * shortfall * shortfall;
      }
    }
    return true;
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* gradient) override {
    evaluatePenalty(x);
    for (int k = 1; k < p_.n; ++k) {
      for (int j = 0; j < p_.m; ++j) gradient[var(k, j)] = gradient_(k, j);
    }
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    evaluateConstraints(x);
    for (std::size_t i = 0; i < values_.size(); ++i) g[i] = values_[i];
    return true;
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* rows, Index* cols, Number* values) override {
    if (values == nullptr) {
      structure(rows, cols);
      return true;
    }
    evaluateConstraints(x);
    for (std::size_t i = 0; i < jacobian_.size(); ++i) values[i] = jacobian_[i];
    return true;
  }

  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index, Index* rows,
              Index* cols, Number* values) override {
    Index count = 0;
    if (values != nullptr) evaluatePenalty(x);
    hessian(rows, cols, values, obj_factor, count);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = trajectory(x);
  }

 private:
  Index var(int waypoint, int joint) const { return (waypoint - 1) * p_.m + joint; }

  /// Lower triangle of the Hessian: dense m x m blocks between waypoints at most 3 apart (the
  /// jerk stencil; collision samples couple neighbours only). Counts, fills structure or values.
  void hessian(Index* rows, Index* cols, Number* values, double obj_factor, Index& count) const {
    count = 0;
    for (int k = 1; k < p_.n; ++k) {
      for (int l = std::max(1, k - 3); l <= k; ++l) {
        for (int a = 0; a < p_.m; ++a) {
          for (int b = 0; b < (l == k ? a + 1 : p_.m); ++b, ++count) {
            if (rows != nullptr) rows[count] = var(k, a), cols[count] = var(l, b);
            if (values != nullptr) {
              double value = a == b ? 2.0 * p_.cost_matrix(k, l) : 0.0;
              if (k - l <= 1) value += gauss_newton_[k - l](((k - 1) * p_.m + a), b);
              values[count] = obj_factor * value;
            }
          }
        }
      }
    }
  }

  Eigen::MatrixXd trajectory(const Number* x) const {
    Eigen::MatrixXd q(p_.n, p_.m);
    for (int j = 0; j < p_.m; ++j) q(0, j) = p_.start[p_.joints[j]];
    for (int k = 1; k < p_.n; ++k) {
      for (int j = 0; j < p_.m; ++j) q(k, j) = x[var(k, j)];
    }
    return q;
  }

  void structure(Index* rows, Index* cols) const {
    Index entry = 0, row = 0;
    for (int i = 0; i < rows_pose_; ++i, ++row) {
      for (int j = 0; j < p_.m; ++j, ++entry) rows[entry] = row, cols[entry] = var(p_.n - 1, j);
    }
    for (int k = 0; k + 1 < p_.n && rows_step_; ++k) {
      for (int j = 0; j < p_.m; ++j, ++row) {
        if (k >= 1) rows[entry] = row, cols[entry++] = var(k, j);
        rows[entry] = row, cols[entry++] = var(k + 1, j);
      }
    }
  }

  /// True when x equals the point `cached` was computed at (and records x otherwise).
  bool cachedAt(const Number* x, std::vector<double>& cached) const {
    const std::size_t n = static_cast<std::size_t>((p_.n - 1) * p_.m);
    if (cached.size() == n && std::equal(cached.begin(), cached.end(), x)) return true;
    cached.assign(x, x + n);
    return false;
  }

  /// The penalty's gradient and Gauss-Newton Hessian blocks (with the cost's gradient).
  void evaluatePenalty(const Number* x) {
    if (cachedAt(x, penalty_x_)) return;
    const Eigen::MatrixXd q = trajectory(x);
    gradient_ = 2.0 * p_.cost_matrix * q;
    // gauss_newton_[d] holds the blocks (k, k - d) stacked by k: rows (k - 1) * m + a, columns b.
    for (auto& block : gauss_newton_) block = Eigen::MatrixXd::Zero((p_.n - 1) * p_.m, p_.m);
    const double cutoff = p_.options.safety_distance + p_.options.activation_margin;
    for (const auto& sample : samples_) {
      for (const auto& entry : p_.model.signedDistances(p_.configuration(q, sample), cutoff, true)) {
        const double shortfall = p_.requiredClearance(entry.pair) - entry.distance;
        if (shortfall <= 0.0) continue;
        const Eigen::VectorXd g = p_.groupGradient(entry.gradient);
        const double wa = sample.a == sample.b ? 1.0 : 1.0 - sample.t;
        const double wb = sample.a == sample.b ? 0.0 : sample.t;
        gradient_.row(sample.a) -= 2.0 * penalty_ * shortfall * wa * g.transpose();
        if (wb > 0.0) gradient_.row(sample.b) -= 2.0 * penalty_ * shortfall * wb * g.transpose();
        const Eigen::MatrixXd outer = 2.0 * penalty_ * g * g.transpose();
        if (sample.a >= 1) gauss_newton_[0].middleRows((sample.a - 1) * p_.m, p_.m) += wa * wa * outer;
        if (wb > 0.0 && sample.b >= 1) {
          gauss_newton_[0].middleRows((sample.b - 1) * p_.m, p_.m) += wb * wb * outer;
          if (sample.a >= 1) gauss_newton_[1].middleRows((sample.b - 1) * p_.m, p_.m) += wa * wb * outer;
        }
      }
    }
  }

  /// Values and Jacobian of the pose-goal and step constraints.
  void evaluateConstraints(const Number* x) {
    if (cachedAt(x, constraint_x_)) return;
    const Eigen::MatrixXd q = trajectory(x);
    values_.clear();
    jacobian_.clear();
    if (rows_pose_) {
      Eigen::VectorXd full = p_.start;
      for (int j = 0; j < p_.m; ++j) full[p_.joints[j]] = q(p_.n - 1, j);
      const auto poses = linkPoses(p_.model.robot(), full);
      const Eigen::Isometry3d& pose = poses[p_.goal.link];
      const Jacobian jac = pointJacobian(p_.model.robot(), poses, p_.goal.link, pose.translation());
      const Eigen::Vector3d position = pose.translation() - p_.goal.pose.translation();
      const Eigen::Vector3d rotation = rotationError(pose.linear(), p_.goal.pose.linear());
      const Eigen::Matrix3d map = rightJacobianInverse(rotation) * pose.linear().transpose();
      for (int i = 0; i < 6; ++i) {
        values_.push_back(i < 3 ? position[i] : rotation[i - 3]);
        for (int j = 0; j < p_.m; ++j) {
          const int column = p_.joints[j];
          jacobian_.push_back(i < 3 ? jac(i, column) : map.row(i - 3).dot(jac.block<3, 1>(3, column)));
        }
      }
    }
    for (int k = 0; k + 1 < p_.n && rows_step_; ++k) {
      for (int j = 0; j < p_.m; ++j) {
        values_.push_back(q(k + 1, j) - q(k, j));
        if (k >= 1) jacobian_.push_back(-1.0);
        jacobian_.push_back(1.0);
      }
    }
  }

  const Problem& p_;
  const std::vector<Sample>& samples_;
  Eigen::MatrixXd initial_;
  Eigen::MatrixXd solution_;
  double penalty_ = 0.0;
  int rows_pose_ = 0, rows_step_ = 0;
  int iterations_ = 0;
  std::vector<double> penalty_x_, constraint_x_;  // where the caches were computed
  Eigen::MatrixXd gradient_;
  std::array<Eigen::MatrixXd, 2> gauss_newton_;
  std::vector<double> values_, jacobian_;
};

}  // namespace vgc::detail
