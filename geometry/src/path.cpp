// A* over navmesh triangles (node = triangle, entered at the midpoint of the portal crossed, as
// Detour does) followed by the "simple stupid funnel" string pulling over the portal sequence.
#include <inhabit/geometry/path.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace inhabit::geometry {

namespace {

double orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c)
{
    return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

/// The edge of triangle `from` shared with `to`: (right, left) seen when walking from → to.
std::pair<Eigen::Vector2d, Eigen::Vector2d> portal(const Navmesh& m, int from, int to)
{
    const auto& nb = m.neighbours()[static_cast<std::size_t>(from)];
    const auto& tri = m.triangles()[static_cast<std::size_t>(from)];
    for (int k = 0; k < 3; ++k) {
        if (nb[static_cast<std::size_t>(k)] == to) {
            // Interior is left of v_k → v_k+1 (CCW); leaving through it, v_k is on the right.
            return {m.vertices()[static_cast<std::size_t>(tri[static_cast<std::size_t>(k)])],
                    m.vertices()[static_cast<std::size_t>(tri[static_cast<std::size_t>((k + 1) % 3)])]};
        }
    }
    return {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()}; // not reached: corridor triangles are adjacent
}

std::string fmt_point(const Eigen::Vector2d& p)
{
    return fmt::format("({:.2f}, {:.2f})", p.x(), p.y());
}

} // namespace

std::string to_string(PathStatus s)
{
    switch (s) {
    case PathStatus::found:
        return "found";
    case PathStatus::unreachable:
        return "unreachable";
    case PathStatus::start_off_mesh:
        return "start_off_mesh";
    case PathStatus::goal_off_mesh:
        return "goal_off_mesh";
    case PathStatus::empty_navmesh:
        return "empty_navmesh";
    }
    return "unknown";
}

double path_length(const std::vector<Eigen::Vector2d>& w)
{
    double len = 0.0;
    for (std::size_t i = 1; i < w.size(); ++i) {
        len += (w[i] - w[i - 1]).norm();
    }
    return len;
}

std::vector<Eigen::Vector2d> resample_path(const std::vector<Eigen::Vector2d>& w, double spacing)
{
    if (!(spacing > 0.0) || w.size() < 2) {
        return w;
    }
    std::vector<Eigen::Vector2d> out{w.front()};
    for (std::size_t i = 1; i < w.size(); ++i) {
        const double len = (w[i] - w[i - 1]).norm();
        const int pieces = std::max(1, static_cast<int>(std::ceil(len / spacing - 1e-9)));
        for (int k = 1; k <= pieces; ++k) {
            out.push_back(w[i - 1] + (w[i] - w[i - 1]) * (static_cast<double>(k) / pieces));
        }
    }
    return out;
}

PathResult PathQuery::find(const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                           const PathOptions& options)
{
    PathResult r;
    if (mesh_.empty()) {
        r.status = PathStatus::empty_navmesh;
        r.message = "the navmesh is empty: the scene has no walkable floor for this agent radius";
        return r;
    }
    if (!start.allFinite() || !goal.allFinite()) {
        r.status = !start.allFinite() ? PathStatus::start_off_mesh : PathStatus::goal_off_mesh;
        r.message = "start and goal must be finite numbers";
        return r;
    }
    const MeshPoint s = mesh_.closest_point(start);
    if (s.triangle < 0 || s.distance > options.max_snap_distance) {
        r.status = PathStatus::start_off_mesh;
        r.message = fmt::format("start {} is {:.2f} m from the walkable area (limit {:.2f} m)",
                                fmt_point(start), s.distance, options.max_snap_distance);
        return r;
    }
    const MeshPoint g = mesh_.closest_point(goal);
    if (g.triangle < 0 || g.distance > options.max_snap_distance) {
        r.status = PathStatus::goal_off_mesh;
        r.message = fmt::format("goal {} is {:.2f} m from the walkable area (limit {:.2f} m)",
                                fmt_point(goal), g.distance, options.max_snap_distance);
        return r;
    }
    r.start = s.point;
    r.start_snap_distance = s.distance;
    r.goal = g.point;
    r.goal_snap_distance = g.distance;

    const int sc = mesh_.components()[static_cast<std::size_t>(s.triangle)];
    if (mesh_.components()[static_cast<std::size_t>(g.triangle)] != sc) {
        const MeshPoint reach = mesh_.closest_point(goal, sc);
        r.status = PathStatus::unreachable;
        r.closest_reachable = reach.point;
        r.message = fmt::format(
            "goal {} cannot be reached from start {}; the closest reachable point is {} ({:.2f} m "
            "from the goal)",
            fmt_point(goal), fmt_point(start), fmt_point(reach.point), reach.distance);
        return r;
    }
    astar(s.triangle, g.triangle, r.start, r.goal);
    funnel(r.start, r.goal, r.waypoints);
    if (options.resample_spacing > 0.0) {
        r.waypoints = resample_path(r.waypoints, options.resample_spacing);
    }
    r.length = path_length(r.waypoints);
    r.status = PathStatus::found;
    return r;
}

