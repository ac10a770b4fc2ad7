// Navmesh stages 1-3 with exact arithmetic (Epeck): which floor area a standing agent can occupy.
//   1. footprints: every triangle clipped to the height band [step_height, agent_height], projected
//      to the floor; vertical-only pieces (zero-thickness walls) become thin slabs so they still block;
//   2. union of all footprints, and the walkable floor (given outline, floor triangles, or bounds);
//   3. dilation of (obstacles ∪ outside of the floor) by a polygon circumscribing the agent's disc
//      (so the agent never gets closer than its radius), and the free floor as what is left.
#include <inhabit/geometry/error.hpp>

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/minkowski_sum_2.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "navmesh_stages.hpp"

namespace inhabit::geometry::detail {

namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using IK = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = EK::Point_2;
using Polygon = CGAL::Polygon_2<EK>;
using Pwh = CGAL::Polygon_with_holes_2<EK>;
using PolygonSet = CGAL::Polygon_set_2<EK>;

double ms_since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// Sutherland-Hodgman against z >= lo and z <= hi; returns the clipped convex polygon (may be empty).
int clip_to_band(const std::array<Eigen::Vector3d, 3>& tri, double lo, double hi,
                 std::array<Eigen::Vector3d, 5>& out)
{
    std::array<Eigen::Vector3d, 5> a, b;
    int na = 3;
    for (int i = 0; i < 3; ++i) {
        a[static_cast<std::size_t>(i)] = tri[static_cast<std::size_t>(i)];
    }
    auto clip = [](const std::array<Eigen::Vector3d, 5>& in, int n, std::array<Eigen::Vector3d, 5>& res,
                   double plane, double sign) {
        int m = 0;
        for (int i = 0; i < n; ++i) {
            const Eigen::Vector3d& p = in[static_cast<std::size_t>(i)];
            const Eigen::Vector3d& q = in[static_cast<std::size_t>((i + 1) % n)];
            const double dp = sign * (p.z() - plane), dq = sign * (q.z() - plane);
            if (dp >= 0) {
                res[static_cast<std::size_t>(m++)] = p;
            }
            if ((dp >= 0) != (dq >= 0) && m < 5) {
                const double t = dp / (dp - dq);
                res[static_cast<std::size_t>(m++)] = p + t * (q - p);
            }
        }
        return m;
    };
    na = clip(a, na, b, lo, 1.0);
    if (na < 2) {
        return 0;
    }
    na = clip(b, na, out, hi, -1.0);
    return na < 2 ? 0 : na;
}

Polygon to_exact(const std::vector<IK::Point_2>& pts)
{
    Polygon poly;
    for (const auto& p : pts) {
        poly.push_back(Point(p.x(), p.y()));
    }
    return poly;
}

struct Segment2 {
    Eigen::Vector2d a, b;
};

/// The footprint of one clipped piece: its convex hull when it has an area, else (vertical geometry,
/// e.g. a zero-thickness wall) the segment it projects to. Returns 0 (nothing), 1 (area) or 2 (segment).
int footprint(const std::array<Eigen::Vector3d, 5>& piece, int n, Polygon& out, Segment2& seg)
{
    std::vector<IK::Point_2> pts, hull;
    for (int i = 0; i < n; ++i) {
        pts.emplace_back(piece[static_cast<std::size_t>(i)].x(), piece[static_cast<std::size_t>(i)].y());
    }
    CGAL::convex_hull_2(pts.begin(), pts.end(), std::back_inserter(hull));
    // Longest chord, to tell slivers from real areas.
    double best = 0.0;
    Eigen::Vector2d a(pts[0].x(), pts[0].y()), b = a;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        for (std::size_t j = i + 1; j < pts.size(); ++j) {
            const Eigen::Vector2d p(pts[i].x(), pts[i].y()), q(pts[j].x(), pts[j].y());
            if ((q - p).squaredNorm() > best) {
                best = (q - p).squaredNorm();
                a = p;
                b = q;
            }
        }
    }
    const double length = std::sqrt(best);
    if (length < 1e-9) {
        return 0;
    }
    double area = 0.0;
    if (hull.size() >= 3) {
        for (std::size_t i = 0; i < hull.size(); ++i) {
            const auto& p = hull[i];
            const auto& q = hull[(i + 1) % hull.size()];
            area += p.x() * q.y() - q.x() * p.y();
        }
        area *= 0.5;
    }
    // Anything wider than a nanometre keeps its area; only truly vertical pieces become segments
    // (their dilation is exact as segments, so no thickness needs inventing).
    if (hull.size() >= 3 && 2.0 * area / length >= 1e-9) {
        out = to_exact(hull);
        return 1;
    }
    seg = {a, b};
    return 2;
}

