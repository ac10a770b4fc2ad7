// Navmesh data, topology and spatial index, and the build pipeline that ties the stages together.
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/navmesh.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include "navmesh_stages.hpp"

namespace inhabit::geometry {

namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
    return a.x() * b.y() - a.y() * b.x();
}

Eigen::Vector2d closest_on_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                                   const Eigen::Vector2d& b)
{
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return a + t * ab;
}

} // namespace

Navmesh::Navmesh(std::vector<Eigen::Vector2d> vertices, std::vector<std::array<int, 3>> triangles,
                 NavmeshConfig config)
    : config_(config), vertices_(std::move(vertices)), triangles_(std::move(triangles))
{
    for (auto& t : triangles_) {
        const Eigen::Vector2d &a = vertices_[static_cast<std::size_t>(t[0])],
                              &b = vertices_[static_cast<std::size_t>(t[1])],
                              &c = vertices_[static_cast<std::size_t>(t[2])];
        if (cross(b - a, c - a) < 0) {
            std::swap(t[1], t[2]);
        }
    }
    build_topology();
    build_index();
}

void Navmesh::build_topology()
{
    neighbours_.assign(triangles_.size(), {-1, -1, -1});
    std::unordered_map<long long, std::pair<int, int>> open_edges;
    open_edges.reserve(triangles_.size() * 2);
    for (int t = 0; t < static_cast<int>(triangles_.size()); ++t) {
        for (int k = 0; k < 3; ++k) {
            const int a = triangles_[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)];
            const int b = triangles_[static_cast<std::size_t>(t)][static_cast<std::size_t>((k + 1) % 3)];
            const long long key =
                static_cast<long long>(std::min(a, b)) << 32 | static_cast<unsigned>(std::max(a, b));
            auto [it, inserted] = open_edges.try_emplace(key, t, k);
            if (!inserted) {
                const auto [u, uk] = it->second;
                neighbours_[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)] = u;
                neighbours_[static_cast<std::size_t>(u)][static_cast<std::size_t>(uk)] = t;
                open_edges.erase(it);
            }
        }
    }
    components_.assign(triangles_.size(), -1);
    component_area_.clear();
    std::vector<int> stack;
    for (int seed = 0; seed < static_cast<int>(triangles_.size()); ++seed) {
        if (components_[static_cast<std::size_t>(seed)] >= 0) {
            continue;
        }
        const int c = static_cast<int>(component_area_.size());
        double area = 0.0;
        stack.assign(1, seed);
        components_[static_cast<std::size_t>(seed)] = c;
        while (!stack.empty()) {
            const int t = stack.back();
            stack.pop_back();
            const auto& tri = triangles_[static_cast<std::size_t>(t)];
            area += 0.5 * cross(vertices_[static_cast<std::size_t>(tri[1])] -
                                    vertices_[static_cast<std::size_t>(tri[0])],
                                vertices_[static_cast<std::size_t>(tri[2])] -
                                    vertices_[static_cast<std::size_t>(tri[0])]);
            for (const int n : neighbours_[static_cast<std::size_t>(t)]) {
                if (n >= 0 && components_[static_cast<std::size_t>(n)] < 0) {
                    components_[static_cast<std::size_t>(n)] = c;
                    stack.push_back(n);
                }
            }
        }
        component_area_.push_back(area);
    }
}

