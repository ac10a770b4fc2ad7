// The dataset builder on a mocap folder the test writes itself: retargeting, windows,
// canonicalisation, labels, subject split, rejected clips, and the file format.
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/bvh.hpp>
#include <inhabit/motion/dataset.hpp>
#include <inhabit/motion/error.hpp>

#include "synthetic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <bit>
#include <numbers>
#include <unistd.h>

namespace im = inhabit::motion;
namespace fs = std::filesystem;
using Eigen::Vector3d;

namespace {

using inhabit::motion::testing::synthetic_walk;

class DatasetTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::temp_directory_path() / ("inhabit_dataset_" + std::to_string(::getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "clips");
        const im::Skeleton s = im::Skeleton::from_shape({});
        im::write_bvh(dir_ / "clips/a.bvh", im::motion_to_bvh(s, synthetic_walk(s, 3.0, 0.3)));
        im::write_bvh(dir_ / "clips/b.bvh", im::motion_to_bvh(s, synthetic_walk(s, 2.0, -1.0)));
        im::Motion glitch = synthetic_walk(s, 1.5, 0.0);
        glitch.frames[90].root.x() += 2.0; // a root teleport
        im::write_bvh(dir_ / "clips/glitch.bvh", im::motion_to_bvh(s, glitch));
        std::string text;
        {
            std::ifstream in(dir_ / "clips/a.bvh");
            text.assign(std::istreambuf_iterator<char>(in), {});
        }
        std::ofstream(dir_ / "clips/cut.bvh") << text.substr(0, text.size() / 2);
        std::ofstream(dir_ / "clips/INDEX.tsv") << "file\tsubject\tdescription\tcategory\ttags\n"
                                                << "a.bvh\t1\twalk\twalk\twalk,turn\n"
                                                << "b.bvh\t2\twalk\twalk\twalk\n"
                                                << "glitch.bvh\t1\twalk\twalk\twalk\n"
                                                << "cut.bvh\t1\twalk\twalk\twalk\n";
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

TEST_F(DatasetTest, BuildsCanonicalWindowsSplitsBySubjectAndRejectsBadClips)
{
    im::DatasetOptions o;
    o.validation_subjects = {2};
    std::vector<std::string> log;
    const im::MocapDataset d = im::build_dataset(dir_, o, [&](const std::string& l) { log.push_back(l); });
    ASSERT_EQ(d.clips.size(), 2u);
    ASSERT_EQ(d.rejected.size(), 2u);
    std::string rejected = d.rejected[0] + d.rejected[1];
    EXPECT_NE(rejected.find("jumps"), std::string::npos) << rejected;
    EXPECT_NE(rejected.find("truncated"), std::string::npos) << rejected;
    EXPECT_EQ(log.size(), 4u);
    EXPECT_EQ(d.clips[0].mapping, "inhabit");
    EXPECT_FALSE(d.clips[0].validation);
    EXPECT_TRUE(d.clips[1].validation);
    // 120 → 40 fps: 3 s is 120 frames (duration 2.99 s → 120 samples), 12 primitives, one sequence.
    EXPECT_EQ(d.clips[0].frames, 120);
    std::size_t from_a = 0;
    for (const auto& w : d.primitives.windows) {
        from_a += w.clip == 0;
        EXPECT_EQ(w.validation, d.clips[static_cast<std::size_t>(w.clip)].validation);
        EXPECT_TRUE(w.labels & im::label::walk) << "walking windows are walk";
    }
    EXPECT_EQ(from_a, 12u);
    EXPECT_EQ(d.sequences.size(), 1u);
    EXPECT_EQ(d.primitives.markers.size(), d.primitives.size() * 10 * 67 * 3);
    EXPECT_EQ(d.primitives.poses.size(), d.primitives.size() * 10 * static_cast<std::size_t>(im::kPoseFeatures));
    // Canonical at each window's first frame: pelvis at the origin, hips along x, facing +y — for
    // any world heading (the clips face 0.3 and −1.0 rad).
    const im::BodyModel body;
    for (std::size_t w = 0; w < d.primitives.size(); ++w) {
        const float* j = &d.primitives.joints[w * 10 * 22 * 3];
        EXPECT_NEAR(Vector3d(j[0], j[1], j[2]).norm(), 0.0, 1e-5);
        const Vector3d lh(j[3], j[4], j[5]), rh(j[6], j[7], j[8]);
        EXPECT_LT(lh.x(), -0.05);
        EXPECT_GT(rh.x(), 0.05);
        EXPECT_NEAR(lh.y(), rh.y(), 1e-5);
        // Markers agree with the stored local pose.
        const float* f = &d.primitives.poses[w * 10 * static_cast<std::size_t>(im::kPoseFeatures)];
        Eigen::VectorXd feat(im::kPoseFeatures);
        for (int i = 0; i < im::kPoseFeatures; ++i) {
            feat[i] = f[i];
        }
        const im::Markers mk = body.markers(body.joints(im::pose_from_features(feat)));
        const float* m = &d.primitives.markers[w * 10 * 67 * 3];
        for (int k = 0; k < im::kNumMarkers; ++k) {
            ASSERT_LT((mk.col(k) - Vector3d(m[3 * k], m[3 * k + 1], m[3 * k + 2])).norm(), 1e-4);
        }
        // Walking forward: the last frame's pelvis is ahead (+y) of the first.
        const float* last = j + 9 * 22 * 3;
        EXPECT_GT(last[1], 0.2);
    }
    EXPECT_NEAR(d.seconds(im::label::walk, false), 12 * 0.25, 1e-9);
    EXPECT_NEAR(d.seconds(im::label::walk, true), 8 * 0.25, 1e-9);
    EXPECT_GT(d.clips[0].foot_contact, 0.0);
    EXPECT_LE(d.clips[0].foot_contact, 1.0);
}

TEST_F(DatasetTest, FileRoundTripAndDamageDetection)
{
    const im::MocapDataset d = im::build_dataset(dir_);
    const fs::path file = dir_ / "set.inhds";
    im::write_dataset(file, d);
    const im::MocapDataset r = im::read_dataset(file);
    EXPECT_EQ(r.clips.size(), d.clips.size());
    EXPECT_EQ(r.rejected, d.rejected);
    EXPECT_EQ(r.primitives.markers, d.primitives.markers);
    EXPECT_EQ(r.sequences.poses, d.sequences.poses);
    ASSERT_EQ(r.primitives.size(), d.primitives.size());
    EXPECT_TRUE(r.primitives.windows[3].frame.rotation.isApprox(d.primitives.windows[3].frame.rotation));
    EXPECT_EQ(r.primitives.windows[3].labels, d.primitives.windows[3].labels);

    const auto size = fs::file_size(file);
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(static_cast<std::streamoff>(size / 2));
        f.put('\x7f');
    }
    const auto message = [&] {
        try {
            (void)im::read_dataset(file);
        } catch (const im::MotionError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message().find("checksum"), std::string::npos);
    fs::resize_file(file, 20);
    EXPECT_NE(message().find("not an Inhabit"), std::string::npos);
    std::ofstream(file) << "junk";
    EXPECT_NE(message().find("not an Inhabit"), std::string::npos);
    EXPECT_THROW(im::build_dataset(dir_ / "nothing"), im::MotionError);
}

TEST(WindowLabels, FollowThePelvis)
{
    const im::Skeleton s = im::Skeleton::from_shape({});
    const auto frames = [&](auto pelvis_at) {
        std::vector<im::JointTransforms> out;
        for (int f = 0; f < 10; ++f) {
            im::Pose p = im::Pose::rest(s);
            p.root = pelvis_at(f / 40.0);
            out.push_back(im::forward_kinematics(s, p));
        }
        return out;
    };
    const std::uint32_t all = 0x3f;
    const double h = s.pelvis_height();
    EXPECT_EQ(im::window_labels(s, frames([&](double t) { return Vector3d(0, 1.2 * t, h); }), 40, all, im::label::walk),
              im::label::walk);
    EXPECT_EQ(im::window_labels(s, frames([&](double t) { return Vector3d(0, 0, h - 0.5 * t); }), 40, all, im::label::walk),
              im::label::sit);
    EXPECT_EQ(im::window_labels(s, frames([&](double t) { return Vector3d(0, 0, 0.5 * h + 0.6 * t); }), 40, all, im::label::walk),
              im::label::stand_up);
    EXPECT_EQ(im::window_labels(s, frames([&](double) { return Vector3d(0, 0, 0.2); }), 40, all, im::label::walk),
              im::label::lie);
    // Only labels the clip claims: a standing window of a walk clip is the clip's category.
    EXPECT_EQ(im::window_labels(s, frames([&](double) { return Vector3d(0, 0, h); }), 40, im::label::walk, im::label::walk),
              im::label::walk);
    EXPECT_EQ(im::parse_labels("sit, stand_up,bogus"), im::label::sit | im::label::stand_up);
}

TEST(SharedMocap, DatasetFromTheRealFolder)
{
    const fs::path root = fs::path(INHABIT_SHARED_DIR) / "data/mocap";
    if (!fs::exists(root / "cmu/INDEX.tsv")) {
        GTEST_SKIP() << "../shared/data/mocap not present: skipping the real-mocap dataset test";
    }
    const im::MocapDataset d = im::build_dataset(root);
    EXPECT_GE(d.clips.size(), 40u);
    EXPECT_TRUE(d.rejected.empty()) << d.rejected.front();
    for (const std::uint32_t l : {im::label::walk, im::label::turn, im::label::sit, im::label::stand_up}) {
        EXPECT_GT(d.seconds(l, false), 0.0) << im::label_name(std::countr_zero(l));
    }
    double contact = 0.0;
    for (const auto& c : d.clips) {
        contact += c.foot_contact / static_cast<double>(d.clips.size());
    }
    EXPECT_GT(contact, 0.7);
}

} // namespace