/// A segment grown by half_width on every side (only used with a zero agent radius, where a
/// zero-thickness wall must still cut the floor).
Polygon slab(const Segment2& s, double half_width)
{
    const double length = (s.b - s.a).norm();
    const Eigen::Vector2d d = (s.b - s.a) / length;
    const Eigen::Vector2d nrm(-d.y(), d.x());
    const Eigen::Vector2d a0 = s.a - half_width * d, b0 = s.b + half_width * d;
    std::vector<IK::Point_2> pts;
    for (const Eigen::Vector2d& p :
         {Eigen::Vector2d(a0 - half_width * nrm), Eigen::Vector2d(b0 - half_width * nrm),
          Eigen::Vector2d(b0 + half_width * nrm), Eigen::Vector2d(a0 + half_width * nrm)}) {
        pts.emplace_back(p.x(), p.y());
    }
    return to_exact(pts);
}

/// segment ⊕ disc: the convex hull of the disc polygon at both ends.
Polygon capsule(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::vector<Eigen::Vector2d>& disc)
{
    std::vector<IK::Point_2> pts, hull;
    pts.reserve(2 * disc.size());
    for (const auto& d : disc) {
        pts.emplace_back(a.x() + d.x(), a.y() + d.y());
        pts.emplace_back(b.x() + d.x(), b.y() + d.y());
    }
    CGAL::convex_hull_2(pts.begin(), pts.end(), std::back_inserter(hull));
    return to_exact(hull);
}

Polygon rectangle(double x0, double y0, double x1, double y1)
{
    Polygon p;
    p.push_back(Point(x0, y0));
    p.push_back(Point(x1, y0));
    p.push_back(Point(x1, y1));
    p.push_back(Point(x0, y1));
    return p;
}

/// The agent's disc as a polygon circumscribing it: every edge is tangent to the circle, and with
/// segments a multiple of 4 the axis-aligned extents are exactly the radius.
std::vector<Eigen::Vector2d> disc_polygon(double radius, int segments)
{
    std::vector<Eigen::Vector2d> p;
    const double circum = radius / std::cos(std::numbers::pi / segments);
    for (int k = 0; k < segments; ++k) {
        const double a = (2.0 * k + 1.0) * std::numbers::pi / segments;
        p.emplace_back(circum * std::cos(a), circum * std::sin(a));
    }
    return p;
}

void collect_edges(const Polygon& poly, std::vector<Segment2>& out)
{
    for (auto e = poly.edges_begin(); e != poly.edges_end(); ++e) {
        out.push_back({{CGAL::to_double(e->source().x()), CGAL::to_double(e->source().y())},
                       {CGAL::to_double(e->target().x()), CGAL::to_double(e->target().y())}});
    }
}

Polygon2 to_double(const Polygon& poly)
{
    Polygon2 out;
    out.reserve(poly.size());
    for (auto it = poly.vertices_begin(); it != poly.vertices_end(); ++it) {
        out.emplace_back(CGAL::to_double(it->x()), CGAL::to_double(it->y()));
    }
    return out;
}

