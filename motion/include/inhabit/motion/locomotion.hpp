#pragma once
// Scene-aware locomotion (paper §3.2, reference §2-§5, §8): a policy over the motion primitives'
// latent space that walks the body to a goal while its feet stay on the walkable floor — state =
// seed markers, unit vectors from each marker to the goal pelvis and the 16×16 walkability map —
// trained with PPO on procedural rooms, and a tree search over its samples at test time.
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/procedural.hpp>
#include <inhabit/geometry/walkability.hpp>
#include <inhabit/motion/foot_lock.hpp>
#include <inhabit/motion/policy.hpp>
#include <inhabit/motion/primitives.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace inhabit::motion {

// ---------------------------------------------------------------------------------------------
// State and rewards

/// Body features per seed frame: markers (201) and unit vectors marker → target (201); two seed
/// frames (a 1-frame seed is repeated), then the walkability map when the policy uses it.
inline constexpr int kLocomotionBodyFeatures = 2 * 2 * 3 * kNumMarkers;

/// One primitive, seed frames included, in its canonical frame (the first seed frame's).
struct PrimitiveGeometry {
    RowMatrixf markers;      ///< T × 201
    RowMatrixf joints;       ///< T × 66 (22 joints × xyz)
    float origin_height = 0; ///< world z of the frame's origin: the floor is at z = −origin_height
    int seed_frames = 1;
};

struct LocomotionRewardWeights {
    double floor = 1, skate = 1, prior = 1, penetration = 1, distance = 1, facing = 1, success = 1;
    double penetration_scale = 2.0; ///< exp(−scale·cells): 2 in training, 1 at test time (reference §3.1-3.2)
    double goal_threshold = 0.05; ///< [m] pelvis–target distance that counts as reached
    double foot_height = 0.02;    ///< [m] the lowest foot marker's height standing (resting_foot_height)
    /// Training weights: the reference's, with the goal terms at 3: at 1 the policy learned to stand
    /// still, since walking costs our primitives more foot-skating reward than reaching earns.
    static LocomotionRewardWeights training()
    {
        LocomotionRewardWeights w;
        w.distance = 3.0;
        w.success = 3.0;
        return w;
    }
    /// Search scoring: the reference's test-time terms with the feet and the walkability term
    /// weighted 6, like the reference's --weight_floor / --weight_pene overrides (measured with
    /// inhabit-eval on 10 walks: foot contact 0.92 → 0.97, feet on the navmesh 0.93 → 0.96).
    static LocomotionRewardWeights search()
    {
        LocomotionRewardWeights w;
        w.penetration_scale = 1.0;
        w.floor = 6.0;
        w.skate = 6.0;
        w.penetration = 6.0;
        return w;
    }
};

struct LocomotionRewards {
    double floor = 0, skate = 0, prior = 0, penetration = 0, distance = 0, facing = 0, success = 0;
    double total = 0;
    double min_distance = 0; ///< [m] min over frames of the 3-D pelvis–target distance
    int blocked_cells = 0;   ///< non-walkable map cells under the feet
};

/// Reference §3.1 with the VPoser pose prior replaced by the latent's typicality under the primitive
/// model's prior N(0, I): exp(−max(0, ‖z‖²/d − 1)), 1 for any latent as likely as a random one.
/// `target`: goal pelvis in the primitive's frame; `map`: the step's walkability map (may be empty:
/// no penetration term); `latent`: the action (may be empty: no prior term).
LocomotionRewards locomotion_rewards(const PrimitiveGeometry& p, const Eigen::Vector3f& target,
                                     std::span<const float> map, std::span<const float> latent,
                                     const LocomotionRewardWeights& w);

/// Height of the lowest foot marker of the body standing on the floor [m].
double resting_foot_height(const BodyModel& body);

/// The policy's state for a seed (1 or 2 frames of markers, S × 201 in the seed's frame) and a
/// target in that frame; `map` (kWalkMapCells values) is appended when not empty.
void locomotion_state(std::span<const float> seed_markers, int seed_frames, const Eigen::Vector3f& target,
                      std::span<const float> map, std::span<float> out);

// ---------------------------------------------------------------------------------------------
// Test time: tree search along a path

