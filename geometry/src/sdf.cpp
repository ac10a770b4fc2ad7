#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/sdf.hpp>

#include "parallel.hpp"
#include "winding_number.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/detail/gjk_solver_indep.h>
#include <fcl/narrowphase/distance.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

// Why the winding number for the sign: FCL's mesh distance is unsigned (and 0 inside), normals of
// real furniture are unreliable (flipped or duplicated faces, open shells, overlapping parts), and
// ray parity breaks on every hole. The generalised winding number is ≈1 inside and ≈0 outside for
// any such soup, degrades gracefully at holes, and with the hierarchical far-field expansion costs
// a few microseconds per query. Pseudonormals are faster but need a closed, consistently oriented
// manifold, which these meshes are not.
//
// The grid: FCL distances only in a narrow band around the surface (the few percent of voxels the
// surface passes near); every other voxel takes the nearest surface point of an upwind neighbour
// in eight directional sweeps (closest-point propagation), so its distance is that of a true
// surface point and errs by a small fraction of a voxel. Signs travel with the nearest point: a
// voxel and the band voxel it got its point from lie on the same side, because the segment to the
// nearest point crosses no surface.

namespace inhabit::geometry {

namespace {

using Clock = std::chrono::steady_clock;
using Solver = fcl::detail::GJKSolver_indep<double>;

void check_options(const SdfOptions& o, std::string_view what)
{
    if (o.resolution < 2 || o.resolution > 1024) {
        throw GeometryError(fmt::format("SDF of '{}': resolution {} is out of range [2, 1024]", what, o.resolution));
    }
    if (!std::isfinite(o.margin) || o.margin < 0.0) {
        throw GeometryError(fmt::format("SDF of '{}': margin {} m must be finite and >= 0", what, o.margin));
    }
    if (!std::isfinite(o.band) || o.band < 1.0 || o.band > 64.0) {
        throw GeometryError(fmt::format("SDF of '{}': band {} voxels is out of range [1, 64]", what, o.band));
    }
}

} // namespace

// ---------------------------------------------------------------------------------------------
// ExactSdf

struct ExactSdf::Impl {
    TriangleMesh solid;   // cleaned, oriented, every face: the winding number's input
    TriangleMesh surface; // the faces that bound the solid: the distance surface
    SdfBuildStats stats;
    std::unique_ptr<detail::WindingNumber> winding;
    std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> bvh;

    // Nearest surface point to p closer than `bound`, walking FCL's OBBRSS tree with a point
    // query: FCL's own mesh–sphere distance fits an RSS around the query and runs RSS–RSS
    // distances per node, which costs several times more than this point–rectangle test. The
    // grid builder makes ~10^5 such queries; ExactSdf::query keeps fcl::distance, and the tests
    // hold the two to each other.
    bool nearest_point(const Eigen::Vector3d& p, double bound, double& distance, Eigen::Vector3d& nearest) const
    {
        double best2 = bound * bound;
        bool found = false;
        struct Item {
            int node;
            double lower;
        };
        // FCL splits at the mean, so a skewed mesh can make a deep tree: no fixed-size stack.
        thread_local std::vector<Item> stack;
        stack.clear();
        stack.push_back({0, 0.0});
        while (!stack.empty()) {
            const Item it = stack.back();
            stack.pop_back();
            if (it.lower * it.lower >= best2) {
                continue;
            }
            const auto& node = bvh->getBV(it.node);
            if (node.isLeaf()) {
                const auto& f = surface.faces[static_cast<std::size_t>(node.primitiveId())];
                const Eigen::Vector3d c =
                    closest_point_on_triangle(p, surface.vertices[static_cast<std::size_t>(f[0])],
                                              surface.vertices[static_cast<std::size_t>(f[1])],
                                              surface.vertices[static_cast<std::size_t>(f[2])]);
                const double d2 = (c - p).squaredNorm();
                if (d2 < best2) {
                    best2 = d2;
                    nearest = c;
                    found = true;
                }
                continue;
            }
            const int a = node.leftChild();
            const int b = node.rightChild();
            const double da = rss_distance(bvh->getBV(a).bv.rss, p);
            const double db = rss_distance(bvh->getBV(b).bv.rss, p);
            // Nearer child on top so it is opened first and tightens the bound for the other.
            if (da <= db) {
                stack.push_back({b, db});
                stack.push_back({a, da});
            } else {
                stack.push_back({a, da});
                stack.push_back({b, db});
            }
        }
        if (found) {
            distance = std::sqrt(best2);
        }
        return found;
    }

