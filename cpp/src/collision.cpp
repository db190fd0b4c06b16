#include "vgc/collision.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "link_pose.hpp"
#include "vgc/errors.hpp"
#include "vgc/kinematics.hpp"

namespace vgc {
namespace {

using Geometry = std::shared_ptr<fcl::CollisionGeometryd>;

const Eigen::Isometry3d kIdentity = Eigen::Isometry3d::Identity();

/// GJK convergence tolerance (m): FCL's default of 1e-6 leaves distances too noisy to
/// difference for gradients.
constexpr double kGjkTolerance = 1e-10;
/// Below this separation (m) the pair is treated as in contact and measured by penetration.
constexpr double kContactTolerance = 1e-9;

Geometry makeGeometry(const Shape& shape) {
  switch (shape.type) {
    case ShapeType::Box:
      return std::make_shared<fcl::Boxd>(shape.box_size);
    case ShapeType::Sphere:
      return std::make_shared<fcl::Sphered>(shape.radius);
    case ShapeType::Cylinder:
      return std::make_shared<fcl::Cylinderd>(shape.radius, shape.length);
    case ShapeType::Capsule:
      return std::make_shared<fcl::Capsuled>(shape.radius, shape.length);
  }
  return nullptr;
}

bool collide(const fcl::CollisionGeometryd& a, const fcl::Transform3d& ta, const fcl::CollisionGeometryd& b,
             const fcl::Transform3d& tb) {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&a, ta, &b, tb, request, result);
  return result.isCollision();
}

/// The squared gap between two axis-aligned boxes, whose root is a lower bound on the distance
/// between what they hold.
double squaredBoxGap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  double squared = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double gap = std::max(a.min()[k] - b.max()[k], b.min()[k] - a.max()[k]);
    if (gap > 0.0) squared += gap * gap;
  }
  return squared;
}

/// Whether that gap exceeds `cutoff` (not negative). The inner loop of the boolean check, so it
/// stops at the first axis beyond the cutoff (squaredBoxGap in its place cost it 29% more).
bool boxesApart(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b, double cutoff) {
  double squared = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double gap = std::max(a.min()[k] - b.max()[k], b.min()[k] - a.max()[k]);
    if (gap > cutoff) return true;
    if (gap > 0.0) squared += gap * gap;
  }
  return squared > cutoff * cutoff;
}

/// The widest separating-axis gap between two oriented boxes (poses and half extents): the face
/// normals of each and the 9 cross products of their edges. Along any unit axis, the distance
/// between two sets is at least the gap between their projections. The search stops at the first
/// gap beyond `enough`, for a caller asking only whether the widest one is.
double orientedBoxGap(const Eigen::Isometry3d& pose_a, const Eigen::Vector3d& half_a, const Eigen::Isometry3d& pose_b,
                      const Eigen::Vector3d& half_b, double enough = INFINITY) {
  const Eigen::Matrix3d rotation = pose_a.linear().transpose() * pose_b.linear();  // b's axes in a's frame
  const Eigen::Matrix3d magnitude = rotation.cwiseAbs();
  const Eigen::Vector3d offset = pose_a.linear().transpose() * (pose_b.translation() - pose_a.translation());
  double gap = 0.0;
  for (int i = 0; i < 3; ++i) {
    gap = std::max(gap, std::abs(offset[i]) - half_a[i] - magnitude.row(i).dot(half_b));
    gap = std::max(gap, std::abs(rotation.col(i).dot(offset)) - magnitude.col(i).dot(half_a) - half_b[i]);
  }
  if (gap > enough) return gap;
  // Axis a_i x b_j, in a's frame (0 in component i, -R(i2, j) in i1, R(i1, j) in i2) and, as
  // (R^T a_i) x e_j, in b's frame (|R(i, j2)| in j1, |R(i, j1)| in j2): Gottschalk's closed forms.
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double length = std::sqrt(rotation(i1, j) * rotation(i1, j) + rotation(i2, j) * rotation(i2, j));
      if (length < 1e-6) continue;  // parallel edges: a face normal above separates as well
      const double radius_a = half_a[i1] * magnitude(i2, j) + half_a[i2] * magnitude(i1, j);
      const double radius_b = half_b[j1] * magnitude(i, j2) + half_b[j2] * magnitude(i, j1);
      const double centre = std::abs(offset[i2] * rotation(i1, j) - offset[i1] * rotation(i2, j));
      gap = std::max(gap, (centre - radius_a - radius_b) / length);
      if (gap > enough) return gap;
    }
  }
  return gap;
}

