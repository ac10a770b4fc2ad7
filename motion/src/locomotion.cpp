#include <inhabit/geometry/path.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "foot_terms.hpp"
#include "locomotion_step.hpp"
#include "seed.hpp"

namespace inhabit::motion {

namespace {
constexpr float kFrameDt = 1.0f / 40.0f;
using Clock = std::chrono::steady_clock;
} // namespace

// ---------------------------------------------------------------------------------------------
// State and rewards

void locomotion_state(std::span<const float> seed_markers, int seed_frames, const Eigen::Vector3f& target,
                      std::span<const float> map, std::span<float> out)
{
    constexpr int m = 3 * kNumMarkers;
    if ((seed_frames != 1 && seed_frames != 2) ||
        seed_markers.size() != static_cast<std::size_t>(seed_frames * m) ||
        (!map.empty() && map.size() != static_cast<std::size_t>(geometry::kWalkMapCells)) ||
        out.size() != static_cast<std::size_t>(kLocomotionBodyFeatures) + map.size()) {
        throw MotionError("locomotion state: array sizes do not fit");
    }
    for (int f = 0; f < 2; ++f) {
        const float* src = seed_markers.data() + std::min(f, seed_frames - 1) * m;
        float* dst = out.data() + f * 2 * m;
        for (int i = 0; i < kNumMarkers; ++i) {
            const Eigen::Vector3f p(src[3 * i], src[3 * i + 1], src[3 * i + 2]);
            const Eigen::Vector3f d = target - p;
            const float n = d.norm();
            const Eigen::Vector3f u = n > 1e-6f ? Eigen::Vector3f(d / n) : Eigen::Vector3f::Zero();
            for (int c = 0; c < 3; ++c) {
                dst[3 * i + c] = p[c];
                dst[m + 3 * i + c] = u[c];
            }
        }
    }
    std::copy(map.begin(), map.end(), out.begin() + kLocomotionBodyFeatures);
}

namespace detail {

FootTerms foot_terms(const PrimitiveGeometry& p, double foot_height, bool xy_speed)
{
    const Eigen::Index frames = p.markers.rows();
    const auto& feet = foot_markers();
    auto marker = [&](Eigen::Index t, int i) { return Eigen::Vector3f(p.markers.row(t).segment<3>(3 * i)); };
    FootTerms r;
    // Feet on the floor (world height of the lowest foot marker against its resting height).
    double floor_err = 0.0;
    for (Eigen::Index t = 0; t < frames; ++t) {
        float lowest = std::numeric_limits<float>::max();
        for (const int f : feet) {
            lowest = std::min(lowest, marker(t, f).z() + p.origin_height);
        }
        floor_err += std::abs(lowest - foot_height);
    }
    r.floor = std::exp(-floor_err / static_cast<double>(frames));
    // No skating: the slowest foot marker should be still (central differences, frames 1..T−2).
    double skate = 0.0;
    for (Eigen::Index t = 1; t + 1 < frames; ++t) {
        float slowest = std::numeric_limits<float>::max();
        for (const int f : feet) {
            const Eigen::Vector3f d = marker(t + 1, f) - marker(t - 1, f);
            slowest = std::min(slowest, (xy_speed ? d.head<2>().norm() : d.norm()) / (2.0f * kFrameDt));
        }
        skate += std::max(slowest - 0.075f, 0.0f);
    }
    r.skate = std::exp(-skate / static_cast<double>(frames - 2));
    return r;
}

} // namespace detail

LocomotionRewards locomotion_rewards(const PrimitiveGeometry& p, const Eigen::Vector3f& target,
                                     std::span<const float> map, std::span<const float> latent,
                                     const LocomotionRewardWeights& w)
{
    const Eigen::Index frames = p.markers.rows();
    if (frames < 3 || p.markers.cols() != 3 * kNumMarkers || p.joints.rows() != frames ||
        p.joints.cols() != 3 * kNumJoints) {
        throw MotionError("locomotion rewards: a primitive needs ≥ 3 frames of 67 markers and 22 joints");
    }
    const auto& feet = foot_markers();
    auto marker = [&](Eigen::Index t, int i) { return Eigen::Vector3f(p.markers.row(t).segment<3>(3 * i)); };
    LocomotionRewards r;

    const detail::FootTerms feet_terms = detail::foot_terms(p, w.foot_height, false);
    r.floor = feet_terms.floor;
    r.skate = feet_terms.skate;

    // Latent typicality under N(0, I).
    if (!latent.empty()) {
        double sq = 0.0;
        for (const float v : latent) {
            sq += static_cast<double>(v) * v;
        }
        r.prior = std::exp(-std::max(0.0, sq / static_cast<double>(latent.size()) - 1.0));
    }

    // Walkability: non-walkable map cells inside the feet's bounding box over the primitive.
    if (!map.empty()) {
        Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::max()), hi = -lo;
        for (Eigen::Index t = 0; t < frames; ++t) {
            for (const int f : feet) {
                lo = lo.cwiseMin(marker(t, f).head<2>());
                hi = hi.cwiseMax(marker(t, f).head<2>());
            }
        }
        const auto& cells = geometry::walkability_cell_offsets();
        for (std::size_t c = 0; c < cells.size() && c < map.size(); ++c) {
            const Eigen::Vector2f q = cells[c].cast<float>();
            if (map[c] < 0.0f && q.x() >= lo.x() && q.x() <= hi.x() && q.y() >= lo.y() && q.y() <= hi.y()) {
                ++r.blocked_cells;
            }
        }
        r.penetration = std::exp(-w.penetration_scale * r.blocked_cells);
    }

