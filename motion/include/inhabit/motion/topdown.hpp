#pragma once
// Top-down SVG plot of a walk: floor, obstacles (objects' footprints), loose and tight navmeshes,
// the planned path and its waypoints, the pelvis trajectory coloured by time, planted feet and
// the frames where a foot left the tight navmesh, penetration events. Used by the demo and docs/results.md.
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
    /// Penetration events: (x, y) of the body where its surface went into an object, and the depth
    /// [m] (z), e.g. from the objects' SDFs; drawn as magenta diamonds sized by depth.
    std::vector<Eigen::Vector3d> penetrations;
    std::string title;
};

/// The SVG text (a self-contained document, 1 px = 1 cm).
std::string topdown_svg(const TopdownPlot& plot);
/// Writes it atomically; throws MotionError if the file cannot be written.
void write_topdown_svg(const std::filesystem::path& file, const TopdownPlot& plot);
/// Rasterises an SVG file to PNG with librsvg's rsvg-convert (Debian: librsvg2-bin) at `scale`
/// pixels per SVG pixel. Returns an empty string on success, else why not (tool missing, failed).
std::string svg_to_png(const std::filesystem::path& svg, const std::filesystem::path& png,
                       double scale = 1.0);

} // namespace inhabit::motion