    static double rss_distance(const fcl::RSSd& r, const Eigen::Vector3d& p)
    {
        const Eigen::Vector3d local = r.axis.transpose() * (p - r.To);
        const double x = local.x() - std::clamp(local.x(), 0.0, r.l[0]);
        const double y = local.y() - std::clamp(local.y(), 0.0, r.l[1]);
        return std::max(0.0, std::sqrt(x * x + y * y + local.z() * local.z()) - r.r);
    }
};

ExactSdf::ExactSdf(const TriangleMesh& mesh, std::string_view what) : impl_(std::make_unique<Impl>())
{
    const std::string name(what);
    validate_mesh(mesh, name);
    if (mesh.empty()) {
        throw GeometryError(fmt::format("SDF of '{}': the mesh has no triangles", what));
    }
    Impl& m = *impl_;
    m.solid = mesh;
    clean_mesh(m.solid);
    if (m.solid.empty()) {
        throw GeometryError(fmt::format("SDF of '{}': all {} triangles have zero area", what, mesh.num_triangles()));
    }
    const OrientReport orient = orient_outward(m.solid);
    m.stats.triangles = m.solid.num_triangles();
    m.stats.parts = orient.parts;
    m.stats.faces_flipped = orient.flipped;
    m.winding = std::make_unique<detail::WindingNumber>(m.solid);

    // Faces buried inside another part (a seat board pushed into the frame) are not the boundary of
    // the solid: distances to them would make penetrations look shallow. A face is buried when the
    // winding number says "inside" just off both of its sides.
    m.surface.vertices = m.solid.vertices;
    if (orient.parts > 1) {
        const double eps = 1e-6 * std::max(1e-3, m.solid.bounds().size().norm());
        std::vector<std::uint8_t> keep(m.solid.faces.size(), 1);
        detail::parallel_for(m.solid.faces.size(), 0, [&](std::size_t begin, std::size_t end) {
            for (std::size_t f = begin; f < end; ++f) {
                const auto& t = m.solid.faces[f];
                const Eigen::Vector3d& a = m.solid.vertices[static_cast<std::size_t>(t[0])];
                const Eigen::Vector3d& b = m.solid.vertices[static_cast<std::size_t>(t[1])];
                const Eigen::Vector3d& c = m.solid.vertices[static_cast<std::size_t>(t[2])];
                const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
                const Eigen::Vector3d centre = (a + b + c) / 3.0;
                keep[f] = !((*m.winding)(centre + eps * n) > 0.5 && (*m.winding)(centre - eps * n) > 0.5);
            }
        });
        for (std::size_t f = 0; f < keep.size(); ++f) {
            if (keep[f]) {
                m.surface.faces.push_back(m.solid.faces[f]);
            }
        }
        if (m.surface.faces.empty()) { // cannot happen for a bounded solid; keep every face if it does
            m.surface.faces = m.solid.faces;
        }
    } else {
        m.surface.faces = m.solid.faces;
    }
    m.stats.surface_triangles = m.surface.num_triangles();

    std::vector<fcl::Triangle> tris;
    tris.reserve(m.surface.faces.size());
    for (const auto& f : m.surface.faces) {
        tris.emplace_back(static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]), static_cast<std::size_t>(f[2]));
    }
    m.bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    m.bvh->beginModel(static_cast<int>(tris.size()), static_cast<int>(m.surface.vertices.size()));
    m.bvh->addSubModel(m.surface.vertices, tris);
    m.bvh->endModel();
}

ExactSdf::~ExactSdf() = default;
ExactSdf::ExactSdf(ExactSdf&&) noexcept = default;
ExactSdf& ExactSdf::operator=(ExactSdf&&) noexcept = default;