/// The boundary segments of a region (cycles: outer boundaries and holes) in a uniform grid, for
/// the coverage test of thin pieces: which cells a segment touches, and ray parity for inside.
class BoundaryGrid {
public:
    explicit BoundaryGrid(std::vector<Segment2> edges) : edges_(std::move(edges))
    {
        if (edges_.empty()) {
            return;
        }
        lo_ = hi_ = edges_.front().a;
        for (const auto& e : edges_) {
            lo_ = lo_.cwiseMin(e.a).cwiseMin(e.b);
            hi_ = hi_.cwiseMax(e.a).cwiseMax(e.b);
        }
        const Eigen::Vector2d ext = (hi_ - lo_).cwiseMax(1e-6);
        cell_ = std::max(std::sqrt(ext.x() * ext.y() / static_cast<double>(edges_.size())), 1e-3);
        w_ = std::min(4096, static_cast<int>(ext.x() / cell_) + 1);
        h_ = std::min(4096, static_cast<int>(ext.y() / cell_) + 1);
        cells_.resize(static_cast<std::size_t>(w_) * static_cast<std::size_t>(h_));
        for (int i = 0; i < static_cast<int>(edges_.size()); ++i) {
            const auto& e = edges_[static_cast<std::size_t>(i)];
            const auto [x0, y0] = cell_of(e.a.cwiseMin(e.b));
            const auto [x1, y1] = cell_of(e.a.cwiseMax(e.b));
            for (int y = y0; y <= y1; ++y) {
                for (int x = x0; x <= x1; ++x) {
                    cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) +
                           static_cast<std::size_t>(x)]
                        .push_back(i);
                }
            }
        }
    }

    /// Calls f(edge) for every edge whose cells meet the box [a, b] (an edge may come twice).
    template <class F> void for_edges_near(const Eigen::Vector2d& a, const Eigen::Vector2d& b, F&& f) const
    {
        if (edges_.empty()) {
            return;
        }
        const auto [x0, y0] = cell_of(a.cwiseMin(b));
        const auto [x1, y1] = cell_of(a.cwiseMax(b));
        for (int y = y0; y <= y1; ++y) {
            for (int x = x0; x <= x1; ++x) {
                for (const int i : cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) +
                                          static_cast<std::size_t>(x)]) {
                    f(edges_[static_cast<std::size_t>(i)]);
                }
            }
        }
    }

    bool on_boundary(const Eigen::Vector2d& p, double eps) const
    {
        bool on = false;
        const Eigen::Vector2d pad = Eigen::Vector2d::Constant(eps);
        for_edges_near(p - pad, p + pad, [&](const Segment2& e) {
            const Eigen::Vector2d f = e.b - e.a;
            const double len2 = f.squaredNorm();
            const double u = len2 > 0 ? std::clamp((p - e.a).dot(f) / len2, 0.0, 1.0) : 0.0;
            on = on || (e.a + u * f - p).squaredNorm() <= eps * eps;
        });
        return on;
    }

    /// Even-odd test with a ray towards +x (edges counted once: the ray meets each row of cells).
    bool inside(const Eigen::Vector2d& p) const
    {
        if (edges_.empty() || p.x() > hi_.x() || p.y() < lo_.y() || p.y() > hi_.y()) {
            return false;
        }
        const auto [x0, y] = cell_of(p);
        bool in = false;
        for (int x = x0; x < w_; ++x) {
            for (const int i : cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) +
                                      static_cast<std::size_t>(x)]) {
                const auto& e = edges_[static_cast<std::size_t>(i)];
                // Count an edge only in the first cell of this row that it touches at or right of p.
                const int first = std::max(x0, cell_of(e.a.cwiseMin(e.b)).first);
                if (x != first) {
                    continue;
                }
                if ((e.a.y() > p.y()) != (e.b.y() > p.y()) &&
                    p.x() < (e.b.x() - e.a.x()) * (p.y() - e.a.y()) / (e.b.y() - e.a.y()) + e.a.x()) {
                    in = !in;
                }
            }
        }
        return in;
    }

