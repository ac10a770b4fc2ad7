// BVH reading, writing and retargeting: files the tests write themselves (odd channel orders,
// bad input), and the CMU clips in ../shared when present.
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/bvh.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/retarget.hpp>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <numbers>
#include <random>

namespace im = inhabit::motion;
namespace fs = std::filesystem;
using Eigen::Vector3d;

namespace {

// A small y-up, centimetre hierarchy with unusual channel orders: root XYZ then "Yrotation
// Xrotation Zrotation", a joint with only two channels, one with position channels.
std::string odd_bvh(int frames, double frame_time = 0.01)
{
    std::string s = R"(HIERARCHY
ROOT Base
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Mid
  {
    OFFSET 0 20 1
    CHANNELS 3 Xrotation Zrotation Yrotation
    JOINT Tip
    {
      OFFSET 5 10 0
      CHANNELS 2 Yrotation Xrotation
      End Site
      {
        OFFSET 0 7 0
      }
    }
  }
  JOINT Slide
  {
    OFFSET -10 0 0
    CHANNELS 4 Zposition Zrotation Yrotation Xrotation
  }
}
MOTION
)";
    s += fmt::format("Frames: {}\nFrame Time: {}\n", frames, frame_time);
    for (int f = 0; f < frames; ++f) {
        s += fmt::format("{} {} {} {} {} {} {} {} {} {} {} {} {} {} {}\n", f, 90 + f * 0.5, -f, 10.0 * f, -5, 3,
                         20 + f, -7, 30, 45, -12, 2.5 * f, 15, -25, 8);
    }
    return s;
}

