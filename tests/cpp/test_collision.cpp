#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "support.hpp"
#include "vgc/collision.hpp"
#include "vgc/errors.hpp"
#include "vgc/kinematics.hpp"

using namespace vgc;

namespace {

Primitive at(const Shape& shape, double x, double y = 0.0, double z = 0.0, double yaw = 0.0) {
  Primitive primitive{shape, Eigen::Isometry3d::Identity()};
  primitive.pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  primitive.pose.translation() = Eigen::Vector3d(x, y, z);
  return primitive;
}

}  // namespace

TEST(PrimitiveSignedDistance, SphereAndBoxMatchAnalyticValues) {
  const Primitive box = at(Shape::box(0.4, 0.6, 0.8), 0.0);
  for (double x : {0.5, 0.31, 0.25, 0.15, 0.05}) {
    // Along x the nearest box feature is the face at x = 0.2, inside and out.
    const double expected = x >= 0.2 ? x - 0.2 - 0.1 : -(0.2 - x) - 0.1;
    EXPECT_NEAR(primitiveSignedDistance(at(Shape::sphere(0.1), x), box), expected, 1e-6) << "x " << x;
  }
  for (double x : {0.6, 0.45, 0.35}) {
    EXPECT_NEAR(primitiveSignedDistance(at(Shape::box(0.2, 0.2, 0.2), x), box), x - 0.1 - 0.2, 1e-6) << "x " << x;
  }
}

TEST(PrimitiveSignedDistance, FortyFiveDegreeBoxAgainstEveryShape) {
  // A 0.4 m cube turned 45 degrees about z puts a vertical edge on the x axis at 0.2 * sqrt(2).
  const double edge = 0.2 * std::sqrt(2.0);
  const Primitive turned = at(Shape::box(0.4, 0.4, 0.4), 0.0, 0.0, 0.0, M_PI / 4);
  const double r = 0.05;
  for (double x : {edge + 0.1, edge + 0.03, edge, edge - 0.02, edge - 0.06}) {
    // Signed distance from the centre line to the box in the xy plane, minus the radius.
    const double centre = x >= edge ? x - edge : -(edge - x) / std::sqrt(2.0);
    for (const Shape& shape : {Shape::sphere(r), Shape::capsule(r, 0.2), Shape::cylinder(r, 0.2)}) {
      Eigen::Vector3d pa, pb;
      const double d = primitiveSignedDistance(at(shape, x), turned, &pa, &pb);
      const double expected = centre - r;
      if (expected > 0.0 || shape.type == ShapeType::Sphere) {
        EXPECT_NEAR(d, expected, 2e-4) << shapeTypeName(shape.type) << " x " << x;
      } else {
        // Without an analytic pair formula FCL measures penetration along one direction (MPR):
        // never shallower than the true depth, so the answer errs on the safe side.
        EXPECT_LE(d, expected + 1e-6) << shapeTypeName(shape.type) << " x " << x;
        EXPECT_GT(d, 2.0 * expected) << shapeTypeName(shape.type) << " x " << x;
      }
      EXPECT_NEAR((pa - pb).norm(), std::abs(d), 2e-4);
    }
    const double box_face = x - 0.05;  // an axis-aligned 0.1 m box's face towards the edge
    const double expected_box = box_face >= edge ? box_face - edge : -std::min(edge - box_face, x + 0.05 - 0.0);
    if (box_face >= edge) {
      EXPECT_NEAR(primitiveSignedDistance(at(Shape::box(0.1, 0.1, 0.2), x), turned), expected_box, 2e-4)
          << "box x " << x;
    } else {
      EXPECT_LT(primitiveSignedDistance(at(Shape::box(0.1, 0.1, 0.2), x), turned), 0.0) << "box x " << x;
    }
  }
}