private:
    std::pair<int, int> cell_of(const Eigen::Vector2d& p) const
    {
        return {std::clamp(static_cast<int>((p.x() - lo_.x()) / cell_), 0, w_ - 1),
                std::clamp(static_cast<int>((p.y() - lo_.y()) / cell_), 0, h_ - 1)};
    }

    std::vector<Segment2> edges_;
    Eigen::Vector2d lo_ = Eigen::Vector2d::Zero(), hi_ = Eigen::Vector2d::Zero();
    double cell_ = 1.0;
    int w_ = 0, h_ = 0;
    std::vector<std::vector<int>> cells_;
};

/// True when every point of s lies in the closed region bounded by `boundary` (vertical faces of
/// closed furniture lie on their footprint's edge and add nothing). s is cut where it crosses the
/// boundary, and both ends and the middle of every piece are classified. Clipping rounds points of
/// a vertical face off its footprint's edge by ~1e-16 m: within a nanometre counts as on it.
bool covered(const Segment2& s, const BoundaryGrid& boundary)
{
    std::vector<double> cuts{0.0, 1.0};
    const Eigen::Vector2d d = s.b - s.a;
    boundary.for_edges_near(s.a, s.b, [&](const Segment2& e) {
        const Eigen::Vector2d f = e.b - e.a;
        const double den = d.x() * f.y() - d.y() * f.x();
        if (std::abs(den) < 1e-15) {
            return; // parallel (or collinear: then the pieces' midpoints decide)
        }
        const Eigen::Vector2d w = e.a - s.a;
        const double t = (w.x() * f.y() - w.y() * f.x()) / den, u = (w.x() * d.y() - w.y() * d.x()) / den;
        if (t > 0.0 && t < 1.0 && u >= -1e-12 && u <= 1.0 + 1e-12) {
            cuts.push_back(t);
        }
    });
    std::sort(cuts.begin(), cuts.end());
    for (std::size_t i = 0; i <= cuts.size(); ++i) {
        const double t = i == cuts.size() ? 1.0 : (i == 0 ? 0.0 : 0.5 * (cuts[i - 1] + cuts[i]));
        const Eigen::Vector2d p = s.a + t * d;
        if (!boundary.on_boundary(p, 1e-9) && !boundary.inside(p)) {
            return false;
        }
    }
    return true;
}

PolygonSet floor_region(const Scene& scene, const NavmeshConfig& cfg, const AABB& bounds)
{
    PolygonSet floor;
    if (!scene.floor.empty()) {
        for (std::size_t i = 0; i < scene.floor.size(); ++i) {
            Polygon p;
            for (const auto& v : scene.floor[i]) {
                if (!v.allFinite()) {
                    throw GeometryError(
                        fmt::format("scene '{}': floor outline {} has a non-finite point", scene.name, i));
                }
                p.push_back(Point(v.x(), v.y()));
            }
            if (p.size() < 3 || !p.is_simple()) {
                throw GeometryError(fmt::format("scene '{}': floor outline {} is not a simple polygon (needs "
                                                ">= 3 points and no self-crossing)",
                                                scene.name, i));
            }
            if (p.orientation() == CGAL::CLOCKWISE) {
                p.reverse_orientation();
            }
            floor.join(p);
        }
        return floor;
    }
    // Upward-facing triangles at floor height of room objects (shells, floor slabs). Furniture never
    // defines floor: the bottoms of real models often face up (flipped normals).
    std::vector<Polygon> pieces;
    double area = 0.0;
    for (const auto& obj : scene.objects) {
        if (obj.category != Category::room) {
            continue;
        }
        const auto& m = obj.mesh;
        for (const auto& f : m.faces) {
            const Eigen::Vector3d& a = m.vertices[static_cast<std::size_t>(f[0])];
            const Eigen::Vector3d& b = m.vertices[static_cast<std::size_t>(f[1])];
            const Eigen::Vector3d& c = m.vertices[static_cast<std::size_t>(f[2])];
            const double tol = cfg.floor_tolerance;
            if (std::abs(a.z()) > tol || std::abs(b.z()) > tol || std::abs(c.z()) > tol) {
                continue;
            }
            const Eigen::Vector3d n = (b - a).cross(c - a);
            const double a2 = n.z(); // twice the projected signed area
            if (!(n.norm() > 0) || std::abs(n.z()) < 0.7 * n.norm() || std::abs(a2) < 1e-10) {
                continue;
            }
            Polygon p;
            p.push_back(Point(a.x(), a.y()));
            p.push_back(Point(b.x(), b.y()));
            p.push_back(Point(c.x(), c.y()));
            if (a2 < 0) {
                p.reverse_orientation(); // downward winding: a floor modelled the other way up
            }
            area += 0.5 * std::abs(a2);
            pieces.push_back(std::move(p));
        }
    }
    if (area >= 0.25) {
        floor.join(pieces.begin(), pieces.end());
        return floor;
    }
    const double m = cfg.floor_margin;
    floor.join(rectangle(bounds.min.x() - m, bounds.min.y() - m, bounds.max.x() + m, bounds.max.y() + m));
    return floor;
}

} // namespace

