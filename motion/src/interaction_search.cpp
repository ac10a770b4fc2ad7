// Interaction goals, the batched interaction step and the test-time tree search (reference §4).
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/foot_lock.hpp>
#include <inhabit/motion/interaction.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "locomotion_step.hpp"
#include "seed.hpp"

namespace inhabit::motion {

namespace {
using Clock = std::chrono::steady_clock;
constexpr int kM = 3 * kNumMarkers;
} // namespace

InteractionGoal interaction_goal(const BodyModel& body, const Pose& pose, const geometry::SdfGrid* sdf)
{
    InteractionGoal g;
    g.pose = pose;
    g.markers = body.markers(body.joints(pose));
    g.sdf = sdf;
    if (!g.markers.allFinite()) {
        throw MotionError("interaction: the goal body has NaN or infinite values");
    }
    return g;
}

InteractionGoal standing_goal(const BodyModel& body, const Eigen::Vector2d& at, const Eigen::Vector2d& facing,
                              const geometry::SdfGrid* sdf)
{
    if (!at.allFinite() || !facing.allFinite() || facing.norm() < 1e-9) {
        throw MotionError("stand up: the target point or facing is NaN, infinite or zero");
    }
    const double yaw = std::atan2(-facing.x(), facing.y()); // 0 = facing +y
    return interaction_goal(body, standing_pose(body.skeleton(), at.x(), at.y(), yaw), sdf);
}

PolicyConfig interaction_policy_config(geometry::Action action, int latent_dim, int hidden)
{
    PolicyConfig c;
    c.state_dim = kInteractionBodyFeatures;
    c.map_dim = 0;
    c.action_dim = latent_dim;
    c.hidden = hidden;
    c.task = fmt::format("interaction-{}", geometry::to_string(action));
    return c;
}

Eigen::Vector2d goal_approach(const BodyModel& body, const GoalBody& g, const geometry::SdfGrid& sdf)
{
    if (g.action == geometry::Action::sit) {
        return (g.pose.local[0] * Eigen::Vector3d::UnitY()).head<2>().normalized(); // it faces its +y
    }
    // Lying: the long side where a standing body 0.8 m out is furthest from the object.
    const Eigen::Vector2d head = (g.pose.local[0] * Eigen::Vector3d::UnitZ()).head<2>().normalized();
    double best = -std::numeric_limits<double>::max();
    Eigen::Vector2d out(-head.y(), head.x());
    for (const double side : {1.0, -1.0}) {
        const Eigen::Vector2d dir = side * Eigen::Vector2d(-head.y(), head.x());
        const Eigen::Vector2d at = g.pose.root.head<2>() + 0.8 * dir;
        const Pose p = standing_pose(body.skeleton(), at.x(), at.y(), 0.0);
        const Eigen::Matrix3Xf v = body.vertices(body.joints(p)).cast<float>();
        Eigen::VectorXf d(v.cols());
        sdf.sample(v, d);
        if (d.minCoeff() > best) {
            best = d.minCoeff();
            out = dir;
        }
    }
    return out;
}

double goal_marker_distance(const BodyModel& body, const Pose& pose, const Markers& goal)
{
    return (body.markers(body.joints(pose)) - goal).colwise().norm().mean();
}

namespace detail {

void StepBatch::prepare_interaction(const BodyModel& body,
                                    const std::vector<const std::vector<Pose>*>& seed_poses,
                                    const std::vector<const InteractionGoal*>& goals)
{
    if (goals.size() != seed_poses.size()) {
        throw MotionError("interaction step: seeds and goals differ in number");
    }
    const auto n = static_cast<Eigen::Index>(seed_poses.size());
    seed_frames = seed_poses.empty() ? 1 : static_cast<int>(seed_poses.front()->size());
    seeds.resize(static_cast<std::size_t>(n));
    local_targets.assign(static_cast<std::size_t>(n), Eigen::Vector3f::Zero());
    local_goals.resize(n, kM);
    seed_markers.resize(n, seed_frames * kM);
    seed_pose.resize(n, kPoseFeatures);
    states.resize(n, kInteractionBodyFeatures);
    Eigen::Matrix3Xf world(3, kNumMarkers), gradient(3, kNumMarkers);
    Eigen::VectorXf values(kNumMarkers);
    Eigen::Matrix3Xf local_gradient(3, kNumMarkers);
    for (Eigen::Index b = 0; b < n; ++b) {
        const auto k = static_cast<std::size_t>(b);
        if (static_cast<int>(seed_poses[k]->size()) != seed_frames) {
            throw MotionError("interaction step: seeds of one batch differ in length");
        }
        if (k > 0 && seed_poses[k] == seed_poses[k - 1] && goals[k] == goals[k - 1]) {
            seeds[k] = seeds[k - 1];
            local_goals.row(b) = local_goals.row(b - 1);
            seed_markers.row(b) = seed_markers.row(b - 1);
            seed_pose.row(b) = seed_pose.row(b - 1);
            states.row(b) = states.row(b - 1);
            continue;
        }
        seeds[k] = seed_input(body, *seed_poses[k]);
        const BodyFrame& f = seeds[k].frame;
        const Eigen::Matrix3f r = f.rotation.cast<float>();
        const Eigen::Vector3f o = f.origin.cast<float>();
        for (int m = 0; m < kNumMarkers; ++m) {
            local_goals.row(b).segment<3>(3 * m) =
                f.to_local(goals[k]->markers.col(m)).cast<float>().transpose();
        }
        seed_markers.row(b) = seeds[k].markers;
        seed_pose.row(b) = seeds[k].pose;
        const SceneSdf sdf(goals[k]->sdf);
        for (int t = 0; t < 2; ++t) {
            const int ft = std::min(t, seed_frames - 1);
            const Eigen::Map<const Eigen::Matrix3Xf> local(seeds[k].markers.data() + ft * kM, 3, kNumMarkers);
            world = (r * local).colwise() + o;
            sdf.sample(world, values, gradient);
            local_gradient = r.transpose() * gradient;
            interaction_state({local.data(), static_cast<std::size_t>(kM)},
                              {local_goals.row(b).data(), static_cast<std::size_t>(kM)},
                              {values.data(), static_cast<std::size_t>(kNumMarkers)},
                              {local_gradient.data(), static_cast<std::size_t>(kM)},
                              {states.row(b).data() + t * kInteractionFeatures,
                               static_cast<std::size_t>(kInteractionFeatures)});
        }
    }
}

VertexPenetration vertex_penetration(const BodyModel& body, const SceneSdf& sdf, std::span<const Pose> poses,
                                     int stride)
{
    VertexPenetration out;
    const auto step = static_cast<Eigen::Index>(std::max(stride, 1));
    Eigen::Matrix3Xf sampled;
    for (const Pose& p : poses) {
        const Eigen::Matrix3Xd v = body.vertices(body.joints(p));
        const Eigen::Index count = (v.cols() + step - 1) / step;
        sampled.resize(3, count);
        for (Eigen::Index i = 0; i < count; ++i) {
            sampled.col(i) = v.col(i * step).cast<float>();
        }
        out.negative_sum += sdf.negative_sum(sampled);
        out.vertices = static_cast<std::size_t>(count);
    }
    return out;
}

Eigen::Vector2d interaction_start(const BodyModel& body, const GoalBody& goal,
                                  const Eigen::Vector2d& approach, const geometry::SdfGrid& sdf,
                                  const StartSampling& s, std::mt19937_64& rng)
{
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double r = s.min_distance + (s.max_distance - s.min_distance) * u(rng);
    const double a = (2.0 * u(rng) - 1.0) * s.max_angle;
    const Eigen::Vector2d dir = Eigen::Rotation2Dd(a) * approach.normalized();
    const Eigen::Vector2d pelvis = goal.pose.root.head<2>();
    Eigen::Vector2d at = pelvis + r * dir;
    for (int k = 0; k < 10; ++k) {
        const Pose standing = standing_pose(body.skeleton(), at.x(), at.y(), std::atan2(-dir.x(), dir.y()));
        const Eigen::Matrix3Xf v = body.vertices(body.joints(standing)).cast<float>();
        Eigen::VectorXf d(v.cols());
        sdf.sample(v, d);
        if (d.minCoeff() > -0.01f) {
            break;
        }
        at += 0.1 * dir;
    }
    return at;
}

} // namespace detail

// ---------------------------------------------------------------------------------------------
// Tree search

InteractionPolicy::InteractionPolicy(PrimitiveModel primitives, GaussianPolicy policy)
    : primitives_(std::move(primitives)), policy_(std::move(policy))
{
    const PolicyConfig& c = policy_.config();
    if (c.action_dim != primitives_.latent_dim() || c.state_dim != kInteractionBodyFeatures ||
        c.map_dim != 0) {
        throw MotionError(fmt::format(
            "interaction: the policy (state {}, map {}, action {}) does not fit the "
            "primitive model (latent {}) and the interaction state ({})",
            c.state_dim, c.map_dim, c.action_dim, primitives_.latent_dim(), kInteractionBodyFeatures));
    }
}

InteractionPolicy InteractionPolicy::load(const std::filesystem::path& primitives,
                                          const std::filesystem::path& policy)
{
    return InteractionPolicy(PrimitiveModel::load(primitives), GaussianPolicy::load(policy));
}

namespace {

struct Node {
    int parent = -1;
    std::vector<Pose> frames; // generated, world
    std::vector<Pose> seed;   // the next seed
    double quality = 0;
    double distance = 0; // [m] min over the primitive's frames of the mean goal-marker distance
};

} // namespace

InteractionResult InteractionPolicy::run(const std::vector<Pose>& seed, const InteractionGoal& goal,
                                         const InteractionSearchOptions& o, std::uint64_t rng_seed,
                                         double success_distance) const
{
    detail::check_seed(seed, "interaction");
    if (!goal.markers.allFinite()) {
        throw MotionError("interaction: the goal body has NaN or infinite values");
    }
    if (o.root_samples < 1 || o.children < 1 || o.keep < 1 || o.max_depth < 1) {
        throw MotionError("interaction: search sizes must be positive");
    }
    const auto start_time = Clock::now();
    const BodyModel& body = primitives_.body();
    InteractionRewardWeights weights = o.weights;
    weights.foot_height = resting_foot_height(body);
    const SceneSdf sdf(goal.sdf);

    std::mt19937_64 rng(rng_seed);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    std::vector<Node> nodes(1);
    nodes[0].seed = seed;
    std::vector<int> frontier{0};
    detail::StepBatch batch;
    PolicyOutput act;
    RowMatrixf noise;
    InteractionResult result;
    for (int depth = 0; depth < o.max_depth; ++depth) {
        const int per = depth == 0 ? o.root_samples : o.children;
        std::vector<const std::vector<Pose>*> seeds;
        std::vector<int> parents;
        for (const int f : frontier) {
            for (int c = 0; c < per; ++c) {
                seeds.push_back(&nodes[static_cast<std::size_t>(f)].seed);
                parents.push_back(f);
            }
        }
        batch.prepare_interaction(body, seeds, std::vector<const InteractionGoal*>(seeds.size(), &goal));
        const auto n = static_cast<Eigen::Index>(seeds.size());
        noise.resize(o.use_policy_mean ? 0 : n, o.use_policy_mean ? 0 : primitives_.latent_dim());
        for (Eigen::Index i = 0; i < noise.size(); ++i) {
            noise.data()[i] = normal(rng);
        }
        policy_.act(batch.states, noise, act);
        batch.decode(primitives_, act.action);
        std::vector<int> children;
        for (Eigen::Index b = 0; b < n; ++b) {
            detail::Expansion e = batch.expansion(body, b);
            const auto k = static_cast<std::size_t>(b);
            // By index: `seeds` points into `nodes`, which the children below reallocate.
            std::vector<Pose> all = nodes[static_cast<std::size_t>(parents[k])].seed;
            all.insert(all.end(), e.world.begin(), e.world.end());
            const detail::VertexPenetration pen = detail::vertex_penetration(body, sdf, all);
            const InteractionRewards r = interaction_rewards(
                e.geometry, {batch.local_goals.row(b).data(), static_cast<std::size_t>(kM)}, pen.negative_sum,
                pen.vertices, weights);
            Node child;
            child.parent = parents[k];
            child.frames = std::move(e.world);
            child.seed.assign(child.frames.end() - 2, child.frames.end());
            child.quality = r.total;
            child.distance = r.distance;
            nodes.push_back(std::move(child));
            children.push_back(static_cast<int>(nodes.size()) - 1);
        }
        const auto kept = std::min<std::size_t>(static_cast<std::size_t>(o.keep), children.size());
        std::partial_sort(children.begin(), children.begin() + static_cast<std::ptrdiff_t>(kept),
                          children.end(), [&](int a, int b) {
                              return nodes[static_cast<std::size_t>(a)].quality >
                                     nodes[static_cast<std::size_t>(b)].quality;
                          });
        children.resize(kept);
        frontier = children;
        result.primitives = depth + 1;
        if (o.stop_distance > 0 &&
            nodes[static_cast<std::size_t>(frontier.front())].distance < o.stop_distance) {
            break;
        }
    }

    std::vector<int> chain;
    for (int k = frontier.front(); k > 0; k = nodes[static_cast<std::size_t>(k)].parent) {
        chain.push_back(k);
    }
    std::reverse(chain.begin(), chain.end());
    result.motion.fps = 40.0;
    result.motion.frames = seed;
    for (const int k : chain) {
        const auto& f = nodes[static_cast<std::size_t>(k)].frames;
        result.motion.frames.insert(result.motion.frames.end(), f.begin(), f.end());
    }
    if (o.lock_feet) {
        result.motion = lock_feet(body.skeleton(), result.motion);
    }
    result.min_distance = std::numeric_limits<double>::max();
    for (const Pose& p : result.motion.frames) {
        result.min_distance = std::min(result.min_distance, goal_marker_distance(body, p, goal.markers));
    }
    result.final_distance = goal_marker_distance(body, result.motion.frames.back(), goal.markers);
    result.reached = result.final_distance < success_distance;
    if (!result.reached) {
        result.message =
            fmt::format("the search ended {:.2f} m (mean over the markers) from the goal body after "
                        "{} primitives",
                        result.final_distance, result.primitives);
    }
    result.seconds = std::chrono::duration<double>(Clock::now() - start_time).count();
    return result;
}

} // namespace inhabit::motion