struct SearchOptions {
    // 24 / 6 × 4: as good as 32 / 8 × 4 on inhabit-eval and ≥ 20 s of motion per second of
    // compute on one core (docs/benchmarks.md).
    int root_samples = 24; ///< latents tried for the first primitive
    int children = 6;      ///< latents tried per kept node at every later level
    int keep = 4;          ///< best nodes kept per level (the reference's num_expand)
    int max_depth = 240;   ///< primitives at most (60 s)
    int depth_per_waypoint = 30;
    double waypoint_threshold = 0.5; ///< [m] advance to the next waypoint within this distance
    double goal_threshold = 0.1;     ///< [m] done when the pelvis is this close to the last waypoint
    double waypoint_spacing = 1.0;   ///< [m] path resampling (the reference's clip_far)
    bool use_policy_mean = false;    ///< false: sample the policy (the reference's default)
    bool trace = false;              ///< record every level's candidate and kept qualities
    bool lock_feet = true;           ///< pin planted feet in the result (foot_lock.hpp)
    LocomotionRewardWeights weights = LocomotionRewardWeights::search();
};

struct WalkResult {
    bool reached = false;
    std::string message;                    ///< why not, for a user
    Motion motion;                          ///< world, 40 fps, starts with the start pose
    std::vector<Eigen::Vector3d> waypoints; ///< the followed path (z = pelvis height)
    double final_distance = 0;              ///< [m] pelvis (xy) to the goal at the end
    int primitives = 0;
    double seconds = 0;              ///< compute time
    std::vector<int> waypoint_index; ///< per frame: the waypoint being walked to
    struct Level {
        std::vector<double> candidates, kept; ///< node qualities (reward + waypoint bonus)
    };
    std::vector<Level> levels; ///< with SearchOptions::trace
};

class Locomotion {
public:
    Locomotion(PrimitiveModel primitives, GaussianPolicy policy);
    /// Throws MotionError when a file is missing or the two do not fit together.
    static Locomotion load(const std::filesystem::path& primitives, const std::filesystem::path& policy);
    const PrimitiveModel& primitives() const { return primitives_; }
    const GaussianPolicy& policy() const { return policy_; }
    bool uses_map() const { return policy_.config().map_dim > 0; }

    /// Walks from `seed` (1 or 2 world poses) through `waypoints` (xy; the first is where the body
    /// is) with the tight navmesh's walkability maps.
    ///
    /// `on_frames` (optional) streams the motion while it is searched: frames are final once every
    /// node the search keeps descends from them (their common ancestor), and foot locking only
    /// looks one frame ahead, so they are passed on as soon as that holds. In order, without gaps
    /// or repeats; together exactly `motion.frames`, the seed included (when a path was found).
    using FrameSink = std::function<void(std::span<const Pose> frames, std::size_t first_index)>;
    WalkResult follow(const geometry::Navmesh& tight, const std::vector<Pose>& seed,
                      const std::vector<Eigen::Vector2d>& waypoints, const SearchOptions& options,
                      std::uint64_t rng_seed, const FrameSink& on_frames = {}) const;
    /// Plans a path on the loose navmesh from the seed's pelvis to `goal` and follows it. An
    /// unreachable goal returns reached = false with the path finder's message.
    WalkResult walk(const geometry::SceneNavmeshes& navmeshes, const std::vector<Pose>& seed,
                    const Eigen::Vector2d& goal, const SearchOptions& options, std::uint64_t rng_seed,
                    const FrameSink& on_frames = {}) const;

private:
    PrimitiveModel primitives_;
    GaussianPolicy policy_;
};

/// The policy configuration of the locomotion task, with or without the walkability map.
PolicyConfig locomotion_policy_config(bool use_map, int latent_dim, int hidden = 256);

/// A natural standing pose (arms down) at (x, y) facing `yaw` (0 = +y).
Pose standing_pose(const Skeleton& skeleton, double x, double y, double yaw);

// ---------------------------------------------------------------------------------------------
// Training (reference §2.3-2.4, §5.3)

struct TrainingScene {
    geometry::SceneNavmeshes navmeshes;
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> legs; ///< consecutive waypoints of random paths
};

struct SceneSetOptions {
    int scenes = 48;
    int paths_per_scene = 24;
    std::uint64_t first_seed = 1000;
    geometry::ProceduralRoomConfig room;
    double tight_radius = 0.05, loose_radius = 0.2;
    double waypoint_spacing = 1.0;
};