struct Footprints {
    PolygonSet obstacles;       // union of the area footprints
    std::vector<Segment2> thin; // vertical-only pieces
    PolygonSet floor;
    std::size_t blocking_triangles = 0;
    double ms = 0.0;
};

void FootprintsDeleter::operator()(Footprints* f) const
{
    std::default_delete<Footprints>()(f);
}

FootprintsPtr compute_footprints(const Scene& scene, const NavmeshConfig& cfg)
{
    FootprintsPtr result(new Footprints());
    const auto t0 = std::chrono::steady_clock::now();

    const AABB bounds = scene.bounds();
    if (bounds.empty()) {
        throw GeometryError(
            fmt::format("scene '{}' has no geometry and no floor outline: nothing to walk on", scene.name));
    }
    if ((bounds.size().array() > cfg.max_extent).any()) {
        throw GeometryError(fmt::format(
            "scene '{}' is {:.1f} x {:.1f} x {:.1f} m, larger than max_extent {:.0f} m: check the unit scale",
            scene.name, bounds.size().x(), bounds.size().y(), bounds.size().z(), cfg.max_extent));
    }

    // 1. Footprints.
    std::vector<Polygon> footprints;
    std::vector<Segment2>& thin = result->thin;
    std::array<Eigen::Vector3d, 5> piece;
    for (const auto& obj : scene.objects) {
        validate_mesh(obj.mesh, fmt::format("object '{}'", obj.id));
        const auto& m = obj.mesh;
        for (const auto& f : m.faces) {
            const std::array<Eigen::Vector3d, 3> tri{m.vertices[static_cast<std::size_t>(f[0])],
                                                     m.vertices[static_cast<std::size_t>(f[1])],
                                                     m.vertices[static_cast<std::size_t>(f[2])]};
            const int n = clip_to_band(tri, cfg.step_height, cfg.agent_height, piece);
            if (n == 0) {
                continue;
            }
            ++result->blocking_triangles;
            Polygon fp;
            Segment2 seg;
            const int kind = footprint(piece, n, fp, seg);
            if (kind == 1) {
                footprints.push_back(std::move(fp));
            } else if (kind == 2) {
                thin.push_back(seg);
            }
        }
    }
    result->obstacles.join(footprints.begin(), footprints.end());

    // 2. The floor.
    result->floor = floor_region(scene, cfg, bounds);
    if (result->floor.is_empty()) {
        throw GeometryError(fmt::format("scene '{}': no floor found", scene.name));
    }
    result->ms = ms_since(t0);
    return result;
}