const TriangleMesh& ExactSdf::surface() const { return impl_->surface; }
const SdfBuildStats& ExactSdf::stats() const { return impl_->stats; }

double ExactSdf::winding_number(const Eigen::Vector3d& p) const { return (*impl_->winding)(p); }

bool ExactSdf::unsigned_distance(const Eigen::Vector3d& p, double bound, double& distance, Eigen::Vector3d& nearest) const
{
    // A zero-radius sphere at p: FCL's sphere–triangle distance is exact. The mesh keeps the
    // identity transform, so FCL reads the shared BVH without touching it (thread-safe).
    const fcl::Sphered point(0.0);
    fcl::Transform3d at = fcl::Transform3d::Identity();
    at.translation() = p;
    const Solver solver;
    fcl::DistanceRequest<double> request(true);
    fcl::DistanceResult<double> result;
    // FCL keeps the best distance in the result and prunes BVH nodes farther than it: seeding it
    // with the bound skips most of the tree when only nearby surface matters.
    result.min_distance = bound;
    fcl::distance<Solver>(impl_->bvh.get(), fcl::Transform3d::Identity(), &point, at, &solver, request, result);
    if (!(result.min_distance < bound)) {
        return false;
    }
    distance = result.min_distance;
    nearest = result.nearest_points[0];
    return true;
}

bool ExactSdf::nearest_surface_point(const Eigen::Vector3d& p, double bound, double& distance,
                                     Eigen::Vector3d& nearest) const
{
    return impl_->nearest_point(p, bound, distance, nearest);
}

ExactSdf::Result ExactSdf::query(const Eigen::Vector3d& p) const
{
    Result r;
    double d = 0.0;
    if (!unsigned_distance(p, std::numeric_limits<double>::max(), d, r.nearest)) {
        throw GeometryError("SDF query: no surface (this is a bug)");
    }
    const double sign = inside(p) ? -1.0 : 1.0;
    r.distance = sign * d;
    if (d > 0.0) {
        r.gradient = sign * (p - r.nearest) / d;
    } else { // on the surface: the normal of the face there, pointing out
        double best = std::numeric_limits<double>::infinity();
        for (const auto& f : impl_->surface.faces) {
            const auto& v = impl_->surface.vertices;
            const Eigen::Vector3d c = closest_point_on_triangle(p, v[f[0]], v[f[1]], v[f[2]]);
            const double e = (c - p).squaredNorm();
            if (e < best) {
                best = e;
                r.gradient = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]).normalized();
            }
        }
    }
    return r;
}

// ---------------------------------------------------------------------------------------------
// Grid geometry

SdfGridSpec sdf_grid_spec(const AABB& bounds, const SdfOptions& options)
{
    check_options(options, "grid");
    if (bounds.empty()) {
        throw GeometryError("SDF grid: the bounds are empty");
    }
    SdfGridSpec spec;
    const int n = options.resolution;
    if (options.layout == SdfLayout::reference) {
        const Eigen::Vector3d c = bounds.center();
        const double s = 0.5 * (bounds.size() + Eigen::Vector3d(2.0, 2.0, 1.0)).maxCoeff();
        spec.spacing = 2.0 * s / (n - 1);
        spec.dims = Eigen::Vector3i::Constant(n);
        spec.origin = c - Eigen::Vector3d::Constant(s);
        return spec;
    }
    const Eigen::Vector3d ext = bounds.size() + Eigen::Vector3d::Constant(2.0 * options.margin);
    const double longest = ext.maxCoeff();
    if (!(longest > 0.0)) {
        throw GeometryError("SDF grid: a point-sized object with zero margin has no grid");
    }
    spec.spacing = longest / (n - 1);
    for (int a = 0; a < 3; ++a) {
        spec.dims[a] = std::clamp(static_cast<int>(std::ceil(ext[a] / spec.spacing - 1e-9)) + 1, 2, n);
    }
    // Centre the samples on the object so the margin is the same on both sides.
    spec.origin = bounds.center() - 0.5 * spec.spacing * (spec.dims - Eigen::Vector3i::Ones()).cast<double>();
    return spec;
}

