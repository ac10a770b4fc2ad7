#pragma once
// Internal: the stages of the navmesh build, split so that the slow CGAL translation units stay
// few (navmesh_regions.cpp: Boolean set operations; navmesh_triangulate.cpp: CDT). Only plain
// double-precision data crosses this header; no CGAL type leaks out of those files.
#include <inhabit/geometry/navmesh.hpp>

#include <array>
#include <memory>
#include <vector>

namespace inhabit::geometry::detail {

struct PolygonWithHoles2 {
    Polygon2 outer;              // counter-clockwise
    std::vector<Polygon2> holes; // clockwise
};

struct FreeSpace {
    std::vector<PolygonWithHoles2> regions;
    std::size_t blocking_triangles = 0;
    std::size_t obstacle_polygons = 0;
    double ms_footprints = 0.0;
};

/// Stages 1-2, independent of the agent radius (so the loose and tight navmeshes share them):
/// footprints of blocking geometry and their union, and the floor. Opaque: CGAL inside.
struct Footprints;
struct FootprintsDeleter {
    void operator()(Footprints* f) const;
};
using FootprintsPtr = std::unique_ptr<Footprints, FootprintsDeleter>;
FootprintsPtr compute_footprints(const Scene& scene, const NavmeshConfig& config);

/// Stage 3: dilation by the agent disc → free floor.
FreeSpace compute_free_space(const Footprints& footprints, const NavmeshConfig& config);

/// Stage 4: constrained Delaunay triangulation of the free floor; triangles only (CCW).
void triangulate_free_space(const std::vector<PolygonWithHoles2>& regions,
                            std::vector<Eigen::Vector2d>& vertices,
                            std::vector<std::array<int, 3>>& triangles);

} // namespace inhabit::geometry::detail
