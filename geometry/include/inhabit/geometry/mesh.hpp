#pragma once
// Triangle meshes: z-up, metres. One concept, a few free functions.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace inhabit::geometry {

struct AABB {
    Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
    bool empty() const { return (min.array() > max.array()).any(); }
    Eigen::Vector3d size() const { return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min); }
    Eigen::Vector3d center() const { return 0.5 * (min + max); }
    void extend(const Eigen::Vector3d& p)
    {
        min = min.cwiseMin(p);
        max = max.cwiseMax(p);
    }
    void extend(const AABB& o)
    {
        if (!o.empty()) {
            extend(o.min);
            extend(o.max);
        }
    }
};

struct TriangleMesh {
    std::vector<Eigen::Vector3d> vertices; // [m]
    std::vector<Eigen::Vector3i> faces; // counter-clockwise seen from outside, when the mesh has an outside

    std::size_t num_triangles() const { return faces.size(); }
    bool empty() const { return faces.empty(); }
    AABB bounds() const;
    /// Appends another mesh (a separate part: no vertices are shared).
    void append(const TriangleMesh& other);
    void transform(const Eigen::Isometry3d& t);
    void scale(double s);
    /// Sum of triangle areas [m^2].
    double surface_area() const;
};

/// What clean_mesh removed, so loaders can report it.
struct MeshCleanReport {
    std::size_t degenerate_removed = 0; // zero-area or repeated-index triangles
    std::size_t duplicates_removed = 0; // the same three vertices again (any order)
    std::size_t unreferenced_vertices = 0;
};

/// Throws GeometryError naming `what` if any vertex is NaN/inf or a face index is out of range.
void validate_mesh(const TriangleMesh& mesh, const std::string& what);

/// Removes zero-area and duplicated triangles and unused vertices. Keeps open, non-manifold and
/// multi-part meshes as they are: the navmesh and SDF builders handle those.
MeshCleanReport clean_mesh(TriangleMesh& mesh, double area_epsilon = 1e-12);

/// What orient_outward did.
struct OrientReport {
    std::vector<int> part;     // connected component of each face (sharing edges)
    std::size_t parts = 0;
    std::size_t flipped = 0;   // faces reversed
};

/// Makes the faces of each edge-connected part agree with their neighbours across manifold edges,
/// then turns each part so its signed volume is positive (normals out). Parts that enclose nothing
/// (flat sheets) keep the orientation of their first face. Call after clean_mesh (welded vertices).
OrientReport orient_outward(TriangleMesh& mesh);

/// An axis-aligned box [min, max] as 12 outward-facing triangles.
TriangleMesh make_box(const Eigen::Vector3d& min, const Eigen::Vector3d& max);

/// A closed cylinder along z with its base centred at `base` (n segments around).
TriangleMesh make_cylinder(const Eigen::Vector3d& base, double radius, double height, int segments = 16);

/// A closed UV sphere: `rings` latitude bands (>= 2) of `segments` (>= 3) quads, fans at the poles;
/// 2·segments·(rings − 1) triangles.
TriangleMesh make_sphere(const Eigen::Vector3d& centre, double radius, int rings = 16, int segments = 32);

} // namespace inhabit::geometry
