#pragma once
// Signed distance fields of single objects: a regular grid of signed distances [m] (negative inside)
// and unit gradients, built from the object's triangle mesh. The grid is what the policies and
// metrics sample (trilinear, many points per call); ExactSdf answers single queries exactly.
//
// Inside/outside comes from the generalised winding number, not from normals or ray parity, so the
// meshes real furniture comes as work: several overlapping parts, open shells, flipped or
// duplicated faces (see sdf.cpp for the reasoning).
#include <inhabit/geometry/mesh.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

namespace inhabit::geometry {

enum class SdfLayout {
    /// The object's bounds plus `margin` on every side, cubic voxels; the longest axis gets
    /// `resolution` samples, the others as many as they need. The default.
    padded,
    /// The DIMOS layout (reference §6): a cube centred at the bounds' centre with half-side
    /// 0.5·max(extent + (2, 2, 1)) m, `resolution`³ samples with the outer ones on the cube's faces,
    /// and a 0.5 m floor slab (extent + 2 m wide, top at z = 0) added to the mesh. Use it to compare
    /// features and metrics with the paper.
    reference,
};

struct SdfOptions {
    SdfLayout layout = SdfLayout::padded;
    int resolution = 128;  // samples along the longest axis (every axis in the reference layout)
    double margin = 0.5;   // [m] free space around the object (padded layout): covers the markers
                           // of a body approaching it
    double band = 1.5;     // [voxels] exact distances this close to the surface; beyond, swept
    int threads = 0;       // 0: all hardware threads
};

/// Grid geometry: sample (i, j, k) sits at origin + spacing·(i, j, k).
struct SdfGridSpec {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    double spacing = 0.0;                       // [m]
    Eigen::Vector3i dims = Eigen::Vector3i::Zero();
    std::size_t size() const { return static_cast<std::size_t>(dims.prod()); }
    std::size_t index(int i, int j, int k) const
    {
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(dims.x()) *
                   (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims.y()) * static_cast<std::size_t>(k));
    }
    /// The (i, j, k) of a linear index: the inverse of index().
    Eigen::Vector3i voxel(std::size_t v) const
    {
        const auto nx = static_cast<std::size_t>(dims.x()), ny = static_cast<std::size_t>(dims.y());
        return {static_cast<int>(v % nx), static_cast<int>(v / nx % ny), static_cast<int>(v / (nx * ny))};
    }
    Eigen::Vector3d point(int i, int j, int k) const { return origin + spacing * Eigen::Vector3d(i, j, k); }
    Eigen::Vector3d max_corner() const { return origin + spacing * (dims - Eigen::Vector3i::Ones()).cast<double>(); }
};

/// Where a sampled point lies and how deep: the penetration terms of the rewards and metrics.
struct Penetration {
    double sum_abs_negative = 0.0; // Σ |min(sdf, 0)| over the points [m]
    double max_depth = 0.0;        // max |min(sdf, 0)| [m]
    std::size_t penetrating = 0;   // points with sdf < 0
};

class SdfGrid {
public:
    SdfGrid() = default;
    SdfGrid(SdfGridSpec spec, std::vector<float> values, std::vector<Eigen::Vector3f> gradients);

    const SdfGridSpec& spec() const { return spec_; }
    const std::vector<float>& values() const { return values_; }
    const std::vector<Eigen::Vector3f>& gradients() const { return gradients_; }
    bool empty() const { return values_.empty(); }

    /// Trilinear signed distance at each column of `points` (world, metres). Points outside the grid
    /// are clamped to its border first, as the reference's grid_sample(padding="border") does: the
    /// value there is a lower bound of the distance, never a false penetration. A point with a NaN
    /// coordinate gets NaN (and a NaN gradient), so a bad marker upstream shows instead of hiding.
    void sample(const Eigen::Ref<const Eigen::Matrix3Xf>& points, Eigen::Ref<Eigen::VectorXf> values) const;
    /// Values and unit gradients (trilinear per component, renormalised).
    void sample(const Eigen::Ref<const Eigen::Matrix3Xf>& points, Eigen::Ref<Eigen::VectorXf> values,
                Eigen::Ref<Eigen::Matrix3Xf> gradients) const;
    /// One point, for callers that have just one.
    float value(const Eigen::Vector3f& p) const;
    /// True if p lies within the grid's box (where values are not clamped).
    bool covers(const Eigen::Vector3f& p) const;

