// Locomotion: reward terms against hand-computed cases, the policy state, GAE, a PPO update that
// improves a toy problem, the search keeping the best K, and a walk with the shipped weights.
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/scene.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/locomotion.hpp>
#include <inhabit/motion/policy.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

namespace ig = inhabit::geometry;
namespace im = inhabit::motion;
namespace fs = std::filesystem;

namespace {

// A still primitive: every marker at `p` plus a per-marker offset, feet at height `foot_z`
// (world), pelvis at the origin, hips along x (facing +y).
im::PrimitiveGeometry still_primitive(float origin_height, float foot_z)
{
    im::PrimitiveGeometry g;
    g.origin_height = origin_height;
    g.markers = im::RowMatrixf::Zero(10, 3 * im::kNumMarkers);
    g.joints = im::RowMatrixf::Zero(10, 3 * im::kNumJoints);
    for (int t = 0; t < 10; ++t) {
        for (int i = 0; i < im::kNumMarkers; ++i) {
            g.markers(t, 3 * i + 2) = 0.3f; // above the feet
        }
        for (const int f : im::foot_markers()) {
            g.markers(t, 3 * f + 2) = foot_z - origin_height;
        }
        g.joints(t, 3 * im::index(im::Joint::left_hip)) = -0.1f;
        g.joints(t, 3 * im::index(im::Joint::right_hip)) = 0.1f;
    }
    return g;
}

im::LocomotionRewardWeights unit_weights()
{
    im::LocomotionRewardWeights w;
    w.foot_height = 0.02;
    return w;
}

TEST(LocomotionRewards, StillFeetOnTheFloorAtTheTargetScoreFull)
{
    const im::PrimitiveGeometry g = still_primitive(0.9f, 0.02f);
    const std::vector<float> map(ig::kWalkMapCells, 1.0f);
    const std::vector<float> z(128, 0.5f); // ‖z‖²/d = 0.25 < 1: typical
    const auto r = im::locomotion_rewards(g, Eigen::Vector3f(0, 0, 0), map, z, unit_weights());
    EXPECT_NEAR(r.floor, 1.0, 1e-6);
    EXPECT_NEAR(r.skate, 1.0, 1e-6);
    EXPECT_NEAR(r.prior, 1.0, 1e-6);
    EXPECT_NEAR(r.penetration, 1.0, 1e-6);
    EXPECT_NEAR(r.distance, 1.0, 1e-4);
    EXPECT_EQ(r.success, 1.0);
    EXPECT_EQ(r.blocked_cells, 0);
    EXPECT_NEAR(r.total, r.floor + r.skate + r.prior + r.penetration + r.distance + r.facing + r.success,
                1e-9);
}

TEST(LocomotionRewards, HandComputedTerms)
{
    im::PrimitiveGeometry g = still_primitive(0.9f, 0.12f); // feet 10 cm above their resting height
    // Feet sliding at 1 m/s along x (the slowest foot as fast as the others).
    for (int t = 0; t < 10; ++t) {
        for (const int f : im::foot_markers()) {
            g.markers(t, 3 * f) = static_cast<float>(t) / 40.0f;
        }
    }
    const Eigen::Vector3f target(0, 2.05f, 0); // 2.05 m ahead
    const std::vector<float> z(4, 2.0f);       // ‖z‖²/d = 4 → prior exp(−3)
    const auto w = unit_weights();
    const auto r = im::locomotion_rewards(g, target, {}, z, w);
    EXPECT_NEAR(r.floor, std::exp(-0.10), 1e-5);
    EXPECT_NEAR(r.skate, std::exp(-(1.0 - 0.075)), 1e-4);
    EXPECT_NEAR(r.prior, std::exp(-3.0), 1e-6);
    EXPECT_NEAR(r.distance, 1.0 - std::sqrt(2.05 - 0.05), 1e-5);
    EXPECT_NEAR(r.facing, 1.0, 1e-6); // the target is straight ahead
    EXPECT_EQ(r.success, 0.0);
    EXPECT_EQ(r.penetration, 0.0); // no map: no term

    // Target behind: facing 0; to the side: 0.5.
    EXPECT_NEAR(im::locomotion_rewards(g, Eigen::Vector3f(0, -1, 0), {}, {}, w).facing, 0.0, 1e-6);
    EXPECT_NEAR(im::locomotion_rewards(g, Eigen::Vector3f(1, 0, 0), {}, {}, w).facing, 0.5, 1e-6);
}

TEST(LocomotionRewards, PenetrationCountsBlockedCellsUnderTheFeet)
{
    im::PrimitiveGeometry g = still_primitive(0.9f, 0.02f);
    // Feet spread over x ∈ [−0.15, 0.15], y ∈ [−0.05, 0.25].
    int k = 0;
    for (const int f : im::foot_markers()) {
        for (int t = 0; t < 10; ++t) {
            g.markers(t, 3 * f) = (k % 2 == 0) ? -0.15f : 0.15f;
            g.markers(t, 3 * f + 1) = (k < 3) ? -0.05f : 0.25f;
        }
        ++k;
    }
    std::vector<float> map(ig::kWalkMapCells, 1.0f);
    int expected = 0;
    const auto& cells = ig::walkability_cell_offsets();
    for (std::size_t c = 0; c < cells.size(); ++c) {
        if (cells[c].y() > 0.0) { // the forward half is blocked
            map[c] = -1.0f;
            expected += (cells[c].x() >= -0.15 && cells[c].x() <= 0.15 && cells[c].y() <= 0.25) ? 1 : 0;
        }
    }
    ASSERT_GT(expected, 0);
    auto w = unit_weights();
    const auto r = im::locomotion_rewards(g, Eigen::Vector3f(0, 0, 0), map, {}, w);
    EXPECT_EQ(r.blocked_cells, expected);
    EXPECT_NEAR(r.penetration, std::exp(-2.0 * expected), 1e-9);
    w.penetration_scale = 1.0;
    EXPECT_NEAR(im::locomotion_rewards(g, Eigen::Vector3f(0, 0, 0), map, {}, w).penetration,
                std::exp(-1.0 * expected), 1e-9);
}

TEST(LocomotionState, LayoutAndUnitDirections)
{
    std::vector<float> markers(3 * im::kNumMarkers);
    for (std::size_t i = 0; i < markers.size(); ++i) {
        markers[i] = 0.01f * static_cast<float>(i % 50);
    }
    const std::vector<float> map(ig::kWalkMapCells, -1.0f);
    std::vector<float> state(im::kLocomotionBodyFeatures + ig::kWalkMapCells);
    const Eigen::Vector3f target(1, 2, 0.9f);
    im::locomotion_state(markers, 1, target, map, state);
    const int m = 3 * im::kNumMarkers;
    for (int i = 0; i < im::kNumMarkers; ++i) {
        const Eigen::Vector3f p(markers[3 * i], markers[3 * i + 1], markers[3 * i + 2]);
        const Eigen::Vector3f u(state[m + 3 * i], state[m + 3 * i + 1], state[m + 3 * i + 2]);
        EXPECT_NEAR(u.norm(), 1.0f, 1e-5);
        EXPECT_NEAR(u.dot((target - p).normalized()), 1.0f, 1e-5);
        EXPECT_EQ(state[3 * i], p.x());
        EXPECT_EQ(state[2 * m + 3 * i + 2], p.z()); // a 1-frame seed fills both frames
    }
    EXPECT_EQ(state.back(), -1.0f);
    std::vector<float> wrong(10);
    EXPECT_THROW(im::locomotion_state(markers, 1, target, map, wrong), im::MotionError);
}

TEST(Ppo, GaeMatchesHandComputation)
{
    const std::vector<float> r{1, 1}, v{0.5f, 0.5f};
    std::vector<float> a(2), g(2);
    im::gae(r, v, 0.0f, 0.9f, 0.8f, a, g);
    EXPECT_NEAR(a[1], 0.5f, 1e-6);                       // 1 + 0 − 0.5
    EXPECT_NEAR(a[0], 0.95f + 0.9f * 0.8f * 0.5f, 1e-6); // δ0 = 1 + 0.9·0.5 − 0.5
    EXPECT_NEAR(g[0], a[0] + 0.5f, 1e-6);
    im::gae(r, v, 2.0f, 0.9f, 1.0f, a, g); // λ = 1 with bootstrap: discounted return
    EXPECT_NEAR(g[0], 1 + 0.9f * (1 + 0.9f * 2.0f), 1e-5);
}

TEST(Ppo, UpdateImprovesAToyProblem)
{
    // One-step episodes: the best action copies the first state value; reward −(a₀ − s₀)².
    im::PolicyConfig c;
    c.state_dim = 2;
    c.action_dim = 2;
    c.hidden = 32;
    im::GaussianPolicy policy(c, 5);
    im::PpoOptions o;
    o.kl_prior_weight = 0.0;
    o.lr = 3e-3;
    o.minibatch = 128;
    o.passes = 4;
    o.target_kl = 1.0;
    im::PpoTrainer trainer(policy, o);
    std::mt19937_64 rng(3);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    auto run = [&](bool learn) {
        const int n = 512;
        im::RowMatrixf states(n, 2), noise(n, 2);
        for (Eigen::Index i = 0; i < states.size(); ++i) {
            states.data()[i] = normal(rng);
            noise.data()[i] = normal(rng);
        }
        im::PolicyOutput out;
        policy.act(states, noise, out);
        im::PpoBatch b;
        b.states = states;
        b.actions = out.action;
        b.log_probs = out.log_prob;
        b.advantages.resize(n);
        b.returns.resize(n);
        double mean = 0.0;
        for (int i = 0; i < n; ++i) {
            const float reward = -std::pow(out.action(i, 0) - states(i, 0), 2.0f);
            mean += reward / n;
            b.returns[i] = reward;
            b.advantages[i] = reward - out.value[i];
        }
        if (learn) {
            trainer.update(b, 11);
        }
        return mean;
    };
    const double before = run(false);
    for (int k = 0; k < 60; ++k) {
        run(true);
    }
    const double after = run(false);
    EXPECT_GT(after, before + 0.5) << "mean reward " << before << " → " << after;
}

TEST(Policy, SaveLoadRoundTripAndBadFiles)
{
    const im::GaussianPolicy p(im::locomotion_policy_config(true, 16, 32), 9);
    const fs::path file =
        fs::temp_directory_path() / ("inhabit_policy_" + std::to_string(::getpid()) + ".pt");
    p.save(file);
    const im::GaussianPolicy q = im::GaussianPolicy::load(file);
    EXPECT_EQ(q.config().task, "locomotion");
    EXPECT_EQ(q.config().map_dim, ig::kWalkMapCells);
    im::RowMatrixf s = im::RowMatrixf::Random(3, p.input_dim());
    im::PolicyOutput a, b;
    p.act(s, {}, a);
    q.act(s, {}, b);
    EXPECT_TRUE(a.mean.isApprox(b.mean));
    EXPECT_TRUE(a.value.isApprox(b.value));
    s(0, 0) = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(p.act(s, {}, a), im::MotionError);
    std::ofstream(file, std::ios::trunc) << "not a policy";
    EXPECT_THROW(im::GaussianPolicy::load(file), im::MotionError);
    fs::remove(file);
    EXPECT_THROW(im::GaussianPolicy::load(file), im::MotionError);
}

TEST(FootLock, PinsAPlantedSlidingFootAndLeavesTheRestAlone)
{
    const im::Skeleton sk = im::Skeleton::from_shape({});
    im::Motion m;
    for (int t = 0; t < 20; ++t) { // the whole body slides forward at 0.2 m/s, knees free to bend
        im::Pose p = im::standing_pose(sk, 0.0, 0.005 * t, 0.0);
        p.root.z() -= 0.06;
        m.frames.push_back(p);
    }
    im::FootLockReport rep;
    const im::Motion locked = im::lock_feet(sk, m, {}, &rep);
    EXPECT_EQ(rep.locked_frames[0], 20);
    EXPECT_EQ(rep.locked_frames[1], 20);
    const auto ankle = static_cast<std::size_t>(im::index(im::Joint::left_ankle));
    const Eigen::Vector3d first = im::forward_kinematics(sk, locked.frames.front()).position[ankle];
    for (std::size_t t = 0; t < locked.frames.size(); ++t) {
        const im::JointTransforms a = im::forward_kinematics(sk, locked.frames[t]);
        const im::JointTransforms b = im::forward_kinematics(sk, m.frames[t]);
        EXPECT_LT((a.position[ankle] - first).head<2>().norm(), 0.005) << "frame " << t;
        EXPECT_EQ(locked.frames[t].root, m.frames[t].root);
        EXPECT_LT((a.position[im::index(im::Joint::head)] - b.position[im::index(im::Joint::head)]).norm(),
                  1e-9);
        // The ankle keeps its world orientation.
        EXPECT_TRUE(a.rotation[ankle].isApprox(b.rotation[ankle], 1e-6));
    }
    // A foot in the air is not touched.
    im::Motion flying = m;
    for (auto& p : flying.frames) {
        p.root.z() += 0.5;
    }
    im::lock_feet(sk, flying, {}, &rep);
    EXPECT_EQ(rep.locked_frames[0] + rep.locked_frames[1], 0);
}

TEST(LocomotionTraining, RoomsHaveShortLegsAndTrainingResumesFromItsCheckpoint)
{
    im::SceneSetOptions so;
    so.scenes = 2;
    so.paths_per_scene = 4;
    const std::vector<im::TrainingScene> rooms = im::make_training_scenes(so);
    ASSERT_FALSE(rooms.empty());
    for (const auto& r : rooms) {
        ASSERT_FALSE(r.legs.empty());
        for (const auto& [a, b] : r.legs) {
            EXPECT_LE((b - a).norm(), so.waypoint_spacing + 1e-6);
            EXPECT_TRUE(r.navmeshes.loose.is_walkable(a, 1e-6));
        }
    }
    const im::PrimitiveModel primitives(im::PrimitiveTask::locomotion, {}, 16, 8, 2);
    im::LocomotionTrainOptions o;
    o.iterations = 2;
    o.agents = 4;
    o.max_steps = 2;
    o.save_every = 1;
    o.checkpoint = fs::temp_directory_path() / ("inhabit_loco_" + std::to_string(::getpid()) + ".ckpt");
    im::GaussianPolicy policy(im::locomotion_policy_config(true, 8, 16), 1);
    const auto first = im::train_locomotion(policy, primitives, rooms, o);
    ASSERT_EQ(first.iterations.size(), 2u);
    EXPECT_EQ(first.iterations.back().mean_steps, 2.0);
    EXPECT_TRUE(std::isfinite(first.iterations.back().mean_reward));
    o.iterations = 3;
    o.resume = true;
    im::GaussianPolicy resumed(im::locomotion_policy_config(true, 8, 16), 99);
    const auto second = im::train_locomotion(resumed, primitives, rooms, o);
    EXPECT_EQ(second.first_iteration, 3);
    ASSERT_EQ(second.iterations.size(), 1u);
    EXPECT_EQ(second.iterations.front().iteration, 3);
    for (const char* ext : {"", ".optim", ".state"}) {
        fs::remove(o.checkpoint.string() + ext);
    }
    EXPECT_THROW(im::train_locomotion(policy, primitives, {}, o), im::MotionError);
}

// An empty 6 m × 3 m room with a table in the middle.
ig::SceneNavmeshes tiny_scene()
{
    ig::Scene s;
    s.name = "tiny";
    s.floor.push_back({{0, 0}, {6, 0}, {6, 3}, {0, 3}});
    ig::SceneObject table;
    table.id = "table";
    table.mesh = ig::make_box({2.6, 1.0, 0.0}, {3.4, 2.0, 0.75});
    s.objects.push_back(std::move(table));
    return ig::build_scene_navmeshes(s);
}

std::optional<im::Locomotion> shipped()
{
    const fs::path models = fs::path(INHABIT_SOURCE_DIR) / "models";
    const fs::path policy = models / "policy_locomotion.pt";
    if (!fs::exists(policy)) {
        return std::nullopt;
    }
    return im::Locomotion::load(models / "primitives_locomotion.pt", policy);
}

TEST(Search, KeepsTheBestK)
{
    const auto loco = shipped();
    ASSERT_TRUE(loco) << "models/policy_locomotion.pt is part of the repository";
    im::PrimitiveModel::set_threads(1);
    const ig::SceneNavmeshes nav = tiny_scene();
    im::SearchOptions o;
    o.root_samples = 12;
    o.children = 5;
    o.keep = 3;
    o.max_depth = 4;
    o.trace = true;
    const auto seed = {im::standing_pose(loco->primitives().body().skeleton(), 0.5, 1.5, -M_PI / 2)};
    const im::WalkResult w = loco->follow(nav.tight, seed, {{0.5, 1.5}, {5.5, 1.5}}, o, 3);
    ASSERT_EQ(w.levels.size(), 4u);
    EXPECT_EQ(w.levels[0].candidates.size(), 12u);
    for (std::size_t l = 0; l < w.levels.size(); ++l) {
        if (l > 0) {
            EXPECT_EQ(w.levels[l].candidates.size(), 15u); // keep × children
        }
        std::vector<double> sorted = w.levels[l].candidates;
        std::sort(sorted.rbegin(), sorted.rend());
        ASSERT_EQ(w.levels[l].kept.size(), 3u);
        for (int k = 0; k < 3; ++k) {
            EXPECT_DOUBLE_EQ(w.levels[l].kept[static_cast<std::size_t>(k)],
                             sorted[static_cast<std::size_t>(k)]);
        }
    }
    EXPECT_EQ(w.motion.frames.size(), 1u + 9u + 3u * 8u);
}

TEST(Walk, CrossesATinyRoomAroundTheTableWithTheShippedWeights)
{
    const auto loco = shipped();
    ASSERT_TRUE(loco) << "models/policy_locomotion.pt is part of the repository";
    im::PrimitiveModel::set_threads(1);
    const ig::SceneNavmeshes nav = tiny_scene();
    const im::BodyModel& body = loco->primitives().body();
    const Eigen::Vector2d goal(5.4, 1.5);
    const im::WalkResult w =
        loco->walk(nav, {im::standing_pose(body.skeleton(), 0.6, 1.5, 0.0)}, goal, im::SearchOptions{}, 1);
    ASSERT_TRUE(w.reached) << w.message;
    EXPECT_LT(w.final_distance, 0.25);
    EXPECT_EQ(w.waypoint_index.size(), w.motion.frames.size());
    // The pelvis never crosses the table, and the feet stay on the tight navmesh most of the time:
    // the path runs 0.2 m from the table for 0.8 m and the body cuts the corners by ~0.1 m there
    // (random rooms measure 0.96 with inhabit-eval; docs/results.md).
    int feet_in = 0;
    for (const im::Pose& p : w.motion.frames) {
        const im::JointTransforms j = body.joints(p);
        EXPECT_FALSE(p.root.x() > 2.6 && p.root.x() < 3.4 && p.root.y() > 1.0 && p.root.y() < 2.0);
        feet_in += nav.tight.is_walkable(j.position[im::index(im::Joint::left_foot)].head<2>()) &&
                   nav.tight.is_walkable(j.position[im::index(im::Joint::right_foot)].head<2>());
    }
    EXPECT_GT(feet_in, static_cast<int>(0.7 * static_cast<double>(w.motion.frames.size())));
}

TEST(Walk, StreamsFinalFramesWhileSearching)
{
    const auto loco = shipped();
    ASSERT_TRUE(loco) << "models/policy_locomotion.pt is part of the repository";
    im::PrimitiveModel::set_threads(1);
    const ig::SceneNavmeshes nav = tiny_scene();
    const im::Pose start = im::standing_pose(loco->primitives().body().skeleton(), 0.6, 1.5, 0.0);
    for (const bool lock : {true, false}) {
        im::SearchOptions o;
        o.lock_feet = lock;
        std::vector<im::Pose> streamed;
        std::vector<std::size_t> chunks;
        const im::WalkResult w =
            loco->walk(nav, {start}, {5.4, 1.5}, o, 4, [&](std::span<const im::Pose> f, std::size_t first) {
                EXPECT_EQ(first, streamed.size()); // in order, no gaps
                streamed.insert(streamed.end(), f.begin(), f.end());
                chunks.push_back(f.size());
            });
        ASSERT_TRUE(w.reached) << w.message;
        ASSERT_EQ(streamed.size(), w.motion.frames.size());
        for (std::size_t t = 0; t < streamed.size(); ++t) {
            EXPECT_EQ(streamed[t].root, w.motion.frames[t].root) << "frame " << t;
            for (int j = 0; j < im::kNumJoints; ++j) {
                EXPECT_EQ(streamed[t].local[j].coeffs(), w.motion.frames[t].local[j].coeffs())
                    << "frame " << t;
            }
        }
        // Streamed while searching: many chunks, the first long before the end.
        EXPECT_GT(chunks.size(), 5u);
        EXPECT_LT(chunks.front(), streamed.size() / 4);
    }
}

TEST(Walk, BadRequestsSayWhy)
{
    const auto loco = shipped();
    ASSERT_TRUE(loco) << "models/policy_locomotion.pt is part of the repository";
    const ig::SceneNavmeshes nav = tiny_scene();
    const im::Pose start = im::standing_pose(loco->primitives().body().skeleton(), 0.6, 1.5, 0.0);
    const im::WalkResult off = loco->walk(nav, {start}, {30.0, 30.0}, {}, 1);
    EXPECT_FALSE(off.reached);
    EXPECT_FALSE(off.message.empty());
    EXPECT_THROW(loco->walk(nav, {start}, {std::nan(""), 1.0}, {}, 1), im::MotionError);
    im::Pose bad = start;
    bad.root.x() = std::numeric_limits<double>::infinity();
    EXPECT_THROW(loco->walk(nav, {bad}, {5.0, 1.5}, {}, 1), im::MotionError);
    EXPECT_THROW(loco->walk(nav, {}, {5.0, 1.5}, {}, 1), im::MotionError);
}

} // namespace