    // Goal: the closest the pelvis came, and facing it at the end.
    double d = std::numeric_limits<double>::max();
    for (Eigen::Index t = 0; t < frames; ++t) {
        d = std::min(d, static_cast<double>((Eigen::Vector3f(p.joints.row(t).head<3>()) - target).norm()));
    }
    r.min_distance = d;
    r.distance = 1.0 - std::sqrt(std::max(d - w.goal_threshold, 1e-10));
    const auto last = p.joints.row(frames - 1);
    const Eigen::Vector2f right =
        (last.segment<2>(3 * index(Joint::right_hip)) - last.segment<2>(3 * index(Joint::left_hip)));
    const Eigen::Vector2f to_goal = target.head<2>() - last.head<2>().transpose();
    if (right.norm() > 1e-6f && to_goal.norm() > 1e-6f) {
        const Eigen::Vector2f forward = Eigen::Vector2f(-right.y(), right.x()).normalized();
        r.facing = 0.5 * (1.0 + forward.dot(to_goal.normalized()));
    } else {
        r.facing = 1.0;
    }
    r.success = d < w.goal_threshold ? 1.0 : 0.0;
    r.total = w.floor * r.floor + w.skate * r.skate + w.prior * r.prior + w.penetration * r.penetration +
              w.distance * r.distance + w.facing * r.facing + w.success * r.success;
    return r;
}

PolicyConfig locomotion_policy_config(bool use_map, int latent_dim, int hidden)
{
    PolicyConfig c;
    c.state_dim = kLocomotionBodyFeatures;
    c.map_dim = use_map ? geometry::kWalkMapCells : 0;
    c.action_dim = latent_dim;
    c.hidden = hidden;
    c.task = use_map ? "locomotion" : "locomotion-nomap";
    return c;
}

Pose standing_pose(const Skeleton& skeleton, double x, double y, double yaw)
{
    Pose p = Pose::rest(skeleton, x, y);
    p.local[0] = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
    // Arms down by the sides instead of the rest pose's T.
    p.local[index(Joint::left_shoulder)] = Eigen::AngleAxisd(-1.25, Eigen::Vector3d::UnitY());
    p.local[index(Joint::right_shoulder)] = Eigen::AngleAxisd(1.25, Eigen::Vector3d::UnitY());
    return p;
}

double resting_foot_height(const BodyModel& body)
{
    const Markers m = body.markers(body.joints(standing_pose(body.skeleton(), 0, 0, 0)));
    double lowest = std::numeric_limits<double>::max();
    for (const int f : foot_markers()) {
        lowest = std::min(lowest, m(2, f));
    }
    return lowest;
}

// ---------------------------------------------------------------------------------------------
// Batched steps