bool PathQuery::astar(int start_tri, int goal_tri, const Eigen::Vector2d& start, const Eigen::Vector2d& goal)
{
    const std::size_t n = mesh_.triangles().size();
    if (visit_stamp_.size() != n) {
        visit_stamp_.assign(n, 0);
        g_.resize(n);
        parent_.resize(n);
        entry_.resize(n);
        stamp_ = 0;
    }
    if (++stamp_ == 0) { // wrapped: clear once every 4 billion queries
        std::fill(visit_stamp_.begin(), visit_stamp_.end(), 0);
        stamp_ = 1;
    }
    // Open list as a min-heap on f in reused storage (no allocation per query once warm).
    auto& open = open_;
    open.clear();
    const auto push = [&open](double f, int t) {
        open.emplace_back(f, t);
        std::push_heap(open.begin(), open.end(), std::greater<>());
    };
    auto touch = [&](int t) { return visit_stamp_[static_cast<std::size_t>(t)] == stamp_; };
    visit_stamp_[static_cast<std::size_t>(start_tri)] = stamp_;
    g_[static_cast<std::size_t>(start_tri)] = 0.0;
    parent_[static_cast<std::size_t>(start_tri)] = -1;
    entry_[static_cast<std::size_t>(start_tri)] = start;
    push((goal - start).norm(), start_tri);
    bool reached = false;
    while (!open.empty()) {
        std::pop_heap(open.begin(), open.end(), std::greater<>());
        const auto [f, t] = open.back();
        open.pop_back();
        const auto ts = static_cast<std::size_t>(t);
        if (f > g_[ts] + (goal - entry_[ts]).norm() + 1e-12) {
            continue; // stale entry
        }
        if (t == goal_tri) {
            reached = true;
            break;
        }
        for (const int nb : mesh_.neighbours()[ts]) {
            if (nb < 0) {
                continue;
            }
            const auto [right, left] = portal(mesh_, t, nb);
            const Eigen::Vector2d mid = 0.5 * (right + left);
            const double g = g_[ts] + (mid - entry_[ts]).norm();
            const auto ns = static_cast<std::size_t>(nb);
            if (!touch(nb) || g < g_[ns]) {
                visit_stamp_[ns] = stamp_;
                g_[ns] = g;
                parent_[ns] = t;
                entry_[ns] = mid;
                push(g + (goal - mid).norm(), nb);
            }
        }
    }
    corridor_.clear();
    if (!reached) {
        return false;
    }
    for (int t = goal_tri; t >= 0; t = parent_[static_cast<std::size_t>(t)]) {
        corridor_.push_back(t);
    }
    std::reverse(corridor_.begin(), corridor_.end());
    return true;
}

void PathQuery::funnel(const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                       std::vector<Eigen::Vector2d>& out)
{
    out.clear();
    auto& rights = rights_;
    auto& lefts = lefts_;
    rights.assign(1, start);
    lefts.assign(1, start);
    for (std::size_t i = 0; i + 1 < corridor_.size(); ++i) {
        const auto [r, l] = portal(mesh_, corridor_[i], corridor_[i + 1]);
        rights.push_back(r);
        lefts.push_back(l);
    }
    rights.push_back(goal);
    lefts.push_back(goal);

    out.push_back(start);
    Eigen::Vector2d apex = start, left = lefts[0], right = rights[0];
    std::size_t apex_i = 0, left_i = 0, right_i = 0;
    const auto same = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return (a - b).squaredNorm() < 1e-18;
    };
    // A side crossed over the other: that other side's point becomes a corner and the new apex;
    // the scan restarts after it.
    auto corner = [&](const Eigen::Vector2d& p, std::size_t p_i, std::size_t& i) {
        apex = p;
        apex_i = p_i;
        out.push_back(apex);
        left = right = apex;
        left_i = right_i = apex_i;
        i = apex_i;
    };
    for (std::size_t i = 1; i < rights.size(); ++i) {
        const Eigen::Vector2d& r = rights[i];
        const Eigen::Vector2d& l = lefts[i];
        if (orient(apex, right, r) >= 0.0) { // r does not widen the funnel on the right
            if (same(apex, right) || orient(apex, left, r) < 0.0) {
                right = r;
                right_i = i;
            } else {
                corner(left, left_i, i);
                continue;
            }
        }
        if (orient(apex, left, l) <= 0.0) { // l does not widen the funnel on the left
            if (same(apex, left) || orient(apex, right, l) > 0.0) {
                left = l;
                left_i = i;
            } else {
                corner(right, right_i, i);
                continue;
            }
        }
    }
    if (out.size() == 1 || !same(out.back(), goal)) { // start and goal are always both there
        out.push_back(goal);
    }
}

} // namespace inhabit::geometry
