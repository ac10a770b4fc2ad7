#pragma once
// One batched policy step (internal): seeds → states (+ walkability maps) → decoded primitives,
// shared by the PPO rollouts and the test-time search.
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
    RowMatrixf maps;   // B × 256 (all walkable without a navmesh)
    RowMatrixf states; // B × policy input
    RowMatrixf seed_markers, seed_pose;
    PrimitiveModel::Output out;

    /// Seeds (world poses, all of one length) and world targets → states. Maps come from the tight
    /// navmesh of each body (`tight` has one entry per body, or one for all; null: all walkable).
    void prepare(const BodyModel& body, const std::vector<const std::vector<Pose>*>& seed_poses,
                 const std::vector<Eigen::Vector3d>& targets,
                 const std::vector<const geometry::Navmesh*>& tight, bool with_map);
    void decode(const PrimitiveModel& model, const RowMatrixf& latents);
    Expansion expansion(const BodyModel& body, Eigen::Index b) const;
};

} // namespace inhabit::motion::detail