/// The closest points of segments [p0, p1] and [q0, q1] (Ericson, Real-Time Collision Detection
/// 5.1.9, which also covers parallel segments).
void closestSegmentPoints(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                          const Eigen::Vector3d& q1, Eigen::Vector3d& on_p, Eigen::Vector3d& on_q) {
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double c = d1.dot(r), b = d1.dot(d2), denominator = a * e - b * b;
  double s = denominator > 1e-14 * a * e ? std::clamp((b * f - c * e) / denominator, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0, s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0, s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  on_p = p0 + s * d1;
  on_q = q0 + t * d2;
}

/// The 8 vertices of a box in the frame its pose maps to; vertex v has +half along axis k where
/// bit k of v is set.
std::array<Eigen::Vector3d, 8> boxVertices(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half) {
  std::array<Eigen::Vector3d, 8> vertices;
  for (int v = 0; v < 8; ++v) {
    vertices[v] = pose * Eigen::Vector3d((v & 1) ? half.x() : -half.x(), (v & 2) ? half.y() : -half.y(),
                                         (v & 4) ? half.z() : -half.z());
  }
  return vertices;
}

/// The exact distance between two disjoint boxes, with its witness points. The closest points of
/// two convex polytopes lie on a vertex of one (against the other solid box) or on an edge of each,
/// so the minimum over those is exact; FCL 0.7's GJK is not, and returns up to twice the distance
/// of exactly aligned boxes (docs/collision.md). The search ends once it reaches `lower_bound`
/// (orientedBoxGap): nothing can come nearer. Candidates compare by squared distance.
double disjointBoxDistance(const Eigen::Isometry3d& pose_a, const Eigen::Vector3d& half_a,
                           const Eigen::Isometry3d& pose_b, const Eigen::Vector3d& half_b, double lower_bound,
                           Eigen::Vector3d& point_a, Eigen::Vector3d& point_b) {
  const auto vertices_a = boxVertices(pose_a, half_a), vertices_b = boxVertices(pose_b, half_b);
  double best_squared = INFINITY;
  // A vertex of one box against the other solid box: clamp it in that box's frame, where the
  // distance is the same.
  auto vertices = [&](const std::array<Eigen::Vector3d, 8>& corners, const Eigen::Isometry3d& other,
                      const Eigen::Vector3d& other_half, Eigen::Vector3d& on_this, Eigen::Vector3d& on_other) {
    const Eigen::Isometry3d into_other = other.inverse();
    for (const Eigen::Vector3d& corner : corners) {
      const Eigen::Vector3d in_other = into_other * corner;
      const Eigen::Vector3d clamped = in_other.cwiseMax(-other_half).cwiseMin(other_half);
      const double squared = (in_other - clamped).squaredNorm();
      if (squared < best_squared) best_squared = squared, on_this = corner, on_other = other * clamped;
    }
  };
  vertices(vertices_a, pose_b, half_b, point_a, point_b);
  vertices(vertices_b, pose_a, half_a, point_b, point_a);
  // Within rounding of the bound, the nearest vertex is the answer (a face faces it).
  const double reached = lower_bound + 1e-12;
  double best = std::sqrt(best_squared);
  if (best <= reached) return best;
  // The 12 edges as vertex pairs (boxVertices' numbering): along x, then y, then z, four each.
  static constexpr std::array<std::pair<int, int>, 12> kEdges = {
      {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};
  std::array<Eigen::Vector3d, 12> middles_b;
  for (int j = 0; j < 12; ++j) middles_b[j] = 0.5 * (vertices_b[kEdges[j].first] + vertices_b[kEdges[j].second]);
  Eigen::Vector3d on_a, on_b;
  for (int i = 0; i < 12; ++i) {
    const auto [a0, a1] = kEdges[i];
    const Eigen::Vector3d middle_a = 0.5 * (vertices_a[a0] + vertices_a[a1]);
    for (int j = 0; j < 12; ++j) {
      // Edges whose enclosing spheres lie farther apart than the best so far cannot do better.
      const double reach = best + half_a[i / 4] + half_b[j / 4];
      if ((middle_a - middles_b[j]).squaredNorm() >= reach * reach) continue;
      const auto [b0, b1] = kEdges[j];
      closestSegmentPoints(vertices_a[a0], vertices_a[a1], vertices_b[b0], vertices_b[b1], on_a, on_b);
      const double squared = (on_a - on_b).squaredNorm();
      if (squared < best_squared) {
        best_squared = squared, best = std::sqrt(squared), point_a = on_a, point_b = on_b;
        if (best <= reached) return best;
      }
    }
  }
  return best;
}

/// Signed distance with witness points. Disjoint boxes are measured exactly here. Otherwise it
/// avoids FCL 0.7's signed-distance paths: GST_INDEP aborts on some penetrating box-capsule pairs,
/// and libccd's EPA (behind `enable_signed_distance`) trips an assertion on coplanar box faces,
/// e.g. a box at exactly 45 degrees. Separation comes from plain GJK distance (or FCL's analytic pair formulas);
/// penetration from FCL's contact query (analytic for box-box and spheres, MPR otherwise).
double signedDistance(const fcl::CollisionGeometryd& a, const fcl::Transform3d& ta, const fcl::CollisionGeometryd& b,
                      const fcl::Transform3d& tb, Eigen::Vector3d& point_a, Eigen::Vector3d& point_b) {
  if (a.getNodeType() == fcl::GEOM_BOX && b.getNodeType() == fcl::GEOM_BOX) {
    const Eigen::Vector3d half_a = 0.5 * static_cast<const fcl::Boxd&>(a).side;
    const Eigen::Vector3d half_b = 0.5 * static_cast<const fcl::Boxd&>(b).side;
    // A separating axis proves the boxes disjoint; touching or overlapping ones go to FCL below.
    const double gap = orientedBoxGap(ta, half_a, tb, half_b);
    if (gap > 0.0) return disjointBoxDistance(ta, half_a, tb, half_b, gap, point_a, point_b);
  }
  fcl::DistanceRequestd request(true, false);
  request.distance_tolerance = kGjkTolerance;
  fcl::DistanceResultd result;
  fcl::distance(&a, ta, &b, tb, request, result);
  if (result.min_distance > kContactTolerance) {
    point_a = result.nearest_points[0];
    point_b = result.nearest_points[1];
    return result.min_distance;
  }
  // Box-box contacts come as a manifold of points with their own depths: take the deepest.
  fcl::CollisionRequestd contact_request(8, true);
  fcl::CollisionResultd contact_result;
  fcl::collide(&a, ta, &b, tb, contact_request, contact_result);
  if (contact_result.numContacts() == 0) {
    // Touching within the tolerance but not overlapping.
    point_a = result.nearest_points[0];
    point_b = result.nearest_points[1];
    return std::max(result.min_distance, 0.0);
  }
  std::size_t deepest = 0;
  for (std::size_t i = 1; i < contact_result.numContacts(); ++i) {
    if (contact_result.getContact(i).penetration_depth > contact_result.getContact(deepest).penetration_depth) {
      deepest = i;
    }
  }
  const auto& contact = contact_result.getContact(deepest);
  // FCL's contact normal points from the first body into the second; pos lies midway.
  point_a = contact.pos + 0.5 * contact.penetration_depth * contact.normal;
  point_b = contact.pos - 0.5 * contact.penetration_depth * contact.normal;
  return -contact.penetration_depth;
}

fcl::Transform3d toFcl(const Eigen::Isometry3d& pose) {
  fcl::Transform3d transform = fcl::Transform3d::Identity();
  transform.linear() = pose.linear();
  transform.translation() = pose.translation();
  return transform;
}

Eigen::Vector3d halfExtent(const Shape& shape) {
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (shape.type) {
    case ShapeType::Box:
      half = 0.5 * shape.box_size;
      break;
    case ShapeType::Sphere:
      half.setConstant(shape.radius);
      break;
    case ShapeType::Cylinder:
      half = Eigen::Vector3d(shape.radius, shape.radius, 0.5 * shape.length);
      break;
    case ShapeType::Capsule:
      half = Eigen::Vector3d(shape.radius, shape.radius, 0.5 * shape.length + shape.radius);
      break;
  }
  return half;
}

/// The axis-aligned box holding a shape of the given half extents at `pose`.
Eigen::AlignedBox3d boundingBox(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half_extent) {
  const Eigen::Vector3d extent = pose.linear().cwiseAbs() * half_extent;
  return Eigen::AlignedBox3d(pose.translation() - extent, pose.translation() + extent);
}

}  // namespace

std::string describeCollision(const CollisionModel& model, const Eigen::VectorXd& q) {
  model.robot().checkConfiguration(q, "describeCollision");
  const std::vector<SignedDistance> overlaps = model.signedDistances(q, 0.0, false);
  const auto deepest = std::min_element(overlaps.begin(), overlaps.end(),
                                        [](const auto& a, const auto& b) { return a.distance < b.distance; });
  if (deepest == overlaps.end()) return "";
  const auto& links = model.robot().links();
  const std::string other =
      deepest->object >= 0 ? "'" + model.objects()[deepest->object].id + "'" : links[deepest->other_link].name;
  char depth[32];
  const double millimetres = std::max(0.0, -1e3 * deepest->distance);                     // a touching pair: 0, not -0
  std::snprintf(depth, sizeof depth, millimetres >= 0.1 ? "%.1f" : "%.3f", millimetres);  // 1 um: not 0.0
  return links[deepest->link].name + " and " + other + " overlap by " + depth + " mm";
}

double separationLowerBound(const Primitive& a, const Primitive& b) {
  a.shape.validate("separationLowerBound", "a");
  b.shape.validate("separationLowerBound", "b");
  validatePose(a.pose, "separationLowerBound", "a");
  validatePose(b.pose, "separationLowerBound", "b");
  return orientedBoxGap(a.pose, halfExtent(a.shape), b.pose, halfExtent(b.shape));
}

double primitiveSignedDistance(const Primitive& a, const Primitive& b, Eigen::Vector3d* point_a,
                               Eigen::Vector3d* point_b) {
  a.shape.validate("primitiveSignedDistance", "a");
  b.shape.validate("primitiveSignedDistance", "b");
  validatePose(a.pose, "primitiveSignedDistance", "a");
  validatePose(b.pose, "primitiveSignedDistance", "b");
  Eigen::Vector3d pa, pb;
  const double distance =
      signedDistance(*makeGeometry(a.shape), toFcl(a.pose), *makeGeometry(b.shape), toFcl(b.pose), pa, pb);
  if (point_a) *point_a = pa;
  if (point_b) *point_b = pb;
  return distance;
}

struct CollisionModel::Impl {
  struct RobotPrimitive {
    int link;
    int index;  // within the link's collision geometry
    Eigen::Isometry3d local;
    Geometry geometry;
    Eigen::Vector3d half_extent;  // of the shape's own bounding box
    bool is_box;                  // a box, so half_extent is the shape itself
    bool local_rotated;           // whether `local` turns the shape in its link's frame at all
  };
  struct Obstacle {
    Geometry geometry;
    fcl::Transform3d pose;
    Eigen::AlignedBox3d box;
    Eigen::Vector3d half_extent;  // of the shape's own bounding box
    bool is_box;                  // a box, so half_extent is the shape itself
  };
  std::vector<RobotPrimitive> primitives;
  std::vector<int> moving_primitives;  // those some joint moves: no joint moves the others' poses
  bool fixed_part_collides = false;    // a primitive no joint moves overlaps an obstacle
  std::vector<Obstacle> obstacles;
  Eigen::AlignedBox3d obstacles_box;            // the axis-aligned box holding every obstacle (empty for none)
  std::vector<std::pair<int, int>> self_pairs;  // primitive indices of non-allowed link pairs
  // reach(j, p): how far (m) primitive p can move per unit of joint j (lever arm bound).
  Eigen::MatrixXd reach;
  // self_reach(j, s): how fast (m per unit of joint j) self pair s's gap can change: the reach of
  // the primitive that j moves without the other (0 for a joint above both, which moves them rigidly).
  Eigen::MatrixXd self_reach;

  /// Robot primitives placed by forward kinematics, with their axis-aligned boxes in the base frame.
  struct Placed {
    std::vector<fcl::Transform3d> poses;
    std::vector<Eigen::AlignedBox3d> boxes;
  };

  Placed place(const std::vector<Eigen::Isometry3d>& poses) const {
    Placed placed;
    place(poses, placed);
    return placed;
  }
  /// place into `placed`, reusing its storage.
  void place(const std::vector<Eigen::Isometry3d>& poses, Placed& placed) const {
    placed.poses.resize(primitives.size());
    placed.boxes.resize(primitives.size());
    for (std::size_t i = 0; i < primitives.size(); ++i) {
      placePrimitive(poses, i, placed.poses[i]);
      placed.boxes[i] = boundingBox(placed.poses[i], primitives[i].half_extent);
    }
  }
  /// Primitive i's pose, given the link poses. Composed by parts: Eigen multiplies two isometries
  /// as 4 x 4 matrices.
  void placePrimitive(const std::vector<Eigen::Isometry3d>& poses, std::size_t i, Eigen::Isometry3d& pose) const {
    const Eigen::Isometry3d& link = poses[primitives[i].link];
    const Eigen::Isometry3d& local = primitives[i].local;
    if (primitives[i].local_rotated) {
      pose.linear().noalias() = link.linear() * local.linear();
    } else {
      pose.linear() = link.linear();
    }
    pose.translation().noalias() = link.linear() * local.translation();
    pose.translation() += link.translation();
    pose.makeAffine();
  }

  /// inCollision's storage, one per thread, so that a check allocates nothing.
  struct Scratch {
    std::vector<Eigen::Isometry3d> poses;  // link poses
    Placed placed;
    std::vector<char> link_placed;  // which of `poses` this check has placed so far
    std::vector<char> is_placed;    // which of `placed`
    std::vector<int> unplaced;      // a link's ancestors not placed yet
    /// The pair that decided this thread's last colliding check, tried first in the next one: a
    /// planner's consecutive checks mostly hit the same pair (states along one motion, samples near
    /// one obstacle). Set by the model `hint_owner`.
    const Impl* hint_owner = nullptr;
    std::size_t hint_primitive = 0;  // with obstacle hint_obstacle,
    std::size_t hint_obstacle = 0;
    std::size_t hint_self_pair = kNoSelfPair;  // or this self pair
  };
  static constexpr std::size_t kNoSelfPair = static_cast<std::size_t>(-1);

  /// inCollision. Not inlined there, where the compiler would fetch the thread-local storage's
  /// address again at each use (a call to __tls_get_addr each, in a shared library). The hint only
  /// orders the tests, and links and primitives are placed when a test first needs them, so that a
  /// colliding check stops before placing the others (most of a planner's checks collide).
  [[gnu::noinline]] bool collides(const RobotModel& robot, const Eigen::VectorXd& q, Scratch& scratch) const {
    robot.checkConfiguration(q, "inCollision");
    if (fixed_part_collides) return true;
    const std::vector<Link>& links = robot.links();
    scratch.poses.resize(links.size());
    scratch.link_placed.assign(links.size(), 0);
    auto placeLinkOnce = [&](int link) {
      scratch.unplaced.clear();
      for (int l = link; l >= 0 && !scratch.link_placed[l]; l = links[l].parent) scratch.unplaced.push_back(l);
      for (auto l = scratch.unplaced.rbegin(); l != scratch.unplaced.rend(); ++l) {
        const int parent = links[*l].parent;
        detail::placeLink(links[*l], parent >= 0 ? scratch.poses[parent] : kIdentity, q, scratch.poses[*l]);
        scratch.link_placed[*l] = 1;
      }
    };
    Placed& placed = scratch.placed;
    placed.poses.resize(primitives.size());
    placed.boxes.resize(primitives.size());
    scratch.is_placed.assign(primitives.size(), 0);
    auto placeOnce = [&](std::size_t i) {
      if (scratch.is_placed[i]) return;
      scratch.is_placed[i] = 1;
      placeLinkOnce(primitives[i].link);
      placePrimitive(scratch.poses, i, placed.poses[i]);
      placed.boxes[i] = boundingBox(placed.poses[i], primitives[i].half_extent);
    };
    auto hitsObstacle = [&](std::size_t i, std::size_t k) {
      placeOnce(i);
      return overlaps(placed, i, obstacles[k]);
    };
    auto hitsSelf = [&](std::size_t s) {
      placeOnce(self_pairs[s].first);
      placeOnce(self_pairs[s].second);
      return overlaps(placed, self_pairs[s].first, self_pairs[s].second);
    };
    // Range-checked: a model built where a destroyed one was shares its address.
    if (scratch.hint_owner == this) {
      if (scratch.hint_self_pair == kNoSelfPair
              ? scratch.hint_primitive < primitives.size() && scratch.hint_obstacle < obstacles.size() &&
                    hitsObstacle(scratch.hint_primitive, scratch.hint_obstacle)
              : scratch.hint_self_pair < self_pairs.size() && hitsSelf(scratch.hint_self_pair)) {
        return true;
      }
    }
    auto remember = [&](std::size_t primitive, std::size_t obstacle, std::size_t self_pair) {
      scratch.hint_owner = this;
      scratch.hint_primitive = primitive, scratch.hint_obstacle = obstacle, scratch.hint_self_pair = self_pair;
      return true;
    };
    for (const int i : moving_primitives) {
      placeOnce(i);
      if (boxesApart(placed.boxes[i], obstacles_box, 0.0)) continue;  // clear of every obstacle
      for (std::size_t k = 0; k < obstacles.size(); ++k) {
        if (overlaps(placed, i, obstacles[k])) return remember(i, k, kNoSelfPair);
      }
    }
    for (std::size_t s = 0; s < self_pairs.size(); ++s) {
      if (hitsSelf(s)) return remember(0, 0, s);
    }
    return false;
  }

  /// Whether placed primitive i overlaps an obstacle.
  bool primitiveHitsObstacle(const Placed& placed, std::size_t i) const {
    for (const auto& obstacle : obstacles) {
      if (overlaps(placed, i, obstacle)) return true;
    }
    return false;
  }
  /// Whether placed primitive i overlaps `obstacle`. Past the broad phase, two boxes overlap: its
  /// separating-axis test is exact for them.
  bool overlaps(const Placed& placed, std::size_t i, const Obstacle& obstacle) const {
    if (apart(placed, i, obstacle, 0.0)) return false;
    return (primitives[i].is_box && obstacle.is_box) ||
           collide(*primitives[i].geometry, placed.poses[i], *obstacle.geometry, obstacle.pose);
  }
  /// Whether placed primitives a and b overlap.
  bool overlaps(const Placed& placed, std::size_t a, std::size_t b) const {
    if (apart(placed, a, b, 0.0)) return false;
    return (primitives[a].is_box && primitives[b].is_box) ||
           collide(*primitives[a].geometry, placed.poses[a], *primitives[b].geometry, placed.poses[b]);
  }

  /// Whether the broad phase proves primitive i more than `cutoff` from the obstacle: the gap of
  /// their axis-aligned boxes, then of their oriented boxes (cutoff 0: disjoint).
  bool apart(const Placed& placed, std::size_t i, const Obstacle& obstacle, double cutoff) const {
    return boxesApart(placed.boxes[i], obstacle.box, cutoff) ||
           orientedBoxGap(placed.poses[i], primitives[i].half_extent, obstacle.pose, obstacle.half_extent, cutoff) >
               cutoff;
  }
  /// The same for primitives a and b.
  bool apart(const Placed& placed, std::size_t a, std::size_t b, double cutoff) const {
    return boxesApart(placed.boxes[a], placed.boxes[b], cutoff) ||
           orientedBoxGap(placed.poses[a], primitives[a].half_extent, placed.poses[b], primitives[b].half_extent,
                          cutoff) > cutoff;
  }

  /// A lower bound (m) on the distance between two placed shapes (poses, half extents of their own
  /// boxes, axis-aligned boxes): their signed distance, unless the broad phase proves them more than
  /// `cutoff` apart: then the axis-aligned boxes' gap, or where that falls short of the cutoff, the
  /// oriented boxes' wider one.
  static double separation(const fcl::CollisionGeometryd& a, const Eigen::Isometry3d& pose_a,
                           const Eigen::Vector3d& half_a, const Eigen::AlignedBox3d& box_a,
                           const fcl::CollisionGeometryd& b, const Eigen::Isometry3d& pose_b,
                           const Eigen::Vector3d& half_b, const Eigen::AlignedBox3d& box_b, double cutoff) {
    if (cutoff < INFINITY) {
      const double box_gap = std::sqrt(squaredBoxGap(box_a, box_b));
      const double gap = box_gap > cutoff ? box_gap : std::max(box_gap, orientedBoxGap(pose_a, half_a, pose_b, half_b));
      if (gap > cutoff) return gap;
    }
    Eigen::Vector3d point_a, point_b;
    return signedDistance(a, pose_a, b, pose_b, point_a, point_b);
  }

  /// How far (m) each primitive can move along a straight joint-space motion of |dq| = `joint_motion`.
  Eigen::RowVectorXd primitiveMotionBounds(const RobotModel& robot, const Eigen::VectorXd& joint_motion,
                                           const char* caller) const {
    if (joint_motion.size() != robot.dof() || !joint_motion.allFinite()) {
      throw InvalidInput(caller, "joint_motion", "expected " + std::to_string(robot.dof()) + " finite values");
    }
    return joint_motion.cwiseAbs().transpose() * reach;
  }
};

CollisionModel::CollisionModel(std::shared_ptr<const RobotModel> robot, std::vector<WorldObject> objects)
    : robot_(std::move(robot)), objects_(std::move(objects)), impl_(std::make_unique<Impl>()) {
  if (!robot_) throw InvalidInput("CollisionModel", "robot", "no robot given");
  std::map<std::string, int> ids;
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    const WorldObject& object = objects_[i];
    const std::string field = "objects[" + std::to_string(i) + "] '" + object.id + "'";
    if (object.id.empty()) throw InvalidInput("CollisionModel", field, "empty id");
    if (!ids.emplace(object.id, static_cast<int>(i)).second)
      throw InvalidInput("CollisionModel", field, "duplicate id");
    object.shape.validate("CollisionModel", field);
    validatePose(object.pose, "CollisionModel", field + " pose");
    impl_->obstacles.push_back({makeGeometry(object.shape), toFcl(object.pose),
                                boundingBox(object.pose, halfExtent(object.shape)), halfExtent(object.shape),
                                object.shape.type == ShapeType::Box});
  }
  impl_->obstacles_box.setEmpty();
  for (const auto& obstacle : impl_->obstacles) impl_->obstacles_box.extend(obstacle.box);
  const auto& links = robot_->links();
  for (std::size_t link = 0; link < links.size(); ++link) {
    for (std::size_t k = 0; k < links[link].collision.size(); ++k) {
      const Primitive& primitive = links[link].collision[k];
      impl_->primitives.push_back({static_cast<int>(link), static_cast<int>(k), primitive.pose,
                                   makeGeometry(primitive.shape), halfExtent(primitive.shape),
                                   primitive.shape.type == ShapeType::Box,
                                   primitive.pose.linear() != Eigen::Matrix3d::Identity()});
    }
  }
  // A primitive whose link no joint moves has one pose: whether it hits an obstacle is decided once.
  const Impl::Placed placed = impl_->place(linkPoses(*robot_, robot_->defaultConfiguration()));
  for (std::size_t p = 0; p < impl_->primitives.size(); ++p) {
    if (!robot_->chain(impl_->primitives[p].link).empty()) {
      impl_->moving_primitives.push_back(static_cast<int>(p));
    } else {
      impl_->fixed_part_collides |= impl_->primitiveHitsObstacle(placed, p);
    }
  }
  for (std::size_t a = 0; a < impl_->primitives.size(); ++a) {
    for (std::size_t b = a + 1; b < impl_->primitives.size(); ++b) {
      if (!robot_->isCollisionAllowed(impl_->primitives[a].link, impl_->primitives[b].link)) {
        impl_->self_pairs.emplace_back(static_cast<int>(a), static_cast<int>(b));
      }
    }
  }
  computeReach();
}

