#pragma once
// Checks a synthesis request before it is queued: first on its own (versions, ids, numbers,
// task list), then against its scene (objects, affordances, the start on the floor, goals with a
// path). A rejection carries the status error code and a message a user can act on.
#include <inhabit/idl/Service.h>
#include <inhabit/server/scene_registry.hpp>

#include <Eigen/Core>

#include <optional>
#include <string>

namespace inhabit::server {

struct Rejection {
    msg::ErrorCode code = msg::BAD_REQUEST;
    std::string message;
    std::optional<Eigen::Vector2d> closest_reachable; ///< with UNREACHABLE
};

struct RequestLimits {
    std::uint32_t max_root_samples = 1024, max_children = 256, max_keep = 64, max_primitives = 2400;
    double max_wait_seconds = 600.0;
    double max_start_snap = 0.5; ///< [m] the start may be this far from the walkable floor
};

std::optional<Rejection> validate_request(const msg::SynthesisRequest& r, const RequestLimits& limits = {});
std::optional<Rejection> validate_in_scene(const msg::SynthesisRequest& r, const LoadedScene& scene,
                                           const RequestLimits& limits = {});

/// A failed status for the request.
msg::Status failed_status(const msg::SynthesisRequest& r, const Rejection& why);

} // namespace inhabit::server