TriangleMesh reference_floor_slab(const AABB& bounds)
{
    const Eigen::Vector3d c = bounds.center();
    const Eigen::Vector2d half = 0.5 * (bounds.size().head<2>() + Eigen::Vector2d(2.0, 2.0));
    return make_box(Eigen::Vector3d(c.x() - half.x(), c.y() - half.y(), -0.5),
                    Eigen::Vector3d(c.x() + half.x(), c.y() + half.y(), 0.0));
}

// ---------------------------------------------------------------------------------------------
// Building

SdfGrid build_sdf(const TriangleMesh& mesh, const SdfOptions& options, std::string_view what, SdfBuildStats* stats)
{
    const auto start = Clock::now();
    check_options(options, what);
    TriangleMesh input;
    const TriangleMesh* source = &mesh;
    if (options.layout == SdfLayout::reference) {
        validate_mesh(mesh, std::string(what));
        if (mesh.empty()) {
            throw GeometryError(fmt::format("SDF of '{}': the mesh has no triangles", what));
        }
        input = mesh;
        input.append(reference_floor_slab(mesh.bounds()));
        source = &input;
    }
    const ExactSdf exact(*source, what);
    const auto prepared = Clock::now();
    const int threads = detail::resolve_threads(options.threads);
    // The grid covers the object, not the slab: the slab only shapes distances near the floor.
    const SdfGridSpec spec = sdf_grid_spec(mesh.bounds(), options);
    const std::size_t n = spec.size();
    const double h = spec.spacing;
    const Eigen::Vector3i& dims = spec.dims;

    constexpr float unknown = std::numeric_limits<float>::infinity();
    std::vector<float> dist(n, unknown);
    std::vector<Eigen::Vector3f> nearest(n, Eigen::Vector3f::Zero());
    std::vector<std::int8_t> sign(n, 0);
    std::vector<std::uint8_t> exact_voxel(n, 0);

    // 1. The narrow band: voxels inside some surface triangle's bounds grown by the band width.
    const double width = options.band * h;
    const TriangleMesh& surface = exact.surface();
    for (const auto& f : surface.faces) {
        Eigen::Vector3d lo = surface.vertices[static_cast<std::size_t>(f[0])];
        Eigen::Vector3d hi = lo;
        for (int k = 1; k < 3; ++k) {
            lo = lo.cwiseMin(surface.vertices[static_cast<std::size_t>(f[k])]);
            hi = hi.cwiseMax(surface.vertices[static_cast<std::size_t>(f[k])]);
        }
        Eigen::Vector3i i0, i1;
        for (int a = 0; a < 3; ++a) {
            i0[a] = std::max(0, static_cast<int>(std::ceil((lo[a] - width - spec.origin[a]) / h)));
            i1[a] = std::min(dims[a] - 1, static_cast<int>(std::floor((hi[a] + width - spec.origin[a]) / h)));
        }
        for (int k = i0.z(); k <= i1.z(); ++k) {
            for (int j = i0.y(); j <= i1.y(); ++j) {
                for (int i = i0.x(); i <= i1.x(); ++i) {
                    exact_voxel[spec.index(i, j, k)] = 1;
                }
            }
        }
    }
    std::vector<std::size_t> band;
    for (std::size_t v = 0; v < n; ++v) {
        if (exact_voxel[v]) {
            band.push_back(v);
        }
    }
    if (band.empty()) {
        throw GeometryError(fmt::format("SDF of '{}': the surface misses the grid (this is a bug)", what));
    }

    // 2. Exact distances and winding-number signs in the band, in parallel.
    auto voxel_point = [&](std::size_t v) {
        const Eigen::Vector3i c = spec.voxel(v);
        return spec.point(c.x(), c.y(), c.z());
    };
    // Anything in the grown triangle bounds is within √3 band widths of its triangle.
    const double bound = width * std::sqrt(3.0) * 1.001;
    detail::parallel_for(band.size(), threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t b = begin; b < end; ++b) {
            const std::size_t v = band[b];
            const Eigen::Vector3d q = voxel_point(v);
            double d = 0.0;
            Eigen::Vector3d p;
            if (!exact.nearest_surface_point(q, bound, d, p)) {
                exact_voxel[v] = 0;
                continue;
            }
            dist[v] = static_cast<float>(d);
            nearest[v] = p.cast<float>();
            sign[v] = exact.inside(q) ? -1 : 1;
        }
    });
    std::size_t exact_count = 0;
    for (const std::size_t v : band) {
        exact_count += exact_voxel[v];
    }
    const auto banded = Clock::now();

    // 3. Closest-point sweeps: in each of the eight diagonal orders every voxel looks at its three
    // upwind neighbours and takes the nearest surface point any of them knows (squared distances,
    // precomputed coordinates: this loop runs 8 × 3 × voxels times).
    std::vector<float> xs(static_cast<std::size_t>(dims.x())), ys(static_cast<std::size_t>(dims.y())),
        zs(static_cast<std::size_t>(dims.z()));
    for (int i = 0; i < dims.x(); ++i) xs[static_cast<std::size_t>(i)] = static_cast<float>(spec.origin.x() + h * i);
    for (int j = 0; j < dims.y(); ++j) ys[static_cast<std::size_t>(j)] = static_cast<float>(spec.origin.y() + h * j);
    for (int k = 0; k < dims.z(); ++k) zs[static_cast<std::size_t>(k)] = static_cast<float>(spec.origin.z() + h * k);
    std::vector<float>& dist2 = dist; // squared from here on
    for (float& d : dist2) {
        d = d * d;
    }
    const std::ptrdiff_t nx = dims.x(), ny = dims.y(), nz = dims.z();
    const std::ptrdiff_t plane = nx * ny;
    for (int dir = 0; dir < 8; ++dir) {
        const std::ptrdiff_t di = (dir & 1) ? -1 : 1, dj = (dir & 2) ? -1 : 1, dk = (dir & 4) ? -1 : 1;
        for (std::ptrdiff_t kk = 0; kk < nz; ++kk) {
            const std::ptrdiff_t k = dk > 0 ? kk : nz - 1 - kk;
            const float z = zs[static_cast<std::size_t>(k)];
            const bool has_k = kk > 0;
            for (std::ptrdiff_t jj = 0; jj < ny; ++jj) {
                const std::ptrdiff_t j = dj > 0 ? jj : ny - 1 - jj;
                const float y = ys[static_cast<std::size_t>(j)];
                const bool has_j = jj > 0;
                const std::ptrdiff_t row = k * plane + j * nx;
                for (std::ptrdiff_t ii = 0; ii < nx; ++ii) {
                    const std::ptrdiff_t i = di > 0 ? ii : nx - 1 - ii;
                    const std::size_t v = static_cast<std::size_t>(row + i);
                    if (exact_voxel[v]) {
                        continue;
                    }
                    const float x = xs[static_cast<std::size_t>(i)];
                    float best = dist2[v];
                    std::size_t from = v;
                    const auto consider = [&](std::size_t u) {
                        if (dist2[u] == unknown) {
                            return;
                        }
                        const Eigen::Vector3f& p = nearest[u];
                        const float d2 = (x - p.x()) * (x - p.x()) + (y - p.y()) * (y - p.y()) + (z - p.z()) * (z - p.z());
                        if (d2 < best) {
                            best = d2;
                            from = u;
                        }
                    };
                    if (ii > 0) consider(static_cast<std::size_t>(static_cast<std::ptrdiff_t>(v) - di));
                    if (has_j) consider(static_cast<std::size_t>(static_cast<std::ptrdiff_t>(v) - dj * nx));
                    if (has_k) consider(static_cast<std::size_t>(static_cast<std::ptrdiff_t>(v) - dk * plane));
                    if (from != v) {
                        dist2[v] = best;
                        nearest[v] = nearest[from];
                        sign[v] = sign[from];
                    }
                }
            }
        }
    }
    for (float& d : dist2) {
        d = std::sqrt(d);
    }

    // 3b. Sign repair. Propagated signs are those of the winding number wherever it is far from
    // 1/2 off the surface, which is everywhere for closed parts. Across a hole it passes 1/2 in
    // free space, and there the propagated sign can be wrong. Check it on a coarse lattice; where
    // it disagrees, evaluate every voxel of the surrounding cells, growing the region cell by cell
    // while signs keep changing.
    {
        constexpr int stride = 4;
        const Eigen::Vector3i cells = (dims - Eigen::Vector3i::Ones()) / stride + Eigen::Vector3i::Ones();
        const auto cell_index = [&](const Eigen::Vector3i& c) {
            return static_cast<std::size_t>(c.x() + cells.x() * (c.y() + cells.y() * c.z()));
        };
        std::vector<std::uint8_t> verified(exact_voxel);
        std::vector<std::uint8_t> queued(static_cast<std::size_t>(cells.prod()), 0);
        std::vector<Eigen::Vector3i> wave;
        const auto enqueue = [&](const Eigen::Vector3i& c) {
            if ((c.array() >= 0).all() && (c.array() < cells.array()).all() && !queued[cell_index(c)]) {
                queued[cell_index(c)] = 1;
                wave.push_back(c);
            }
        };
        std::vector<std::size_t> lattice;
        for (int k = 0; k < dims.z(); k += stride) {
            for (int j = 0; j < dims.y(); j += stride) {
                for (int i = 0; i < dims.x(); i += stride) {
                    const std::size_t v = spec.index(i, j, k);
                    if (!verified[v]) {
                        lattice.push_back(v);
                    }
                }
            }
        }
        std::vector<std::uint8_t> disagrees(lattice.size(), 0);
        detail::parallel_for(lattice.size(), threads, [&](std::size_t begin, std::size_t end) {
            for (std::size_t l = begin; l < end; ++l) {
                const std::size_t v = lattice[l];
                const std::int8_t w = exact.inside(voxel_point(v)) ? -1 : 1;
                disagrees[l] = w != sign[v];
                sign[v] = w;
                verified[v] = 1;
            }
        });
        for (std::size_t l = 0; l < lattice.size(); ++l) {
            if (disagrees[l]) {
                const std::size_t v = lattice[l];
                const Eigen::Vector3i c = spec.voxel(v) / stride;
                for (int dz = -1; dz <= 0; ++dz)
                    for (int dy = -1; dy <= 0; ++dy)
                        for (int dx = -1; dx <= 0; ++dx) enqueue(c + Eigen::Vector3i(dx, dy, dz));
            }
        }
        while (!wave.empty()) {
            const std::vector<Eigen::Vector3i> current = std::move(wave);
            wave.clear();
            std::vector<std::uint8_t> changed(current.size(), 0);
            detail::parallel_for(current.size(), threads, [&](std::size_t begin, std::size_t end) {
                for (std::size_t w = begin; w < end; ++w) {
                    const Eigen::Vector3i lo = current[w] * stride;
                    const Eigen::Vector3i hi = (lo + Eigen::Vector3i::Constant(stride)).cwiseMin(dims - Eigen::Vector3i::Ones());
                    for (int k = lo.z(); k <= hi.z(); ++k)
                        for (int j = lo.y(); j <= hi.y(); ++j)
                            for (int i = lo.x(); i <= hi.x(); ++i) {
                                const std::size_t v = spec.index(i, j, k);
                                // Cells share their faces: a voxel there may be claimed by two
                                // threads, which then write the same value.
                                if (verified[v]) {
                                    continue;
                                }
                                const std::int8_t sv = exact.inside(spec.point(i, j, k)) ? -1 : 1;
                                changed[w] |= sv != sign[v];
                                sign[v] = sv;
                                verified[v] = 1;
                            }
                }
            });
            for (std::size_t w = 0; w < current.size(); ++w) {
                if (changed[w]) {
                    for (int dz = -1; dz <= 1; ++dz)
                        for (int dy = -1; dy <= 1; ++dy)
                            for (int dx = -1; dx <= 1; ++dx) enqueue(current[w] + Eigen::Vector3i(dx, dy, dz));
                }
            }
        }
    }

    // 4. Values and gradients. The gradient is the unit vector from the nearest surface point
    // (exact wherever the nearest point is unique); on the surface itself, central differences.
    std::vector<float> values(n);
    std::vector<Eigen::Vector3f> gradients(n, Eigen::Vector3f::Zero());
    std::vector<std::size_t> on_surface;
    for (std::size_t v = 0; v < n; ++v) {
        values[v] = static_cast<float>(sign[v]) * dist[v];
        const Eigen::Vector3f q = voxel_point(v).cast<float>();
        const Eigen::Vector3f r = q - nearest[v];
        const float len = r.norm();
        if (len > 1e-4f * static_cast<float>(h)) {
            gradients[v] = static_cast<float>(sign[v]) * r / len;
        } else {
            on_surface.push_back(v);
        }
    }
    for (const std::size_t v : on_surface) {
        const Eigen::Vector3i ijk = spec.voxel(v);
        const std::array<int, 3> c{ijk.x(), ijk.y(), ijk.z()};
        Eigen::Vector3f g;
        for (int a = 0; a < 3; ++a) {
            std::array<int, 3> lo = c, hi = c;
            lo[a] = std::max(0, c[a] - 1);
            hi[a] = std::min(dims[a] - 1, c[a] + 1);
            g[a] = values[spec.index(hi[0], hi[1], hi[2])] - values[spec.index(lo[0], lo[1], lo[2])];
        }
        gradients[v] = g.norm() > 0.0f ? Eigen::Vector3f(g.normalized()) : Eigen::Vector3f::UnitZ();
    }

    if (stats) {
        *stats = exact.stats();
        stats->exact_voxels = exact_count;
        const auto end = Clock::now();
        stats->seconds = std::chrono::duration<double>(end - start).count();
        stats->prepare_seconds = std::chrono::duration<double>(prepared - start).count();
        stats->band_seconds = std::chrono::duration<double>(banded - prepared).count();
        stats->sweep_seconds = std::chrono::duration<double>(end - banded).count();
    }
    return SdfGrid(spec, std::move(values), std::move(gradients));
}

