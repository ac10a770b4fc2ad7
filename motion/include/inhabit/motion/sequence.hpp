#pragma once
// Activity sequences (reference §7.2): walk_to, sit_on, lie_on, stand_up and wait chained into one
// continuous motion, each stage seeded with the last two frames of the one before. A stage that
// needs the body elsewhere or upright first gets it: sitting down on an object out of reach walks
// to the place in front of the goal body first, walking from a seat stands up first.
#include <inhabit/geometry/affordance.hpp>
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/motion/interaction.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace inhabit::motion {

/// An object a sequence can name: its SDF and affordances (both may be missing for objects that
/// are only walked to) and the centre of its footprint.
struct ActivityObject {
    std::string id;
    const geometry::SdfGrid* sdf = nullptr;
    const geometry::Affordances* affordances = nullptr;
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
};

struct ActivityScene {
    const geometry::SceneNavmeshes* navmeshes = nullptr;
    std::vector<ActivityObject> objects;
    const ActivityObject* find(std::string_view id) const;
};

enum class ActivityKind { walk_to, sit_on, lie_on, stand_up, wait };
std::string_view to_string(ActivityKind k);

struct Activity {
    ActivityKind kind = ActivityKind::wait;
    Eigen::Vector2d point = Eigen::Vector2d::Zero(); ///< walk_to without an object
    std::string object;                              ///< walk_to (optional), sit_on, lie_on
    double seconds = 0;                              ///< wait

    static Activity walk_to(const Eigen::Vector2d& p) { return {ActivityKind::walk_to, p, {}, 0}; }
    static Activity walk_to(std::string id) { return {ActivityKind::walk_to, {}, std::move(id), 0}; }
    static Activity sit_on(std::string id) { return {ActivityKind::sit_on, {}, std::move(id), 0}; }
    static Activity lie_on(std::string id) { return {ActivityKind::lie_on, {}, std::move(id), 0}; }
    static Activity stand_up() { return {ActivityKind::stand_up, {}, {}, 0}; }
    static Activity wait(double s) { return {ActivityKind::wait, {}, {}, s}; }
};

/// The trained models a sequence uses; any may be missing (its activities are then unavailable).
struct ActivityModels {
    std::shared_ptr<const Locomotion> locomotion;
    std::shared_ptr<const InteractionPolicy> sit, lie;
    std::shared_ptr<const GoalPoses> goal_poses; ///< the goal bodies' poses (null: built poses)
    /// primitives_locomotion.pt + policy_locomotion.pt, primitives_interaction.pt + policy_sit.pt
    /// / policy_lie.pt, goal_poses.json from `dir`; missing files leave the model out, damaged ones throw.
    static ActivityModels load(const std::filesystem::path& dir);
    /// Why `kind` cannot be done with these models, or nothing.
    std::optional<std::string> unavailable(ActivityKind kind) const;
};

struct SequenceOptions {
    SearchOptions walk;
    InteractionSearchOptions settle = InteractionSearchOptions::settle();
    InteractionSearchOptions stand = InteractionSearchOptions::stand_up();
    double approach_distance = 0.7; ///< [m] walk targets this far in front of the goal body's pelvis
    double reach = 1.2;             ///< [m] farther than this from the goal pelvis: walk there first
    double stand_distance = 0.6;    ///< [m] stand up to a point this far in front of the seat
    double success_distance = kInteractionSuccessDistance; ///< [m] of a reached sit / lie
    double stand_success_distance = 0.25; ///< [m] the same for a stand-up (a standing goal body)
};

/// What one stage did. Implied stages (a stand-up before walking, a walk before sitting) carry
/// the index of the activity that needed them.
struct StageReport {
    ActivityKind kind = ActivityKind::wait;
    std::size_t activity = 0;
    bool implied = false;
    bool reached = true;
    std::string message; ///< why not reached
    std::size_t first_frame = 0, frames = 0;
    double goal_distance = 0; ///< [m] walk: pelvis to goal (xy); interaction: mean marker distance
    double seconds = 0;       ///< compute
};

struct SequenceResult {
    Motion motion; ///< world, 40 fps, the start pose first
    std::vector<StageReport> stages;
    bool complete = false; ///< every stage reached its goal
    std::string message;   ///< the first stage that did not, for a user
    double seconds = 0;
};

/// New frames as they become final, in order (`motion.frames` from `first` on), with the activity
/// they belong to and its progress 0 … 1. May throw to stop the sequence.
using SequenceSink = std::function<void(std::span<const Pose> frames, std::size_t first, std::size_t activity,
                                        double progress)>;

/// Runs the activities from `start` (1 or 2 world poses). Throws MotionError for bad input
/// (unknown objects, unavailable activities, NaNs); a goal that cannot be reached ends the sequence
/// early with complete = false and the reason.
SequenceResult run_sequence(const ActivityModels& models, const ActivityScene& scene,
                            const std::vector<Pose>& start, const std::vector<Activity>& activities,
                            const SequenceOptions& options, std::uint64_t seed,
                            const SequenceSink& sink = {});

/// The goal body a sequence sits or lies down into on an object (the best ranked), with the
/// direction a body approaches it from; nothing when the object does not afford the action.
struct PlacedGoal {
    GoalBody body;
    Eigen::Vector2d approach = Eigen::Vector2d::UnitY();
};
std::optional<PlacedGoal> place_goal(const BodyModel& body, const ActivityObject& object,
                                     geometry::Action action, const GoalPoses* poses = nullptr);

/// Where a body walking to the object stops: `distance` in front of its best goal body (sitting
/// if it can be sat on, else lying), on the loose navmesh; else the walkable point nearest its centre.
Eigen::Vector2d approach_point(const BodyModel& body, const geometry::SceneNavmeshes& navmeshes,
                               const ActivityObject& object, double distance = 0.7,
                               const GoalPoses* poses = nullptr);

} // namespace inhabit::motion
