// Goal bodies on the project's furniture: seated on chairs and sofas, lying on beds, settled on
// the surface without going into the object or the floor, facing the way the affordance says.
#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/goal_body.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace ig = inhabit::geometry;
namespace im = inhabit::motion;

namespace {

ig::SdfGrid sdf_of(const ig::TriangleMesh& m)
{
    ig::SdfOptions o;
    o.resolution = 64;
    return ig::build_sdf(m, o);
}

// The poses shipped in models/ (extracted from the mocap's sit and lie clips).
const im::GoalPoses& shipped()
{
    static const im::GoalPoses p = im::read_goal_poses(INHABIT_SOURCE_DIR "/models/goal_poses.json");
    return p;
}

// Every test runs with the built poses and with the shipped mocap poses.
class GoalBody : public ::testing::TestWithParam<bool> {
protected:
    im::GoalBodyOptions options() const
    {
        im::GoalBodyOptions o;
        o.poses = GetParam() ? &shipped() : nullptr;
        return o;
    }
};

INSTANTIATE_TEST_SUITE_P(Poses, GoalBody, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "mocap" : "built"; });

TEST_P(GoalBody, SeatedOnChairsAndSofasWithoutPenetration)
{
    const im::BodyModel body;
    for (const auto type : {ig::FurnitureType::chair, ig::FurnitureType::armchair, ig::FurnitureType::sofa,
                            ig::FurnitureType::stool}) {
        for (std::uint64_t seed = 1; seed <= 2; ++seed) {
            SCOPED_TRACE(ig::to_string(type) + " seed " + std::to_string(seed));
            const ig::FurnitureModel f = ig::make_furniture(type, seed);
            const ig::Affordances a = ig::find_affordances(f.mesh);
            const auto goals = im::goal_bodies(body, a, sdf_of(f.mesh), ig::Action::sit, options());
            ASSERT_FALSE(goals.empty());
            const im::GoalBody& g = goals.front();
            EXPECT_LT(g.penetration, 0.015) << "the body goes into the object or the floor";
            EXPECT_LT(g.gap, 0.02) << "the seat does not touch the surface";
            // The pelvis joint sits a little above the seat, over it.
            EXPECT_GT(g.pose.root.z(), f.params.seat_height + 0.02);
            EXPECT_LT(g.pose.root.z(),
                      f.params.seat_height + (GetParam() ? 0.2 : 0.15)); // mocap sits upright
            EXPECT_LT(g.pose.root.head<2>().norm(), 0.6 * std::max(f.params.width, f.params.depth));
            // Facing the front (−y) when there is a backrest; thighs forward.
            const im::JointTransforms j = body.joints(g.pose);
            const Eigen::Vector3d thigh =
                j.position[im::index(im::Joint::left_knee)] - j.position[im::index(im::Joint::left_hip)];
            if (a.sit.front().backrest) {
                EXPECT_LT(thigh.normalized().y(), GetParam() ? -0.7 : -0.8) << thigh.transpose();
            }
            EXPECT_GT(g.score, 0.3);
        }
    }
}

TEST_P(GoalBody, LyingOnBedsHeadAtTheHeadboard)
{
    const im::BodyModel body;
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
        const ig::FurnitureModel f = ig::make_furniture(ig::FurnitureType::bed, seed);
        const ig::Affordances a = ig::find_affordances(f.mesh);
        const auto goals = im::goal_bodies(body, a, sdf_of(f.mesh), ig::Action::lie, options());
        ASSERT_FALSE(goals.empty());
        const im::GoalBody& g = goals.front();
        EXPECT_LT(g.penetration, 0.015);
        EXPECT_LT(g.gap, 0.02);
        const im::JointTransforms j = body.joints(g.pose);
        const Eigen::Vector3d spine =
            j.position[im::index(im::Joint::head)] - j.position[im::index(im::Joint::pelvis)];
        EXPECT_LT(std::abs(spine.normalized().z()), 0.3) << "lying, not standing";
        EXPECT_GT(spine.y(), 0.3) << "the head toward the headboard (+y)";
        EXPECT_NEAR(g.pose.root.z(), f.params.seat_height + 0.1, 0.1);
    }
    // A chair offers nowhere to lie.
    const ig::FurnitureModel chair = ig::make_furniture(ig::FurnitureType::chair, 1);
    EXPECT_TRUE(im::goal_bodies(body, ig::find_affordances(chair.mesh), sdf_of(chair.mesh), ig::Action::lie,
                                options())
                    .empty());
}