namespace detail {

void check_seed(const std::vector<Pose>& seed, std::string_view task)
{
    if (seed.empty() || seed.size() > 2) {
        throw MotionError(fmt::format("{}: the start has {} frames (1 or 2)", task, seed.size()));
    }
    for (const Pose& p : seed) {
        bool ok = p.root.allFinite();
        for (const auto& q : p.local) {
            ok = ok && q.coeffs().allFinite() && std::abs(q.norm() - 1.0) < 1e-3;
        }
        if (!ok) {
            throw MotionError(
                fmt::format("{}: the start pose has NaN, infinite or non-unit rotation values", task));
        }
    }
}

geometry::BodyFrame2 floor_frame(const BodyFrame& f)
{
    geometry::BodyFrame2 b;
    b.pelvis = f.origin.head<2>();
    const Eigen::Vector2d right = f.rotation.col(0).head<2>();
    b.right = right.norm() > 1e-9 ? Eigen::Vector2d(right.normalized()) : Eigen::Vector2d::UnitX();
    return b;
}

void StepBatch::prepare(const BodyModel& body, const std::vector<const std::vector<Pose>*>& seed_poses,
                        const std::vector<Eigen::Vector3d>& targets,
                        const std::vector<const geometry::Navmesh*>& tight, bool with_map)
{
    if (targets.size() != seed_poses.size() || (tight.size() != 1 && tight.size() != seed_poses.size())) {
        throw MotionError("locomotion step: seeds, targets and navmeshes differ in number");
    }
    const auto n = static_cast<Eigen::Index>(seed_poses.size());
    seed_frames = seed_poses.empty() ? 1 : static_cast<int>(seed_poses.front()->size());
    constexpr int m = 3 * kNumMarkers;
    const int input = kLocomotionBodyFeatures + (with_map ? geometry::kWalkMapCells : 0);
    seeds.resize(static_cast<std::size_t>(n));
    local_targets.resize(static_cast<std::size_t>(n));
    maps.resize(n, geometry::kWalkMapCells);
    seed_markers.resize(n, seed_frames * m);
    seed_pose.resize(n, kPoseFeatures);
    states.resize(n, input);
    for (Eigen::Index b = 0; b < n; ++b) {
        const auto k = static_cast<std::size_t>(b);
        if (static_cast<int>(seed_poses[k]->size()) != seed_frames) {
            throw MotionError("locomotion step: seeds of one batch differ in length");
        }
        // The search's children of one node share its seed and target: compute them once.
        if (k > 0 && seed_poses[k] == seed_poses[k - 1] && targets[k] == targets[k - 1] &&
            (tight.size() == 1 || tight[k] == tight[k - 1])) {
            seeds[k] = seeds[k - 1];
            local_targets[k] = local_targets[k - 1];
            seed_markers.row(b) = seed_markers.row(b - 1);
            seed_pose.row(b) = seed_pose.row(b - 1);
            maps.row(b) = maps.row(b - 1);
            states.row(b) = states.row(b - 1);
            continue;
        }
        seeds[k] = seed_input(body, *seed_poses[k]);
        local_targets[k] = seeds[k].frame.to_local(targets[k]).cast<float>();
        seed_markers.row(b) = seeds[k].markers;
        seed_pose.row(b) = seeds[k].pose;
        std::span<float> map(maps.row(b).data(), geometry::kWalkMapCells);
        if (const geometry::Navmesh* nav = tight.size() == 1 ? tight.front() : tight[k]; nav != nullptr) {
            geometry::walkability_map(*nav, floor_frame(seeds[k].frame), map);
        } else {
            std::fill(map.begin(), map.end(), 1.0f);
        }
        locomotion_state({seeds[k].markers.data(), static_cast<std::size_t>(seeds[k].markers.size())},
                         seed_frames, local_targets[k],
                         with_map ? std::span<const float>(map) : std::span<const float>{},
                         {states.row(b).data(), static_cast<std::size_t>(input)});
    }
}

void StepBatch::decode(const PrimitiveModel& model, const RowMatrixf& latents)
{
    model.decode(seed_markers, seed_frames, seed_pose, latents, out);
}

Expansion StepBatch::expansion(const BodyModel& body, Eigen::Index b) const
{
    const auto k = static_cast<std::size_t>(b);
    const int generated = kPrimitiveFrames - seed_frames;
    constexpr int m = 3 * kNumMarkers;
    Expansion e;
    e.geometry.seed_frames = seed_frames;
    e.geometry.origin_height = static_cast<float>(seeds[k].frame.origin.z());
    e.geometry.markers.resize(kPrimitiveFrames, m);
    e.geometry.joints.resize(kPrimitiveFrames, 3 * kNumJoints);
    for (int t = 0; t < seed_frames; ++t) {
        e.geometry.markers.row(t) = seeds[k].markers.segment(t * m, m);
        e.geometry.joints.row(t) = seeds[k].joints.segment(t * 3 * kNumJoints, 3 * kNumJoints);
    }
    e.world.reserve(static_cast<std::size_t>(generated));
    for (int t = 0; t < generated; ++t) {
        e.geometry.markers.row(seed_frames + t) = out.markers.row(b).segment(t * m, m);
        const Eigen::VectorXd feat =
            out.poses.row(b).segment(t * kPoseFeatures, kPoseFeatures).transpose().cast<double>();
        const Pose local = pose_from_features(feat);
        const JointTransforms j = body.joints(local);
        for (int i = 0; i < kNumJoints; ++i) {
            e.geometry.joints.row(seed_frames + t).segment<3>(3 * i) =
                j.position[static_cast<std::size_t>(i)].cast<float>().transpose();
        }
        e.world.push_back(seeds[k].frame.to_world(local));
    }
    return e;
}

} // namespace detail