CollisionModel::~CollisionModel() = default;

void CollisionModel::computeReach() {
  // A point of primitive p lies at most (sum of the segment offsets from joint j's link down to
  // p's link, a slide's furthest travel included) + (p's offset in its link) + (p's bounding radius)
  // from joint j's origin, within the limits; a revolute joint moves it by at most that per radian,
  // a prismatic by 1 per metre.
  const auto& links = robot_->links();
  impl_->reach = Eigen::MatrixXd::Zero(robot_->dof(), static_cast<Eigen::Index>(impl_->primitives.size()));
  for (std::size_t p = 0; p < impl_->primitives.size(); ++p) {
    const auto& primitive = impl_->primitives[p];
    const Shape& shape = links[primitive.link].collision[primitive.index].shape;
    double lever = primitive.local.translation().norm() + shape.boundingRadius();
    for (int link = primitive.link; link >= 0; link = links[link].parent) {
      const int joint = links[link].joint;
      const bool slide = joint >= 0 && robot_->joints()[joint].type == JointType::Prismatic;
      if (joint >= 0) impl_->reach(joint, p) = slide ? 1.0 : lever;
      lever += links[link].origin.p.Norm();
      if (slide) lever += std::max(std::abs(robot_->joints()[joint].lower), std::abs(robot_->joints()[joint].upper));
    }
  }
  // A self pair's gap changes only with the joints that move one of its primitives without the other.
  impl_->self_reach = Eigen::MatrixXd::Zero(robot_->dof(), static_cast<Eigen::Index>(impl_->self_pairs.size()));
  for (std::size_t s = 0; s < impl_->self_pairs.size(); ++s) {
    const auto [a, b] = impl_->self_pairs[s];
    const std::vector<int>& chain_a = robot_->chain(impl_->primitives[a].link);
    const std::vector<int>& chain_b = robot_->chain(impl_->primitives[b].link);
    auto moves = [](const std::vector<int>& chain, int joint) {
      return std::find(chain.begin(), chain.end(), joint) != chain.end();
    };
    for (int joint : chain_a) {
      if (!moves(chain_b, joint)) impl_->self_reach(joint, static_cast<Eigen::Index>(s)) += impl_->reach(joint, a);
    }
    for (int joint : chain_b) {
      if (!moves(chain_a, joint)) impl_->self_reach(joint, static_cast<Eigen::Index>(s)) += impl_->reach(joint, b);
    }
  }
}