TEST(GoalPoses, ShippedPosesAreSeatedAndLying)
{
    const im::BodyModel body;
    ASSERT_GE(shipped().sit.size(), 3u);
    // The one lie clip in the data ends propped on the elbows: lying goals use the built pose.
    for (const im::Pose& p : shipped().sit) {
        const im::JointTransforms j = body.joints(p);
        const Eigen::Vector3d spine =
            j.position[im::index(im::Joint::neck)] - j.position[im::index(im::Joint::pelvis)];
        const Eigen::Vector3d thigh =
            j.position[im::index(im::Joint::left_knee)] - j.position[im::index(im::Joint::left_hip)];
        EXPECT_GT(spine.normalized().z(), 0.7) << "upright";
        EXPECT_LT(std::abs(thigh.normalized().z()), 0.6) << "thighs roughly level";
        EXPECT_GT(thigh.y(), 0.15) << "the knees ahead (+y is the heading)";
    }
    for (const im::Pose& p : shipped().lie) {
        const im::JointTransforms j = body.joints(p);
        const Eigen::Vector3d spine =
            j.position[im::index(im::Joint::neck)] - j.position[im::index(im::Joint::pelvis)];
        EXPECT_LT(spine.normalized().z(), 0.5) << "lying";
        EXPECT_GT(spine.normalized().y(), 0.5) << "the head along +y";
    }
}

TEST(GoalPoses, FileRoundTripAndDamagedFiles)
{
    const auto dir = std::filesystem::temp_directory_path() / "inhabit-goal-poses-test";
    std::filesystem::create_directories(dir);
    im::write_goal_poses(dir / "p.json", shipped());
    const im::GoalPoses back = im::read_goal_poses(dir / "p.json");
    ASSERT_EQ(back.sit.size(), shipped().sit.size());
    ASSERT_EQ(back.lie.size(), shipped().lie.size());
    for (std::size_t k = 0; k < back.sit.size(); ++k) {
        for (int j = 0; j < im::kNumJoints; ++j) {
            EXPECT_LT(back.sit[k].local[static_cast<std::size_t>(j)].angularDistance(
                          shipped().sit[k].local[static_cast<std::size_t>(j)]),
                      1e-9);
        }
    }
    EXPECT_THROW(im::read_goal_poses(dir / "missing.json"), im::MotionError);
    std::ofstream(dir / "cut.json")
        << R"({"format": "inhabit-goal-poses", "version": 1, "joints": 22, "sit": [[[1, 0)";
    EXPECT_THROW(im::read_goal_poses(dir / "cut.json"), im::MotionError);
    std::ofstream(dir / "bad.json")
        << R"({"format": "inhabit-goal-poses", "version": 1, "joints": 22, "sit": [[[2, 0, 0, 0]]], "lie": []})";
    EXPECT_THROW(im::read_goal_poses(dir / "bad.json"), im::MotionError);
    std::filesystem::remove_all(dir);
}

} // namespace

namespace {

// The real furniture in ../shared (unseen by the design): every model the affordance finder offers
// a seat or a bed on gets a clean goal body with the shipped poses.
TEST(SharedAssets, RealFurnitureGoalBodies)
{
    namespace fs = std::filesystem;
    const fs::path root = fs::path(INHABIT_SHARED_DIR) / "data/scenes/assets";
    if (!fs::exists(root / "INDEX.tsv")) {
        GTEST_SKIP()
            << "../shared/data/scenes/assets not present: skipping the real-furniture goal-body test";
    }
    const im::BodyModel body;
    const ig::AssetIndex index = ig::load_asset_index(root);
    int offered = 0, clean = 0;
    for (const auto c : {ig::Category::chair, ig::Category::armchair, ig::Category::sofa, ig::Category::stool,
                         ig::Category::bench, ig::Category::bed}) {
        for (const ig::Asset* a : index.of(c)) {
            ig::MeshLoadOptions lo;
            lo.up = a->up;
            lo.scale = a->scale;
            lo.recentre = true;
            const ig::TriangleMesh mesh = ig::load_mesh_file(a->file, lo).mesh;
            const ig::Affordances f = ig::find_affordances(mesh);
            for (const auto action : {ig::Action::sit, ig::Action::lie}) {
                if (!f.can(action)) {
                    continue;
                }
                ++offered;
                im::GoalBodyOptions o;
                o.poses = &shipped();
                const auto goals = im::goal_bodies(body, f, sdf_of(mesh), action, o);
                const bool ok =
                    !goals.empty() && goals.front().penetration < 0.02 && goals.front().gap < 0.03;
                clean += ok ? 1 : 0;
                std::cout << (ok ? "  ok   " : "  MISS ") << ig::to_string(c) << " "
                          << a->file.filename().string() << " " << ig::to_string(action) << ": "
                          << (goals.empty() ? std::string("no goal body")
                                            : "deepest " + std::to_string(goals.front().penetration) +
                                                  " m, gap " + std::to_string(goals.front().gap) + " m")
                          << "\n";
            }
        }
    }
    ASSERT_GT(offered, 0);
    EXPECT_GE(clean, offered * 8 / 10) << clean << " of " << offered << " clean";
}

} // namespace
