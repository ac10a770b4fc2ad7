// Goal bodies on the project's furniture: seated on chairs and sofas, lying on beds, settled on
// the surface without going into the object or the floor, facing the way the affordance says.
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/motion/goal_body.hpp>

#include <gtest/gtest.h>

namespace ig = inhabit::geometry;
namespace im = inhabit::motion;

namespace {

ig::SdfGrid sdf_of(const ig::TriangleMesh& m)
{
    ig::SdfOptions o;
    o.resolution = 64;
    return ig::build_sdf(m, o);
}

TEST(GoalBody, SeatedOnChairsAndSofasWithoutPenetration)
{
    const im::BodyModel body;
    for (const auto type : {ig::FurnitureType::chair, ig::FurnitureType::armchair, ig::FurnitureType::sofa,
                            ig::FurnitureType::stool}) {
        for (std::uint64_t seed = 1; seed <= 2; ++seed) {
            SCOPED_TRACE(ig::to_string(type) + " seed " + std::to_string(seed));
            const ig::FurnitureModel f = ig::make_furniture(type, seed);
            const ig::Affordances a = ig::find_affordances(f.mesh);
            const auto goals = im::goal_bodies(body, a, sdf_of(f.mesh), ig::Action::sit);
            ASSERT_FALSE(goals.empty());
            const im::GoalBody& g = goals.front();
            EXPECT_LT(g.penetration, 0.015) << "the body goes into the object or the floor";
            EXPECT_LT(g.gap, 0.02) << "the seat does not touch the surface";
            // The pelvis joint sits a little above the seat, over it.
            EXPECT_GT(g.pose.root.z(), f.params.seat_height + 0.02);
            EXPECT_LT(g.pose.root.z(), f.params.seat_height + 0.15);
            EXPECT_LT(g.pose.root.head<2>().norm(), 0.6 * std::max(f.params.width, f.params.depth));
            // Facing the front (−y) when there is a backrest; thighs forward.
            const im::JointTransforms j = body.joints(g.pose);
            const Eigen::Vector3d thigh =
                j.position[im::index(im::Joint::left_knee)] - j.position[im::index(im::Joint::left_hip)];
            if (a.sit.front().backrest) {
                EXPECT_LT(thigh.normalized().y(), -0.8) << thigh.transpose();
            }
            EXPECT_GT(g.score, 0.3);
        }
    }
}

TEST(GoalBody, LyingOnBedsOnTheBackHeadAtTheHeadboard)
{
    const im::BodyModel body;
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
        const ig::FurnitureModel f = ig::make_furniture(ig::FurnitureType::bed, seed);
        const ig::Affordances a = ig::find_affordances(f.mesh);
        const auto goals = im::goal_bodies(body, a, sdf_of(f.mesh), ig::Action::lie);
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
    EXPECT_TRUE(
        im::goal_bodies(body, ig::find_affordances(chair.mesh), sdf_of(chair.mesh), ig::Action::lie).empty());
}

} // namespace
