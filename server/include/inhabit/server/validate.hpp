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
    /// Frames one request may make: 20 min of motion at 40 fps. Chosen so the largest accepted
    /// request streams completely to a live subscriber (the frames topic holds 8,192 unacknowledged
    /// frames and waits for slow readers) and its replay fits the server's store.
    std::uint32_t max_frames = 48'000;
    /// [m] points (the start, walk_to goals) may lie this far outside the scene's bounds; further
    /// out they are refused before any path query.
    double scene_margin = 2.0;
};

/// [m] no coordinate of a request may be larger: scenes are rooms and buildings.
inline constexpr double kMaxCoordinate = 1e4;

/// Why a message of another protocol version is refused, or nothing for this one.
std::optional<Rejection> api_mismatch(std::uint16_t api_version);
std::optional<Rejection> validate_request(const msg::SynthesisRequest& r, const RequestLimits& limits = {});
std::optional<Rejection> validate_in_scene(const msg::SynthesisRequest& r, const LoadedScene& scene,
                                           const RequestLimits& limits = {});

/// A failed status for the request.
msg::Status failed_status(const msg::SynthesisRequest& r, const Rejection& why);

} // namespace inhabit::server