int CollisionModel::pairCount() const {
  return static_cast<int>(impl_->primitives.size() * impl_->obstacles.size() + impl_->self_pairs.size());
}

double CollisionModel::motionBound(const Eigen::VectorXd& joint_motion) const {
  const Eigen::RowVectorXd bounds = impl_->primitiveMotionBounds(*robot_, joint_motion, "motionBound");
  return bounds.size() > 0 ? bounds.maxCoeff() : 0.0;
}

Eigen::VectorXd CollisionModel::pairMotionBounds(const Eigen::VectorXd& joint_motion) const {
  const Eigen::RowVectorXd bounds = impl_->primitiveMotionBounds(*robot_, joint_motion, "pairMotionBounds");
  const Eigen::Index objects = static_cast<Eigen::Index>(impl_->obstacles.size());
  Eigen::VectorXd pairs(pairCount());
  for (Eigen::Index p = 0; p < bounds.size(); ++p) pairs.segment(p * objects, objects).setConstant(bounds[p]);
  pairs.tail(static_cast<Eigen::Index>(impl_->self_pairs.size())) =
      (joint_motion.cwiseAbs().transpose() * impl_->self_reach).transpose();
  return pairs;
}

int CollisionModel::objectIndex(const std::string& id) const {
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    if (objects_[i].id == id) return static_cast<int>(i);
  }
  throw InvalidInput("scene", "object", "unknown object '" + id + "'");
}