// ---------------------------------------------------------------------------------------------
// Sampling

SdfGrid::SdfGrid(SdfGridSpec spec, std::vector<float> values, std::vector<Eigen::Vector3f> gradients)
    : spec_(std::move(spec)), values_(std::move(values)), gradients_(std::move(gradients))
{
    if ((spec_.dims.array() < 2).any() || !(spec_.spacing > 0.0) || values_.size() != spec_.size() ||
        gradients_.size() != spec_.size()) {
        throw GeometryError(fmt::format("SDF grid: {}x{}x{} samples, spacing {} m, {} values and {} gradients "
                                        "do not fit together",
                                        spec_.dims.x(), spec_.dims.y(), spec_.dims.z(), spec_.spacing,
                                        values_.size(), gradients_.size()));
    }
}

namespace {
struct Cell {
    std::size_t base;  // index of the lower corner
    Eigen::Vector3f t; // fractional position in the cell
    bool nan = false;  // a NaN coordinate: the sample is NaN too, never a made-up distance
};
constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();

// Border semantics: positions are clamped into the grid, so outside points read the border.
inline Cell locate(const SdfGridSpec& s, const Eigen::Vector3f& p)
{
    Cell c;
    Eigen::Vector3i i;
    for (int a = 0; a < 3; ++a) {
        const float hi = static_cast<float>(s.dims[a] - 1);
        float u = (p[a] - static_cast<float>(s.origin[a])) / static_cast<float>(s.spacing);
        c.nan = c.nan || std::isnan(u);
        u = std::isnan(u) ? 0.0f : std::clamp(u, 0.0f, hi);
        const int i0 = std::min(static_cast<int>(u), s.dims[a] - 2);
        i[a] = i0;
        c.t[a] = u - static_cast<float>(i0);
    }
    c.base = s.index(i.x(), i.y(), i.z());
    return c;
}

template <class T>
inline T trilinear(const std::vector<T>& g, const SdfGridSpec& s, const Cell& c)
{
    const std::size_t dx = 1;
    const std::size_t dy = static_cast<std::size_t>(s.dims.x());
    const std::size_t dz = dy * static_cast<std::size_t>(s.dims.y());
    const std::size_t b = c.base;
    const float tx = c.t.x(), ty = c.t.y(), tz = c.t.z();
    const T c00 = g[b] * (1 - tx) + g[b + dx] * tx;
    const T c10 = g[b + dy] * (1 - tx) + g[b + dy + dx] * tx;
    const T c01 = g[b + dz] * (1 - tx) + g[b + dz + dx] * tx;
    const T c11 = g[b + dz + dy] * (1 - tx) + g[b + dz + dy + dx] * tx;
    const T c0 = c00 * (1 - ty) + c10 * ty;
    const T c1 = c01 * (1 - ty) + c11 * ty;
    return c0 * (1 - tz) + c1 * tz;
}
} // namespace

