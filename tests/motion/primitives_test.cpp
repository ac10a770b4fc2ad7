// Motion primitives: training on a tiny generated dataset, save/load, determinism, valid poses,
// bad input and bad weight files.
#include <inhabit/motion/dataset.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/primitives.hpp>

#include "synthetic.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace im = inhabit::motion;
namespace fs = std::filesystem;

namespace {

class PrimitivesTest : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        dir_ = fs::temp_directory_path() / ("inhabit_primitives_" + std::to_string(::getpid()));
        im::testing::write_walk_folder(dir_ / "clips");
        im::DatasetOptions o;
        o.validation_subjects = {2};
        o.primitive_stride = 5;
        data_ = std::make_unique<im::MocapDataset>(im::build_dataset(dir_ / "clips", o));
        im::PrimitiveModel::set_threads(1);
    }
    static void TearDownTestSuite()
    {
        fs::remove_all(dir_);
        data_.reset();
    }
    static im::PrimitiveModel small_model(std::uint64_t seed = 3)
    {
        return im::PrimitiveModel(im::PrimitiveTask::locomotion, {}, 32, 8, seed);
    }
    static im::TrainOptions few_steps()
    {
        im::TrainOptions o;
        o.epochs = 6;
        o.batch = 16;
        o.lr = 2e-3;
        o.lr_constant_epochs = 6;
        o.threads = 1;
        o.max_steps_per_epoch = 4;
        return o;
    }
    static std::vector<im::Pose> seed_of(const im::MocapDataset& d)
    {
        std::vector<im::Pose> seed;
        for (int f = 0; f < 2; ++f) {
            Eigen::VectorXd feat(im::kPoseFeatures);
            for (int i = 0; i < im::kPoseFeatures; ++i) {
                feat[i] = d.primitives.poses[static_cast<std::size_t>(f * im::kPoseFeatures + i)];
            }
            seed.push_back(im::pose_from_features(feat));
        }
        return seed;
    }
    static fs::path dir_;
    static std::unique_ptr<im::MocapDataset> data_;
};
fs::path PrimitivesTest::dir_;
std::unique_ptr<im::MocapDataset> PrimitivesTest::data_;

TEST_F(PrimitivesTest, TrainingOnATinyDatasetLowersTheLoss)
{
    im::PrimitiveModel model = small_model();
    std::vector<double> losses;
    const im::TrainReport r = im::train_primitives(model, *data_, few_steps(), [&](const im::EpochReport& e) { losses.push_back(e.loss); });
    ASSERT_EQ(losses.size(), 6u);
    EXPECT_LT(losses.back(), 0.7 * losses.front()) << "first " << losses.front() << ", last " << losses.back();
    EXPECT_GT(r.train_windows, 0u);
    EXPECT_GT(r.validation_windows, 0u);
    EXPECT_GT(r.epochs.back().samples_per_second, 0.0);
}

TEST_F(PrimitivesTest, TrainingIsDeterministicGivenTheSeed)
{
    im::TrainOptions o = few_steps();
    o.epochs = 2;
    std::vector<double> a, b;
    im::PrimitiveModel ma = small_model(9), mb = small_model(9);
    im::train_primitives(ma, *data_, o, [&](const im::EpochReport& e) { a.push_back(e.loss); });
    im::train_primitives(mb, *data_, o, [&](const im::EpochReport& e) { b.push_back(e.loss); });
    EXPECT_EQ(a, b);
}

TEST_F(PrimitivesTest, CheckpointsResumeWhereTheyStopped)
{
    const fs::path ckpt = dir_ / "resume.ckpt";
    im::TrainOptions o = few_steps();
    o.checkpoint = ckpt;
    o.save_every = 1;
    o.epochs = 3;
    im::PrimitiveModel a = small_model();
    im::train_primitives(a, *data_, o);
    ASSERT_TRUE(fs::exists(ckpt));
    o.epochs = 5;
    o.resume = true;
    im::PrimitiveModel b = small_model();
    const im::TrainReport r = im::train_primitives(b, *data_, o);
    EXPECT_EQ(r.first_epoch, 4);
    EXPECT_EQ(r.epochs.size(), 2u);
}