bool CollisionModel::inCollision(const Eigen::VectorXd& q) const {
  thread_local Impl::Scratch scratch;
  return impl_->collides(*robot_, q, scratch);
}

std::vector<SignedDistance> CollisionModel::signedDistances(const Eigen::VectorXd& q, double cutoff,
                                                            bool with_gradients) const {
  // Negative cutoffs would read as penetrations where there are none (minimumDistance's default).
  if (!(std::isfinite(cutoff) && cutoff >= 0.0)) {
    throw InvalidInput("signedDistances", "cutoff", "must be finite and not negative");
  }
  const auto poses = linkPoses(*robot_, q, "signedDistances");
  const auto placed = impl_->place(poses);
  std::vector<SignedDistance> distances;
  auto finish = [&](SignedDistance& entry, const Eigen::Vector3d& other_center) {
    const Eigen::Vector3d difference = entry.point - entry.other_point;
    const double gap = difference.norm();
    if (gap > 1e-9) {
      entry.normal = entry.distance >= 0.0 ? Eigen::Vector3d(difference / gap) : Eigen::Vector3d(-difference / gap);
    } else {
      // Touching: no witness direction, so move away from the other body's centre.
      const Eigen::Vector3d away = entry.point - other_center;
      entry.normal = away.norm() > 1e-12 ? Eigen::Vector3d(away.normalized()) : Eigen::Vector3d::UnitZ();
    }
    if (with_gradients) {
      entry.gradient =
          (entry.normal.transpose() * pointJacobian(*robot_, poses, entry.link, entry.point).topRows<3>()).transpose();
      if (entry.other_link >= 0) {
        entry.gradient -=
            (entry.normal.transpose() * pointJacobian(*robot_, poses, entry.other_link, entry.other_point).topRows<3>())
                .transpose();
      }
    }
    distances.push_back(std::move(entry));
  };
  for (std::size_t i = 0; i < impl_->primitives.size(); ++i) {
    const auto& primitive = impl_->primitives[i];
    for (std::size_t k = 0; k < impl_->obstacles.size(); ++k) {
      const auto& obstacle = impl_->obstacles[k];
      if (impl_->apart(placed, i, obstacle, cutoff)) continue;
      SignedDistance entry;
      entry.link = primitive.link;
      entry.primitive = primitive.index;
      entry.object = static_cast<int>(k);
      entry.pair = static_cast<int>(i * impl_->obstacles.size() + k);
      entry.distance = signedDistance(*primitive.geometry, placed.poses[i], *obstacle.geometry, obstacle.pose,
                                      entry.point, entry.other_point);
      if (entry.distance <= cutoff) finish(entry, obstacle.pose.translation());
    }
  }
  const int first_self_pair = static_cast<int>(impl_->primitives.size() * impl_->obstacles.size());
  for (std::size_t s = 0; s < impl_->self_pairs.size(); ++s) {
    const auto [a, b] = impl_->self_pairs[s];
    if (impl_->apart(placed, a, b, cutoff)) continue;
    SignedDistance entry;
    entry.pair = first_self_pair + static_cast<int>(s);
    entry.link = impl_->primitives[a].link;
    entry.primitive = impl_->primitives[a].index;
    entry.other_link = impl_->primitives[b].link;
    entry.other_primitive = impl_->primitives[b].index;
    entry.distance = signedDistance(*impl_->primitives[a].geometry, placed.poses[a], *impl_->primitives[b].geometry,
                                    placed.poses[b], entry.point, entry.other_point);
    if (entry.distance <= cutoff) finish(entry, placed.poses[b].translation());
  }
  return distances;
}

