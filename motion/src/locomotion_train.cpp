// PPO training of the locomotion policy (reference §2.3-2.4, §5.3) and its training scenes.
#include <inhabit/geometry/path.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

#include "locomotion_step.hpp"
#include "ppo_rollout.hpp"

namespace inhabit::motion {

namespace detail {

// A uniformly distributed point on the navmesh (triangles drawn by area).
Eigen::Vector2d random_point(const geometry::Navmesh& nav, const std::vector<double>& cumulative_area,
                             std::mt19937_64& rng)
{
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double pick = u(rng) * cumulative_area.back();
    const auto t = static_cast<std::size_t>(
        std::lower_bound(cumulative_area.begin(), cumulative_area.end(), pick) - cumulative_area.begin());
    const auto& tri = nav.triangles()[std::min(t, nav.triangles().size() - 1)];
    double a = u(rng), b = u(rng);
    if (a + b > 1.0) {
        a = 1.0 - a;
        b = 1.0 - b;
    }
    const auto& v = nav.vertices();
    return v[static_cast<std::size_t>(tri[0])] +
           a * (v[static_cast<std::size_t>(tri[1])] - v[static_cast<std::size_t>(tri[0])]) +
           b * (v[static_cast<std::size_t>(tri[2])] - v[static_cast<std::size_t>(tri[0])]);
}

std::vector<double> cumulative_areas(const geometry::Navmesh& nav)
{
    std::vector<double> c;
    double sum = 0.0;
    for (const auto& t : nav.triangles()) {
        const auto& v = nav.vertices();
        const Eigen::Vector2d e1 = v[static_cast<std::size_t>(t[1])] - v[static_cast<std::size_t>(t[0])];
        const Eigen::Vector2d e2 = v[static_cast<std::size_t>(t[2])] - v[static_cast<std::size_t>(t[0])];
        sum += 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
        c.push_back(sum);
    }
    return c;
}

Pose place_pose(const BodyModel& body, const Pose& pose, const Eigen::Vector2d& at, double yaw)
{
    const BodyFrame from = BodyFrame::from_joints(body.joints(pose));
    BodyFrame to;
    to.rotation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    to.origin = Eigen::Vector3d(at.x(), at.y(), from.origin.z());
    return to.to_world(from.to_local(pose));
}

} // namespace detail

std::vector<TrainingScene> make_training_scenes(const SceneSetOptions& o)
{
    std::vector<TrainingScene> out;
    for (int i = 0; i < o.scenes; ++i) {
        const std::uint64_t seed = o.first_seed + static_cast<std::uint64_t>(i);
        TrainingScene ts;
        ts.navmeshes = geometry::build_scene_navmeshes(geometry::generate_room(seed, o.room), o.loose_radius,
                                                       o.tight_radius);
        if (ts.navmeshes.loose.empty() || ts.navmeshes.tight.empty()) {
            continue;
        }
        std::mt19937_64 rng(seed * 7919u + 17u);
        const std::vector<double> area = detail::cumulative_areas(ts.navmeshes.loose);
        geometry::PathQuery query(ts.navmeshes.loose);
        geometry::PathOptions po;
        po.resample_spacing = o.waypoint_spacing;
        for (int p = 0; p < o.paths_per_scene; ++p) {
            const Eigen::Vector2d a = detail::random_point(ts.navmeshes.loose, area, rng);
            const Eigen::Vector2d b = detail::random_point(ts.navmeshes.loose, area, rng);
            const geometry::PathResult path = query.find(a, b, po);
            if (!path.found()) {
                continue;
            }
            for (std::size_t k = 0; k + 1 < path.waypoints.size(); ++k) {
                if ((path.waypoints[k + 1] - path.waypoints[k]).norm() > 0.2) {
                    ts.legs.emplace_back(path.waypoints[k], path.waypoints[k + 1]);
                }
            }
        }
        if (!ts.legs.empty()) {
            out.push_back(std::move(ts));
        }
    }
    return out;
}

namespace {

struct Episode {
    const TrainingScene* scene = nullptr;
    std::vector<Pose> seed;
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    bool done = false; // terminated at the target (no bootstrap)
    bool reached = false;
    std::vector<std::size_t> samples;
    double min_distance = std::numeric_limits<double>::max();
    double reward = 0;
};

} // namespace

LocomotionTrainReport train_locomotion(GaussianPolicy& policy, const PrimitiveModel& primitives,
                                       const std::vector<TrainingScene>& scenes,
                                       const LocomotionTrainOptions& o,
                                       const std::function<void(const LocomotionIteration&)>& progress)
{
    if (scenes.empty()) {
        throw MotionError(
            "locomotion training: no training scenes (every generated room lacked a walkable path)");
    }
    if (o.agents < 1 || o.max_steps < 1 || o.iterations < 0) {
        throw MotionError("locomotion training: agents, steps and iterations must be positive");
    }
    const PolicyConfig config = policy.config();
    if (config.state_dim != kLocomotionBodyFeatures || config.action_dim != primitives.latent_dim()) {
        throw MotionError(
            "locomotion training: the policy does not fit the locomotion state or the primitive model");
    }
    PrimitiveModel::set_threads(o.threads);
    const BodyModel& body = primitives.body();
    LocomotionRewardWeights weights = o.weights;
    weights.foot_height = resting_foot_height(body);
    const bool with_map = config.map_dim > 0;
    const double weight_sum = weights.floor + weights.skate + weights.prior +
                              (with_map ? weights.penetration : 0.0) + weights.distance + weights.facing +
                              weights.success;
    const float learn_scale =
        o.scale_rewards && weight_sum > 0.0 ? static_cast<float>(1.0 / weight_sum) : 1.0f;

    LocomotionTrainReport report;
    const detail::TrainingCheckpoint checkpoint(o.checkpoint, "locomotion");
    report.first_iteration = checkpoint.resume(policy, o.resume);
    PpoTrainer trainer(policy, o.ppo);
    checkpoint.resume(trainer, report.first_iteration);

    std::vector<const std::vector<Pose>*> seeds;
    std::vector<Eigen::Vector3d> targets;
    std::vector<const geometry::Navmesh*> navs;
    detail::StepBatch batch;
    PolicyOutput act;
    RowMatrixf noise;
    detail::TrainingClock clock;
    for (int it = report.first_iteration; it <= o.iterations; ++it) {
        clock.iteration_started();
        std::mt19937_64 rng(o.seed * 1000003u + static_cast<std::uint64_t>(it));
        std::uniform_real_distribution<double> u(0.0, 1.0);
        std::normal_distribution<float> normal(0.0f, 1.0f);

        std::vector<Episode> episodes(static_cast<std::size_t>(o.agents));
        for (Episode& e : episodes) {
            e.scene = &scenes[static_cast<std::size_t>(u(rng) * static_cast<double>(scenes.size())) %
                              scenes.size()];
            const auto& leg =
                e.scene->legs[static_cast<std::size_t>(u(rng) * static_cast<double>(e.scene->legs.size())) %
                              e.scene->legs.size()];
            const double yaw = (2.0 * u(rng) - 1.0) * std::numbers::pi; // fully random heading (reference)
            Pose p;
            if (o.start_poses.empty() || u(rng) < o.standing_probability) {
                p = standing_pose(body.skeleton(), leg.first.x(), leg.first.y(), yaw);
            } else {
                const auto k = static_cast<std::size_t>(u(rng) * static_cast<double>(o.start_poses.size())) %
                               o.start_poses.size();
                p = detail::place_pose(body, o.start_poses[k], leg.first, yaw);
            }
            e.seed = {p};
            e.target = Eigen::Vector3d(leg.second.x(), leg.second.y(), p.root.z());
        }

        detail::RolloutSamples s;
        LocomotionRewards terms;
        const int input = policy.input_dim();
        std::size_t primitives_done = 0;
        // The episodes still running, with their seeds, targets and navmeshes for the next step.
        auto running = [&] {
            seeds.clear();
            targets.clear();
            navs.clear();
            std::vector<std::size_t> ids;
            for (std::size_t k = 0; k < episodes.size(); ++k) {
                if (!episodes[k].done) {
                    ids.push_back(k);
                    seeds.push_back(&episodes[k].seed);
                    targets.push_back(episodes[k].target);
                    navs.push_back(&episodes[k].scene->navmeshes.tight);
                }
            }
            return ids;
        };
        for (int step = 0; step < o.max_steps; ++step) {
            const std::vector<std::size_t> active = running();
            if (active.empty()) {
                break;
            }
            batch.prepare(body, seeds, targets, navs, with_map);
            const auto n = static_cast<Eigen::Index>(active.size());
            noise.resize(n, config.action_dim);
            for (Eigen::Index i = 0; i < noise.size(); ++i) {
                noise.data()[i] = normal(rng);
            }
            policy.act(batch.states, noise, act);
            batch.decode(primitives, act.action);
            for (Eigen::Index b = 0; b < n; ++b) {
                Episode& e = episodes[active[static_cast<std::size_t>(b)]];
                detail::Expansion x = batch.expansion(body, b);
                const std::span<const float> map(batch.maps.row(b).data(),
                                                 with_map ? geometry::kWalkMapCells : 0);
                const std::span<const float> z(act.action.row(b).data(),
                                               static_cast<std::size_t>(config.action_dim));
                const LocomotionRewards r = locomotion_rewards(
                    x.geometry, batch.local_targets[static_cast<std::size_t>(b)], map, z, weights);
                e.samples.push_back(s.add(batch.states, act, b, static_cast<float>(r.total)));
                e.reward += r.total;
                for (auto [sum, v] : {std::pair{&terms.floor, r.floor},
                                      {&terms.skate, r.skate},
                                      {&terms.prior, r.prior},
                                      {&terms.penetration, r.penetration},
                                      {&terms.distance, r.distance},
                                      {&terms.facing, r.facing},
                                      {&terms.success, r.success},
                                      {&terms.min_distance, r.min_distance}}) {
                    *sum += v;
                }
                e.min_distance = std::min(e.min_distance, r.min_distance);
                e.seed.assign(x.world.end() - 2, x.world.end());
                e.reached = e.reached || r.success > 0.5;
                e.done = o.stop_at_target && e.reached;
                ++primitives_done;
            }
        }

        // With bootstrap_truncated, episodes cut off by the step limit get the value of where they stopped.
        std::vector<float> bootstrap(episodes.size(), 0.0f);
        if (o.bootstrap_truncated) {
            const std::vector<std::size_t> open = running();
            if (!open.empty()) {
                batch.prepare(body, seeds, targets, navs, with_map);
                policy.act(batch.states, RowMatrixf(), act);
                for (std::size_t i = 0; i < open.size(); ++i) {
                    bootstrap[open[i]] = act.value[static_cast<Eigen::Index>(i)];
                }
            }
        }

        std::vector<std::vector<std::size_t>> episode_samples;
        LocomotionIteration rep;
        for (const Episode& e : episodes) {
            episode_samples.push_back(e.samples);
            rep.mean_return += e.reward / static_cast<double>(episodes.size());
            rep.success_rate += (e.reached ? 1.0 : 0.0) / static_cast<double>(episodes.size());
            rep.mean_min_distance += e.min_distance / static_cast<double>(episodes.size());
        }
        const PpoBatch pb =
            detail::ppo_batch(s, input, config.action_dim, episode_samples, bootstrap, learn_scale,
                              static_cast<float>(o.gamma), static_cast<float>(o.lambda));
        rep.ppo = trainer.update(pb, o.seed * 31u + static_cast<std::uint64_t>(it));

        rep.iteration = it;
        rep.iterations = o.iterations;
        rep.mean_steps = static_cast<double>(primitives_done) / static_cast<double>(episodes.size());
        for (double* v : {&terms.floor, &terms.skate, &terms.prior, &terms.penetration, &terms.distance,
                          &terms.facing, &terms.success, &terms.min_distance}) {
            *v /= static_cast<double>(std::max<std::size_t>(primitives_done, 1));
        }
        rep.terms = terms;
        rep.mean_reward = s.mean_reward();
        rep.steps_per_second = clock.steps_per_second(primitives_done);
        rep.eta_seconds = clock.eta(it, report.first_iteration, o.iterations);
        report.iterations.push_back(rep);
        if (progress) {
            progress(rep);
        }
        checkpoint.save_if_due(policy, trainer, it, o.save_every, o.iterations);
    }
    report.seconds = clock.seconds();
    return report;
}

} // namespace inhabit::motion
