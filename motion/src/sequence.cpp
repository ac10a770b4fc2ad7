#include <inhabit/motion/error.hpp>
#include <inhabit/motion/sequence.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "seed.hpp"

namespace inhabit::motion {

namespace fs = std::filesystem;

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kFps = 40.0;
} // namespace

std::string_view to_string(ActivityKind k)
{
    switch (k) {
    case ActivityKind::walk_to:
        return "walk_to";
    case ActivityKind::sit_on:
        return "sit_on";
    case ActivityKind::lie_on:
        return "lie_on";
    case ActivityKind::stand_up:
        return "stand_up";
    case ActivityKind::wait:
        return "wait";
    }
    return "unknown";
}

const ActivityObject* ActivityScene::find(std::string_view id) const
{
    for (const ActivityObject& o : objects) {
        if (o.id == id) {
            return &o;
        }
    }
    return nullptr;
}

ActivityModels ActivityModels::load(const fs::path& dir)
{
    ActivityModels m;
    const fs::path loco = dir / "primitives_locomotion.pt", loco_policy = dir / "policy_locomotion.pt";
    if (fs::exists(loco) && fs::exists(loco_policy)) {
        m.locomotion = std::make_shared<const Locomotion>(Locomotion::load(loco, loco_policy));
    }
    if (const fs::path poses = dir / "goal_poses.json"; fs::exists(poses)) {
        m.goal_poses = std::make_shared<const GoalPoses>(read_goal_poses(poses));
    }
    const fs::path inter = dir / "primitives_interaction.pt";
    if (fs::exists(inter)) {
        for (auto [slot, name] : {std::pair{&m.sit, "policy_sit.pt"}, {&m.lie, "policy_lie.pt"}}) {
            if (fs::exists(dir / name)) {
                *slot = std::make_shared<const InteractionPolicy>(InteractionPolicy::load(inter, dir / name));
            }
        }
    }
    return m;
}

std::optional<std::string> ActivityModels::unavailable(ActivityKind kind) const
{
    switch (kind) {
    case ActivityKind::wait:
        return std::nullopt;
    case ActivityKind::walk_to:
        if (!locomotion) {
            return std::string(
                "no locomotion model (models/primitives_locomotion.pt and models/policy_locomotion.pt)");
        }
        return std::nullopt;
    case ActivityKind::sit_on:
    case ActivityKind::lie_on: {
        const bool sitting = kind == ActivityKind::sit_on;
        if (!(sitting ? sit : lie)) {
            return fmt::format("no {} policy (models/primitives_interaction.pt and models/policy_{}.pt)",
                               sitting ? "sitting" : "lying", sitting ? "sit" : "lie");
        }
        if (!locomotion) {
            return std::string("no locomotion model to walk to the object (models/policy_locomotion.pt)");
        }
        return std::nullopt;
    }
    case ActivityKind::stand_up:
        if (!sit && !lie) {
            return std::string("no interaction policy (models/policy_sit.pt or models/policy_lie.pt)");
        }
        return std::nullopt;
    }
    return std::string("unknown activity");
}

std::optional<PlacedGoal> place_goal(const BodyModel& body, const ActivityObject& object,
                                     geometry::Action action, const GoalPoses* poses)
{
    if (object.sdf == nullptr || object.affordances == nullptr || !object.affordances->can(action)) {
        return std::nullopt;
    }
    GoalBodyOptions o;
    o.max_goals = 3;
    o.poses = poses;
    const std::vector<GoalBody> goals = goal_bodies(body, *object.affordances, *object.sdf, action, o);
    if (goals.empty()) {
        return std::nullopt;
    }
    PlacedGoal g;
    g.body = goals.front();
    g.approach = goal_approach(body, g.body, *object.sdf);
    return g;
}

Eigen::Vector2d approach_point(const BodyModel& body, const geometry::SceneNavmeshes& navmeshes,
                               const ActivityObject& object, double distance, const GoalPoses* poses)
{
    for (const geometry::Action a : {geometry::Action::sit, geometry::Action::lie}) {
        if (const auto g = place_goal(body, object, a, poses)) {
            return navmeshes.loose.closest_point(g->body.pose.root.head<2>() + distance * g->approach).point;
        }
    }
    return navmeshes.loose.closest_point(object.centre).point;
}

namespace {

// Where the body is between stages: standing, or in a goal body it can stand up from.
struct Posture {
    bool seated = false; // sitting or lying
    geometry::Action action = geometry::Action::sit;
    Eigen::Vector3d pelvis = Eigen::Vector3d::Zero();
    Eigen::Vector2d approach = Eigen::Vector2d::UnitY();
    const geometry::SdfGrid* sdf = nullptr;
};

class Runner {
public:
    Runner(const ActivityModels& m, const ActivityScene& s, const SequenceOptions& o, std::uint64_t seed,
           const SequenceSink& sink, SequenceResult& r)
        : models_(m), scene_(s), o_(o), seed_(seed), sink_(sink), result_(r)
    {
    }