// ---------------------------------------------------------------------------------------------
// Tree search

Locomotion::Locomotion(PrimitiveModel primitives, GaussianPolicy policy)
    : primitives_(std::move(primitives)), policy_(std::move(policy))
{
    const PolicyConfig& c = policy_.config();
    if (c.action_dim != primitives_.latent_dim() || c.state_dim != kLocomotionBodyFeatures ||
        (c.map_dim != 0 && c.map_dim != geometry::kWalkMapCells)) {
        throw MotionError(
            fmt::format("locomotion: the policy (state {}, map {}, action {}) does not fit the primitive "
                        "model (latent {}) and the locomotion state ({} + {})",
                        c.state_dim, c.map_dim, c.action_dim, primitives_.latent_dim(),
                        kLocomotionBodyFeatures, geometry::kWalkMapCells));
    }
}

Locomotion Locomotion::load(const std::filesystem::path& primitives, const std::filesystem::path& policy)
{
    return Locomotion(PrimitiveModel::load(primitives), GaussianPolicy::load(policy));
}

namespace {

struct Node {
    int parent = -1;
    int depth = 0;
    std::vector<Pose> frames; // generated, world
    std::vector<Pose> seed;   // the next seed (world)
    int waypoint = 1;
    double quality = 0;
    double goal_distance = 0; // [m] min over the primitive's frames of the pelvis–last-waypoint distance
};

} // namespace