TEST(PrimitiveSignedDistance, AlignedBoxesAreMeasuredExactly) {
  // Exactly aligned features, where FCL 0.7's GJK returned up to twice the distance: a vertical
  // edge (a cube turned about z) crossing a horizontal one (a cube turned about y) at right angles,
  // and two axis-aligned boxes whose nearest features are parallel edges.
  const double edge = 0.1 * std::sqrt(2.0);
  for (const double gap : {0.01, 0.1, 0.2, 0.35}) {
    const Primitive a = at(Shape::box(0.2, 0.2, 0.2), 0.0, 0.0, 0.0, M_PI / 4);
    Primitive b = at(Shape::box(0.2, 0.2, 0.2), 2.0 * edge + gap);
    b.pose.linear() = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitY()).toRotationMatrix();
    Eigen::Vector3d pa, pb;
    EXPECT_NEAR(primitiveSignedDistance(a, b, &pa, &pb), gap, 1e-12) << "gap " << gap;
    EXPECT_NEAR((pa - Eigen::Vector3d(edge, 0, 0)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((pb - Eigen::Vector3d(edge + gap, 0, 0)).norm(), 0.0, 1e-12);
    const double dx = gap, dy = 0.5 * gap;
    EXPECT_NEAR(primitiveSignedDistance(at(Shape::box(0.2, 0.2, 0.2), 0.0),
                                        at(Shape::box(0.1, 0.1, 0.3), 0.15 + dx, 0.15 + dy, 0.02)),
                std::hypot(dx, dy), 1e-12)
        << "gap " << gap;
  }
}

TEST(SeparationLowerBound, NeverExceedsTheDistance) {
  std::mt19937_64 generator(5);
  std::uniform_real_distribution<double> size(0.02, 0.3), position(-0.4, 0.4), unit(-1.0, 1.0);
  auto randomPrimitive = [&](int kind) {
    const Shape shape = kind == 0   ? Shape::box(size(generator), size(generator), size(generator))
                        : kind == 1 ? Shape::sphere(size(generator))
                        : kind == 2 ? Shape::cylinder(size(generator), size(generator))
                                    : Shape::capsule(size(generator), size(generator));
    Primitive primitive{shape, Eigen::Isometry3d::Identity()};
    const Eigen::Quaterniond turn(Eigen::Vector4d(unit(generator), unit(generator), unit(generator), unit(generator)));
    primitive.pose.linear() = turn.normalized().toRotationMatrix();
    primitive.pose.translation() = Eigen::Vector3d(position(generator), position(generator), position(generator));
    return primitive;
  };
  int separated = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const Primitive a = randomPrimitive(trial % 4), b = randomPrimitive((trial / 4) % 4);
    const double bound = separationLowerBound(a, b);
    const double distance = primitiveSignedDistance(a, b);
    EXPECT_GE(bound, 0.0);
    EXPECT_LE(bound, std::max(distance, 0.0) + 1e-9) << "trial " << trial;
    separated += bound > 0.0;
  }
  EXPECT_GT(separated, 1000);  // the bound proves separation for many of the pairs
}

TEST(SeparationLowerBound, IsTheWidestGapBetweenTheBoxesVertexProjections) {
  // Independent truth: project both boxes' 8 vertices on each of the 15 axes (3 face normals of
  // each box, and the 9 normalised cross products of their edges) and take the widest gap.
  std::mt19937_64 generator(11);
  std::uniform_real_distribution<double> size(0.02, 0.4), position(-0.5, 0.5), unit(-1.0, 1.0);
  auto randomBox = [&] {
    Primitive box{Shape::box(size(generator), size(generator), size(generator)), Eigen::Isometry3d::Identity()};
    const Eigen::Quaterniond turn(Eigen::Vector4d(unit(generator), unit(generator), unit(generator), unit(generator)));
    box.pose.linear() = turn.normalized().toRotationMatrix();
    box.pose.translation() = Eigen::Vector3d(position(generator), position(generator), position(generator));
    return box;
  };
  auto vertices = [](const Primitive& box) {
    std::vector<Eigen::Vector3d> corners;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d sign((corner & 1) ? 1.0 : -1.0, (corner & 2) ? 1.0 : -1.0, (corner & 4) ? 1.0 : -1.0);
      corners.push_back(box.pose * (0.5 * sign.cwiseProduct(box.shape.box_size)));
    }
    return corners;
  };
  int edge_axis_widest = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Primitive a = randomBox(), b = randomBox();
    const auto corners_a = vertices(a), corners_b = vertices(b);
    std::vector<Eigen::Vector3d> axes;
    for (int i = 0; i < 3; ++i) axes.push_back(a.pose.linear().col(i)), axes.push_back(b.pose.linear().col(i));
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3d axis = a.pose.linear().col(i).cross(b.pose.linear().col(j));
        if (axis.norm() > 1e-6) axes.push_back(axis.normalized());
      }
    }
    double widest = 0.0;
    bool from_edges = false;
    for (std::size_t k = 0; k < axes.size(); ++k) {
      double min_a = INFINITY, max_a = -INFINITY, min_b = INFINITY, max_b = -INFINITY;
      for (const auto& v : corners_a) min_a = std::min(min_a, v.dot(axes[k])), max_a = std::max(max_a, v.dot(axes[k]));
      for (const auto& v : corners_b) min_b = std::min(min_b, v.dot(axes[k])), max_b = std::max(max_b, v.dot(axes[k]));
      const double gap = std::max(min_b - max_a, min_a - max_b);
      if (gap > widest) widest = gap, from_edges = k >= 6;
    }
    EXPECT_NEAR(separationLowerBound(a, b), widest, 1e-12) << "trial " << trial;
    edge_axis_widest += from_edges;
  }
  EXPECT_GT(edge_axis_widest, 100);  // the edge axes' closed forms decide many of the trials
}