TEST_F(PrimitivesTest, SaveLoadGivesIdenticalOutputsAndSameSeedSameSamples)
{
    im::PrimitiveModel model = small_model();
    im::train_primitives(model, *data_, few_steps());
    const fs::path file = dir_ / "model.pt";
    model.save(file);
    const im::PrimitiveModel loaded = im::PrimitiveModel::load(file);
    EXPECT_EQ(loaded.latent_dim(), 8);
    EXPECT_EQ(loaded.hidden_dim(), 32);
    EXPECT_EQ(loaded.task(), im::PrimitiveTask::locomotion);
    const std::vector<im::Pose> seed = seed_of(*data_);
    const im::Motion a = im::rollout(model, seed, 4, 42);
    const im::Motion b = im::rollout(loaded, seed, 4, 42);
    const im::Motion c = im::rollout(loaded, seed, 4, 43);
    ASSERT_EQ(a.frames.size(), 2u + 4u * 8u);
    double diff_same = 0, diff_other = 0;
    for (std::size_t f = 0; f < a.frames.size(); ++f) {
        diff_same += (a.frames[f].root - b.frames[f].root).norm();
        diff_other += (a.frames[f].root - c.frames[f].root).norm();
    }
    EXPECT_EQ(diff_same, 0.0) << "same weights, same seed: same samples";
    EXPECT_GT(diff_other, 0.0) << "another seed: other samples";
}

TEST_F(PrimitivesTest, DecodedFramesAreValidPosesWhoseMarkersMatchTheBody)
{
    const im::PrimitiveModel model = small_model();
    const im::BodyModel& body = model.body();
    const std::vector<im::Pose> seed = seed_of(*data_);
    im::RowMatrixf sm(3, 2 * 201), sp(3, im::kPoseFeatures), z = im::RowMatrixf::Random(3, 8);
    const im::BodyFrame frame = im::BodyFrame::from_joints(body.joints(seed[0]));
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 2; ++k) {
            const im::Markers m = body.markers(body.joints(frame.to_local(seed[static_cast<std::size_t>(k)])));
            for (int i = 0; i < 67; ++i) {
                for (int c = 0; c < 3; ++c) {
                    sm(r, k * 201 + 3 * i + c) = static_cast<float>(m(c, i));
                }
            }
        }
        sp.row(r) = im::pose_to_features(frame.to_local(seed[1])).cast<float>().transpose();
    }
    im::PrimitiveModel::Output out;
    model.decode(sm, 2, sp, z, out);
    ASSERT_EQ(out.poses.rows(), 3);
    ASSERT_EQ(out.poses.cols(), 8 * im::kPoseFeatures);
    ASSERT_EQ(out.markers.cols(), 8 * 201);
    for (int r = 0; r < 3; ++r) {
        for (int t = 0; t < 8; ++t) {
            const Eigen::VectorXd feat = out.poses.row(r).segment(t * im::kPoseFeatures, im::kPoseFeatures).transpose().cast<double>();
            const im::Markers m = body.markers(body.joints(im::pose_from_features(feat)));
            for (int i = 0; i < 67; ++i) {
                const Eigen::Vector3d got = out.markers.row(r).segment<3>(t * 201 + 3 * i).transpose().cast<double>();
                ASSERT_LT((got - m.col(i)).norm(), 1e-4) << "frame " << t << " marker " << i;
            }
        }
    }
    // Bad shapes and NaN are errors, not garbage.
    EXPECT_THROW(model.decode(sm, 1, sp, z, out), im::MotionError);
    im::RowMatrixf bad = z;
    bad(0, 0) = std::nanf("");
    EXPECT_THROW(model.decode(sm, 2, sp, bad, out), im::MotionError);
    EXPECT_THROW(model.decode(sm, 2, sp, im::RowMatrixf::Zero(3, 5), out), im::MotionError);
}

TEST_F(PrimitivesTest, MissingOrBadWeightFilesNameTheFile)
{
    const auto message = [](const fs::path& f) {
        try {
            (void)im::PrimitiveModel::load(f);
        } catch (const im::MotionError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const fs::path missing = dir_ / "nothing.pt";
    EXPECT_NE(message(missing).find(missing.string()), std::string::npos);
    const fs::path junk = dir_ / "junk.pt";
    std::ofstream(junk) << "not a model";
    EXPECT_NE(message(junk).find(junk.string()), std::string::npos);
    EXPECT_THROW(im::parse_task("dance"), im::MotionError);
}

// The shipped models, when present in models/: they load and roll out without leaving the
// human range.
TEST(ShippedModels, LoadAndRollOut)
{
    for (const char* name : {"primitives_locomotion.pt", "primitives_interaction.pt"}) {
        const fs::path file = fs::path(INHABIT_SOURCE_DIR) / "models" / name;
        if (!fs::exists(file)) {
            GTEST_SKIP() << file << " not trained yet";
        }
        const im::PrimitiveModel m = im::PrimitiveModel::load(file);
        im::Pose start = im::Pose::rest(m.body().skeleton());
        start.local[im::index(im::Joint::left_shoulder)] = Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitY());
        start.local[im::index(im::Joint::right_shoulder)] = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitY());
        const im::Motion r = im::rollout(m, {start, start}, 16, 5);
        for (const auto& p : r.frames) {
            EXPECT_GT(p.root.z(), 0.2) << name;
            EXPECT_LT(p.root.z(), 1.3) << name;
        }
    }
}

} // namespace