WalkResult Locomotion::follow(const geometry::Navmesh& tight, const std::vector<Pose>& seed,
                              const std::vector<Eigen::Vector2d>& waypoints_xy, const SearchOptions& o,
                              std::uint64_t rng_seed, const FrameSink& on_frames) const
{
    detail::check_seed(seed, "walk");
    if (waypoints_xy.size() < 2) {
        throw MotionError("walk: a path needs at least a start and a goal");
    }
    if (o.root_samples < 1 || o.children < 1 || o.keep < 1 || o.max_depth < 1) {
        throw MotionError("walk: search sizes must be positive");
    }
    const auto start_time = Clock::now();
    const BodyModel& body = primitives_.body();
    LocomotionRewardWeights weights = o.weights;
    weights.foot_height = resting_foot_height(body);
    const double height = seed.front().root.z();
    WalkResult result;
    for (const auto& w : waypoints_xy) {
        result.waypoints.emplace_back(w.x(), w.y(), height);
    }
    result.waypoints.front() = seed.back().root; // the body is where it is
    const auto last = static_cast<int>(result.waypoints.size()) - 1;

    std::mt19937_64 rng(rng_seed);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    std::vector<Node> nodes;
    Node root;
    root.seed = seed;
    root.waypoint = 1;
    nodes.push_back(root);
    std::vector<int> frontier{0};

    // Streaming: the frames of the kept nodes' common ancestor are final.
    std::vector<Pose> committed = seed; // seed + frames of the chain up to committed_node
    int committed_node = 0;
    std::size_t emitted = 0;
    auto common_ancestor = [&](const std::vector<int>& ids) {
        int a = ids.front();
        for (const int id : ids) {
            int b = id;
            while (nodes[static_cast<std::size_t>(a)].depth > nodes[static_cast<std::size_t>(b)].depth) {
                a = nodes[static_cast<std::size_t>(a)].parent;
            }
            while (nodes[static_cast<std::size_t>(b)].depth > nodes[static_cast<std::size_t>(a)].depth) {
                b = nodes[static_cast<std::size_t>(b)].parent;
            }
            while (a != b) {
                a = nodes[static_cast<std::size_t>(a)].parent;
                b = nodes[static_cast<std::size_t>(b)].parent;
            }
        }
        return a;
    };
    auto emit = [&](const std::vector<Pose>& frames, std::size_t end) {
        if (end > emitted) {
            on_frames(std::span<const Pose>(frames.data() + emitted, end - emitted), emitted);
            emitted = end;
        }
    };
    auto commit = [&](int node) {
        if (nodes[static_cast<std::size_t>(node)].depth <=
            nodes[static_cast<std::size_t>(committed_node)].depth) {
            return;
        }
        std::vector<int> chain;
        for (int k = node; k != committed_node; k = nodes[static_cast<std::size_t>(k)].parent) {
            chain.push_back(k);
        }
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
            const auto& f = nodes[static_cast<std::size_t>(*it)].frames;
            committed.insert(committed.end(), f.begin(), f.end());
        }
        committed_node = node;
        if (!o.lock_feet) {
            emit(committed, committed.size());
        } else if (committed.size() >= 3) {
            // Foot locking decides frame t from frames ≤ t + 1: all but the last frame are final.
            emit(lock_feet(body.skeleton(), Motion{40.0, committed}).frames, committed.size() - 1);
        }
    };
    const int depth_limit = std::min(o.max_depth, o.depth_per_waypoint * last);
    detail::StepBatch batch;
    PolicyOutput act;
    RowMatrixf noise;
    int best = -1;
    bool reached = false;
    for (int depth = 0; depth < depth_limit && !reached; ++depth) {
        const int per = depth == 0 ? o.root_samples : o.children;
        std::vector<const std::vector<Pose>*> seeds;
        std::vector<Eigen::Vector3d> targets;
        std::vector<int> parents;
        for (const int f : frontier) {
            for (int c = 0; c < per; ++c) {
                seeds.push_back(&nodes[static_cast<std::size_t>(f)].seed);
                targets.push_back(
                    result.waypoints[static_cast<std::size_t>(nodes[static_cast<std::size_t>(f)].waypoint)]);
                parents.push_back(f);
            }
        }
        batch.prepare(body, seeds, targets, {&tight}, uses_map());
        const auto n = static_cast<Eigen::Index>(seeds.size());
        if (o.use_policy_mean) {
            noise.resize(0, 0);
        } else {
            noise.resize(n, primitives_.latent_dim());
            for (Eigen::Index i = 0; i < noise.size(); ++i) {
                noise.data()[i] = normal(rng);
            }
        }
        policy_.act(batch.states, noise, act);
        batch.decode(primitives_, act.action);

        std::vector<int> children;
        for (Eigen::Index b = 0; b < n; ++b) {
            detail::Expansion e = batch.expansion(body, b);
            const auto k = static_cast<std::size_t>(b);
            // The map-free baseline is scored without the map too: it knows nothing of the scene.
            const std::span<const float> map(batch.maps.row(b).data(),
                                             uses_map() ? geometry::kWalkMapCells : 0);
            const std::span<const float> z(act.action.row(b).data(),
                                           static_cast<std::size_t>(act.action.cols()));
            const LocomotionRewards r =
                locomotion_rewards(e.geometry, batch.local_targets[k], map, z, weights);
            Node child;
            child.parent = parents[k];
            child.depth = nodes[static_cast<std::size_t>(parents[k])].depth + 1;
            child.waypoint = nodes[static_cast<std::size_t>(parents[k])].waypoint;
            child.frames = std::move(e.world);
            child.seed.assign(child.frames.end() - 2, child.frames.end());
            // Next waypoint once a seed frame's pelvis is close enough to the current one.
            auto near = [&](int w) {
                return std::any_of(child.seed.begin(), child.seed.end(), [&](const Pose& p) {
                    return (p.root - result.waypoints[static_cast<std::size_t>(w)]).norm() <
                           o.waypoint_threshold;
                });
            };
            while (child.waypoint < last && near(child.waypoint)) {
                ++child.waypoint;
            }
            child.goal_distance = std::numeric_limits<double>::max();
            for (const Pose& p : child.frames) {
                child.goal_distance =
                    std::min(child.goal_distance, (p.root - result.waypoints.back()).head<2>().norm());
            }
            child.quality = r.total + child.waypoint; // waypoint progress bonus (reference §3.2)
            nodes.push_back(std::move(child));
            children.push_back(static_cast<int>(nodes.size()) - 1);
        }
        const auto kept = std::min<std::size_t>(static_cast<std::size_t>(o.keep), children.size());
        std::partial_sort(children.begin(), children.begin() + static_cast<std::ptrdiff_t>(kept),
                          children.end(), [&](int a, int b) {
                              return nodes[static_cast<std::size_t>(a)].quality >
                                     nodes[static_cast<std::size_t>(b)].quality;
                          });
        if (o.trace) {
            WalkResult::Level level;
            for (Eigen::Index b = 0; b < n; ++b) {
                level.candidates.push_back(
                    nodes[nodes.size() - static_cast<std::size_t>(n) + static_cast<std::size_t>(b)].quality);
            }
            for (std::size_t k = 0; k < kept; ++k) {
                level.kept.push_back(nodes[static_cast<std::size_t>(children[k])].quality);
            }
            result.levels.push_back(std::move(level));
        }
        children.resize(kept);
        frontier = children;
        best = frontier.front();
        for (const int f : frontier) {
            const Node& nd = nodes[static_cast<std::size_t>(f)];
            if (nd.waypoint == last && nd.goal_distance < o.goal_threshold) {
                best = f;
                reached = true;
                break;
            }
        }
        result.primitives = depth + 1;
        if (on_frames) {
            commit(common_ancestor(frontier));
        }
    }

    // The chain of the best leaf.
    std::vector<int> chain;
    for (int k = best; k > 0; k = nodes[static_cast<std::size_t>(k)].parent) {
        chain.push_back(k);
    }
    std::reverse(chain.begin(), chain.end());
    result.motion.fps = 40.0;
    result.motion.frames = seed;
    result.waypoint_index.assign(seed.size(), 1);
    for (const int k : chain) {
        const Node& nd = nodes[static_cast<std::size_t>(k)];
        result.motion.frames.insert(result.motion.frames.end(), nd.frames.begin(), nd.frames.end());
        result.waypoint_index.insert(result.waypoint_index.end(), nd.frames.size(), nd.waypoint);
    }
    if (o.lock_feet) {
        result.motion = lock_feet(body.skeleton(), result.motion);
    }
    if (on_frames) {
        emit(result.motion.frames, result.motion.frames.size());
    }
    result.final_distance = (result.motion.frames.back().root - result.waypoints.back()).head<2>().norm();
    result.reached = reached;
    if (!reached) {
        result.message = fmt::format("the search stopped after {} primitives {:.2f} m from the goal",
                                     result.primitives, result.final_distance);
    }
    result.seconds = std::chrono::duration<double>(Clock::now() - start_time).count();
    return result;
}

WalkResult Locomotion::walk(const geometry::SceneNavmeshes& navmeshes, const std::vector<Pose>& seed,
                            const Eigen::Vector2d& goal, const SearchOptions& o, std::uint64_t rng_seed,
                            const FrameSink& on_frames) const
{
    detail::check_seed(seed, "walk");
    if (!goal.allFinite()) {
        throw MotionError("walk: the goal has NaN or infinite coordinates");
    }
    geometry::PathQuery query(navmeshes.loose);
    geometry::PathOptions po;
    po.resample_spacing = o.waypoint_spacing;
    const geometry::PathResult path = query.find(seed.back().root.head<2>(), goal, po);
    if (!path.found()) {
        WalkResult r;
        r.message = path.message;
        r.motion.frames = seed;
        return r;
    }
    return follow(navmeshes.tight, seed, path.waypoints, o, rng_seed, on_frames);
}

} // namespace inhabit::motion