void Navmesh::build_index()
{
    cell_start_.clear();
    cell_items_.clear();
    grid_w_ = grid_h_ = 0;
    if (triangles_.empty()) {
        return;
    }
    Eigen::Vector2d lo = vertices_.front(), hi = lo;
    for (const auto& v : vertices_) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
    }
    const Eigen::Vector2d ext = (hi - lo).cwiseMax(1e-6);
    // About two triangles per cell on average; never finer than 2 cm, never more than 1M cells.
    cell_size_ = std::max({std::sqrt(ext.x() * ext.y() / (0.5 * static_cast<double>(triangles_.size()))),
                           0.02, std::sqrt(ext.x() * ext.y() / 1e6)});
    grid_origin_ = lo;
    grid_w_ = std::max(1, static_cast<int>(std::ceil(ext.x() / cell_size_)));
    grid_h_ = std::max(1, static_cast<int>(std::ceil(ext.y() / cell_size_)));
    const auto ncell = static_cast<std::size_t>(grid_w_) * static_cast<std::size_t>(grid_h_);
    std::vector<int> counts(ncell + 1, 0);
    auto cell_range = [&](const std::array<int, 3>& t, int& x0, int& y0, int& x1, int& y1) {
        Eigen::Vector2d a = vertices_[static_cast<std::size_t>(t[0])], b = a;
        for (int k = 1; k < 3; ++k) {
            a = a.cwiseMin(vertices_[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])]);
            b = b.cwiseMax(vertices_[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])]);
        }
        x0 = std::clamp(static_cast<int>(std::floor((a.x() - lo.x()) / cell_size_)), 0, grid_w_ - 1);
        y0 = std::clamp(static_cast<int>(std::floor((a.y() - lo.y()) / cell_size_)), 0, grid_h_ - 1);
        x1 = std::clamp(static_cast<int>(std::floor((b.x() - lo.x()) / cell_size_)), 0, grid_w_ - 1);
        y1 = std::clamp(static_cast<int>(std::floor((b.y() - lo.y()) / cell_size_)), 0, grid_h_ - 1);
    };
    int x0, y0, x1, y1;
    for (const auto& t : triangles_) {
        cell_range(t, x0, y0, x1, y1);
        for (int y = y0; y <= y1; ++y) {
            for (int x = x0; x <= x1; ++x) {
                ++counts[static_cast<std::size_t>(y) * static_cast<std::size_t>(grid_w_) +
                         static_cast<std::size_t>(x) + 1];
            }
        }
    }
    for (std::size_t i = 1; i < counts.size(); ++i) {
        counts[i] += counts[i - 1];
    }
    cell_start_ = counts;
    cell_items_.resize(static_cast<std::size_t>(counts.back()));
    for (int i = 0; i < static_cast<int>(triangles_.size()); ++i) {
        cell_range(triangles_[static_cast<std::size_t>(i)], x0, y0, x1, y1);
        for (int y = y0; y <= y1; ++y) {
            for (int x = x0; x <= x1; ++x) {
                cell_items_[static_cast<std::size_t>(
                    counts[static_cast<std::size_t>(y) * static_cast<std::size_t>(grid_w_) +
                           static_cast<std::size_t>(x)]++)] = i;
            }
        }
    }
}

std::span<const int> Navmesh::cell(int cx, int cy) const
{
    const std::size_t c =
        static_cast<std::size_t>(cy) * static_cast<std::size_t>(grid_w_) + static_cast<std::size_t>(cx);
    return {cell_items_.data() + cell_start_[c],
            static_cast<std::size_t>(cell_start_[c + 1] - cell_start_[c])};
}

double Navmesh::area() const
{
    double a = 0.0;
    for (const double c : component_area_) {
        a += c;
    }
    return a;
}

bool Navmesh::contains(int t, const Eigen::Vector2d& p, double eps) const
{
    const auto& tri = triangles_[static_cast<std::size_t>(t)];
    for (std::size_t k = 0; k < 3; ++k) {
        const Eigen::Vector2d& a = vertices_[static_cast<std::size_t>(tri[k])];
        const Eigen::Vector2d e = vertices_[static_cast<std::size_t>(tri[(k + 1) % 3])] - a;
        // Signed distance of p to the edge's line (positive inside, CCW) >= -eps, without a sqrt.
        const double c = cross(e, p - a);
        if (c < 0.0 && c * c > eps * eps * e.squaredNorm()) {
            return false;
        }
    }
    return true;
}

int Navmesh::locate(const Eigen::Vector2d& p, double eps) const
{
    if (grid_w_ == 0 || !p.allFinite()) {
        return -1;
    }
    const int cx = static_cast<int>(std::floor((p.x() - grid_origin_.x()) / cell_size_));
    const int cy = static_cast<int>(std::floor((p.y() - grid_origin_.y()) / cell_size_));
    // A point within eps outside the grid can still touch a boundary triangle: clamp.
    if (cx < -1 || cy < -1 || cx > grid_w_ || cy > grid_h_) {
        return -1;
    }
    const int x = std::clamp(cx, 0, grid_w_ - 1), y = std::clamp(cy, 0, grid_h_ - 1);
    for (const int t : cell(x, y)) {
        if (contains(t, p, eps)) {
            return t;
        }
    }
    return -1;
}

int Navmesh::locate(const Eigen::Vector2d& p, int hint, double eps) const
{
    if (hint >= 0 && hint < static_cast<int>(triangles_.size()) && p.allFinite()) {
        if (contains(hint, p, eps)) {
            return hint;
        }
        for (const int n : neighbours_[static_cast<std::size_t>(hint)]) {
            if (n >= 0 && contains(n, p, eps)) {
                return n;
            }
        }
    }
    return locate(p, eps);
}