    const BodyModel& body() const
    {
        return models_.locomotion
                   ? models_.locomotion->primitives().body()
                   : (models_.sit ? models_.sit->primitives().body() : models_.lie->primitives().body());
    }

    std::vector<Pose> seed() const
    {
        const auto& f = result_.motion.frames;
        return f.size() >= 2 ? std::vector<Pose>(f.end() - 2, f.end()) : std::vector<Pose>{f.back()};
    }

    void append(std::span<const Pose> frames, std::size_t activity, double progress)
    {
        const std::size_t first = result_.motion.frames.size();
        result_.motion.frames.insert(result_.motion.frames.end(), frames.begin(), frames.end());
        if (sink_ && !frames.empty()) {
            sink_(frames, first, activity, progress);
        }
    }

    std::size_t begin(ActivityKind kind, std::size_t activity, bool implied)
    {
        StageReport s;
        s.kind = kind;
        s.activity = activity;
        s.implied = implied;
        s.first_frame = result_.motion.frames.size();
        result_.stages.push_back(s);
        stage_start_ = Clock::now();
        return result_.stages.size() - 1;
    }

    void end(std::size_t index)
    {
        StageReport& s = result_.stages[index];
        s.frames = result_.motion.frames.size() - s.first_frame;
        s.seconds = std::chrono::duration<double>(Clock::now() - stage_start_).count();
        if (!s.reached && result_.message.empty()) {
            result_.message = fmt::format("activity {} ({}{}): {}", s.activity, to_string(s.kind),
                                          s.implied ? ", implied" : "", s.message);
        }
    }

    // Returns false when the walk did not get there (the sequence stops).
    bool walk(const Eigen::Vector2d& goal, std::size_t activity, bool implied)
    {
        if (posture_.seated) {
            stand_up(activity, true);
        }
        const std::size_t stage = begin(ActivityKind::walk_to, activity, implied);
        const std::vector<Pose> seed_poses = seed();
        const double total = std::max((seed_poses.back().root.head<2>() - goal).norm(), 1e-3);
        std::size_t streamed = 0;
        const auto on_frames = [&](std::span<const Pose> frames, std::size_t first) {
            for (std::size_t k = 0; k < frames.size(); ++k) {
                if (first + k >= seed_poses.size()) { // the seed frames are out already
                    const double left = (frames[k].root.head<2>() - goal).norm();
                    append({&frames[k], 1}, activity, 1.0 - left / total);
                    ++streamed;
                }
            }
        };
        const WalkResult w =
            models_.locomotion->walk(*scene_.navmeshes, seed_poses, goal, o_.walk, stage_seed(), on_frames);
        // Frames the search had not made final when it stopped still belong to the motion.
        for (std::size_t k = seed_poses.size() + streamed; k < w.motion.frames.size(); ++k) {
            append({&w.motion.frames[k], 1}, activity, 1.0);
        }
        StageReport& s = result_.stages[stage];
        s.reached = w.reached;
        s.message = w.message;
        s.goal_distance = w.final_distance;
        end(stage);
        return w.reached;
    }

    const InteractionPolicy& policy(geometry::Action a) const
    {
        const auto& p = a == geometry::Action::sit ? models_.sit : models_.lie;
        return p ? *p : *(models_.sit ? models_.sit : models_.lie);
    }

    void interact(const InteractionPolicy& policy, const InteractionGoal& goal,
                  const InteractionSearchOptions& so, double success, std::size_t stage, std::size_t activity)
    {
        const std::vector<Pose> seed_poses = seed();
        const InteractionResult r = policy.run(seed_poses, goal, so, stage_seed(), success);
        append({r.motion.frames.data() + seed_poses.size(), r.motion.frames.size() - seed_poses.size()},
               activity, 1.0);
        StageReport& s = result_.stages[stage];
        s.reached = r.reached;
        s.message = r.message;
        s.goal_distance = r.final_distance;
    }

    // A stand-up that ends short of its point is still upright enough to go on: it never stops
    // the sequence.
    void stand_up(std::size_t activity, bool implied)
    {
        const std::size_t stage = begin(ActivityKind::stand_up, activity, implied);
        if (posture_.seated) {
            const Eigen::Vector2d at = posture_.pelvis.head<2>() + o_.stand_distance * posture_.approach;
            const Eigen::Vector2d target =
                scene_.navmeshes != nullptr ? scene_.navmeshes->loose.closest_point(at).point : at;
            const InteractionGoal goal = standing_goal(body(), target, posture_.approach, posture_.sdf);
            interact(policy(posture_.action), goal, o_.stand, o_.stand_success_distance, stage, activity);
            posture_.seated = false;
        }
        end(stage);
    }

