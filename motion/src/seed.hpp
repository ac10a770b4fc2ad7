#pragma once
// Seeds of a primitive from world poses, shared by the rollouts, the policies and their search.
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/skeleton.hpp>

#include <Eigen/Core>

#include <string_view>
#include <vector>

namespace inhabit::motion::detail {

/// The canonical frame of the first seed frame, the seed markers (S × 201 flattened), the seed
/// joints and the last seed pose's features in it.
struct SeedInput {
    BodyFrame frame;
    Eigen::RowVectorXf markers;
    Eigen::RowVectorXf pose;
    Eigen::RowVectorXf joints; // S × 66: joint positions of the seed frames in the frame
};

/// Throws MotionError (prefixed with `task`) unless the seed is 1 or 2 finite poses.
void check_seed(const std::vector<Pose>& seed, std::string_view task);

SeedInput seed_input(const BodyModel& body, const std::vector<Pose>& seed);

/// `frames` generated poses (pose features, flattened) of frame `f`, in the world.
std::vector<Pose> to_world(const BodyFrame& f, const Eigen::Ref<const Eigen::RowVectorXf>& poses, int frames);

} // namespace inhabit::motion::detail
