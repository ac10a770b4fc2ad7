// The body model: skeleton proportions, forward kinematics, skinned surface, SSM2 markers, the
// canonical frame and rotation features.
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/skeleton.hpp>

#include <gtest/gtest.h>

#include <random>
#include <map>
#include <set>

namespace im = inhabit::motion;
namespace ig = inhabit::geometry;
using Eigen::Vector3d;

namespace {

im::Pose random_pose(std::mt19937& rng, double spread = 0.8)
{
    std::normal_distribution<double> n(0.0, spread);
    im::Pose p;
    p.root = Vector3d(n(rng), n(rng), 0.9 + 0.1 * n(rng));
    for (auto& q : p.local) {
        q = Eigen::Quaterniond(Eigen::AngleAxisd(std::abs(n(rng)), Vector3d(n(rng), n(rng), n(rng)).normalized()));
    }
    return p;
}

TEST(Skeleton, ProportionsArePlausibleForEveryPresetAndRange)
{
    for (const auto& shape : {im::BodyShape::average(), im::BodyShape::small(), im::BodyShape::tall(),
                              im::BodyShape::heavy(), im::BodyShape{1.4, -1.0}, im::BodyShape{2.1, 1.0}}) {
        const im::Skeleton s = im::Skeleton::from_shape(shape);
        const auto at = [&](im::Joint j) { return s.rest[static_cast<std::size_t>(im::index(j))]; };
        EXPECT_NEAR(s.pelvis_height() / shape.height, 0.545, 1e-9);
        EXPECT_GT(at(im::Joint::right_hip).x(), at(im::Joint::left_hip).x()) << "x points to the body's right";
        EXPECT_GT(at(im::Joint::left_foot).y(), at(im::Joint::left_ankle).y()) << "feet point forward (+y)";
        const double leg = s.bone_length(im::index(im::Joint::left_knee)) + s.bone_length(im::index(im::Joint::left_ankle));
        EXPECT_GT(leg / shape.height, 0.4);
        EXPECT_LT(leg / shape.height, 0.55);
        const double span = at(im::Joint::right_wrist).x() - at(im::Joint::left_wrist).x();
        EXPECT_GT(span / shape.height, 0.75); // wrists; fingertips reach about the height
        EXPECT_LT(span / shape.height, 1.0);
    }
    EXPECT_THROW(im::Skeleton::from_shape({3.0, 0.0}), im::MotionError);
    EXPECT_THROW(im::Skeleton::from_shape({1.7, std::nan("")}), im::MotionError);
}

TEST(Skeleton, BoneLengthsStayConstantUnderAnyPose)
{
    const im::Skeleton s = im::Skeleton::from_shape({});
    std::mt19937 rng(1);
    const auto& parents = im::joint_parents();
    for (int n = 0; n < 50; ++n) {
        const im::JointTransforms t = im::forward_kinematics(s, random_pose(rng));
        for (int j = 1; j < im::kNumJoints; ++j) {
            const double len = (t.position[static_cast<std::size_t>(j)] -
                                t.position[static_cast<std::size_t>(parents[static_cast<std::size_t>(j)])])
                                   .norm();
            ASSERT_NEAR(len, s.bone_length(j), 1e-12) << im::joint_name(j);
        }
    }
    // The rest pose reproduces the rest positions.
    const im::JointTransforms rest = im::forward_kinematics(s, im::Pose::rest(s));
    for (int j = 0; j < im::kNumJoints; ++j) {
        EXPECT_TRUE(rest.position[static_cast<std::size_t>(j)].isApprox(s.rest[static_cast<std::size_t>(j)], 1e-12));
    }
}

TEST(Skeleton, SixDRotationsRoundTripAndPoseFeaturesToo)
{
    std::mt19937 rng(2);
    for (int n = 0; n < 100; ++n) {
        const im::Pose p = random_pose(rng, 1.5);
        const im::Pose q = im::pose_from_features(im::pose_to_features(p));
        EXPECT_TRUE(q.root.isApprox(p.root));
        for (int j = 0; j < im::kNumJoints; ++j) {
            EXPECT_LT(q.local[static_cast<std::size_t>(j)].angularDistance(p.local[static_cast<std::size_t>(j)]), 1e-9);
        }
    }
    // Any non-degenerate 6-vector is a rotation.
    im::Rot6 v;
    v << 2, 0.1, 0, 0.3, 1, 0.2;
    const Eigen::Matrix3d r = im::from_6d(v);
    EXPECT_TRUE((r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    Eigen::VectorXd bad = im::pose_to_features(im::Pose{});
    bad[7] = std::nan("");
    EXPECT_THROW(im::pose_from_features(bad), im::MotionError);
    EXPECT_THROW(im::pose_from_features(Eigen::VectorXd::Zero(10)), im::MotionError);
}

TEST(BodyModel, SurfaceIsClosedOutwardFacingAndAFewThousandVertices)
{
    const im::BodyModel body;
    const ig::TriangleMesh& m = body.rest_mesh();
    EXPECT_GT(m.vertices.size(), 2000u);
    EXPECT_LT(m.vertices.size(), 10000u);
    ig::TriangleMesh copy = m;
    const ig::OrientReport r = ig::orient_outward(copy);
    EXPECT_EQ(r.flipped, 0u) << "every part already faces outwards";
    EXPECT_EQ(r.parts, 19u);
    // Closed: every edge is used by exactly two faces.
    std::map<std::pair<int, int>, int> edges;
    for (const auto& f : m.faces) {
        for (int k = 0; k < 3; ++k) {
            const int a = f[k], b = f[(k + 1) % 3];
            ++edges[{std::min(a, b), std::max(a, b)}];
        }
    }
    for (const auto& [e, n] : edges) {
        ASSERT_EQ(n, 2) << e.first << "-" << e.second;
    }
    // The sole touches the floor; the crown is at the body's height.
    const ig::AABB b = m.bounds();
    EXPECT_NEAR(b.min.z(), 0.0, 0.003);
    EXPECT_NEAR(b.max.z(), 1.75, 0.03);
    // Inside the body's SDF: the pelvis, the chest, a thigh; outside: between the legs below the crotch.
    const ig::ExactSdf sdf(m, "body");
    const auto& s = body.skeleton();
    EXPECT_TRUE(sdf.inside(s.rest[im::index(im::Joint::pelvis)]));
    EXPECT_TRUE(sdf.inside(s.rest[im::index(im::Joint::spine3)]));
    EXPECT_TRUE(sdf.inside(0.5 * (s.rest[im::index(im::Joint::left_hip)] + s.rest[im::index(im::Joint::left_knee)])));
    EXPECT_FALSE(sdf.inside(Vector3d(0, 0, 0.25)));
}

TEST(BodyModel, MarkersAreTheSsm2SetOnTheSurfaceWhereTheyBelong)
{
    const im::BodyModel body;
    EXPECT_EQ(im::marker_name(0), "C7");
    EXPECT_EQ(im::marker_name(66), "RBHD");
    EXPECT_EQ(im::marker_index("T8"), 62);
    const std::array<int, 6> feet{47, 60, 55, 16, 30, 25};
    EXPECT_EQ(im::foot_markers(), feet);
    const im::JointTransforms rest = body.joints(im::Pose::rest(body.skeleton()));
    const im::Markers mk = body.markers(rest);
    std::set<int> vertices;
    for (int m = 0; m < im::kNumMarkers; ++m) {
        // At rest each marker is a surface vertex.
        const Vector3d v = body.rest_mesh().vertices[static_cast<std::size_t>(body.marker_vertex(m))];
        EXPECT_TRUE(mk.col(m).isApprox(v, 1e-12)) << im::marker_name(m);
        vertices.insert(body.marker_vertex(m));
        // Left markers on the left, right on the right (midline ones near x = 0).
        const std::string_view n = im::marker_name(m);
        if (n[0] == 'L') {
            EXPECT_LT(mk(0, m), -0.005) << n;
        } else if (n[0] == 'R') {
            EXPECT_GT(mk(0, m), 0.005) << n;
        } else {
            EXPECT_NEAR(mk(0, m), 0.0, 0.02) << n;
        }
    }
    EXPECT_EQ(vertices.size(), static_cast<std::size_t>(im::kNumMarkers)) << "67 distinct vertices";
    const auto z = [&](const char* n) { return mk(2, im::marker_index(n)); };
    const auto y = [&](const char* n) { return mk(1, im::marker_index(n)); };
    EXPECT_LT(z("LHEE"), 0.06);
    EXPECT_LT(z("RTOE"), 0.06);
    EXPECT_GT(z("LFHD"), 1.55);
    EXPECT_GT(z("C7"), z("T8"));
    EXPECT_GT(y("STRN"), y("T8")) << "sternum in front of the back";
    EXPECT_GT(y("RTOE"), y("RHEE")) << "toes in front of heels";
    EXPECT_GT(z("LKNE"), z("LANK"));
}

TEST(BodyModel, MarkersMoveRigidlyWithTheirSegmentAndSkinFollows)
{
    const im::BodyModel body;
    std::mt19937 rng(4);
    const im::JointTransforms rest = body.joints(im::Pose::rest(body.skeleton()));
    const im::Markers m0 = body.markers(rest);
    for (int n = 0; n < 20; ++n) {
        const im::JointTransforms t = body.joints(random_pose(rng));
        const im::Markers m = body.markers(t);
        for (int k = 0; k < im::kNumMarkers; ++k) {
            const auto j = static_cast<std::size_t>(body.marker_joint(k));
            const Vector3d local0 = rest.rotation[j].transpose() * (m0.col(k) - rest.position[j]);
            const Vector3d local = t.rotation[j].transpose() * (m.col(k) - t.position[j]);
            ASSERT_TRUE(local.isApprox(local0, 1e-9)) << im::marker_name(k);
        }
        // Vertices far from any joint move rigidly with their joint too.
        const Eigen::Matrix3Xd v = body.vertices(t);
        const Eigen::Matrix3Xd v0 = body.vertices(rest);
        for (const int k : {im::marker_index("LTHI"), im::marker_index("RTIB"), im::marker_index("STRN")}) {
            const int vid = body.marker_vertex(k);
            const auto j = static_cast<std::size_t>(body.vertex_joint(static_cast<std::size_t>(vid)));
            const Vector3d a = t.rotation[j].transpose() * (v.col(vid) - t.position[j]);
            const Vector3d b = rest.rotation[j].transpose() * (v0.col(vid) - rest.position[j]);
            EXPECT_TRUE(a.isApprox(b, 1e-9)) << im::marker_name(k);
        }
    }
}

TEST(BodyFrame, CanonicalisationIsInvariantToWorldYawAndTranslation)
{
    const im::BodyModel body;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-3, 3);
    for (int n = 0; n < 20; ++n) {
        const im::Pose p = random_pose(rng, 0.4);
        const im::JointTransforms t = body.joints(p);
        const im::BodyFrame f = im::BodyFrame::from_joints(t);
        EXPECT_TRUE((f.rotation.transpose() * f.rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
        EXPECT_NEAR(f.rotation(2, 0), 0.0, 1e-12); // x in the floor plane
        const im::Markers m = body.markers(t);
        // The same pose turned and moved in the world.
        const Eigen::Matrix3d yaw = Eigen::AngleAxisd(u(rng), Vector3d::UnitZ()).toRotationMatrix();
        const Vector3d shift(u(rng), u(rng), 0);
        im::Pose q = p;
        q.root = yaw * p.root + shift;
        q.local[0] = Eigen::Quaterniond(yaw * p.local[0].toRotationMatrix());
        const im::JointTransforms tq = body.joints(q);
        const im::BodyFrame fq = im::BodyFrame::from_joints(tq);
        const im::Markers mq = body.markers(tq);
        for (int k = 0; k < im::kNumMarkers; ++k) {
            ASSERT_TRUE(fq.to_local(Vector3d(mq.col(k))).isApprox(f.to_local(Vector3d(m.col(k))), 1e-9));
        }
        // Pose round trip through the frame.
        const im::Pose local = f.to_local(p);
        const im::Pose back = f.to_world(local);
        EXPECT_TRUE(back.root.isApprox(p.root, 1e-12));
        EXPECT_LT(back.local[0].angularDistance(p.local[0]), 1e-9);
        const im::Pose lq = fq.to_local(q);
        EXPECT_TRUE(lq.root.isApprox(local.root, 1e-9));
        EXPECT_LT(lq.local[0].angularDistance(local.local[0]), 1e-9);
    }
    // Composition: a frame given inside another.
    im::BodyFrame outer;
    outer.rotation = Eigen::AngleAxisd(0.7, Vector3d::UnitZ()).toRotationMatrix();
    outer.origin = Vector3d(1, 2, 0.9);
    im::BodyFrame inner;
    inner.rotation = Eigen::AngleAxisd(-0.3, Vector3d::UnitZ()).toRotationMatrix();
    inner.origin = Vector3d(0.2, 0.5, 0.0);
    const Vector3d p(0.3, -0.1, 0.4);
    EXPECT_TRUE(outer.compose(inner).to_world(p).isApprox(outer.to_world(inner.to_world(p))));
}

} // namespace
