#pragma once
// The self-contained HTML viewer of a synthesized motion: one file with the scene, the skinned
// body and its animation (an embedded .glb), the loose and tight navmeshes, the planned path and
// waypoints, the pelvis trajectory and goal bodies as layers, an orbit camera and play / pause /
// scrub / speed controls. three.js is bundled in at build time; the page loads nothing.
//
// For tests and tools the page exposes `window.inhabitViewer`: `ready`, `error`, `clock()` (the
// animation time in seconds), `duration`, `playing`, `frames`.
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/scene.hpp>
#include <inhabit/motion/body.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace inhabit::viewer {

struct ViewerPage {
    std::string title;
    const geometry::Scene* scene = nullptr;
    const geometry::SceneNavmeshes* navmeshes = nullptr;
    std::vector<Eigen::Vector2d> path;      ///< the planned path (floor)
    std::vector<Eigen::Vector3d> waypoints; ///< what the search walked to
    std::vector<Eigen::Vector3d> goals;     ///< goal-body markers, when a task has them
    const motion::BodyModel* body = nullptr;
    const motion::Motion* motion = nullptr;
    /// Live mode: poll this URL (`?from=N` → {"frames": [...], "status", "done", "reset"}) and play
    /// the frames as they come instead of `motion` (which then only gives the body's first pose).
    std::string live;
};

/// One frame as the live bridge sends it: {"i": index, "r": [root x, y, z], "q": [w, x, y, z, ...]
/// for the 22 joints}.
std::string live_frame_json(std::uint32_t index, const Eigen::Vector3d& root,
                            const std::vector<double>& wxyz);

/// The page. Throws std::invalid_argument without a body and a non-empty motion.
std::string viewer_html(const ViewerPage& page);
/// Writes it atomically.
void write_viewer(const std::filesystem::path& file, const ViewerPage& page);

} // namespace inhabit::viewer
