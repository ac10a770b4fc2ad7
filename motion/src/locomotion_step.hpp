#pragma once
// One batched policy step (internal): seeds → states (+ walkability maps) → decoded primitives,
// shared by the PPO rollouts and the test-time search.
#include <inhabit/motion/interaction.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <random>
#include <vector>

#include "seed.hpp"

namespace inhabit::motion::detail {

struct Expansion {
    PrimitiveGeometry geometry; // the whole primitive, seed included, in its frame
    std::vector<Pose> world;    // the generated frames in the world
};

geometry::BodyFrame2 floor_frame(const BodyFrame& f);

/// Area weights of the navmesh's triangles, cumulative, and a uniform random point on it.
std::vector<double> cumulative_areas(const geometry::Navmesh& nav);
Eigen::Vector2d random_point(const geometry::Navmesh& nav, const std::vector<double>& cumulative_area,
                             std::mt19937_64& rng);

struct StepBatch {
    int seed_frames = 1;
    std::vector<SeedInput> seeds;
    std::vector<Eigen::Vector3f> local_targets;
    RowMatrixf local_goals; // B × 201: the goal markers in each seed's frame (interaction)
    RowMatrixf maps;        // B × 256 (all walkable without a navmesh)
    RowMatrixf states;      // B × policy input
    RowMatrixf seed_markers, seed_pose;
    PrimitiveModel::Output out;

    /// Seeds (world poses, all of one length) and world targets → states. Maps come from the tight
    /// navmesh of each body (`tight` has one entry per body, or one for all; null: all walkable).
    void prepare(const BodyModel& body, const std::vector<const std::vector<Pose>*>& seed_poses,
                 const std::vector<Eigen::Vector3d>& targets,
                 const std::vector<const geometry::Navmesh*>& tight, bool with_map);
    /// The interaction policy's states instead: each body's goal (markers and SDF) per seed.
    void prepare_interaction(const BodyModel& body, const std::vector<const std::vector<Pose>*>& seed_poses,
                             const std::vector<const InteractionGoal*>& goals);
    void decode(const PrimitiveModel& model, const RowMatrixf& latents);
    Expansion expansion(const BodyModel& body, Eigen::Index b) const;
};

/// Σ min(SDF, 0) over every `stride`-th body vertex of each pose (object + floor) and how many
/// vertices that is per pose.
struct VertexPenetration {
    double negative_sum = 0;
    std::size_t vertices = 0;
};
VertexPenetration vertex_penetration(const BodyModel& body, const SceneSdf& sdf, std::span<const Pose> poses,
                                     int stride = 1);

/// A pose moved on the floor: its canonical frame to `at` (xy), facing `yaw` (0 = +y).
Pose place_pose(const BodyModel& body, const Pose& pose, const Eigen::Vector2d& at, double yaw);

/// Start of an interaction episode or evaluation run (InteractionTrainOptions::start): a point
/// r from the goal pelvis along `approach` turned by up to ±angle, pushed out while a standing body
/// there would penetrate the object.
Eigen::Vector2d interaction_start(const BodyModel& body, const GoalBody& goal,
                                  const Eigen::Vector2d& approach, const geometry::SdfGrid& sdf,
                                  const StartSampling& s, std::mt19937_64& rng);

} // namespace inhabit::motion::detail
