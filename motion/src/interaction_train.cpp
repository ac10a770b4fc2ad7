// PPO training of the interaction policies (reference §2.3-2.4, §3.3) and the objects they train on.
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/interaction.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>

#include "locomotion_step.hpp"
#include "ppo_rollout.hpp"

namespace inhabit::motion {

namespace {
constexpr double kSuccessDistance = 0.15; // [m] mean marker–goal-marker distance that counts as done

} // namespace

InteractionObject interaction_object(const BodyModel& body, const geometry::TriangleMesh& mesh,
                                     geometry::Action action, std::string name, int sdf_resolution, int goals,
                                     const GoalPoses* poses)
{
    InteractionObject obj;
    obj.name = std::move(name);
    const geometry::Affordances aff = geometry::find_affordances(mesh);
    if (!aff.can(action)) {
        return obj;
    }
    geometry::SdfOptions so;
    so.resolution = sdf_resolution;
    obj.sdf = geometry::build_sdf(mesh, so, obj.name);
    GoalBodyOptions go;
    go.max_goals = goals;
    go.poses = poses;
    for (GoalBody& g : goal_bodies(body, aff, obj.sdf, action, go)) {
        if (g.score <= 0.0) {
            continue; // it did not fit cleanly
        }
        obj.approach.push_back(goal_approach(body, g, obj.sdf));
        obj.goals.push_back(std::move(g));
    }
    return obj;
}

std::vector<InteractionObject> make_interaction_objects(const BodyModel& body,
                                                        const InteractionObjectOptions& o)
{
    using geometry::FurnitureType;
    const std::vector<FurnitureType> kinds =
        o.action == geometry::Action::sit
            ? std::vector<FurnitureType>{FurnitureType::chair, FurnitureType::stool,  FurnitureType::armchair,
                                         FurnitureType::sofa,  FurnitureType::l_sofa, FurnitureType::bed}
            : std::vector<FurnitureType>{FurnitureType::sofa, FurnitureType::l_sofa, FurnitureType::bed};
    std::vector<InteractionObject> out;
    for (int i = 0; i < o.objects; ++i) {
        const FurnitureType kind = kinds[static_cast<std::size_t>(i) % kinds.size()];
        const std::uint64_t seed = o.first_seed + static_cast<std::uint64_t>(i);
        const geometry::FurnitureModel m = geometry::make_furniture(kind, seed);
        InteractionObject obj =
            interaction_object(body, m.mesh, o.action, fmt::format("{} {}", geometry::to_string(kind), seed),
                               o.sdf_resolution, o.goals_per_object, o.poses);
        if (!obj.goals.empty()) {
            out.push_back(std::move(obj));
        }
    }
    return out;
}

namespace {

struct Episode {
    const InteractionObject* object = nullptr;
    InteractionGoal goal;
    std::vector<Pose> seed;
    bool reverse = false;
    std::vector<std::size_t> samples;
    double reward = 0;
    double final_distance = 0;
};

} // namespace

InteractionTrainReport train_interaction(GaussianPolicy& policy, const PrimitiveModel& primitives,
                                         const std::vector<InteractionObject>& objects,
                                         const InteractionTrainOptions& o,
                                         const std::function<void(const InteractionIteration&)>& progress)
{
    if (objects.empty()) {
        throw MotionError("interaction training: no objects with goal bodies to train on");
    }
    if (o.agents < 1 || o.max_steps < 1 || o.iterations < 0) {
        throw MotionError("interaction training: agents, steps and iterations must be positive");
    }
    const PolicyConfig config = policy.config();
    if (config.state_dim != kInteractionBodyFeatures || config.map_dim != 0 ||
        config.action_dim != primitives.latent_dim()) {
        throw MotionError(
            "interaction training: the policy does not fit the interaction state or the primitive model");
    }
    PrimitiveModel::set_threads(o.threads);
    const BodyModel& body = primitives.body();
    InteractionRewardWeights weights = o.weights.value_or(InteractionRewardWeights::training(o.action));
    weights.foot_height = resting_foot_height(body);
    const double weight_sum = weights.contact_feet + weights.target + weights.penetration;
    const float learn_scale =
        o.scale_rewards && weight_sum > 0.0 ? static_cast<float>(1.0 / weight_sum) : 1.0f;

    InteractionTrainReport report;
    const detail::TrainingCheckpoint checkpoint(o.checkpoint, "interaction");
    report.first_iteration = checkpoint.resume(policy, o.resume);
    PpoTrainer trainer(policy, o.ppo);
    checkpoint.resume(trainer, report.first_iteration);

    detail::StepBatch batch;
    PolicyOutput act;
    RowMatrixf noise;
    detail::TrainingClock clock;
    for (int it = report.first_iteration; it <= o.iterations; ++it) {
        clock.iteration_started();
        std::mt19937_64 rng(o.seed * 1000003u + static_cast<std::uint64_t>(it));
        std::uniform_real_distribution<double> u(0.0, 1.0);
        std::normal_distribution<float> normal(0.0f, 1.0f);
        auto pick = [&](std::size_t n) {
            return static_cast<std::size_t>(u(rng) * static_cast<double>(n)) % n;
        };

        std::vector<Episode> episodes(static_cast<std::size_t>(o.agents));
        for (Episode& e : episodes) {
            e.object = &objects[pick(objects.size())];
            const std::size_t g = pick(e.object->goals.size());
            const GoalBody& goal = e.object->goals[g];
            const Eigen::Vector2d approach = e.object->approach[g];
            e.reverse = u(rng) < o.reverse_probability;
            const bool near = !e.reverse && u(rng) < o.near_probability;
            const Eigen::Vector2d at =
                detail::interaction_start(body, goal, approach, e.object->sdf, near ? o.near : o.start, rng);
            if (e.reverse) {
                // Stand up: from the goal body to a standing body where a forward episode starts.
                e.seed = {goal.pose};
                e.goal = standing_goal(body, at, approach, &e.object->sdf);
            } else {
                // Near: the back to the goal body; else any heading.
                const double yaw =
                    near ? std::atan2(-approach.x(), approach.y()) + (2.0 * u(rng) - 1.0) * o.near.max_angle
                         : (2.0 * u(rng) - 1.0) * std::numbers::pi;
                Pose p;
                if (o.start_poses.empty() || u(rng) < o.standing_probability) {
                    p = standing_pose(body.skeleton(), at.x(), at.y(), yaw);
                } else {
                    p = detail::place_pose(body, o.start_poses[pick(o.start_poses.size())], at, yaw);
                }
                e.seed = {p};
                e.goal = interaction_goal(body, goal.pose, &e.object->sdf);
            }
        }

        detail::RolloutSamples s;
        InteractionRewards terms;
        std::size_t primitives_done = 0;
        for (int step = 0; step < o.max_steps; ++step) {
            // Batches need seeds of one length: the first step has 1-frame seeds, the rest 2.
            std::vector<const std::vector<Pose>*> seeds;
            std::vector<const InteractionGoal*> goals;
            for (const Episode& e : episodes) {
                seeds.push_back(&e.seed);
                goals.push_back(&e.goal);
            }
            batch.prepare_interaction(body, seeds, goals);
            const auto n = static_cast<Eigen::Index>(episodes.size());
            noise.resize(n, config.action_dim);
            for (Eigen::Index i = 0; i < noise.size(); ++i) {
                noise.data()[i] = normal(rng);
            }
            policy.act(batch.states, noise, act);
            batch.decode(primitives, act.action);
            for (Eigen::Index b = 0; b < n; ++b) {
                Episode& e = episodes[static_cast<std::size_t>(b)];
                detail::Expansion x = batch.expansion(body, b);
                std::vector<Pose> all = e.seed;
                all.insert(all.end(), x.world.begin(), x.world.end());
                const detail::VertexPenetration pen =
                    detail::vertex_penetration(body, SceneSdf(e.goal.sdf), all, o.vertex_stride);
                const InteractionRewards r = interaction_rewards(
                    x.geometry, {batch.local_goals.row(b).data(), static_cast<std::size_t>(3 * kNumMarkers)},
                    pen.negative_sum, pen.vertices, weights);
                e.samples.push_back(s.add(batch.states, act, b, static_cast<float>(r.total)));
                e.reward += r.total;
                for (auto [sum, v] : {std::pair{&terms.floor, r.floor},
                                      {&terms.skate, r.skate},
                                      {&terms.contact_feet, r.contact_feet},
                                      {&terms.target, r.target},
                                      {&terms.penetration, r.penetration},
                                      {&terms.distance, r.distance}}) {
                    *sum += v;
                }
                e.seed.assign(x.world.end() - 2, x.world.end());
                ++primitives_done;
            }
        }

        std::vector<std::vector<std::size_t>> episode_samples;
        InteractionIteration rep;
        int reverse = 0;
        for (Episode& e : episodes) {
            episode_samples.push_back(e.samples);
            e.final_distance = goal_marker_distance(body, e.seed.back(), e.goal.markers);
            const double ok = e.final_distance < kSuccessDistance ? 1.0 : 0.0;
            rep.mean_return += e.reward / static_cast<double>(episodes.size());
            rep.mean_final_distance += e.final_distance / static_cast<double>(episodes.size());
            rep.success_rate += ok / static_cast<double>(episodes.size());
            if (e.reverse) {
                rep.reverse_success += ok;
                ++reverse;
            }
        }
        rep.reverse_success /= std::max(reverse, 1);
        const PpoBatch pb = detail::ppo_batch(s, policy.input_dim(), config.action_dim, episode_samples,
                                              std::vector<float>(episodes.size(), 0.0f), learn_scale,
                                              static_cast<float>(o.gamma), static_cast<float>(o.lambda));
        rep.ppo = trainer.update(pb, o.seed * 31u + static_cast<std::uint64_t>(it));
        rep.iteration = it;
        rep.iterations = o.iterations;
        for (double* v : {&terms.floor, &terms.skate, &terms.contact_feet, &terms.target, &terms.penetration,
                          &terms.distance}) {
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
