// Procedural rooms: reproducible, realistic, and their navmeshes satisfy the path properties.
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/path.hpp>
#include <inhabit/geometry/procedural.hpp>
#include <inhabit/geometry/scene_io.hpp>

#include <gtest/gtest.h>

#include <random>

namespace ig = inhabit::geometry;

namespace {

TEST(Furniture, SameSeedSameMeshAndRealisticSizes)
{
    for (const auto type : {ig::FurnitureType::chair, ig::FurnitureType::stool, ig::FurnitureType::armchair,
                            ig::FurnitureType::sofa, ig::FurnitureType::l_sofa, ig::FurnitureType::bed,
                            ig::FurnitureType::table, ig::FurnitureType::desk}) {
        const auto a = ig::make_furniture(type, 7), b = ig::make_furniture(type, 7);
        ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
        for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i) {
            ASSERT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]);
        }
        const ig::AABB box = a.mesh.bounds();
        EXPECT_NEAR(box.min.z(), 0.0, 1e-12) << ig::to_string(type) << " rests on the floor";
        EXPECT_NEAR(box.max.z(), std::max(a.params.seat_height, a.params.back_height), 0.21)
            << ig::to_string(type);
        EXPECT_NEAR(box.size().x(), a.params.width, 1e-9) << ig::to_string(type);
        EXPECT_NEAR(box.center().x(), 0.0, 1e-9) << ig::to_string(type);
        EXPECT_NEAR(box.center().y(), 0.0, 1e-9) << ig::to_string(type);
        EXPECT_GT(a.params.seat_height, 0.39);
        EXPECT_LT(a.params.seat_height, 0.8);
    }
}

TEST(ProceduralRoom, SeedReproducesTheScene)
{
    const ig::Scene a = ig::generate_room(42), b = ig::generate_room(42), c = ig::generate_room(43);
    ASSERT_EQ(a.objects.size(), b.objects.size());
    for (std::size_t i = 0; i < a.objects.size(); ++i) {
        EXPECT_EQ(a.objects[i].id, b.objects[i].id);
        EXPECT_TRUE(a.objects[i].transform.isApprox(b.objects[i].transform, 0.0));
    }
    EXPECT_FALSE(a.objects.size() == c.objects.size() && a.bounds().max == c.bounds().max);
}

// On random rooms: every waypoint and every segment stays on the navmesh, a path is never shorter
// than the straight line, and is-walkable agrees with an exact point-in-triangle test.
TEST(ProceduralRoom, PathPropertiesOnRandomRooms)
{
    std::mt19937_64 rng(1234);
    for (std::uint64_t seed = 0; seed < 6; ++seed) {
        ig::ProceduralRoomConfig cfg;
        cfg.walls = seed % 2 == 1;
        const ig::Scene scene = ig::generate_room(seed, cfg);
        const ig::Navmesh mesh = ig::build_navmesh(scene, {});
        ASSERT_FALSE(mesh.empty()) << scene.name;
        const ig::AABB b = scene.bounds();
        std::uniform_real_distribution<double> ux(b.min.x(), b.max.x()), uy(b.min.y(), b.max.y());
        ig::PathQuery query(mesh);
        int found = 0;
        for (int k = 0; k < 40; ++k) {
            const Eigen::Vector2d s(ux(rng), uy(rng)), g(ux(rng), uy(rng));
            if (!mesh.is_walkable(s) || !mesh.is_walkable(g)) {
                continue;
            }
            const ig::PathResult p = query.find(s, g);
            if (p.status == ig::PathStatus::unreachable) {
                EXPECT_TRUE(mesh.is_walkable(p.closest_reachable, 1e-7));
                continue;
            }
            ASSERT_TRUE(p.found()) << p.message;
            ++found;
            EXPECT_GE(p.length, (g - s).norm() - 1e-9);
            for (std::size_t i = 1; i < p.waypoints.size(); ++i) {
                const Eigen::Vector2d a = p.waypoints[i - 1], c = p.waypoints[i];
                for (int t = 0; t <= 50; ++t) {
                    const Eigen::Vector2d q = a + (c - a) * (t / 50.0);
                    ASSERT_TRUE(mesh.is_walkable(q, 1e-7))
                        << scene.name << ": segment " << i << " leaves the mesh at (" << q.x() << ", "
                        << q.y() << ")";
                }
            }
        }
        EXPECT_GT(found, 0) << scene.name;

        // is-walkable vs a brute-force exact test over all triangles.
        for (int k = 0; k < 500; ++k) {
            const Eigen::Vector2d q(ux(rng), uy(rng));
            bool inside = false;
            for (const auto& t : mesh.triangles()) {
                const auto& v = mesh.vertices();
                const Eigen::Vector2d a = v[static_cast<std::size_t>(t[0])],
                                      bb = v[static_cast<std::size_t>(t[1])],
                                      c = v[static_cast<std::size_t>(t[2])];
                auto o = [](const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& p2) {
                    return (p1 - p0).x() * (p2 - p0).y() - (p1 - p0).y() * (p2 - p0).x();
                };
                if (o(a, bb, q) >= 0 && o(bb, c, q) >= 0 && o(c, a, q) >= 0) {
                    inside = true;
                    break;
                }
            }
            EXPECT_EQ(mesh.is_walkable(q), inside) << "(" << q.x() << ", " << q.y() << ")";
        }
    }
}

TEST(DemoScene, HasTheTeaserFurnitureAndOnePathAcross)
{
    const ig::Scene s =
        ig::load_manifest(INHABIT_SOURCE_DIR "/data/scenes/living_room.json", INHABIT_SOURCE_DIR "/data");
    for (const char* id : {"sofa", "bed", "chair", "stool", "coffee_table", "dining_table", "walls"}) {
        EXPECT_NE(s.find(id), nullptr) << id;
    }
    const ig::SceneNavmeshes nav = ig::build_scene_navmeshes(s);
    EXPECT_EQ(nav.loose.num_components(), 1u);
    EXPECT_GT(nav.tight.area(), nav.loose.area());
    ig::PathQuery q(nav.loose);
    EXPECT_TRUE(q.find({3.0, 0.4}, {5.5, 4.5}).found());
    // Inside the sofa is not walkable on either mesh.
    EXPECT_FALSE(nav.tight.is_walkable({3.0, 4.5}));
}

} // namespace
