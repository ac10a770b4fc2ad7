// Navmesh and path finding against analytic scenes with known answers, and properties on random ones.
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/path.hpp>
#include <inhabit/geometry/walkability.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace ig = inhabit::geometry;

namespace {

ig::Scene empty_room(double w, double d)
{
    ig::Scene s;
    s.name = "empty";
    s.floor.push_back({{0, 0}, {w, 0}, {w, d}, {0, d}});
    return s;
}

void add_box(ig::Scene& s, const std::string& id, Eigen::Vector3d lo, Eigen::Vector3d hi)
{
    ig::SceneObject o;
    o.id = id;
    o.mesh = ig::make_box(lo, hi);
    s.objects.push_back(std::move(o));
}

ig::NavmeshConfig config(double r, int segments = 32)
{
    ig::NavmeshConfig c;
    c.agent_radius = r;
    c.disc_segments = segments;
    return c;
}

TEST(Navmesh, EmptyRoomAreaIsTheErodedRectangle)
{
    for (const double r : {0.02, 0.05, 0.2}) {
        const ig::Navmesh m = ig::build_navmesh(empty_room(4.0, 3.0), config(r));
        const double expected = (4.0 - 2 * r) * (3.0 - 2 * r);
        EXPECT_NEAR(m.area(), expected, 1e-6 * expected) << "r = " << r;
        EXPECT_EQ(m.num_components(), 1u);
        EXPECT_TRUE(m.is_walkable({2.0, 1.5}));
        EXPECT_FALSE(m.is_walkable({r * 0.5, 1.5}));
    }
}

TEST(Navmesh, BoxObstacleRemovesTheBoxDilatedByTheRadius)
{
    const double r = 0.2, a = 1.0, b = 0.6;
    ig::Scene s = empty_room(5.0, 5.0);
    add_box(s, "box", {2.0, 2.0, 0.0}, {2.0 + a, 2.0 + b, 0.8});
    const ig::Navmesh m = ig::build_navmesh(s, config(r, 256));
    const double dilated = (a + 2 * r) * (b + 2 * r) - (4.0 - std::numbers::pi) * r * r;
    const double expected = (5.0 - 2 * r) * (5.0 - 2 * r) - dilated;
    EXPECT_NEAR(m.area(), expected, 1e-6 * expected);
    EXPECT_FALSE(m.is_walkable({2.5, 2.3}));       // inside the box
    EXPECT_FALSE(m.is_walkable({2.5, 2.0 - 0.1})); // within r of it
    EXPECT_TRUE(m.is_walkable({2.5, 2.0 - 0.25}));
}

TEST(Navmesh, DefaultDiscIsConservativeAndClose)
{
    const double r = 0.2;
    ig::Scene s = empty_room(5.0, 5.0);
    add_box(s, "box", {2.0, 2.0, 0.0}, {3.0, 2.6, 0.8});
    const ig::Navmesh m = ig::build_navmesh(s, config(r));
    const double exact = 4.6 * 4.6 - ((1.4 * 1.0) - (4.0 - std::numbers::pi) * r * r);
    EXPECT_LE(m.area(), exact);                // circumscribed disc: never closer than r
    EXPECT_GT(m.area(), exact - 0.02 * r * r); // 32 sides: N tan(pi/N) - pi < 0.011
}

TEST(Navmesh, LowAndHighGeometryDoesNotBlock)
{
    ig::Scene s = empty_room(4.0, 4.0);
    add_box(s, "rug", {1.0, 1.0, 0.0}, {3.0, 3.0, 0.05}); // below step height
    add_box(s, "lamp", {1.0, 1.0, 2.2}, {3.0, 3.0, 2.4}); // above agent height
    const ig::Navmesh m = ig::build_navmesh(s, config(0.1));
    EXPECT_NEAR(m.area(), 3.8 * 3.8, 1e-6);
}

TEST(Navmesh, ZeroThicknessWallStillBlocks)
{
    ig::Scene s = empty_room(4.0, 4.0);
    ig::SceneObject wall;
    wall.id = "wall";
    wall.mesh.vertices = {{2.0, -1.0, 0.0}, {2.0, 5.0, 0.0}, {2.0, 5.0, 2.5}, {2.0, -1.0, 2.5}};
    wall.mesh.faces = {{0, 1, 2}, {0, 2, 3}};
    s.objects.push_back(wall);
    const ig::Navmesh m = ig::build_navmesh(s, config(0.1));
    EXPECT_EQ(m.num_components(), 2u);
    ig::PathQuery q(m);
    const ig::PathResult p = q.find({1.0, 2.0}, {3.0, 2.0});
    EXPECT_EQ(p.status, ig::PathStatus::unreachable);
    EXPECT_LT(p.closest_reachable.x(), 2.0);
    EXPECT_FALSE(p.message.empty());
}

// A wall across the room with a door gap of the given width.
ig::Scene wall_with_door(double gap)
{
    ig::Scene s = empty_room(6.0, 4.0);
    add_box(s, "wall_a", {2.9, 0.0, 0.0}, {3.1, 2.0 - gap / 2, 2.5});
    add_box(s, "wall_b", {2.9, 2.0 + gap / 2, 0.0}, {3.1, 4.0, 2.5});
    return s;
}

TEST(Path, DoorNarrowerThanTheAgentBlocks)
{
    const double r = 0.2;
    const ig::Navmesh narrow = ig::build_navmesh(wall_with_door(2 * r - 0.02), config(r));
    ig::PathQuery qn(narrow);
    EXPECT_EQ(qn.find({1.0, 2.0}, {5.0, 2.0}).status, ig::PathStatus::unreachable);

    const ig::Navmesh wide = ig::build_navmesh(wall_with_door(2 * r + 0.1), config(r));
    ig::PathQuery qw(wide);
    const ig::PathResult p = qw.find({1.0, 2.0}, {5.0, 2.0});
    ASSERT_TRUE(p.found()) << p.message;
    EXPECT_NEAR(p.length, 4.0, 1e-9); // straight through the door
}

TEST(Path, LRoomPathBendsAtTheInnerCorner)
{
    // L-shaped floor: [0,4]x[0,2] ∪ [0,2]x[2,4]; inner corner at (2,2).
    ig::Scene s;
    s.name = "L";
    s.floor.push_back({{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}});
    const double r = 0.2;
    const ig::Navmesh m = ig::build_navmesh(s, config(r));
    ig::PathQuery q(m);
    const Eigen::Vector2d a(3.5, 1.0), b(1.0, 3.5);
    const ig::PathResult p = q.find(a, b);
    ASSERT_TRUE(p.found()) << p.message;
    // Erosion rounds the reflex corner (2, 2) into an arc of radius r, so the shortest path is:
    // tangent from a, arc around the corner, tangent to b. The navmesh's disc is a circumscribed
    // polygon, so its path is at least that long and only slightly longer.
    const Eigen::Vector2d c(2.0, 2.0);
    const double da = (a - c).norm(), db = (b - c).norm();
    // The path wraps around c on the floor's side, away from the missing quadrant: the reflex angle.
    const double angle = 2.0 * std::numbers::pi - std::acos((a - c).normalized().dot((b - c).normalized()));
    const double theta = angle - std::acos(r / da) - std::acos(r / db);
    ASSERT_GT(theta, 0.0);
    const double exact = std::sqrt(da * da - r * r) + std::sqrt(db * db - r * r) + r * theta;
    EXPECT_GE(p.length, exact - 1e-9);
    EXPECT_LE(p.length, exact + 0.01);
    for (const auto& w : p.waypoints) {
        EXPECT_GE((w - c).norm(), r - 1e-9) << "waypoint cuts the corner";
    }
}

TEST(Path, SnapsOffMeshPointsAndReportsTheDistance)
{
    const ig::Navmesh m = ig::build_navmesh(empty_room(4.0, 4.0), config(0.2));
    ig::PathQuery q(m);
    const ig::PathResult p = q.find({-0.3, 2.0}, {2.0, 2.0});
    ASSERT_TRUE(p.found());
    EXPECT_NEAR(p.start_snap_distance, 0.5, 1e-9);
    EXPECT_NEAR(p.start.x(), 0.2, 1e-9);
    const ig::PathResult far = q.find({-30.0, 2.0}, {2.0, 2.0});
    EXPECT_EQ(far.status, ig::PathStatus::start_off_mesh);
    const ig::PathResult nan = q.find({std::nan(""), 2.0}, {2.0, 2.0});
    EXPECT_FALSE(nan.found());
}

TEST(Path, StartEqualToGoalIsATwoPointPath)
{
    // Found by the fuzz target: the path used to hold a single waypoint.
    const ig::Navmesh m = ig::build_navmesh(empty_room(4.0, 4.0), config(0.2));
    ig::PathQuery q(m);
    const ig::PathResult p = q.find({3.0, 1.0}, {3.0, 1.0});
    ASSERT_TRUE(p.found());
    ASSERT_EQ(p.waypoints.size(), 2u);
    EXPECT_EQ(p.waypoints.front(), p.waypoints.back());
    EXPECT_EQ(p.length, 0.0);
}

TEST(Path, ResamplingKeepsSegmentsAtMostTheSpacing)
{
    const std::vector<Eigen::Vector2d> w{{0, 0}, {3.5, 0}, {3.5, 0.5}};
    const auto r = ig::resample_path(w, 1.0);
    ASSERT_EQ(r.size(), 6u); // 4 pieces + 1 piece + start
    for (std::size_t i = 1; i < r.size(); ++i) {
        EXPECT_LE((r[i] - r[i - 1]).norm(), 1.0 + 1e-12);
    }
    EXPECT_NEAR(ig::path_length(r), 4.0, 1e-12);
}

TEST(Navmesh, BadConfigurationIsAClearError)
{
    ig::NavmeshConfig c;
    c.agent_radius = -1;
    EXPECT_THROW(ig::build_navmesh(empty_room(2, 2), c), ig::GeometryError);
    c = {};
    c.disc_segments = 10;
    EXPECT_THROW(ig::build_navmesh(empty_room(2, 2), c), ig::GeometryError);
    ig::Scene huge = empty_room(2000.0, 2.0);
    EXPECT_THROW(ig::build_navmesh(huge, {}), ig::GeometryError);
    ig::Scene nothing;
    EXPECT_THROW(ig::build_navmesh(nothing, {}), ig::GeometryError);
    ig::Scene nan = empty_room(2, 2);
    add_box(nan, "nan", {0.5, 0.5, 0.0}, {std::nan(""), 1.0, 1.0});
    EXPECT_THROW(ig::build_navmesh(nan, {}), ig::GeometryError);
}

TEST(Walkability, MapLayoutMatchesTheReference)
{
    const auto& o = ig::walkability_cell_offsets();
    EXPECT_NEAR(o[0].x(), -0.8, 1e-12);
    EXPECT_NEAR(o[0].y(), -0.8, 1e-12);
    EXPECT_NEAR(o[1].y(), -0.8 + 1.6 / 15, 1e-12); // j (forward) is the fast index
    EXPECT_NEAR(o[16].x(), -0.8 + 1.6 / 15, 1e-12);
    EXPECT_NEAR(o[255].x(), 0.8, 1e-12);

    // A body facing +y next to the right wall of a 4 m room: cells to its right are not walkable.
    const ig::Navmesh m = ig::build_navmesh(empty_room(4.0, 4.0), config(0.05));
    ig::BodyFrame2 body;
    body.pelvis = {3.5, 2.0};
    body.right = {1.0, 0.0};
    std::vector<float> map(ig::kWalkMapCells);
    ig::walkability_map(m, body, map);
    for (int i = 0; i < 16; ++i) {
        const double lateral = o[static_cast<std::size_t>(i * 16)].x();
        const bool walkable = 3.5 + lateral < 3.95;
        EXPECT_EQ(map[static_cast<std::size_t>(i * 16 + 7)], walkable ? 1.0f : -1.0f) << "i = " << i;
    }
    // The same body turned to face -x (right = +y): now the wall is behind it.
    body.right = {0.0, 1.0};
    ig::walkability_map(m, body, map);
    EXPECT_EQ(map[static_cast<std::size_t>(7 * 16 + 0)], -1.0f); // 0.8 m behind = x 4.3
    EXPECT_EQ(map[static_cast<std::size_t>(7 * 16 + 15)], 1.0f); // 0.8 m ahead = x 2.7
}

} // namespace