std::string message_of(const std::function<void()>& f)
{
    try {
        f();
    } catch (const im::MotionError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Bvh, ReadsAnyHierarchyAndChannelOrder)
{
    const im::BvhClip c = im::parse_bvh(odd_bvh(5), "odd");
    ASSERT_EQ(c.joints.size(), 4u);
    EXPECT_EQ(c.num_channels(), 15);
    EXPECT_EQ(c.num_frames(), 5);
    EXPECT_NEAR(c.fps(), 100.0, 1e-9);
    EXPECT_EQ(c.joints[2].name, "Tip");
    EXPECT_EQ(c.joints[2].parent, 1);
    EXPECT_TRUE(c.joints[2].has_end_site);
    EXPECT_EQ(c.joints[3].parent, 0);
    // Euler order from the channel order: Mid is X·Z·Y.
    const double d = std::numbers::pi / 180.0;
    const Eigen::Matrix3d want = (Eigen::AngleAxisd(20 * d, Vector3d::UnitX()) * Eigen::AngleAxisd(-7 * d, Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(30 * d, Vector3d::UnitY()))
                                     .toRotationMatrix();
    EXPECT_TRUE(c.local_rotation(1, 0).isApprox(want, 1e-12));
    // Position channels add to the offset.
    EXPECT_TRUE(c.local_translation(3, 2).isApprox(Vector3d(-10, 0, 2.5 * 2)));
    const im::BvhPose p = im::bvh_forward_kinematics(c, 3);
    EXPECT_TRUE(p.position[0].isApprox(Vector3d(3, 91.5, -3)));
    EXPECT_NEAR((p.position[2] - p.position[1]).norm(), Vector3d(5, 10, 0).norm(), 1e-9);
    EXPECT_NEAR((p.end_site[2] - p.position[2]).norm(), 7.0, 1e-9);
}

TEST(Bvh, WriteThenReadGivesTheSameClip)
{
    const im::BvhClip a = im::parse_bvh(odd_bvh(7), "odd");
    const fs::path file = fs::temp_directory_path() / "inhabit_bvh_roundtrip.bvh";
    im::write_bvh(file, a);
    const im::BvhClip b = im::read_bvh(file);
    fs::remove(file);
    ASSERT_EQ(b.joints.size(), a.joints.size());
    for (std::size_t j = 0; j < a.joints.size(); ++j) {
        EXPECT_EQ(b.joints[j].name, a.joints[j].name);
        EXPECT_EQ(b.joints[j].parent, a.joints[j].parent);
        EXPECT_EQ(b.joints[j].channels, a.joints[j].channels);
        EXPECT_TRUE(b.joints[j].offset.isApprox(a.joints[j].offset));
    }
    EXPECT_NEAR(b.frame_time, a.frame_time, 1e-9);
    EXPECT_TRUE(b.frames.isApprox(a.frames, 1e-6));
}

TEST(Bvh, CanonicalMotionExportsAndImportsBack)
{
    const im::BodyModel body;
    std::mt19937 rng(9);
    std::normal_distribution<double> n(0, 0.6);
    im::Motion m;
    m.fps = 40;
    for (int f = 0; f < 12; ++f) {
        im::Pose p;
        p.root = Vector3d(0.1 * f, 0.3, 0.9 + 0.01 * f);
        for (auto& q : p.local) {
            q = Eigen::Quaterniond(Eigen::AngleAxisd(std::abs(n(rng)), Vector3d(n(rng), n(rng), n(rng)).normalized()));
        }
        m.frames.push_back(p);
    }
    for (const auto axes : {im::BvhAxes{}, im::BvhAxes{im::BvhAxes::Up::z, 1.0}}) {
        const im::BvhClip clip = im::motion_to_bvh(body.skeleton(), m, axes);
        const im::BvhClip again = im::parse_bvh(im::format_bvh(clip), "export");
        const im::Motion back = im::bvh_to_motion(again, axes);
        ASSERT_EQ(back.frames.size(), m.frames.size());
        EXPECT_NEAR(back.fps, 40.0, 1e-6);
        for (std::size_t f = 0; f < m.frames.size(); ++f) {
            const im::JointTransforms a = body.joints(m.frames[f]);
            const im::JointTransforms b = body.joints(back.frames[f]);
            for (int j = 0; j < im::kNumJoints; ++j) {
                ASSERT_LT((a.position[static_cast<std::size_t>(j)] - b.position[static_cast<std::size_t>(j)]).norm(), 1e-5)
                    << im::joint_name(j);
            }
        }
        // The file's own FK places the joints where ours does (in file axes and units).
        const im::BvhPose fp = im::bvh_forward_kinematics(again, 5);
        const im::JointTransforms ours = body.joints(m.frames[5]);
        for (int j = 0; j < im::kNumJoints; ++j) {
            const Vector3d w = axes.basis() * fp.position[static_cast<std::size_t>(again.find(im::joint_name(j)))] * axes.unit;
            ASSERT_LT((w - ours.position[static_cast<std::size_t>(j)]).norm(), 1e-5) << im::joint_name(j);
        }
    }
}

TEST(Bvh, BadFilesGiveClearErrors)
{
    const std::string good = odd_bvh(4);
    EXPECT_NE(message_of([&] { im::parse_bvh(good.substr(0, good.size() - 30), "cut"); }).find("truncated"),
              std::string::npos);
    EXPECT_NE(message_of([&] { im::parse_bvh(good.substr(0, 200), "cut"); }).find("truncated"), std::string::npos);
    std::string extra = good;
    extra.insert(extra.rfind('\n'), " 1.0");
    EXPECT_NE(message_of([&] { im::parse_bvh(extra, "extra"); }).find("more than the 15 values"), std::string::npos);
    std::string cut_last = good;
    cut_last.erase(cut_last.rfind(' '));
    EXPECT_NE(message_of([&] { im::parse_bvh(cut_last, "cut"); }).find("truncated"), std::string::npos);
    std::string fewer = good;
    const std::size_t row = fewer.find("Frame Time:");
    const std::size_t row_end = fewer.find('\n', fewer.find('\n', row) + 1);
    fewer.erase(fewer.rfind(' ', row_end), row_end - fewer.rfind(' ', row_end)); // drop the first frame's last value
    EXPECT_NE(message_of([&] { im::parse_bvh(fewer, "fewer"); }).find("has 14 values"), std::string::npos);
    std::string nan = good;
    nan.replace(nan.rfind("8\n"), 1, "nan");
    EXPECT_NE(message_of([&] { im::parse_bvh(nan, "nan"); }).find("non-finite"), std::string::npos);
    EXPECT_NE(message_of([&] { im::parse_bvh(odd_bvh(3, 0.0), "zero"); }).find("frame time"), std::string::npos);
    EXPECT_NE(message_of([&] { im::parse_bvh("HIERARCHY\nROOT a\n{\n OFFSET 0 0\n", "short"); }).find("line"),
              std::string::npos);
    EXPECT_NE(message_of([&] { im::parse_bvh("not a bvh", "junk"); }).find("HIERARCHY"), std::string::npos);
    EXPECT_NE(message_of([] { im::read_bvh("/nonexistent/x.bvh"); }).find("cannot open"), std::string::npos);
}

// The retargeter on a clip whose skeleton is not ours: a y-up, centimetre figure whose legs stand
// splayed at rest (as CMU's do), walking forward at 1.2 m/s with swinging legs.
TEST(Retarget, SyntheticWalkKeepsFeetOnTheFloorAndFacesForward)
{
    const im::BodyModel body;
    im::BvhClip clip = im::parse_bvh(R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LHipJoint { OFFSET 0 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT LeftUpLeg { OFFSET 9 -5 0 CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT LeftLeg { OFFSET 2 -42 0 CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT LeftFoot { OFFSET 1 -41 0 CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT LeftToeBase { OFFSET 0 -6 13 CHANNELS 3 Zrotation Yrotation Xrotation
            End Site { OFFSET 0 0 5 } } } } } }
  JOINT RHipJoint { OFFSET 0 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT RightUpLeg { OFFSET -9 -5 0 CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT RightLeg { OFFSET -2 -42 0 CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT RightFoot { OFFSET -1 -41 0 CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT RightToeBase { OFFSET 0 -6 13 CHANNELS 3 Zrotation Yrotation Xrotation
            End Site { OFFSET 0 0 5 } } } } } }
  JOINT LowerBack { OFFSET 0 2 0 CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT Spine { OFFSET 0 10 0 CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT Spine1 { OFFSET 0 12 0 CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT Neck { OFFSET 0 20 0 CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT Neck1 { OFFSET 0 5 0 CHANNELS 3 Zrotation Yrotation Xrotation
            JOINT Head { OFFSET 0 6 0 CHANNELS 3 Zrotation Yrotation Xrotation
              End Site { OFFSET 0 15 0 } } } }
        JOINT LeftShoulder { OFFSET 4 18 0 CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT LeftArm { OFFSET 14 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
            JOINT LeftForeArm { OFFSET 28 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
              JOINT LeftHand { OFFSET 25 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
                End Site { OFFSET 8 0 0 } } } } }
        JOINT RightShoulder { OFFSET -4 18 0 CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT RightArm { OFFSET -14 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
            JOINT RightForeArm { OFFSET -28 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
              JOINT RightHand { OFFSET -25 0 0 CHANNELS 3 Zrotation Yrotation Xrotation
                End Site { OFFSET -8 0 0 } } } } } } } }
}
)" + std::string("MOTION\nFrames: 1\nFrame Time: 0.0083333\n") + [] {
        std::string z;
        for (int c = 0; c < 78; ++c) z += "0 ";
        return z + "\n";
    }(),
                                     "synthetic");
    // Frames: the root moves along +z (the file's forward) at 1.2 m/s and bobs; the thighs swing.
    const int frames = 240;
    clip.frames = Eigen::MatrixXd::Zero(frames, clip.num_channels());
    const int lup = clip.joints[static_cast<std::size_t>(clip.find("LeftUpLeg"))].first_channel;
    const int rup = clip.joints[static_cast<std::size_t>(clip.find("RightUpLeg"))].first_channel;
    for (int f = 0; f < frames; ++f) {
        const double t = f / 120.0;
        clip.frames(f, 1) = 97 + 2 * std::cos(4 * std::numbers::pi * t); // hips 97 cm up (rest legs: 94 + toe)
        clip.frames(f, 2) = 120 * t;
        clip.frames(f, lup + 2) = 25 * std::sin(2 * std::numbers::pi * t); // X rotation: swing
        clip.frames(f, rup + 2) = -25 * std::sin(2 * std::numbers::pi * t);
    }
    const im::RetargetMap* map = im::detect_map(clip);
    ASSERT_NE(map, nullptr);
    EXPECT_EQ(map->name, "cmu-31");
    const im::RetargetResult r = im::retarget(clip, *map, body, {}, "synthetic");
    ASSERT_EQ(r.motion.frames.size(), static_cast<std::size_t>(frames));
    double lowest = INFINITY;
    std::vector<double> low;
    for (const auto& p : r.motion.frames) {
        const im::JointTransforms j = body.joints(p);
        const double z = body.vertices(j).row(2).minCoeff();
        low.push_back(z);
        lowest = std::min(lowest, z);
        // Facing +y: toes ahead of the ankles, hips across x.
        const im::BodyFrame f = im::BodyFrame::from_joints(j);
        EXPECT_GT(f.rotation.col(1).y(), 0.95);
        EXPECT_GT(j.position[im::index(im::Joint::left_foot)].y(), j.position[im::index(im::Joint::left_ankle)].y() - 0.05);
    }
    EXPECT_GE(lowest, -1e-9) << "no frame sinks into the floor";
    // Every second of motion touches the floor (no floating).
    for (int s = 0; s + 120 <= frames; s += 60) {
        EXPECT_LT(*std::min_element(low.begin() + s, low.begin() + s + 120), 0.01);
    }
    // Forward speed in metres, scaled to our legs: about 1.2 m/s × (our pelvis / theirs).
    const double speed = (r.motion.frames.back().root.y() - r.motion.frames.front().root.y()) / r.motion.duration();
    EXPECT_NEAR(speed, 120.0 * r.scale, 0.05);
    EXPECT_GT(speed, 0.9);
    // A teleporting root is rejected.
    clip.frames(100, 0) += 300;
    EXPECT_NE(message_of([&] { (void)im::retarget(clip, *map, body, {}, "glitch"); }).find("jumps"), std::string::npos);
}