    bool settle(const Activity& a, std::size_t activity)
    {
        const geometry::Action action =
            a.kind == ActivityKind::sit_on ? geometry::Action::sit : geometry::Action::lie;
        const ActivityObject* object = scene_.find(a.object);
        const std::optional<PlacedGoal> g = place_goal(body(), *object, action, models_.goal_poses.get());
        if (!g) {
            throw MotionError(fmt::format("{}: '{}' cannot be {}", to_string(a.kind), a.object,
                                          action == geometry::Action::sit ? "sat on" : "lain on"));
        }
        if (posture_.seated) {
            stand_up(activity, true);
        }
        const Eigen::Vector2d front = g->body.pose.root.head<2>() + o_.approach_distance * g->approach;
        if ((result_.motion.frames.back().root.head<2>() - g->body.pose.root.head<2>()).norm() > o_.reach &&
            !walk(scene_.navmeshes->loose.closest_point(front).point, activity, true)) {
            return false;
        }
        const std::size_t stage = begin(a.kind, activity, false);
        interact(policy(action), interaction_goal(body(), g->body.pose, object->sdf), o_.settle,
                 o_.success_distance, stage, activity);
        end(stage);
        posture_ = {true, action, g->body.pose.root, g->approach, object->sdf};
        return true;
    }

    void wait(double seconds, std::size_t activity)
    {
        const std::size_t stage = begin(ActivityKind::wait, activity, false);
        const int n = std::max(1, static_cast<int>(std::lround(seconds * kFps)));
        const Pose hold = result_.motion.frames.back();
        for (int k = 0; k < n; ++k) {
            append({&hold, 1}, activity, static_cast<double>(k + 1) / n);
        }
        end(stage);
    }

private:
    std::uint64_t stage_seed() { return seed_ * 1000003ULL + stages_++; }

    const ActivityModels& models_;
    const ActivityScene& scene_;
    const SequenceOptions& o_;
    std::uint64_t seed_;
    const SequenceSink& sink_;
    SequenceResult& result_;
    Posture posture_;
    std::uint64_t stages_ = 0;
    Clock::time_point stage_start_;
};

} // namespace

SequenceResult run_sequence(const ActivityModels& models, const ActivityScene& scene,
                            const std::vector<Pose>& start, const std::vector<Activity>& activities,
                            const SequenceOptions& options, std::uint64_t seed, const SequenceSink& sink)
{
    detail::check_seed(start, "sequence");
    for (std::size_t i = 0; i < activities.size(); ++i) {
        const Activity& a = activities[i];
        if (const auto why = models.unavailable(a.kind)) {
            throw MotionError(fmt::format("activity {} ({}): {}", i, to_string(a.kind), *why));
        }
        const bool needs_object = a.kind == ActivityKind::sit_on || a.kind == ActivityKind::lie_on;
        if ((needs_object || !a.object.empty()) && scene.find(a.object) == nullptr) {
            throw MotionError(fmt::format("activity {} ({}): the scene has no object '{}'", i,
                                          to_string(a.kind), a.object));
        }
        if ((a.kind == ActivityKind::walk_to || needs_object) && scene.navmeshes == nullptr) {
            throw MotionError(
                fmt::format("activity {} ({}): the scene has no navmesh", i, to_string(a.kind)));
        }
        if (!a.point.allFinite() || !std::isfinite(a.seconds) || a.seconds < 0) {
            throw MotionError(
                fmt::format("activity {} ({}): NaN, infinite or negative values", i, to_string(a.kind)));
        }
    }
    const auto t0 = Clock::now();
    SequenceResult result;
    result.motion.fps = kFps;
    result.motion.frames = start;
    if (sink) {
        sink(result.motion.frames, 0, 0, 0.0);
    }
    Runner run(models, scene, options, seed, sink, result);
    bool going = true;
    for (std::size_t i = 0; i < activities.size() && going; ++i) {
        const Activity& a = activities[i];
        switch (a.kind) {
        case ActivityKind::walk_to: {
            const Eigen::Vector2d goal =
                a.object.empty() ? a.point
                                 : approach_point(run.body(), *scene.navmeshes, *scene.find(a.object),
                                                  options.approach_distance, models.goal_poses.get());
            going = run.walk(goal, i, false);
            break;
        }
        case ActivityKind::sit_on:
        case ActivityKind::lie_on:
            going = run.settle(a, i);
            break;
        case ActivityKind::stand_up:
            run.stand_up(i, false);
            break;
        case ActivityKind::wait:
            run.wait(a.seconds, i);
            break;
        }
    }
    result.complete = std::all_of(result.stages.begin(), result.stages.end(),
                                  [](const StageReport& s) { return s.reached; });
    result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return result;
}

} // namespace inhabit::motion