/// Procedural rooms with their navmeshes and path legs (scenes whose navmesh has no path are skipped).
std::vector<TrainingScene> make_training_scenes(const SceneSetOptions& options);

struct LocomotionTrainOptions {
    int iterations = 1500;
    int agents = 128;   ///< episodes per iteration, each in its own scene and leg
    int max_steps = 15; ///< primitives per episode (reference max_depth)
    /// Ending an episode at the target forfeits the positive per-step rewards still to come, so the
    /// policy learns to avoid the target; episodes run their full length instead (the reference's
    /// map_nostop) and reaching and standing at the target is what pays.
    bool stop_at_target = false;
    /// Bootstrap episodes cut at max_steps with the critic's value. Off: the task is the finite
    /// episode (as the reference's returns); on, value errors at the cut were measured to steer
    /// the policy into standing still.
    bool bootstrap_truncated = false;
    double gamma = 0.99, lambda = 0.95;
    /// Rewards are divided by the sum of the weights before learning (reported unscaled): returns of
    /// order 10 instead of 100 keep the shared encoder's value gradient from drowning the policy's
    /// under the gradient-norm clip.
    bool scale_rewards = true;
    PpoOptions ppo;
    LocomotionRewardWeights weights = LocomotionRewardWeights::training();
    std::vector<Pose> start_poses;      ///< world poses to start from (random yaw and place); empty: standing
    double standing_probability = 0.25; ///< otherwise a random pose of start_poses
    std::uint64_t seed = 1;
    int threads = 1;
    std::filesystem::path checkpoint; ///< empty: none; else policy + optimiser + progress, every save_every
    int save_every = 25;
    bool resume = false;
};

struct LocomotionIteration {
    int iteration = 0, iterations = 0;
    double mean_reward = 0;  ///< per primitive
    double mean_return = 0;  ///< per episode
    double success_rate = 0; ///< episodes whose pelvis came within the goal threshold
    double mean_min_distance = 0;
    double mean_steps = 0;
    LocomotionRewards terms;     ///< mean of each reward term per primitive
    double steps_per_second = 0; ///< primitives simulated per second, update included
    double eta_seconds = 0;
    PpoStats ppo;
};

struct LocomotionTrainReport {
    std::vector<LocomotionIteration> iterations;
    double seconds = 0;
    int first_iteration = 1;
};

LocomotionTrainReport train_locomotion(GaussianPolicy& policy, const PrimitiveModel& primitives,
                                       const std::vector<TrainingScene>& scenes,
                                       const LocomotionTrainOptions& options,
                                       const std::function<void(const LocomotionIteration&)>& progress = {});

// ---------------------------------------------------------------------------------------------
// Evaluation (paper Table 1, reference §8)

struct LocomotionEvalOptions {
    SceneSetOptions scenes = [] {
        SceneSetOptions s; // unseen rooms: training draws seeds from 1000 on
        s.scenes = 5;
        s.paths_per_scene = 0;
        s.first_seed = 900001;
        return s;
    }();
    int pairs_per_scene = 10;
    double min_path = 2.0, max_path = 6.0; ///< [m] start–goal path lengths drawn
    double tight_radius = 0.01;            ///< the reference's tight navmesh of test scenes
    SearchOptions search;
    std::uint64_t seed = 7;
};

struct LocomotionEvalRow {
    std::string name;
    int episodes = 0;
    double time = 0;                ///< [s] motion length
    double final_distance = 0;      ///< [m] min over joints of xy distance to the goal, last frame
    double min_distance = 0;        ///< [m] the same, minimum over frames
    double contact = 0;             ///< reference §8 foot contact
    double in_navmesh_feet = 0;     ///< fraction of frames with all four foot joints on the tight navmesh
    double in_navmesh_vertices = 0; ///< mean fraction of body vertices over the tight navmesh
    double success = 0;             ///< min distance < 0.2 m
    double compute_per_motion_second = 0; ///< [s] compute per second of motion (one core)
};

/// Runs the protocol for one locomotion model (same scenes and pairs for every model given the options).
LocomotionEvalRow evaluate_locomotion(const Locomotion& model, const LocomotionEvalOptions& options,
                                      const std::string& name);

} // namespace inhabit::motion
