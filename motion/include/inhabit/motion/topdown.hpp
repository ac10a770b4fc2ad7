#pragma once
// Top-down SVG plot of a walk: floor, obstacles (objects' footprints), loose and tight navmeshes,
// the planned path and its waypoints, the pelvis trajectory coloured by time, planted feet and
// the frames where a foot left the tight navmesh. Used by the demo and docs/results.md.
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/scene.hpp>
#include <inhabit/motion/skeleton.hpp>

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace inhabit::motion {

struct TopdownPlot {
    const geometry::Scene* scene = nullptr;
    const geometry::SceneNavmeshes* navmeshes = nullptr;
    std::vector<Eigen::Vector3d> waypoints;
    const Motion* motion = nullptr;
    const Skeleton* skeleton = nullptr;
    std::string title;
};

/// The SVG text (a self-contained document, 1 px = 1 cm).
std::string topdown_svg(const TopdownPlot& plot);
/// Writes it atomically; throws MotionError if the file cannot be written.
void write_topdown_svg(const std::filesystem::path& file, const TopdownPlot& plot);

} // namespace inhabit::motion