void SdfGrid::sample(const Eigen::Ref<const Eigen::Matrix3Xf>& points, Eigen::Ref<Eigen::VectorXf> values) const
{
    if (values.size() != points.cols()) {
        throw GeometryError(fmt::format("SDF sample: {} points but room for {} values", points.cols(), values.size()));
    }
    if (empty()) {
        throw GeometryError("SDF sample: the grid is empty");
    }
    for (Eigen::Index c = 0; c < points.cols(); ++c) {
        const Cell cell = locate(spec_, points.col(c));
        values[c] = cell.nan ? nan_f : trilinear(values_, spec_, cell);
    }
}

void SdfGrid::sample(const Eigen::Ref<const Eigen::Matrix3Xf>& points, Eigen::Ref<Eigen::VectorXf> values,
                     Eigen::Ref<Eigen::Matrix3Xf> gradients) const
{
    if (values.size() != points.cols() || gradients.cols() != points.cols()) {
        throw GeometryError(fmt::format("SDF sample: {} points but room for {} values and {} gradients",
                                        points.cols(), values.size(), gradients.cols()));
    }
    if (empty()) {
        throw GeometryError("SDF sample: the grid is empty");
    }
    for (Eigen::Index c = 0; c < points.cols(); ++c) {
        const Cell cell = locate(spec_, points.col(c));
        if (cell.nan) {
            values[c] = nan_f;
            gradients.col(c).setConstant(nan_f);
            continue;
        }
        values[c] = trilinear(values_, spec_, cell);
        const Eigen::Vector3f g = trilinear(gradients_, spec_, cell);
        gradients.col(c) = g / std::max(g.norm(), 1e-12f);
    }
}