std::vector<double> CollisionModel::pairDistances(const Eigen::VectorXd& q, const std::vector<int>& pairs,
                                                  double cutoff) const {
  const int count = pairCount();
  for (int pair : pairs) {
    if (pair < 0 || pair >= count) {
      throw InvalidInput("pairDistances", "pairs",
                         "index " + std::to_string(pair) + " is not in [0, " + std::to_string(count) + ")");
    }
  }
  if (!(cutoff >= 0.0)) throw InvalidInput("pairDistances", "cutoff", "must not be negative or NaN");
  thread_local std::vector<Eigen::Isometry3d> storage;  // the dense check's inner loop: no allocation
  std::vector<Eigen::Isometry3d>& poses = storage;
  linkPoses(*robot_, q, poses, "pairDistances");
  const auto& primitives = impl_->primitives;
  // Primitive i's pose and axis-aligned box.
  auto placed = [&](int i) {
    std::pair<Eigen::Isometry3d, Eigen::AlignedBox3d> pose_and_box;
    impl_->placePrimitive(poses, i, pose_and_box.first);
    pose_and_box.second = boundingBox(pose_and_box.first, primitives[i].half_extent);
    return pose_and_box;
  };
  const int objects = static_cast<int>(impl_->obstacles.size());
  const int first_self_pair = static_cast<int>(primitives.size()) * objects;
  std::vector<double> distances;
  distances.reserve(pairs.size());
  for (int pair : pairs) {
    if (pair < first_self_pair) {
      const auto& primitive = primitives[pair / objects];
      const auto& obstacle = impl_->obstacles[pair % objects];
      const auto [pose, box] = placed(pair / objects);
      distances.push_back(Impl::separation(*primitive.geometry, pose, primitive.half_extent, box, *obstacle.geometry,
                                           obstacle.pose, obstacle.half_extent, obstacle.box, cutoff));
    } else {
      const auto [a, b] = impl_->self_pairs[pair - first_self_pair];
      const auto [pose_a, box_a] = placed(a);
      const auto [pose_b, box_b] = placed(b);
      distances.push_back(Impl::separation(*primitives[a].geometry, pose_a, primitives[a].half_extent, box_a,
                                           *primitives[b].geometry, pose_b, primitives[b].half_extent, box_b, cutoff));
    }
  }
  return distances;
}

