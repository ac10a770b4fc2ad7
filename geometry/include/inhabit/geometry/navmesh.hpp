#pragma once
// A navigation mesh: the floor area where a standing agent of a given radius fits, as triangles
// in the floor plane (z = 0). Built exactly with CGAL (footprints → union → dilation → constrained
// Delaunay triangulation); queried with a uniform grid. The mesh is immutable once built; queries
// that need scratch memory (paths) live in PathQuery, one per thread.
#include <inhabit/geometry/scene.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace inhabit::geometry {

struct NavmeshConfig {
    double agent_radius = 0.2; ///< [m] clearance kept from obstacles and walls. Loose 0.2, tight 0.02-0.05.
    double step_height = 0.1;  ///< [m] geometry lower than this is stepped over (rugs, thresholds).
    double agent_height = 2.0; ///< [m] geometry higher than this is walked under (lamps, shelves).
    int disc_segments = 32;    ///< [count, multiple of 4, >= 8] sides of the polygon circumscribing
                               ///< the agent's disc; more = closer to round corners, slower builds.
    double floor_tolerance = 0.02; ///< [m] upward triangles within this of z = 0 count as floor.
    double floor_margin = 1.2;     ///< [m] open floor around the objects when a scene has no floor.
    double thin_wall_half_width =
        0.005;                 ///< [m] vertical-only geometry (zero-thickness walls) blocks this wide.
    double max_extent = 200.0; ///< [m] a scene larger than this is rejected as a unit mistake.
};

/// Where the build's time went and what it produced.
struct NavmeshBuildStats {
    std::size_t blocking_triangles = 0; ///< scene triangles that intersect the [step, height] band
    std::size_t obstacle_polygons = 0;  ///< after union
    std::size_t triangles = 0;
    std::size_t components = 0;
    double walkable_area = 0.0; ///< [m^2]
    double ms_footprints = 0.0, ms_dilation = 0.0, ms_triangulation = 0.0, ms_index = 0.0, ms_total = 0.0;
};

/// Closest point on the mesh to a query point.
struct MeshPoint {
    Eigen::Vector2d point = Eigen::Vector2d::Zero();
    int triangle = -1;     ///< -1 when the mesh is empty (or the component has no triangle)
    double distance = 0.0; ///< [m] from the query point
};

class Navmesh {
public:
    Navmesh() = default;
    Navmesh(std::vector<Eigen::Vector2d> vertices, std::vector<std::array<int, 3>> triangles,
            NavmeshConfig config);

    const NavmeshConfig& config() const { return config_; }
    const std::vector<Eigen::Vector2d>& vertices() const { return vertices_; }
    /// Counter-clockwise vertex indices.
    const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
    /// neighbours()[t][k]: triangle across edge (v_k, v_k+1), or -1 on the boundary.
    const std::vector<std::array<int, 3>>& neighbours() const { return neighbours_; }
    /// Connected component of each triangle, 0..num_components()-1.
    const std::vector<int>& components() const { return components_; }
    std::size_t num_components() const { return component_area_.size(); }
    double component_area(int c) const { return component_area_.at(static_cast<std::size_t>(c)); }
    bool empty() const { return triangles_.empty(); }
    double area() const;

    /// Triangle containing p (boundary counts as inside, within `eps` metres), or -1.
    int locate(const Eigen::Vector2d& p, double eps = 1e-9) const;
    /// The same, trying `hint` (e.g. the answer for a nearby point) and its neighbours first.
    int locate(const Eigen::Vector2d& p, int hint, double eps = 1e-9) const;
    bool is_walkable(const Eigen::Vector2d& p, double eps = 1e-9) const { return locate(p, eps) >= 0; }
    /// Closest point on the mesh (restricted to one component when component >= 0).
    MeshPoint closest_point(const Eigen::Vector2d& p, int component = -1) const;

private:
    void build_topology();
    void build_index();
    bool contains(int t, const Eigen::Vector2d& p, double eps) const;
    std::span<const int> cell(int cx, int cy) const;

    NavmeshConfig config_;
    std::vector<Eigen::Vector2d> vertices_;
    std::vector<std::array<int, 3>> triangles_;
    std::vector<std::array<int, 3>> neighbours_;
    std::vector<int> components_;
    std::vector<double> component_area_;
    // Uniform grid over the mesh bounds: cell (x, y) lists the triangles whose bounds overlap it.
    Eigen::Vector2d grid_origin_ = Eigen::Vector2d::Zero();
    double cell_size_ = 1.0;
    int grid_w_ = 0, grid_h_ = 0;
    std::vector<int> cell_start_; // CSR offsets, grid_w_ * grid_h_ + 1
    std::vector<int> cell_items_;
};

/// Builds the navmesh of a scene. Throws GeometryError on bad configuration or input.
Navmesh build_navmesh(const Scene& scene, const NavmeshConfig& config, NavmeshBuildStats* stats = nullptr);

/// The two navmeshes the method uses: loose for paths, tight for walkability maps. The footprints
/// are computed once for both (each mesh's stats report that shared time as its ms_footprints).
struct SceneNavmeshes {
    Navmesh loose;
    Navmesh tight;
    NavmeshBuildStats loose_stats, tight_stats;
};
SceneNavmeshes build_scene_navmeshes(const Scene& scene, double loose_radius = 0.2,
                                     double tight_radius = 0.05, NavmeshConfig base = {});

} // namespace inhabit::geometry