float SdfGrid::value(const Eigen::Vector3f& p) const
{
    if (empty()) {
        throw GeometryError("SDF sample: the grid is empty");
    }
    const Cell cell = locate(spec_, p);
    return cell.nan ? nan_f : trilinear(values_, spec_, cell);
}

bool SdfGrid::covers(const Eigen::Vector3f& p) const
{
    const Eigen::Vector3f lo = spec_.origin.cast<float>();
    const Eigen::Vector3f hi = spec_.max_corner().cast<float>();
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
}

Penetration SdfGrid::penetration(const Eigen::Ref<const Eigen::Matrix3Xf>& points) const
{
    Penetration p;
    if (empty()) {
        throw GeometryError("SDF penetration: the grid is empty");
    }
    for (Eigen::Index c = 0; c < points.cols(); ++c) {
        const Cell cell = locate(spec_, points.col(c));
        if (cell.nan) {
            throw GeometryError(fmt::format("SDF penetration: point {} is NaN", c));
        }
        const float d = trilinear(values_, spec_, cell);
        if (d < 0.0f) {
            p.sum_abs_negative += -d;
            p.max_depth = std::max(p.max_depth, static_cast<double>(-d));
            ++p.penetrating;
        }
    }
    return p;
}

// ---------------------------------------------------------------------------------------------

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c)
{
    const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) {
        return a;
    }
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) {
        return b;
    }
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        return a + d1 / (d1 - d3) * ab;
    }
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) {
        return c;
    }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        return a + d2 / (d2 - d6) * ac;
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
    }
    const double denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

} // namespace inhabit::geometry
