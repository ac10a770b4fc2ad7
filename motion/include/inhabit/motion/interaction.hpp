#pragma once
// The interaction policies' state and rewards (reference §2.1, §3.3): a body approaching a goal
// body (sit, lie) or standing up from one, with the object's SDF plus the floor slab telling it
// where the surfaces are. The policies, their training and the tree search build on these.
#include <inhabit/geometry/affordance.hpp>
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/goal_body.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace inhabit::motion {

/// Per seed frame: markers (201) ‖ marker → goal-marker distance, clipped to 0.5 (67) ‖ unit
/// direction to the goal marker (201) ‖ SDF at the marker, clipped to [−0.5, 0.5] (67) ‖ unit SDF
/// gradient (201; 0 where the SDF was clipped at +0.5).
inline constexpr int kInteractionFeatures = kNumMarkers * 11; // 737

/// The object's SDF with the floor as a slab below z = 0 (so feet through the floor count as
/// penetration), in world coordinates.
class SceneSdf {
public:
    explicit SceneSdf(const geometry::SdfGrid* object) : object_(object) {}
    /// Values and unit gradients at world points.
    void sample(const Eigen::Ref<const Eigen::Matrix3Xf>& points, Eigen::Ref<Eigen::VectorXf> values,
                Eigen::Ref<Eigen::Matrix3Xf> gradients) const;
    /// Σ min(SDF, 0) over the points (≤ 0) [m].
    double negative_sum(const Eigen::Ref<const Eigen::Matrix3Xf>& points) const;

private:
    const geometry::SdfGrid* object_;
};

/// One seed frame's state. Everything in the seed's canonical frame: `markers` and `goal` 201
/// values each, `sdf` 67 values, `gradient` 201 values (world gradients rotated into the frame).
void interaction_state(std::span<const float> markers, std::span<const float> goal,
                       std::span<const float> sdf, std::span<const float> gradient, std::span<float> out);

struct InteractionRewardWeights {
    double contact_feet = 2, target = 1, penetration = 1;
    double foot_height = 0.02; ///< [m] the lowest foot marker's height standing
    /// Training weights (reference §3.3).
    static InteractionRewardWeights sit() { return {2, 1, 1, 0.02}; }
    static InteractionRewardWeights lie() { return {0, 1, 0.2, 0.02}; }
    static InteractionRewardWeights training(geometry::Action a)
    {
        return a == geometry::Action::sit ? sit() : lie();
    }
    /// Test-time scoring (reference §3.4: every weight 1 for sitting, lying and standing up).
    static InteractionRewardWeights search() { return {1, 1, 1, 0.02}; }
};

struct InteractionRewards {
    double floor = 0, skate = 0, contact_feet = 0, target = 0, penetration = 0, total = 0;
    double distance = 0; ///< [m] min over frames of the mean marker–goal-marker distance
};

/// Reference §3.3 on one primitive: `p` in the canonical frame (markers T × 201, origin height for
/// the floor), `goal` the goal body's 67 markers in that frame, `negative_sdf_sum` Σ min(SDF, 0) over
/// the body's vertices and the primitive's frames (SceneSdf::negative_sum), `vertices` how many
/// vertices the body has: the sum is scaled to SMPL-X's 10,475 so the reference's constants apply.
InteractionRewards interaction_rewards(const PrimitiveGeometry& p, std::span<const float> goal,
                                       double negative_sdf_sum, std::size_t vertices,
                                       const InteractionRewardWeights& w);

/// [m] the mean marker–goal-marker distance under which a sit or lie counts as reached. A body
/// seated well (pelvis within 5 cm of the goal pelvis) measured 0.11-0.17 m: the goal body takes
/// one mocap seated pose, the primitives sit in poses of their own.
inline constexpr double kInteractionSuccessDistance = 0.2;

/// Policy state: two seed frames of kInteractionFeatures (a 1-frame seed is repeated).
inline constexpr int kInteractionBodyFeatures = 2 * kInteractionFeatures;

/// What an interaction stage moves toward: a goal body (seated, lying, or standing for stand-up)
/// and the SDF of the object it interacts with (null: only the floor).
struct InteractionGoal {
    Pose pose;
    Markers markers; ///< the goal body's, world
    const geometry::SdfGrid* sdf = nullptr;
};
InteractionGoal interaction_goal(const BodyModel& body, const Pose& pose, const geometry::SdfGrid* sdf);

/// Where to stand up to: a standing body at `at` (xy) facing `facing` (xy), as the reference's
/// stand-up target (a point in front of the seat).
InteractionGoal standing_goal(const BodyModel& body, const Eigen::Vector2d& at, const Eigen::Vector2d& facing,
                              const geometry::SdfGrid* sdf);

/// The policy configuration of an interaction ("interaction-sit", "interaction-lie").
PolicyConfig interaction_policy_config(geometry::Action action, int latent_dim, int hidden = 256);

// ---------------------------------------------------------------------------------------------
// Test time: tree search toward the goal body (reference §4, sit/lie/stand-up rows)

struct InteractionSearchOptions {
    int root_samples = 32; ///< latents tried for the first primitive (the reference's 128)
    int children = 4;      ///< latents tried per kept node at later levels
    int keep = 4;          ///< best nodes kept per level
    int max_depth = 30;    ///< primitives
    /// [m] stop once the best node's mean marker–goal-marker distance is below this; < 0: never
    /// (use all max_depth primitives and end at the best leaf, as the reference sits and lies).
    double stop_distance = 0.1;
    bool use_policy_mean = false;
    bool lock_feet = true;
    InteractionRewardWeights weights = InteractionRewardWeights::search();
    /// Sit / lie down: up to 30 primitives (7.5 s), done within 0.1 m. The reference searches 15
    /// and never stops early; our primitives lower the pelvis more slowly (measured on a chair from
    /// 0.3 and 0.8 m: after 15 primitives the pelvis was still 0.2 m above the seat, after 30 it sat
    /// within 0.1 m of the goal body).
    static InteractionSearchOptions settle() { return {}; }
    /// Stand up: up to 20 primitives, done within 0.2 m (the reference: 10 and 0.2-0.3 m; ours need
    /// longer for the same reason as sitting down).
    static InteractionSearchOptions stand_up()
    {
        InteractionSearchOptions o;
        o.max_depth = 20;
        o.stop_distance = 0.2;
        return o;
    }
};

struct InteractionResult {
    bool reached = false;      ///< ended within `success_distance` of the goal body
    std::string message;       ///< why not, for a user
    Motion motion;             ///< world, 40 fps, starts with the seed
    double final_distance = 0; ///< [m] mean marker–goal-marker distance, last frame
    double min_distance = 0;   ///< [m] the same, minimum over the motion
    int primitives = 0;
    double seconds = 0; ///< compute time
};

/// A trained interaction policy with its primitive model: sits or lies down onto a goal body and
/// stands up from one (the same policy, trained both ways).
class InteractionPolicy {
public:
    InteractionPolicy(PrimitiveModel primitives, GaussianPolicy policy);
    /// Throws MotionError when a file is missing or the two do not fit together.
    static InteractionPolicy load(const std::filesystem::path& primitives,
                                  const std::filesystem::path& policy);
    const PrimitiveModel& primitives() const { return primitives_; }
    const GaussianPolicy& policy() const { return policy_; }

    /// Moves from `seed` (1 or 2 world poses) toward `goal`. `success_distance` [m]: the final mean
    /// marker distance that counts as reached.
    InteractionResult run(const std::vector<Pose>& seed, const InteractionGoal& goal,
                          const InteractionSearchOptions& options, std::uint64_t rng_seed,
                          double success_distance = kInteractionSuccessDistance) const;

private:
    PrimitiveModel primitives_;
    GaussianPolicy policy_;
};

/// The unit xy direction a body approaches a goal body from and stands up toward: a seat's facing;
/// for lying, the long side of the bed or sofa with more free space.
Eigen::Vector2d goal_approach(const BodyModel& body, const GoalBody& goal, const geometry::SdfGrid& sdf);

/// Mean distance [m] between the body's markers in `pose` and the goal's.
double goal_marker_distance(const BodyModel& body, const Pose& pose, const Markers& goal);

// ---------------------------------------------------------------------------------------------
// Training (reference §2.3-2.4)

/// An object to train on: its SDF and its goal bodies for the action.
struct InteractionObject {
    std::string name;
    geometry::SdfGrid sdf;
    std::vector<GoalBody> goals;
    /// Per goal: the unit xy direction a body approaches from (sit: the seat's facing; lie: the
    /// free long side of the bed or sofa).
    std::vector<Eigen::Vector2d> approach;
};

struct InteractionObjectOptions {
    geometry::Action action = geometry::Action::sit;
    int objects = 48; ///< parametric pieces of the kinds that afford the action
    std::uint64_t first_seed = 5000;
    int sdf_resolution = 64;
    int goals_per_object = 3;
    const GoalPoses* poses = nullptr; ///< mocap goal poses (goal_body.hpp); null: built poses
};

/// Parametric chairs, stools, armchairs, sofas, L-sofas and beds (sit) or sofas, L-sofas and beds
/// (lie) with their SDFs and goal bodies; pieces that offer no goal body are skipped.
std::vector<InteractionObject> make_interaction_objects(const BodyModel& body,
                                                        const InteractionObjectOptions& options);
/// The same for one mesh (world = object frame, floor at z = 0); no goals when it affords none.
InteractionObject interaction_object(const BodyModel& body, const geometry::TriangleMesh& mesh,
                                     geometry::Action action, std::string name, int sdf_resolution = 64,
                                     int goals = 3, const GoalPoses* poses = nullptr);

/// Where episodes (and the evaluation) start: r ~ U(min, max) from the goal pelvis along the
/// approach direction turned by U(−angle, angle), a standing body with a random heading, moved
/// out further while it would penetrate the object.
struct StartSampling {
    double min_distance = 0.6, max_distance = 1.0; ///< [m]
    double max_angle = 0.5236;                     ///< [rad] (30°)
};

struct InteractionTrainOptions {
    geometry::Action action = geometry::Action::sit;
    int iterations = 1000;
    int agents = 128;
    int max_steps = 15;
    double reverse_probability = 0.25; ///< start at the goal body and stand up (reference §2.4)
    double gamma = 0.99, lambda = 0.95;
    bool scale_rewards = true;
    /// Every n-th body vertex for the penetration reward (the sum is rescaled to SMPL-X's count):
    /// all vertices of every frame made the rollouts 4× slower for the same reward.
    int vertex_stride = 4;
    PpoOptions ppo;
    std::optional<InteractionRewardWeights> weights; ///< empty: InteractionRewardWeights::training(action)
    StartSampling start;
    /// Curriculum: this share of the sit / lie episodes starts close (`near`), standing with its
    /// back to the goal body (±30°), where only the sitting or lying down itself is left to learn.
    /// Without it the policy learned to walk up to the seat and stand there (measured: no forward
    /// episode ended within 0.15 m after 700 iterations, while stand-up episodes reached 60 %).
    double near_probability = 0.3;
    StartSampling near{0.25, 0.5, 0.5236};
    std::vector<Pose> start_poses;      ///< world poses to start from; empty: standing
    double standing_probability = 0.25; ///< otherwise a random pose of start_poses
    std::uint64_t seed = 1;
    int threads = 1;
    std::filesystem::path checkpoint;
    int save_every = 25;
    bool resume = false;
};

struct InteractionIteration {
    int iteration = 0, iterations = 0;
    double mean_reward = 0, mean_return = 0;
    double success_rate = 0; ///< episodes ending within 0.15 m (mean marker distance) of the goal (a stricter
                             ///< threshold than kInteractionSuccessDistance: the training logs kept it)
    double mean_final_distance = 0; ///< [m] mean marker–goal-marker distance at the episode's end
    double reverse_success = 0;     ///< the same success, stand-up episodes only
    InteractionRewards terms;       ///< per primitive
    double steps_per_second = 0, eta_seconds = 0;
    PpoStats ppo;
};

struct InteractionTrainReport {
    std::vector<InteractionIteration> iterations;
    double seconds = 0;
    int first_iteration = 1;
};

InteractionTrainReport
train_interaction(GaussianPolicy& policy, const PrimitiveModel& primitives,
                  const std::vector<InteractionObject>& objects, const InteractionTrainOptions& options,
                  const std::function<void(const InteractionIteration&)>& progress = {});

} // namespace inhabit::motion
