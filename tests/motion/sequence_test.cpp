// Interaction training and search, and activity sequences, with the shipped models on the
// project's own furniture and bundled scene: a sit-then-stand episode ends seated then standing,
// sequences are continuous across stages, bad input is refused with a reason.
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/interaction_eval.hpp>
#include <inhabit/motion/sequence.hpp>

#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <limits>

namespace ig = inhabit::geometry;
namespace im = inhabit::motion;
namespace fs = std::filesystem;

namespace {

const fs::path models = INHABIT_SOURCE_DIR "/models";

const im::ActivityModels& shipped()
{
    static const im::ActivityModels m = im::ActivityModels::load(models);
    return m;
}

// The largest change of any joint position between consecutive frames [m].
double largest_step(const im::BodyModel& body, const im::Motion& m)
{
    double worst = 0;
    for (std::size_t t = 1; t < m.frames.size(); ++t) {
        const im::JointTransforms a = body.joints(m.frames[t - 1]), b = body.joints(m.frames[t]);
        for (int j = 0; j < im::kNumJoints; ++j) {
            worst = std::max(
                worst,
                (a.position[static_cast<std::size_t>(j)] - b.position[static_cast<std::size_t>(j)]).norm());
        }
    }
    return worst;
}

TEST(InteractionObjects, ParametricSeatsAndBedsHaveGoalBodies)
{
    const im::BodyModel body;
    im::InteractionObjectOptions o;
    o.objects = 6;
    const auto sit = im::make_interaction_objects(body, o);
    ASSERT_GE(sit.size(), 4u);
    for (const auto& obj : sit) {
        ASSERT_EQ(obj.goals.size(), obj.approach.size());
        for (std::size_t g = 0; g < obj.goals.size(); ++g) {
            EXPECT_NEAR(obj.approach[g].norm(), 1.0, 1e-9);
            EXPECT_EQ(obj.goals[g].action, ig::Action::sit);
        }
    }
    o.action = ig::Action::lie;
    o.objects = 3; // sofa, L-sofa, bed
    for (const auto& obj : im::make_interaction_objects(body, o)) {
        EXPECT_EQ(obj.name.find("chair"), std::string::npos) << obj.name;
        // Lying: approached from a long side, across the head direction.
        const Eigen::Vector2d head =
            (obj.goals.front().pose.local[0] * Eigen::Vector3d::UnitZ()).head<2>().normalized();
        EXPECT_LT(std::abs(head.dot(obj.approach.front())), 0.2) << obj.name;
    }
    // A chair is nothing to lie on.
    EXPECT_TRUE(im::interaction_object(body, ig::make_furniture(ig::FurnitureType::chair, 3).mesh,
                                       ig::Action::lie, "chair")
                    .goals.empty());
}

TEST(InteractionTraining, RunsResumesAndIsDeterministic)
{
    const im::PrimitiveModel primitives = im::PrimitiveModel::load(models / "primitives_interaction.pt");
    im::InteractionObjectOptions oo;
    oo.objects = 2;
    const auto objects = im::make_interaction_objects(primitives.body(), oo);
    ASSERT_FALSE(objects.empty());
    const fs::path dir = fs::temp_directory_path() / "inhabit-interaction-train-test";
    fs::remove_all(dir);
    fs::create_directories(dir);
    im::InteractionTrainOptions o;
    o.iterations = 2;
    o.agents = 6;
    o.max_steps = 2;
    o.reverse_probability = 0.5;
    o.ppo.minibatch = 6;
    o.checkpoint = dir / "p.ckpt";
    o.save_every = 1;
    const auto config = im::interaction_policy_config(ig::Action::sit, primitives.latent_dim(), 32);
    im::GaussianPolicy a(config, 3), b(config, 3);
    const auto ra = im::train_interaction(a, primitives, objects, o);
    o.checkpoint.clear();
    const auto rb = im::train_interaction(b, primitives, objects, o);
    ASSERT_EQ(ra.iterations.size(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
        EXPECT_DOUBLE_EQ(ra.iterations[k].mean_reward, rb.iterations[k].mean_reward);
        EXPECT_GT(ra.iterations[k].terms.penetration, 0.0);
        EXPECT_LE(ra.iterations[k].terms.penetration, 1.0);
    }
    // Resume from the checkpoint: continues at iteration 3.
    o.checkpoint = dir / "p.ckpt";
    o.iterations = 3;
    o.resume = true;
    im::GaussianPolicy c(config, 9);
    const auto rc = im::train_interaction(c, primitives, objects, o);
    EXPECT_EQ(rc.first_iteration, 3);
    ASSERT_EQ(rc.iterations.size(), 1u);
    // A locomotion-shaped policy does not fit.
    im::GaussianPolicy wrong(im::locomotion_policy_config(false, primitives.latent_dim(), 32));
    EXPECT_THROW(im::train_interaction(wrong, primitives, objects, o), im::MotionError);
    fs::remove_all(dir);
}

TEST(InteractionPolicy, SitsDownOnAChairThenStandsUp)
{
    ASSERT_TRUE(shipped().sit) << "models/policy_sit.pt is missing";
    const im::InteractionPolicy& sit = *shipped().sit;
    const im::BodyModel& body = sit.primitives().body();
    const im::InteractionObject chair =
        im::interaction_object(body, ig::make_furniture(ig::FurnitureType::chair, 77).mesh, ig::Action::sit,
                               "chair", 64, 3, shipped().goal_poses.get());
    ASSERT_FALSE(chair.goals.empty());
    const im::GoalBody& goal = chair.goals.front();
    const Eigen::Vector2d approach = chair.approach.front();
    // 0.6 m in front of the seat with the back to it, as a body stands before it sits down.
    const Eigen::Vector2d at = goal.pose.root.head<2>() + 0.6 * approach;
    const im::Pose start =
        im::standing_pose(body.skeleton(), at.x(), at.y(), std::atan2(-approach.x(), approach.y()));
    const double standing_pelvis = start.root.z();
    const im::InteractionResult down = sit.run({start}, im::interaction_goal(body, goal.pose, &chair.sdf),
                                               im::InteractionSearchOptions::settle(), 5);
    ASSERT_EQ((down.motion.frames.size() - 2) % 8, 0u) << "1 start frame, 9 + 8 per further primitive";
    EXPECT_LE(down.primitives, 30);
    EXPECT_LT(down.final_distance, im::kInteractionSuccessDistance) << down.message;
    EXPECT_TRUE(down.reached);
    const im::Pose& seated = down.motion.frames.back();
    EXPECT_LT(seated.root.z(), standing_pelvis - 0.2) << "the pelvis came down onto the seat";
    EXPECT_LT((seated.root.head<2>() - goal.pose.root.head<2>()).norm(), 0.15) << "on the seat";
    EXPECT_NEAR(seated.root.z(), goal.pose.root.z(), 0.1);

    const std::vector<im::Pose> seed(down.motion.frames.end() - 2, down.motion.frames.end());
    const Eigen::Vector2d stand_at = goal.pose.root.head<2>() + 0.6 * approach;
    const im::InteractionResult up = sit.run(seed, im::standing_goal(body, stand_at, approach, &chair.sdf),
                                             im::InteractionSearchOptions::stand_up(), 6);
    EXPECT_GT(up.motion.frames.back().root.z(), standing_pelvis - 0.15) << "standing again";
    EXPECT_LT(up.final_distance, 0.25) << up.message;
    // Seated: little of the body inside the chair.
    const im::PenetrationStats p = im::motion_penetration(body, {&chair.sdf}, down.motion);
    EXPECT_LT(p.mean_smplx, 10.0);
}

TEST(InteractionPolicy, RefusesBadInput)
{
    ASSERT_TRUE(shipped().sit);
    const im::InteractionPolicy& sit = *shipped().sit;
    const im::BodyModel& body = sit.primitives().body();
    const im::InteractionGoal goal =
        im::interaction_goal(body, im::standing_pose(body.skeleton(), 1, 1, 0), nullptr);
    im::Pose nan = im::standing_pose(body.skeleton(), 0, 0, 0);
    nan.root.x() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(sit.run({nan}, goal, {}, 1), im::MotionError);
    EXPECT_THROW(sit.run({}, goal, {}, 1), im::MotionError);
    EXPECT_THROW(im::standing_goal(body, {0, 0}, {0, 0}, nullptr), im::MotionError);
    // The locomotion policy is no interaction policy.
    EXPECT_THROW(
        im::InteractionPolicy::load(models / "primitives_interaction.pt", models / "policy_locomotion.pt"),
        im::MotionError);
}

// The bundled living room with its navmeshes, affordances and SDFs, as the server would load it.
struct LivingRoom {
    ig::Scene scene = ig::load_manifest(INHABIT_SOURCE_DIR "/data/scenes/living_room.json",
                                        INHABIT_SOURCE_DIR "/data/scenes");
    ig::SceneNavmeshes nav = ig::build_scene_navmeshes(scene, 0.2, 0.05);
    std::deque<ig::SdfGrid> sdfs;
    std::deque<ig::Affordances> found;
    im::ActivityScene activity;
    LivingRoom()
    {
        activity.navmeshes = &nav;
        for (const auto& o : scene.objects) {
            im::ActivityObject a;
            a.id = o.id;
            const ig::AABB b = o.mesh.bounds();
            a.centre = ((b.min + b.max) / 2).head<2>();
            if (o.interactable) {
                found.push_back(ig::find_affordances(o.mesh));
                ig::SdfOptions so;
                so.resolution = 64;
                sdfs.push_back(ig::build_sdf(o.mesh, so));
                a.sdf = &sdfs.back();
                a.affordances = &found.back();
            }
            activity.objects.push_back(a);
        }
    }
};

TEST(Sequence, WalkSitHoldStandIsContinuous)
{
    const LivingRoom room;
    const im::BodyModel& body = shipped().locomotion->primitives().body();
    const im::Pose start = im::standing_pose(body.skeleton(), 3.0, 0.4, 0.0);
    // Then sit_on the stool across the room: the stand-up is explicit, the walk there implied.
    const std::vector<im::Activity> acts{im::Activity::walk_to("chair"), im::Activity::sit_on("chair"),
                                         im::Activity::wait(1.0), im::Activity::stand_up(),
                                         im::Activity::sit_on("stool")};
    std::size_t streamed = 0;
    bool in_order = true;
    const auto sink = [&](std::span<const im::Pose> f, std::size_t first, std::size_t, double) {
        in_order = in_order && first == streamed;
        streamed += f.size();
    };
    const im::SequenceResult r = im::run_sequence(shipped(), room.activity, {start}, acts, {}, 3, sink);
    EXPECT_TRUE(in_order);
    EXPECT_EQ(streamed, r.motion.frames.size()) << "every frame went to the sink once";
    // walk, sit, wait, stand, walk (implied), sit
    ASSERT_EQ(r.stages.size(), 6u) << r.message;
    EXPECT_TRUE(r.stages[4].implied);
    EXPECT_EQ(r.stages[4].kind, im::ActivityKind::walk_to);
    EXPECT_EQ(r.stages[4].activity, 4u);
    std::size_t next = 1;
    for (const auto& s : r.stages) {
        EXPECT_EQ(s.first_frame, next) << im::to_string(s.kind);
        next += s.frames;
        EXPECT_TRUE(s.reached || s.kind != im::ActivityKind::walk_to) << s.message;
    }
    EXPECT_EQ(next, r.motion.frames.size());
    EXPECT_EQ(r.stages[2].frames, 40u); // 1 s held at 40 fps
    // Continuous: the pelvis never jumps, and at every stage seam no joint moves more than a
    // brisk step does (a stage seeded from the wrong frames would teleport the body).
    for (std::size_t t = 1; t < r.motion.frames.size(); ++t) {
        ASSERT_LT((r.motion.frames[t].root - r.motion.frames[t - 1].root).norm(), 0.1)
            << "pelvis jump at " << t;
    }
    for (const auto& s : r.stages) {
        if (s.first_frame < 1 || s.frames == 0) {
            continue;
        }
        im::Motion seam;
        seam.frames = {r.motion.frames[s.first_frame - 1], r.motion.frames[s.first_frame]};
        EXPECT_LT(largest_step(body, seam), 0.1) << "a jump where " << im::to_string(s.kind) << " begins";
    }
    // Seated in the middle, standing at the start and after standing up.
    const std::size_t seated_end = r.stages[1].first_frame + r.stages[1].frames - 1;
    EXPECT_LT(r.motion.frames[seated_end].root.z(), start.root.z() - 0.2);
    const std::size_t stood = r.stages[3].first_frame + r.stages[3].frames - 1;
    EXPECT_GT(r.motion.frames[stood].root.z(), start.root.z() - 0.15);
}

TEST(Sequence, RefusesWhatCannotBeDone)
{
    const LivingRoom room;
    const im::BodyModel& body = shipped().locomotion->primitives().body();
    const std::vector<im::Pose> start{im::standing_pose(body.skeleton(), 3.0, 0.4, 0.0)};
    auto fails = [&](const std::vector<im::Activity>& acts, const im::ActivityModels& m,
                     const std::string& says) {
        try {
            (void)im::run_sequence(m, room.activity, start, acts, {}, 1);
            ADD_FAILURE() << "no error; expected one saying '" << says << "'";
        } catch (const im::MotionError& e) {
            EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
        }
    };
    fails({im::Activity::sit_on("piano")}, shipped(), "no object 'piano'");
    fails({im::Activity::lie_on("chair")}, shipped(), "cannot be lain on");
    fails({im::Activity::sit_on("dining_table")}, shipped(), "cannot be sat on");
    fails({im::Activity::wait(std::numeric_limits<double>::quiet_NaN())}, shipped(), "NaN");
    im::ActivityModels no_sit = shipped();
    no_sit.sit.reset();
    fails({im::Activity::sit_on("chair")}, no_sit, "policy_sit.pt");
    // A goal off the floor: the walk ends early and says why, the motion so far kept.
    const im::SequenceResult r = im::run_sequence(shipped(), room.activity, start,
                                                  {im::Activity::walk_to(Eigen::Vector2d(30, 1))}, {}, 1);
    EXPECT_FALSE(r.complete);
    EXPECT_FALSE(r.message.empty());
    EXPECT_GE(r.motion.frames.size(), 1u);
}

TEST(Penetration, FloorAndObjectAreCounted)
{
    const im::BodyModel body;
    im::Motion m;
    m.frames = {im::standing_pose(body.skeleton(), 0, 0, 0)};
    EXPECT_NEAR(im::motion_penetration(body, {}, m).mean, 0.0, 1e-3) << "standing on the floor";
    im::Pose sunk = m.frames.front();
    sunk.root.z() -= 0.1; // 10 cm into the floor
    m.frames.push_back(sunk);
    const im::PenetrationStats p = im::motion_penetration(body, {}, m);
    EXPECT_GT(p.max, 0.0);
    EXPECT_NEAR(p.mean, p.max / 2, 1e-3 + p.max * 0.05);
    EXPECT_NEAR(p.max_smplx / p.max, 10475.0 / static_cast<double>(body.num_vertices()), 1e-9);
    // Standing through a stool's seat.
    const ig::FurnitureModel stool = ig::make_furniture(ig::FurnitureType::stool, 1);
    ig::SdfOptions so;
    so.resolution = 48;
    const ig::SdfGrid grid = ig::build_sdf(stool.mesh, so);
    im::Motion through;
    through.frames = {im::standing_pose(body.skeleton(), 0, 0, 0)};
    EXPECT_GT(im::motion_penetration(body, {&grid}, through).mean, 0.1);
}

} // namespace