double CollisionModel::minimumDistance(const Eigen::VectorXd& q, double cutoff) const {
  robot_->checkConfiguration(q, "minimumDistance");
  double minimum = cutoff;
  for (const auto& entry : signedDistances(q, cutoff, false)) minimum = std::min(minimum, entry.distance);
  return minimum;
}

std::vector<bool> CollisionModel::inCollisionBatch(const Eigen::MatrixXd& trajectory) const {
  robot_->checkConfigurations(trajectory, "inCollisionBatch");
  std::vector<bool> result(trajectory.rows());
  for (Eigen::Index row = 0; row < trajectory.rows(); ++row) result[row] = inCollision(trajectory.row(row).transpose());
  return result;
}

std::vector<std::vector<SignedDistance>> CollisionModel::signedDistancesBatch(const Eigen::MatrixXd& trajectory,
                                                                              double cutoff,
                                                                              bool with_gradients) const {
  robot_->checkConfigurations(trajectory, "signedDistancesBatch");
  if (!(std::isfinite(cutoff) && cutoff >= 0.0)) {
    throw InvalidInput("signedDistancesBatch", "cutoff", "must be finite and not negative");
  }
  std::vector<std::vector<SignedDistance>> result(trajectory.rows());
  for (Eigen::Index row = 0; row < trajectory.rows(); ++row) {
    result[row] = signedDistances(trajectory.row(row).transpose(), cutoff, with_gradients);
  }
  return result;
}

}  // namespace vgc