TEST(SharedMocap, RealClipsRetargetWithFeetOnTheFloor)
{
    const fs::path root = fs::path(INHABIT_SHARED_DIR) / "data/mocap";
    if (!fs::exists(root / "cmu/INDEX.tsv")) {
        GTEST_SKIP() << "../shared/data/mocap not present: skipping the real-mocap test";
    }
    const im::BodyModel body;
    for (const char* file : {"cmu/02_01.bvh", "cmu/14_27.bvh", "cmu_3dsmax/131_01.bvh", "cmu_mb/77_17.bvh", "cmu_mb/113_15.bvh"}) {
        if (!fs::exists(root / file)) {
            continue;
        }
        const im::BvhClip clip = im::read_bvh(root / file);
        const im::RetargetMap* map = im::detect_map(clip);
        ASSERT_NE(map, nullptr) << file;
        const im::RetargetResult r = im::retarget(clip, *map, body, {}, file);
        const im::Motion m = im::resample(r.motion, 40.0);
        double lowest = INFINITY;
        int facing = 0;
        for (const auto& p : m.frames) {
            const im::JointTransforms j = body.joints(p);
            lowest = std::min(lowest, body.vertices(j).row(2).minCoeff());
            const im::BodyFrame f = im::BodyFrame::from_joints(j);
            facing += f.to_local(j.position[im::index(im::Joint::left_foot)]).y() >
                      f.to_local(j.position[im::index(im::Joint::left_ankle)]).y();
        }
        EXPECT_GE(lowest, -1e-4) << file;
        if (std::string(file) != "cmu_mb/77_17.bvh") { // lying down, the toes point up
            EXPECT_GT(facing, static_cast<int>(m.frames.size() * 8 / 10)) << file << ": toes should point forward";
        }
        const double contact = im::foot_contact_score(body.skeleton(), m);
        if (std::string(file) == "cmu/02_01.bvh") {
            EXPECT_GT(contact, 0.7) << file;
        }
    }
}

} // namespace
