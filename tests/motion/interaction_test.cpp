// The interaction state (reference §2.1: 737 values) and rewards (§3.3) on hand-made cases whose
// answers are known: a body standing at its goal, the goal far away, feet through the floor.
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/interaction.hpp>

#include <gtest/gtest.h>

#include <vector>

namespace ig = inhabit::geometry;
namespace im = inhabit::motion;

namespace {

std::vector<float> flat(const im::Markers& m)
{
    std::vector<float> v;
    for (int k = 0; k < im::kNumMarkers; ++k) {
        v.insert(v.end(),
                 {static_cast<float>(m(0, k)), static_cast<float>(m(1, k)), static_cast<float>(m(2, k))});
    }
    return v;
}

TEST(InteractionState, LayoutClippingAndUnitVectors)
{
    const im::BodyModel body;
    const std::vector<float> markers =
        flat(body.markers(body.joints(im::standing_pose(body.skeleton(), 0, 0, 0))));
    std::vector<float> goal = markers;
    for (std::size_t m = 0; m < goal.size(); m += 3) {
        goal[m + 1] += 2.0f; // every goal marker 2 m ahead
    }
    std::vector<float> sdf(67, 0.2f), grad(201, 0.0f);
    sdf[0] = 3.0f;  // far: clipped, no gradient
    sdf[1] = -0.9f; // deep inside: clipped
    for (std::size_t m = 0; m < 67; ++m) {
        grad[3 * m + 2] = 2.0f; // not unit yet
    }
    std::vector<float> out(im::kInteractionFeatures);
    im::interaction_state(markers, goal, sdf, grad, out);
    EXPECT_EQ(std::vector<float>(out.begin(), out.begin() + 201), markers);
    for (int m = 0; m < 67; ++m) {
        EXPECT_FLOAT_EQ(out[201 + m], 0.5f);           // 2 m, clipped to 0.5
        EXPECT_NEAR(out[268 + 3 * m + 1], 1.0f, 1e-6); // straight ahead (+y)
    }
    EXPECT_FLOAT_EQ(out[469 + 0], 0.5f);
    EXPECT_FLOAT_EQ(out[469 + 1], -0.5f);
    EXPECT_FLOAT_EQ(out[469 + 2], 0.2f);
    EXPECT_FLOAT_EQ(out[536 + 2], 0.0f);     // marker 0: clipped at +0.5, gradient zeroed
    EXPECT_FLOAT_EQ(out[536 + 3 + 2], 1.0f); // marker 1: unit
    std::vector<float> small(10);
    EXPECT_THROW(im::interaction_state(markers, goal, sdf, grad, small), im::MotionError);
}

TEST(SceneSdf, ObjectAndFloorSlab)
{
    const ig::FurnitureModel stool = ig::make_furniture(ig::FurnitureType::stool, 1);
    ig::SdfOptions o;
    o.resolution = 48;
    const ig::SdfGrid grid = ig::build_sdf(stool.mesh, o);
    const im::SceneSdf sdf(&grid);
    const double h = stool.params.seat_height;
    Eigen::Matrix3Xf p(3, 4);
    p.col(0) = Eigen::Vector3f(0, 0, static_cast<float>(h + 0.1));  // above the seat
    p.col(1) = Eigen::Vector3f(0, 0, static_cast<float>(h - 0.01)); // just inside the seat
    p.col(2) = Eigen::Vector3f(1.5f, 0, -0.05f);                    // under the floor, away from the stool
    p.col(3) = Eigen::Vector3f(1.5f, 0, 0.3f);                      // in the air beside it
    Eigen::VectorXf v(4);
    Eigen::Matrix3Xf g(3, 4);
    sdf.sample(p, v, g);
    EXPECT_NEAR(v[0], 0.1f, 0.03f);
    EXPECT_LT(v[1], 0.0f);
    EXPECT_NEAR(v[2], -0.05f, 1e-6);
    EXPECT_TRUE(g.col(2).isApprox(Eigen::Vector3f::UnitZ()));
    EXPECT_GT(v[3], 0.25f);
    EXPECT_NEAR(sdf.negative_sum(p.rightCols(2)), -0.05, 1e-6);
}

im::PrimitiveGeometry standing_primitive(const im::BodyModel& body, double dy_per_frame)
{
    im::PrimitiveGeometry p;
    p.markers.resize(10, 201);
    p.joints.resize(10, 66);
    p.joints.setZero();
    for (int t = 0; t < 10; ++t) {
        const im::Markers m =
            body.markers(body.joints(im::standing_pose(body.skeleton(), 0, t * dy_per_frame, 0)));
        for (int k = 0; k < 67; ++k) {
            p.markers.row(t).segment<3>(3 * k) = m.col(k).cast<float>();
        }
    }
    return p;
}

TEST(InteractionRewards, AtTheGoalFarFromItAndThroughTheFloor)
{
    const im::BodyModel body;
    const im::PrimitiveGeometry still = standing_primitive(body, 0.0);
    std::vector<float> goal(still.markers.row(9).data(), still.markers.row(9).data() + 201);
    im::InteractionRewardWeights w = im::InteractionRewardWeights::sit();
    w.foot_height = static_cast<float>(im::resting_foot_height(body));

    const im::InteractionRewards at = im::interaction_rewards(still, goal, 0.0, body.num_vertices(), w);
    EXPECT_NEAR(at.distance, 0.0, 1e-6);
    EXPECT_GT(at.target, 0.99);
    EXPECT_GT(at.contact_feet, 0.99); // feet still, at their standing height
    EXPECT_DOUBLE_EQ(at.penetration, 1.0);
    EXPECT_NEAR(at.total, 2 * at.contact_feet + at.target + at.penetration, 1e-9);

    std::vector<float> far = goal;
    for (std::size_t m = 0; m < far.size(); m += 3) {
        far[m] += 1.0f;
    }
    const im::InteractionRewards away = im::interaction_rewards(still, far, 0.0, body.num_vertices(), w);
    EXPECT_NEAR(away.distance, 1.0, 1e-5);
    EXPECT_NEAR(away.target, 0.0, 1e-4);

    // 5 cm into the floor with every vertex, every frame: the penetration reward collapses.
    const double sum = -0.05 * static_cast<double>(body.num_vertices()) * 10;
    const im::InteractionRewards pene = im::interaction_rewards(still, goal, sum, body.num_vertices(), w);
    EXPECT_LT(pene.penetration, 0.5);
    EXPECT_NEAR(pene.penetration, std::exp(-0.05 * 10475 / 512.0), 1e-9);

    // Sliding feet cost contact; lying ignores the feet and weighs penetration less.
    const im::PrimitiveGeometry sliding = standing_primitive(body, 0.02); // 0.8 m/s
    EXPECT_LT(im::interaction_rewards(sliding, goal, 0.0, body.num_vertices(), w).skate, 0.7);
    const im::InteractionRewards lie =
        im::interaction_rewards(still, goal, sum, body.num_vertices(), im::InteractionRewardWeights::lie());
    EXPECT_NEAR(lie.total, lie.target + 0.2 * lie.penetration, 1e-9);
}

} // namespace