FreeSpace compute_free_space(const Footprints& fp, const NavmeshConfig& cfg)
{
    FreeSpace result;
    result.blocking_triangles = fp.blocking_triangles;
    result.obstacle_polygons = fp.obstacles.number_of_polygons_with_holes();
    result.ms_footprints = fp.ms;
    const PolygonSet& obstacles = fp.obstacles;
    const PolygonSet& floor = fp.floor;
    const std::vector<Segment2>& thin = fp.thin;

    // 3. Dilation by the agent disc D; free floor = floor \ (obstacles ⊕ D) \ (∂floor ⊕ D).
    // A hole-free obstacle is dilated by CGAL's Minkowski sum of two simple polygons. CGAL 5.5's
    // sum for polygons with holes throws std::bad_array_new_length on some inputs, so those, the
    // floor's boundary and the thin (vertical) pieces use P ⊕ D = P ∪ (∂P ⊕ D): each boundary
    // segment ⊕ D is the convex hull of D at both ends, exact without an invented thickness.
    PolygonSet free_space = floor;
    if (cfg.agent_radius > 0.0) {
        const std::vector<Eigen::Vector2d> disc = disc_polygon(cfg.agent_radius, cfg.disc_segments);
        Polygon disc_exact;
        for (const auto& d : disc) {
            disc_exact.push_back(Point(d.x(), d.y()));
        }
        std::vector<Pwh> dilated_pieces;
        std::vector<Segment2> edges;
        auto collect_pwh_edges = [&edges](const Pwh& p) {
            collect_edges(p.outer_boundary(), edges);
            for (auto h = p.holes_begin(); h != p.holes_end(); ++h) {
                collect_edges(*h, edges);
            }
        };
        std::vector<Pwh> obstacle_pwh;
        obstacles.polygons_with_holes(std::back_inserter(obstacle_pwh));
        for (const auto& p : obstacle_pwh) {
            if (p.has_holes()) {
                dilated_pieces.push_back(p);
                collect_pwh_edges(p);
            } else {
                dilated_pieces.push_back(CGAL::minkowski_sum_2(p.outer_boundary(), disc_exact));
            }
        }
        // Thin pieces count only where no area footprint already covers them.
        std::vector<Segment2> obstacle_boundary;
        for (const auto& p : obstacle_pwh) {
            collect_edges(p.outer_boundary(), obstacle_boundary);
            for (auto h = p.holes_begin(); h != p.holes_end(); ++h) {
                collect_edges(*h, obstacle_boundary);
            }
        }
        const BoundaryGrid boundary_grid(std::move(obstacle_boundary));
        for (const auto& t : thin) {
            if (!covered(t, boundary_grid)) {
                edges.push_back(t);
            }
        }
        std::vector<Pwh> floor_pwh;
        floor.polygons_with_holes(std::back_inserter(floor_pwh));
        for (const auto& p : floor_pwh) {
            collect_pwh_edges(p);
        }
        std::vector<Polygon> capsules;
        capsules.reserve(edges.size());
        for (const auto& e : edges) {
            capsules.push_back(capsule(e.a, e.b, disc));
        }
        PolygonSet dilated;
        dilated.join(dilated_pieces.begin(), dilated_pieces.end());
        dilated.join(capsules.begin(), capsules.end());
        free_space.difference(dilated);
    } else {
        // No clearance: a zero-thickness wall still has to cut the floor, as a thin slab.
        PolygonSet blocked = obstacles;
        std::vector<Polygon> slabs;
        for (const auto& sg : thin) {
            slabs.push_back(slab(sg, cfg.thin_wall_half_width));
        }
        blocked.join(slabs.begin(), slabs.end());
        free_space.difference(blocked);
    }
    std::vector<Pwh> free_pwh;
    free_space.polygons_with_holes(std::back_inserter(free_pwh));
    for (const auto& p : free_pwh) {
        PolygonWithHoles2 out;
        out.outer = to_double(p.outer_boundary());
        for (auto h = p.holes_begin(); h != p.holes_end(); ++h) {
            out.holes.push_back(to_double(*h));
        }
        result.regions.push_back(std::move(out));
    }
    return result;
}

} // namespace inhabit::geometry::detail