    /// Throws GeometryError on a NaN point: a metric must not silently skip vertices.
    Penetration penetration(const Eigen::Ref<const Eigen::Matrix3Xf>& points) const;

private:
    SdfGridSpec spec_;
    std::vector<float> values_;
    std::vector<Eigen::Vector3f> gradients_;
};

/// How a build went, for logs and benchmarks.
struct SdfBuildStats {
    std::size_t triangles = 0;          // after cleaning
    std::size_t surface_triangles = 0;  // those that bound the solid (faces buried in other parts dropped)
    std::size_t parts = 0;              // connected components
    std::size_t faces_flipped = 0;      // reoriented so each part faces outwards
    std::size_t exact_voxels = 0;       // FCL queries in the narrow band
    double seconds = 0.0;               // wall time of the build, of which:
    double prepare_seconds = 0.0;       //   cleaning, orienting, BVH and winding-number trees
    double band_seconds = 0.0;          //   exact distances and signs in the band
    double sweep_seconds = 0.0;         //   propagation beyond the band, sign repair, gradients
};

/// Exact queries against the object's surface: FCL for the distance and the nearest point,
/// winding number for the sign. Thread-safe for concurrent queries.
class ExactSdf {
public:
    /// Cleans and orients a copy of `mesh`; throws GeometryError naming `what` if nothing is left.
    explicit ExactSdf(const TriangleMesh& mesh, std::string_view what = "mesh");
    ~ExactSdf();
    ExactSdf(ExactSdf&&) noexcept;
    ExactSdf& operator=(ExactSdf&&) noexcept;

    struct Result {
        double distance = 0.0;               // signed [m]
        Eigen::Vector3d nearest = Eigen::Vector3d::Zero(); // closest surface point
        Eigen::Vector3d gradient = Eigen::Vector3d::Zero(); // unit, pointing away from the solid
    };
    Result query(const Eigen::Vector3d& p) const;
    double signed_distance(const Eigen::Vector3d& p) const { return query(p).distance; }
    /// Unsigned distance and nearest point by fcl::distance, or false if nothing is closer than `bound`.
    bool unsigned_distance(const Eigen::Vector3d& p, double bound, double& distance, Eigen::Vector3d& nearest) const;
    /// The same answer by a point query over FCL's OBBRSS tree (several times faster; the grid uses it).
    bool nearest_surface_point(const Eigen::Vector3d& p, double bound, double& distance, Eigen::Vector3d& nearest) const;
    /// Generalised winding number: ≈1 inside, ≈0 outside, in between near holes.
    double winding_number(const Eigen::Vector3d& p) const;
    bool inside(const Eigen::Vector3d& p) const { return winding_number(p) > 0.5; }

    /// The cleaned, oriented mesh whose faces bound the solid (the distance surface).
    const TriangleMesh& surface() const;
    const SdfBuildStats& stats() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// The grid the options describe for a mesh with these bounds (no distances yet).
SdfGridSpec sdf_grid_spec(const AABB& bounds, const SdfOptions& options);

/// The floor slab the reference layout adds under an object with these bounds.
TriangleMesh reference_floor_slab(const AABB& bounds);

/// Builds the SDF grid of one object. Exact distances (FCL) within `band` voxels of the surface,
/// closest-point sweeping beyond, winding-number signs; multithreaded. Throws GeometryError
/// naming `what` for empty, non-finite or zero-area meshes and for bad options.
SdfGrid build_sdf(const TriangleMesh& mesh, const SdfOptions& options = {}, std::string_view what = "mesh",
                  SdfBuildStats* stats = nullptr);

/// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection §5.1.5).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);

} // namespace inhabit::geometry