MeshPoint Navmesh::closest_point(const Eigen::Vector2d& p, int component) const
{
    MeshPoint best;
    best.distance = std::numeric_limits<double>::infinity();
    if (grid_w_ == 0 || !p.allFinite()) {
        return best;
    }
    if (const int t = locate(p);
        t >= 0 && (component < 0 || components_[static_cast<std::size_t>(t)] == component)) {
        return {p, t, 0.0};
    }
    auto consider = [&](int t) {
        if (component >= 0 && components_[static_cast<std::size_t>(t)] != component) {
            return;
        }
        const auto& tri = triangles_[static_cast<std::size_t>(t)];
        for (int k = 0; k < 3; ++k) {
            const Eigen::Vector2d q = closest_on_segment(
                p, vertices_[static_cast<std::size_t>(tri[static_cast<std::size_t>(k)])],
                vertices_[static_cast<std::size_t>(tri[static_cast<std::size_t>((k + 1) % 3)])]);
            const double d = (q - p).norm();
            if (d < best.distance) {
                best = {q, t, d};
            }
        }
    };
    // Rings of cells around p (clamped into the grid) until no unvisited cell can be closer.
    const int cx = static_cast<int>(std::floor((p.x() - grid_origin_.x()) / cell_size_));
    const int cy = static_cast<int>(std::floor((p.y() - grid_origin_.y()) / cell_size_));
    const int max_ring =
        std::max({std::abs(cx), std::abs(cy), std::abs(cx - grid_w_), std::abs(cy - grid_h_)}) + 1;
    // Rings with no cell inside the grid are skipped (a query far outside the mesh).
    const int first_ring = std::max({0, -cx, cx - (grid_w_ - 1), -cy, cy - (grid_h_ - 1)});
    for (int r = first_ring; r <= max_ring; ++r) {
        for (int y = cy - r; y <= cy + r; ++y) {
            if (y < 0 || y >= grid_h_) {
                continue;
            }
            const bool edge_row = (y == cy - r || y == cy + r);
            for (int x = cx - r; x <= cx + r; x += (edge_row ? 1 : 2 * r)) {
                if (x >= 0 && x < grid_w_) {
                    for (const int t : cell(x, y)) {
                        consider(t);
                    }
                }
                if (r == 0) {
                    break;
                }
            }
        }
        // Every cell outside ring r is at least r cells (minus the offset inside p's cell) away.
        if (best.triangle >= 0 && best.distance <= r * cell_size_) {
            break;
        }
    }
    if (best.triangle < 0) {
        best.distance = 0.0;
    }
    return best;
}

namespace {

void check_config(const NavmeshConfig& config)
{
    if (!(config.agent_radius >= 0.0) || !(config.agent_radius < 5.0)) {
        throw GeometryError(fmt::format("navmesh: agent_radius {} m is outside [0, 5)", config.agent_radius));
    }
    if (!(config.step_height >= 0.0) || !(config.agent_height > config.step_height)) {
        throw GeometryError(fmt::format("navmesh: need 0 <= step_height ({}) < agent_height ({})",
                                        config.step_height, config.agent_height));
    }
    if (config.disc_segments < 8 || config.disc_segments % 4 != 0 || config.disc_segments > 1024) {
        throw GeometryError(fmt::format("navmesh: disc_segments {} must be a multiple of 4 in [8, 1024]",
                                        config.disc_segments));
    }
}

Navmesh build_from_footprints(const detail::Footprints& footprints, const NavmeshConfig& config,
                              NavmeshBuildStats* stats)
{
    const auto t0 = std::chrono::steady_clock::now();
    const detail::FreeSpace free = detail::compute_free_space(footprints, config);
    const auto t1 = std::chrono::steady_clock::now();
    std::vector<Eigen::Vector2d> vertices;
    std::vector<std::array<int, 3>> triangles;
    detail::triangulate_free_space(free.regions, vertices, triangles);
    const auto t2 = std::chrono::steady_clock::now();
    Navmesh mesh(std::move(vertices), std::move(triangles), config);
    const auto t3 = std::chrono::steady_clock::now();
    if (stats != nullptr) {
        auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
        stats->blocking_triangles = free.blocking_triangles;
        stats->obstacle_polygons = free.obstacle_polygons;
        stats->triangles = mesh.triangles().size();
        stats->components = mesh.num_components();
        stats->walkable_area = mesh.area();
        stats->ms_footprints = free.ms_footprints;
        stats->ms_dilation = ms(t0, t1);
        stats->ms_triangulation = ms(t1, t2);
        stats->ms_index = ms(t2, t3);
        stats->ms_total = free.ms_footprints + ms(t0, t3);
    }
    return mesh;
}

} // namespace

Navmesh build_navmesh(const Scene& scene, const NavmeshConfig& config, NavmeshBuildStats* stats)
{
    check_config(config);
    return build_from_footprints(*detail::compute_footprints(scene, config), config, stats);
}

SceneNavmeshes build_scene_navmeshes(const Scene& scene, double loose_radius, double tight_radius,
                                     NavmeshConfig base)
{
    // Footprints do not depend on the radius: computed once for both meshes.
    SceneNavmeshes out;
    base.agent_radius = loose_radius;
    check_config(base);
    NavmeshConfig tight = base;
    tight.agent_radius = tight_radius;
    check_config(tight);
    const detail::FootprintsPtr footprints = detail::compute_footprints(scene, base);
    out.loose = build_from_footprints(*footprints, base, &out.loose_stats);
    out.tight = build_from_footprints(*footprints, tight, &out.tight_stats);
    return out;
}

} // namespace inhabit::geometry
