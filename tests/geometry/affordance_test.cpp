// The affordance finder on the project's parametric furniture, turned and moved as in a room:
// seats at the generated seat height facing the front, backrests found, sofas with several places,
// beds to lie on with the head at the headboard, and tables refused with a reason.
#include <inhabit/geometry/affordance.hpp>
#include <inhabit/geometry/furniture.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace ig = inhabit::geometry;

namespace {

struct Placed {
    ig::TriangleMesh mesh;
    ig::FurnitureParams params;
    Eigen::Vector2d front; // the way a seated person faces, in the world
    Eigen::Vector2d at;
};

Placed place(ig::FurnitureType type, std::uint64_t seed)
{
    const ig::FurnitureModel m = ig::make_furniture(type, seed);
    const double yaw = 0.7 * static_cast<double>(seed); // any turn
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    t.pretranslate(Eigen::Vector3d(2.0 + seed, -1.0, 0.0));
    Placed p{m.mesh, m.params, Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(0, -1),
             Eigen::Vector2d(2.0 + seed, -1.0)};
    p.mesh.transform(t);
    return p;
}

TEST(Affordance, ChairsAreSatOnAtTheirSeatFacingTheFront)
{
    for (const auto type : {ig::FurnitureType::chair, ig::FurnitureType::armchair}) {
        for (std::uint64_t seed = 1; seed <= 4; ++seed) {
            SCOPED_TRACE(ig::to_string(type) + " seed " + std::to_string(seed));
            const Placed p = place(type, seed);
            const ig::Affordances a = ig::find_affordances(p.mesh);
            ASSERT_FALSE(a.sit.empty()) << a.sit_reason;
            const ig::Affordance& best = a.sit.front();
            EXPECT_NEAR(best.surface_height, p.params.seat_height, 0.04);
            EXPECT_TRUE(best.backrest);
            EXPECT_GT(best.facing.dot(p.front), 0.95)
                << best.facing.transpose() << " vs " << p.front.transpose();
            EXPECT_LT((best.pelvis.head<2>() - p.at).norm(), 0.5 * std::max(p.params.width, p.params.depth));
            EXPECT_GT(best.score, 0.5);
            EXPECT_TRUE(a.lie.empty()); // too short to lie on
            EXPECT_FALSE(a.lie_reason.empty());
        }
    }
}

TEST(Affordance, StoolsHaveNoBackAndCanBeSatOnFacingAnyWay)
{
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const Placed p = place(ig::FurnitureType::stool, seed);
        const ig::Affordances a = ig::find_affordances(p.mesh);
        ASSERT_FALSE(a.sit.empty()) << a.sit_reason;
        EXPECT_FALSE(a.sit.front().backrest);
        EXPECT_GE(a.sit.size(), 2u); // several headings
        EXPECT_NEAR(a.sit.front().surface_height, p.params.seat_height, 0.04);
    }
}

TEST(Affordance, SofasHaveSeveralPlacesAndBedsAreLainOnHeadAtTheHeadboard)
{
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        SCOPED_TRACE("seed " + std::to_string(seed));
        const Placed sofa = place(ig::FurnitureType::sofa, seed);
        const ig::Affordances s = ig::find_affordances(sofa.mesh);
        ASSERT_GE(s.sit.size(), 2u) << s.sit_reason;
        for (const auto& seat : s.sit) {
            EXPECT_TRUE(seat.backrest);
            EXPECT_GT(seat.facing.dot(sofa.front), 0.95);
        }
        const Placed bed = place(ig::FurnitureType::bed, seed);
        const ig::Affordances b = ig::find_affordances(bed.mesh);
        ASSERT_FALSE(b.lie.empty()) << b.lie_reason;
        const ig::Affordance& lie = b.lie.front();
        EXPECT_NEAR(lie.surface_height, bed.params.seat_height, 0.05);
        EXPECT_GE(lie.length, 1.6);
        EXPECT_TRUE(lie.backrest); // the headboard
        EXPECT_GT(lie.facing.dot(-bed.front), 0.95) << "the head should point to the headboard, at the back";
        EXPECT_FALSE(b.sit.empty()); // a bed's edge is a seat too
    }
}

TEST(Affordance, TablesAndEmptyMeshesAreRefusedWithAReason)
{
    for (const auto type : {ig::FurnitureType::table, ig::FurnitureType::desk}) {
        const Placed p = place(type, 2);
        const ig::Affordances a = ig::find_affordances(p.mesh);
        EXPECT_TRUE(a.sit.empty()) << ig::to_string(type) << " at " << a.sit.front().surface_height;
        EXPECT_TRUE(a.lie.empty());
        EXPECT_NE(a.sit_reason.find("high"), std::string::npos) << a.sit_reason;
    }
    const ig::Affordances none = ig::find_affordances(ig::TriangleMesh{});
    EXPECT_FALSE(none.can(ig::Action::sit));
    EXPECT_FALSE(none.sit_reason.empty());
}

} // namespace

#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/scene_io.hpp>

#include <filesystem>
#include <iostream>

namespace {

// Real models the project did not make (../shared): every seat category gets a seat, beds a
// lying place; tables none. Reports each model's result.
TEST(SharedAssets, RealFurnitureAffordances)
{
    namespace fs = std::filesystem;
    const fs::path root = fs::path(INHABIT_SHARED_DIR) / "data/scenes/assets";
    if (!fs::exists(root / "INDEX.tsv")) {
        GTEST_SKIP()
            << "../shared/data/scenes/assets not present: skipping the real-furniture affordance test";
    }
    const ig::AssetIndex index = ig::load_asset_index(root);
    int checked = 0, right = 0;
    for (const auto c : {ig::Category::chair, ig::Category::armchair, ig::Category::sofa, ig::Category::stool,
                         ig::Category::bench, ig::Category::bed, ig::Category::table}) {
        for (const ig::Asset* a : index.of(c)) {
            ig::MeshLoadOptions lo;
            lo.up = a->up;
            lo.scale = a->scale;
            lo.recentre = true;
            const ig::TriangleMesh mesh = ig::load_mesh_file(a->file, lo).mesh;
            const ig::Affordances f = ig::find_affordances(mesh);
            // Low (coffee) tables are sittable surfaces; the server offers only interactable objects.
            const bool want_sit = c != ig::Category::table || mesh.bounds().max.z() < 0.6;
            const bool want_lie = c == ig::Category::bed;
            const bool ok = f.can(ig::Action::sit) == want_sit && (!want_lie || f.can(ig::Action::lie));
            ++checked;
            right += ok ? 1 : 0;
            std::cout << (ok ? "  ok   " : "  MISS ") << ig::to_string(c) << " "
                      << a->file.filename().string() << ": sit " << f.sit.size()
                      << (f.sit.empty() ? " (" + f.sit_reason + ")" : "") << ", lie " << f.lie.size()
                      << (f.sit.empty() ? "" : ", seat at " + std::to_string(f.sit.front().surface_height))
                      << "\n";
        }
    }
    ASSERT_GT(checked, 0);
    EXPECT_GE(right, checked * 8 / 10) << right << " of " << checked << " real models right";
}

} // namespace