TEST(SeparationLowerBound, IsExactAcrossFacesAndAcrossCrossingEdges) {
  for (const double gap : {0.0, 0.01, 0.2}) {
    // Face to face along x.
    EXPECT_NEAR(separationLowerBound(at(Shape::box(0.2, 0.4, 0.4), 0.0), at(Shape::box(0.2, 0.2, 0.2), 0.2 + gap)), gap,
                1e-12);
    // A vertical edge (a cube turned about z) against a horizontal one (a cube turned about y),
    // crossing at right angles: only the axis across both edges (x) separates by the gap.
    const double edge = 0.1 * std::sqrt(2.0);
    Primitive a = at(Shape::box(0.2, 0.2, 0.2), 0.0, 0.0, 0.0, M_PI / 4);
    Primitive b = at(Shape::box(0.2, 0.2, 0.2), 2.0 * edge + gap);
    b.pose.linear() = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitY()).toRotationMatrix();
    EXPECT_NEAR(separationLowerBound(a, b), gap, 1e-12) << "gap " << gap;
  }
}

TEST(CollisionModel, SliderDistanceAndGradientAreAnalytic) {
  WorldObject wall{"wall", Shape::box(0.2, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  wall.pose.translation().x() = 1.0;  // faces at x = 0.9 and 1.1
  const CollisionModel model(test::slider(), {wall});
  for (double x : {0.0, 0.5, 0.75, 0.85, 0.95}) {
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, x);
    const auto distances = model.signedDistances(q, 10.0);
    ASSERT_EQ(distances.size(), 1u);
    EXPECT_NEAR(distances[0].distance, 0.9 - x - 0.1, 1e-6);
    EXPECT_NEAR(distances[0].gradient[0], -1.0, 1e-6);
    EXPECT_NEAR(distances[0].normal.x(), -1.0, 1e-6);
    EXPECT_EQ(model.inCollision(q), 0.9 - x - 0.1 < 0.0);
  }
  EXPECT_TRUE(model.signedDistances(Eigen::VectorXd::Zero(1), 0.5).empty());
  EXPECT_DOUBLE_EQ(model.minimumDistance(Eigen::VectorXd::Zero(1), 0.5), 0.5);
}

TEST(CollisionModel, ACollisionIsDescribedByItsDeepestPair) {
  // The slider's ball (radius 0.1) against two walls: 3 cm into the near one, 1 cm into the far one.
  WorldObject near_wall{"near", Shape::box(0.2, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  near_wall.pose.translation().x() = 0.97;  // faces at x = 0.87 and 1.07
  WorldObject far_wall{"far", Shape::box(0.2, 1.0, 1.0), Eigen::Isometry3d::Identity()};
  far_wall.pose.translation().x() = 0.61;  // faces at x = 0.51 and 0.71, the ball reaching back to 0.7
  const CollisionModel model(test::slider(), {near_wall, far_wall});
  EXPECT_EQ(describeCollision(model, Eigen::VectorXd::Constant(1, 0.8)), "ball and 'near' overlap by 30.0 mm");
  // 2 um into the near wall alone (its face at 0.87, the ball's at x + 0.1): not "0.0 mm".
  const CollisionModel near_only(test::slider(), {near_wall});
  EXPECT_EQ(describeCollision(near_only, Eigen::VectorXd::Constant(1, 0.770002)),
            "ball and 'near' overlap by 0.002 mm");
  EXPECT_EQ(describeCollision(model, Eigen::VectorXd::Constant(1, -1.0)), "");
  EXPECT_THROW(describeCollision(model, Eigen::VectorXd::Zero(2)), InvalidInput);
}

TEST(CollisionModel, FetchGradientsMatchFiniteDifferences) {
  const auto robot = test::fetch();
  WorldObject table{"table", Shape::box(0.8, 1.2, 0.05), Eigen::Isometry3d::Identity()};
  table.pose.translation() = Eigen::Vector3d(0.9, 0.0, 0.7);
  WorldObject can{"can", Shape::cylinder(0.04, 0.15), Eigen::Isometry3d::Identity()};
  can.pose.translation() = Eigen::Vector3d(0.75, 0.1, 0.8);
  const CollisionModel model(robot, {table, can});
  std::mt19937_64 generator(4);
  int checked = 0;
  for (int trial = 0; trial < 200 && checked < 60; ++trial) {
    const Eigen::VectorXd q = test::randomConfiguration(*robot, generator);
    for (const auto& entry : model.signedDistances(q, 0.1)) {
      if (std::abs(entry.distance) < 1e-3) continue;  // the gradient jumps where the contact flips
      // In penetration the distance is exact (and differentiable) only for pairs FCL solves
      // analytically, boxes and spheres; elsewhere the gradient is the contact normal's.
      auto analytic = [](const Shape& shape) {
        return shape.type == ShapeType::Box || shape.type == ShapeType::Sphere;
      };
      const Shape& mine = robot->links()[entry.link].collision[entry.primitive].shape;
      const Shape& other = entry.object >= 0 ? model.objects()[entry.object].shape
                                             : robot->links()[entry.other_link].collision[entry.other_primitive].shape;
      if (entry.distance < 0.0 && !(analytic(mine) && analytic(other))) continue;
      const double h = 1e-5;
      auto distanceAt = [&](const Eigen::VectorXd& config) {
        double best = NAN;
        for (const auto& other : model.signedDistances(config, 1.0, false)) {
          if (other.link == entry.link && other.object == entry.object && other.other_link == entry.other_link &&
              other.primitive == entry.primitive && other.other_primitive == entry.other_primitive) {
            best = other.distance;
          }
        }
        return best;
      };
      for (int j = 0; j < robot->dof(); ++j) {
        Eigen::VectorXd plus = q, minus = q;
        plus[j] += h;
        minus[j] -= h;
        const double numeric = (distanceAt(plus) - distanceAt(minus)) / (2 * h);
        EXPECT_NEAR(entry.gradient[j], numeric, 2e-3)
            << "link " << robot->links()[entry.link].name << " joint " << j << " distance " << entry.distance;
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
}

TEST(CollisionModel, BatchEqualsSingleQueries) {
  const auto robot = test::fetch();
  WorldObject shelf{"shelf", Shape::box(0.4, 1.0, 0.02), Eigen::Isometry3d::Identity()};
  shelf.pose.translation() = Eigen::Vector3d(0.8, 0.0, 1.0);
  const CollisionModel model(robot, {shelf});
  std::mt19937_64 generator(5);
  Eigen::MatrixXd trajectory(20, robot->dof());
  for (int row = 0; row < trajectory.rows(); ++row) trajectory.row(row) = test::randomConfiguration(*robot, generator);
  const auto flags = model.inCollisionBatch(trajectory);
  const auto distances = model.signedDistancesBatch(trajectory, 0.05);
  for (int row = 0; row < trajectory.rows(); ++row) {
    const Eigen::VectorXd q = trajectory.row(row).transpose();
    EXPECT_EQ(flags[row], model.inCollision(q));
    EXPECT_EQ(distances[row].size(), model.signedDistances(q, 0.05).size());
    // Colliding exactly when some pair has non-positive signed distance.
    bool touching = false;
    for (const auto& entry : distances[row]) touching |= entry.distance <= 0.0;
    EXPECT_EQ(flags[row], touching) << "row " << row;
  }
}

TEST(CollisionModel, CollidesExactlyWhereASignedDistanceIsNegative) {
  // inCollision decides two overlapping boxes by its separating-axis test alone, and every other
  // pair by FCL; the signed distances measure each pair another way (exact box distances, FCL's
  // penetration depth). Tilted obstacles of every shape around the arm's reach.
  const auto robot = test::fetch();
  std::vector<WorldObject> objects;
  auto tilted = [&](const std::string& id, const Shape& shape, const Eigen::Vector3d& at, double roll, double yaw) {
    WorldObject object{id, shape, Eigen::Isometry3d::Identity()};
    object.pose.linear() =
        (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    object.pose.translation() = at;
    objects.push_back(object);
  };
  tilted("board", Shape::box(0.5, 0.9, 0.03), Eigen::Vector3d(0.7, 0.0, 0.9), 0.3, 0.4);
  tilted("post", Shape::box(0.06, 0.06, 0.8), Eigen::Vector3d(0.5, -0.4, 1.0), 0.5, -0.3);
  tilted("crate", Shape::box(0.25, 0.2, 0.15), Eigen::Vector3d(0.4, 0.45, 1.2), 1.1, 0.8);
  tilted("can", Shape::cylinder(0.05, 0.2), Eigen::Vector3d(0.6, 0.2, 0.75), 0.7, 0.0);
  tilted("ball", Shape::sphere(0.08), Eigen::Vector3d(0.3, -0.2, 1.4), 0.0, 0.0);
  const CollisionModel model(robot, objects);
  auto isBox = [&](int link, int primitive) {
    return robot->links()[link].collision[primitive].shape.type == ShapeType::Box;
  };
  std::mt19937_64 generator(8);
  int free = 0, boxes_only = 0, others = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const Eigen::VectorXd q = test::randomConfiguration(*robot, generator);
    bool penetrating = false, grazing = false, all_boxes = true;
    for (const auto& entry : model.signedDistances(q, 0.0, false)) {
      grazing |= std::abs(entry.distance) < 1e-9;
      if (entry.distance >= 0.0) continue;
      penetrating = true;
      const bool other_box = entry.object >= 0 ? objects[entry.object].shape.type == ShapeType::Box
                                               : isBox(entry.other_link, entry.other_primitive);
      all_boxes &= isBox(entry.link, entry.primitive) && other_box;
    }
    if (grazing) continue;
    EXPECT_EQ(model.inCollision(q), penetrating) << "trial " << trial;
    (penetrating ? (all_boxes ? boxes_only : others) : free) += 1;
  }
  // Both verdicts, and collisions that only box pairs decide, are common enough to be tested.
  EXPECT_GE(free, 100);
  EXPECT_GE(boxes_only, 100);
  EXPECT_GE(others, 20);
}

TEST(CollisionModel, AVerdictDoesNotDependOnTheChecksBeforeIt) {
  // inCollision tries the pair of its thread's last collision first and places links as its tests
  // reach them. Small steps along motions make runs of collisions with the same and with other
  // pairs, and two models take turns on one thread: each verdict must still be the signed
  // distances' (a negative one somewhere), whatever was checked before.
  const auto robot = test::fetch();
  WorldObject board{"board", Shape::box(0.5, 0.9, 0.03), Eigen::Isometry3d::Identity()};
  board.pose.translation() = Eigen::Vector3d(0.7, 0.0, 0.9);
  WorldObject post{"post", Shape::cylinder(0.05, 1.6), Eigen::Isometry3d::Identity()};
  post.pose.translation() = Eigen::Vector3d(0.5, -0.3, 0.8);
  WorldObject ball{"ball", Shape::sphere(0.1), Eigen::Isometry3d::Identity()};
  ball.pose.translation() = Eigen::Vector3d(0.4, 0.4, 1.1);
  const CollisionModel three(robot, {board, post, ball});
  const CollisionModel one(robot, {ball});
  auto penetrates = [](const CollisionModel& model, const Eigen::VectorXd& q, bool& grazing) {
    bool negative = false;
    for (const auto& entry : model.signedDistances(q, 0.0, false)) {
      grazing |= std::abs(entry.distance) < 1e-9;
      negative |= entry.distance < 0.0;
    }
    return negative;
  };
  std::mt19937_64 generator(12);
  int runs_of_collisions = 0, switches = 0;
  bool last_collided = false;
  for (int motion = 0; motion < 40; ++motion) {
    const Eigen::VectorXd from = test::randomConfiguration(*robot, generator);
    const Eigen::VectorXd to = test::randomConfiguration(*robot, generator);
    for (int step = 0; step <= 20; ++step) {
      const Eigen::VectorXd q = from + (to - from) * (step / 20.0);
      const CollisionModel& model = (step % 7 == 6) ? one : three;
      bool grazing = false;
      const bool truth = penetrates(model, q, grazing);
      if (grazing) continue;
      const bool verdict = model.inCollision(q);
      EXPECT_EQ(verdict, truth) << "motion " << motion << " step " << step;
      runs_of_collisions += verdict && last_collided;
      switches += &model == &one;
      last_collided = verdict;
    }
  }
  EXPECT_GE(runs_of_collisions, 100);  // consecutive collisions, where the remembered pair is tried
  EXPECT_GE(switches, 40);
}

TEST(CollisionModel, AnObstacleInTheFixedBaseCollidesAtEveryConfiguration) {
  // No joint moves the base, so its verdict against the world is decided once, at construction.
  const auto robot = test::fetch();
  const int base = robot->linkIndex("base_link");
  ASSERT_TRUE(robot->chain(base).empty());
  const Eigen::Isometry3d at_base = Eigen::Translation3d(0.2, 0.0, 0.1) * Eigen::Isometry3d::Identity();
  const CollisionModel model(robot, {{"stool", Shape::box(0.1, 0.1, 0.1), at_base}});
  std::mt19937_64 generator(5);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = test::randomConfiguration(*robot, generator);
    bool base_penetrates = false;
    for (const auto& entry : model.signedDistances(q, 0.0, false))
      base_penetrates |= entry.link == base && entry.distance < 0.0;
    EXPECT_TRUE(base_penetrates) << "trial " << trial;
    EXPECT_TRUE(model.inCollision(q)) << "trial " << trial;
  }
}

TEST(CollisionModel, PairDistancesAreThoseOfSignedDistances) {
  const auto robot = test::fetch();
  WorldObject shelf{"shelf", Shape::box(0.4, 1.0, 0.02), Eigen::Isometry3d::Identity()};
  shelf.pose.translation() = Eigen::Vector3d(0.8, 0.0, 1.0);
  WorldObject can{"can", Shape::cylinder(0.04, 0.15), Eigen::Isometry3d::Identity()};
  can.pose.translation() = Eigen::Vector3d(0.7, 0.2, 0.8);
  const CollisionModel model(robot, {shelf, can});
  std::mt19937_64 generator(9);
  int compared = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = test::randomConfiguration(*robot, generator);
    std::vector<int> pairs;
    std::vector<double> expected;
    for (const auto& entry : model.signedDistances(q, 0.3, false)) {
      pairs.push_back(entry.pair), expected.push_back(entry.distance);
    }
    const std::vector<double> distances = model.pairDistances(q, pairs);
    ASSERT_EQ(distances.size(), pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) EXPECT_EQ(distances[k], expected[k]) << "pair " << pairs[k];
    compared += static_cast<int>(pairs.size());
  }
  EXPECT_GT(compared, 100);
  const Eigen::VectorXd tuck = robot->namedConfiguration("tuck");
  EXPECT_THROW(model.pairDistances(tuck, {model.pairCount()}), InvalidInput);
  EXPECT_THROW(model.pairDistances(tuck, {-1}), InvalidInput);
}

TEST(CollisionModel, PairDistancesWithACutoffAreExactWithinItAndLowerBoundsBeyond) {
  const auto robot = test::fetch();
  WorldObject shelf{"shelf", Shape::box(0.4, 1.0, 0.02), Eigen::Isometry3d::Identity()};
  shelf.pose.translation() = Eigen::Vector3d(0.8, 0.0, 1.0);
  shelf.pose.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  WorldObject can{"can", Shape::cylinder(0.04, 0.15), Eigen::Isometry3d::Identity()};
  can.pose.translation() = Eigen::Vector3d(0.7, 0.2, 0.8);
  const CollisionModel model(robot, {shelf, can});
  std::vector<int> all(model.pairCount());
  for (int pair = 0; pair < model.pairCount(); ++pair) all[pair] = pair;
  std::mt19937_64 generator(12);
  const double cutoff = 0.05;
  int exact = 0, bounded = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = test::randomConfiguration(*robot, generator);
    const std::vector<double> distances = model.pairDistances(q, all);
    const std::vector<double> gaps = model.pairDistances(q, all, cutoff);
    for (int pair : all) {
      if (distances[pair] <= cutoff) {
        EXPECT_EQ(gaps[pair], distances[pair]) << "trial " << trial << ", pair " << pair;
      } else {
        EXPECT_GT(gaps[pair], cutoff) << "trial " << trial << ", pair " << pair;
        EXPECT_LE(gaps[pair], distances[pair] + 1e-12) << "trial " << trial << ", pair " << pair;
      }
      (gaps[pair] == distances[pair] ? exact : bounded) += 1;
    }
  }
  EXPECT_GT(exact, 100);
  EXPECT_GT(bounded, 1000);
  EXPECT_THROW(model.pairDistances(robot->namedConfiguration("tuck"), all, -0.1), InvalidInput);
  EXPECT_THROW(model.pairDistances(robot->namedConfiguration("tuck"), all, NAN), InvalidInput);
}

TEST(CollisionModel, NoPairClosesFasterThanItsMotionBound) {
  // A pair's gap, measured exactly at both ends of a straight motion of any fraction, changes by at
  // most that fraction of its bound.
  const auto robot = test::fetch();
  WorldObject post{"post", Shape::box(0.05, 0.05, 1.5), Eigen::Isometry3d::Identity()};
  post.pose.translation() = Eigen::Vector3d(0.6, 0.1, 0.75);
  WorldObject ball{"ball", Shape::sphere(0.1), Eigen::Isometry3d::Identity()};
  ball.pose.translation() = Eigen::Vector3d(0.5, -0.4, 1.0);
  const CollisionModel model(robot, {post, ball});
  std::vector<int> all(model.pairCount());
  for (int pair = 0; pair < model.pairCount(); ++pair) all[pair] = pair;
  std::mt19937_64 generator(13);
  std::normal_distribution<double> step(0.0, 0.3);
  int compared = 0, static_pairs = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::VectorXd a = test::randomConfiguration(*robot, generator);
    Eigen::VectorXd motion = Eigen::VectorXd::Zero(robot->dof());
    for (int joint : robot->group("arm_with_torso")) motion[joint] = step(generator);
    const Eigen::VectorXd bounds = model.pairMotionBounds(motion.cwiseAbs());
    ASSERT_EQ(bounds.size(), model.pairCount());
    EXPECT_EQ(model.pairMotionBounds(-motion), bounds);
    const std::vector<double> before = model.pairDistances(a, all);
    for (double t : {0.1, 0.5, 1.0}) {
      const std::vector<double> after = model.pairDistances(Eigen::VectorXd(a + t * motion), all);
      for (int pair : all) {
        if (before[pair] <= 0.0 || after[pair] <= 0.0) continue;  // penetration depths are FCL's estimates
        EXPECT_LE(std::abs(after[pair] - before[pair]), t * bounds[pair] + 1e-9)
            << "trial " << trial << ", pair " << pair;
        ++compared;
      }
    }
    for (int pair : all) static_pairs += bounds[pair] == 0.0;
  }
  EXPECT_GT(compared, 10000);
  EXPECT_GT(static_pairs, 0);  // the base's primitives do not move with the arm and torso
  // The torso lift carries the head and the arm rigidly: of the self pairs, only those with a
  // link it does not move (the base) can close.
  Eigen::VectorXd lift = Eigen::VectorXd::Zero(robot->dof());
  const int torso = robot->jointIndex("torso_lift_joint");
  lift[torso] = 0.1;
  const Eigen::VectorXd lifted = model.pairMotionBounds(lift);
  int rigid = 0;
  auto moved = [&](int link) {
    const auto& chain = robot->chain(link);
    return std::find(chain.begin(), chain.end(), torso) != chain.end();
  };
  for (const auto& entry : model.signedDistances(robot->namedConfiguration("tuck"), 100.0, false)) {
    if (entry.other_link < 0) continue;
    if (moved(entry.link) == moved(entry.other_link)) {
      EXPECT_EQ(lifted[entry.pair], 0.0) << "pair " << entry.pair;
      ++rigid;
    } else {
      EXPECT_NEAR(lifted[entry.pair], 0.1, 1e-15) << "pair " << entry.pair;  // a slide moves by its travel
    }
  }
  EXPECT_GT(rigid, 10);
  EXPECT_THROW(model.pairMotionBounds(Eigen::VectorXd::Zero(2)), InvalidInput);
}

TEST(CollisionModel, RejectsDuplicateIdsAndBadShapes) {
  WorldObject a{"a", Shape::sphere(0.1), Eigen::Isometry3d::Identity()};
  EXPECT_THROW(CollisionModel(test::slider(), {a, a}), InvalidInput);
  WorldObject bad{"bad", Shape::box(0.1, -0.1, 0.1), Eigen::Isometry3d::Identity()};
  EXPECT_THROW(CollisionModel(test::slider(), {bad}), InvalidInput);
  const CollisionModel model(test::slider(), {a});
  EXPECT_THROW(model.inCollision(Eigen::VectorXd::Zero(3)), InvalidInput);
  EXPECT_THROW(model.objectIndex("nope"), InvalidInput);
  // A negative cutoff would report a penetration for a configuration that is free.
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(model.minimumDistance(q, -1.0), InvalidInput);
  EXPECT_THROW(model.signedDistances(q, -0.5), InvalidInput);
  EXPECT_THROW(model.signedDistancesBatch(Eigen::MatrixXd::Zero(2, 1), -0.5), InvalidInput);
  EXPECT_NO_THROW(model.minimumDistance(q, 0.0));
}

TEST(CollisionModel, RejectsPosesThatAreNotRigidOrFar) {
  Primitive box{Shape::box(1, 1, 1), Eigen::Isometry3d::Identity()};
  const Primitive sphere{Shape::sphere(1), Eigen::Isometry3d::Identity()};
  box.pose.matrix().setConstant(NAN);  // aborted in an Eigen assertion inside FCL
  EXPECT_THROW(primitiveSignedDistance(box, sphere), InvalidInput);
  box.pose = Eigen::Isometry3d::Identity();
  box.pose.linear() *= 0.0;
  EXPECT_THROW(primitiveSignedDistance(box, sphere), InvalidInput);
  box.pose = Eigen::Isometry3d::Identity();
  box.shape = Shape::cylinder(1e300, 1e-300);  // gave a distance of -inf and NaN witness points
  EXPECT_THROW(primitiveSignedDistance(box, sphere), InvalidInput);
  WorldObject far{"far", Shape::sphere(0.1), Eigen::Isometry3d::Identity()};
  far.pose.translation().x() = 2e4;
  EXPECT_THROW(CollisionModel(test::slider(), {far}), InvalidInput);
  const CollisionModel model(test::slider(), {});
  EXPECT_THROW(model.signedDistancesBatch(Eigen::MatrixXd(0, 1), NAN), InvalidInput);
  EXPECT_THROW(model.motionBound(Eigen::VectorXd::Constant(1, NAN)), InvalidInput);
}
