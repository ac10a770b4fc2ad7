#include <inhabit/geometry/affordance.hpp>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>

namespace inhabit::geometry {

std::string_view to_string(Action a)
{
    return a == Action::sit ? "sit" : "lie";
}

namespace {

constexpr double kNone = -std::numeric_limits<double>::infinity();

// The object seen from above: per cell, the highest surface and whether it is flat and upward.
struct HeightField {
    Eigen::Vector2d origin;
    double cell = 0;
    int nx = 0, ny = 0;
    std::vector<double> top;
    std::vector<char> flat;
    double at(int i, int j) const { return top[static_cast<std::size_t>(j * nx + i)]; }
    bool is_flat(int i, int j) const { return flat[static_cast<std::size_t>(j * nx + i)] != 0; }
    Eigen::Vector2d centre(int i, int j) const { return origin + cell * Eigen::Vector2d(i + 0.5, j + 0.5); }
    bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < nx && j < ny; }
};

HeightField height_field(const TriangleMesh& m, const AffordanceOptions& o)
{
    const AABB b = m.bounds();
    HeightField h;
    h.cell = o.cell;
    h.origin = b.min.head<2>() - Eigen::Vector2d::Constant(o.cell);
    h.nx = static_cast<int>(std::ceil((b.max.x() - b.min.x()) / o.cell)) + 2;
    h.ny = static_cast<int>(std::ceil((b.max.y() - b.min.y()) / o.cell)) + 2;
    h.top.assign(static_cast<std::size_t>(h.nx * h.ny), kNone);
    h.flat.assign(h.top.size(), 0);
    for (const auto& f : m.faces) {
        const Eigen::Vector3d& a = m.vertices[static_cast<std::size_t>(f[0])];
        const Eigen::Vector3d& c1 = m.vertices[static_cast<std::size_t>(f[1])];
        const Eigen::Vector3d& c2 = m.vertices[static_cast<std::size_t>(f[2])];
        const Eigen::Vector3d n = (c1 - a).cross(c2 - a);
        if (std::abs(n.z()) < 1e-12) {
            continue; // vertical: nothing seen from above
        }
        const bool up = std::abs(n.z()) / n.norm() > o.flat_normal;
        const double lo_x = std::min({a.x(), c1.x(), c2.x()}), hi_x = std::max({a.x(), c1.x(), c2.x()});
        const double lo_y = std::min({a.y(), c1.y(), c2.y()}), hi_y = std::max({a.y(), c1.y(), c2.y()});
        const int i0 = std::max(0, static_cast<int>(std::floor((lo_x - h.origin.x()) / h.cell - 0.5)));
        const int i1 = std::min(h.nx - 1, static_cast<int>(std::ceil((hi_x - h.origin.x()) / h.cell - 0.5)));
        const int j0 = std::max(0, static_cast<int>(std::floor((lo_y - h.origin.y()) / h.cell - 0.5)));
        const int j1 = std::min(h.ny - 1, static_cast<int>(std::ceil((hi_y - h.origin.y()) / h.cell - 0.5)));
        const double d = (c1.x() - a.x()) * (c2.y() - a.y()) - (c2.x() - a.x()) * (c1.y() - a.y());
        for (int j = j0; j <= j1; ++j) {
            for (int i = i0; i <= i1; ++i) {
                const Eigen::Vector2d p = h.centre(i, j);
                const double u =
                    ((c1.x() - p.x()) * (c2.y() - p.y()) - (c2.x() - p.x()) * (c1.y() - p.y())) / d;
                const double v =
                    ((c2.x() - p.x()) * (a.y() - p.y()) - (a.x() - p.x()) * (c2.y() - p.y())) / d;
                const double w = 1.0 - u - v;
                if (u < -1e-9 || v < -1e-9 || w < -1e-9) {
                    continue;
                }
                const double z = u * a.z() + v * c1.z() + w * c2.z();
                auto& t = h.top[static_cast<std::size_t>(j * h.nx + i)];
                if (z > t) {
                    t = z;
                    h.flat[static_cast<std::size_t>(j * h.nx + i)] = up ? 1 : 0;
                }
            }
        }
    }
    return h;
}

struct Region {
    std::vector<Eigen::Vector2i> cells;
    double height = 0;
    Eigen::Vector2d centre, axis_long, axis_short;
    double length = 0, width = 0;
};

// Flat cells in [lo, hi], grouped by 4-connectivity and height.
std::vector<Region> regions(const HeightField& h, double lo, double hi, double step)
{
    std::vector<int> label(h.top.size(), -1);
    std::vector<Region> out;
    for (int j = 0; j < h.ny; ++j) {
        for (int i = 0; i < h.nx; ++i) {
            const auto k = static_cast<std::size_t>(j * h.nx + i);
            if (label[k] >= 0 || !h.flat[k] || h.top[k] < lo || h.top[k] > hi) {
                continue;
            }
            Region r;
            std::queue<Eigen::Vector2i> q;
            q.emplace(i, j);
            label[k] = static_cast<int>(out.size());
            while (!q.empty()) {
                const Eigen::Vector2i c = q.front();
                q.pop();
                r.cells.push_back(c);
                for (const Eigen::Vector2i& d : {Eigen::Vector2i(1, 0), Eigen::Vector2i(-1, 0),
                                                 Eigen::Vector2i(0, 1), Eigen::Vector2i(0, -1)}) {
                    const Eigen::Vector2i n = c + d;
                    if (!h.inside(n.x(), n.y())) {
                        continue;
                    }
                    const auto kn = static_cast<std::size_t>(n.y() * h.nx + n.x());
                    if (label[kn] < 0 && h.flat[kn] && h.top[kn] >= lo && h.top[kn] <= hi &&
                        std::abs(h.top[kn] - h.at(c.x(), c.y())) < step) {
                        label[kn] = static_cast<int>(out.size());
                        q.push(n);
                    }
                }
            }
            // Shape: principal axes of the cell centres; extents along them.
            Eigen::Vector2d mean = Eigen::Vector2d::Zero();
            double z = 0;
            for (const auto& c : r.cells) {
                mean += h.centre(c.x(), c.y());
                z += h.at(c.x(), c.y());
            }
            mean /= static_cast<double>(r.cells.size());
            r.height = z / static_cast<double>(r.cells.size());
            Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
            for (const auto& c : r.cells) {
                const Eigen::Vector2d d = h.centre(c.x(), c.y()) - mean;
                cov += d * d.transpose();
            }
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
            r.axis_long = eig.eigenvectors().col(1).normalized();
            r.axis_short = Eigen::Vector2d(-r.axis_long.y(), r.axis_long.x());
            double lo_l = 1e9, hi_l = -1e9, lo_s = 1e9, hi_s = -1e9;
            for (const auto& c : r.cells) {
                const Eigen::Vector2d d = h.centre(c.x(), c.y()) - mean;
                lo_l = std::min(lo_l, d.dot(r.axis_long));
                hi_l = std::max(hi_l, d.dot(r.axis_long));
                lo_s = std::min(lo_s, d.dot(r.axis_short));
                hi_s = std::max(hi_s, d.dot(r.axis_short));
            }
            r.length = hi_l - lo_l + h.cell;
            r.width = hi_s - lo_s + h.cell;
            r.centre = mean + r.axis_long * 0.5 * (lo_l + hi_l) + r.axis_short * 0.5 * (lo_s + hi_s);
            out.push_back(std::move(r));
        }
    }
    return out;
}

// What stands beyond the region's edge in direction `dir` (within `reach`): the share of the edge
// behind which the object rises `rise` above the surface, and how high it rises there on average.
struct Rise {
    double coverage = 0, excess = 0;
};
Rise rise_beyond(const HeightField& h, const Region& r, const Eigen::Vector2d& dir, double reach, double rise)
{
    const Eigen::Vector2d across(-dir.y(), dir.x());
    double lo = 1e9, hi = -1e9, edge = -1e9;
    for (const auto& c : r.cells) {
        const Eigen::Vector2d d = h.centre(c.x(), c.y()) - r.centre;
        lo = std::min(lo, d.dot(across));
        hi = std::max(hi, d.dot(across));
        edge = std::max(edge, d.dot(dir));
    }
    int high = 0, total = 0;
    double excess = 0;
    for (double s = lo + 0.1 * (hi - lo); s <= hi - 0.1 * (hi - lo) + 1e-9; s += h.cell) {
        double best = kNone;
        for (double t = edge + 0.5 * h.cell; t <= edge + reach; t += 0.5 * h.cell) {
            const Eigen::Vector2d p = r.centre + dir * t + across * s;
            const int i = static_cast<int>(std::floor((p.x() - h.origin.x()) / h.cell));
            const int j = static_cast<int>(std::floor((p.y() - h.origin.y()) / h.cell));
            if (h.inside(i, j)) {
                best = std::max(best, h.at(i, j));
            }
        }
        if (best > r.height + rise) {
            ++high;
            excess += best - r.height;
        }
        ++total;
    }
    return {total > 0 ? static_cast<double>(high) / total : 0.0, high > 0 ? excess / high : 0.0};
}

double closeness(double v, double best, double spread)
{
    return std::clamp(1.0 - std::abs(v - best) / spread, 0.0, 1.0);
}

} // namespace

Affordances find_affordances(const TriangleMesh& object, const AffordanceOptions& o)
{
    Affordances out;
    if (object.empty()) {
        out.sit_reason = out.lie_reason = "the object has no surface";
        return out;
    }
    const HeightField h = height_field(object, o);
    const double top = *std::max_element(h.top.begin(), h.top.end());

    // Sitting: regions wide enough for a pelvis and thighs at a chair's height.
    double best_seat_height = kNone;
    for (const Region& r : regions(h, o.sit_min, o.bar_max, o.step)) {
        if (r.width < o.min_seat_side || r.length < o.min_seat_side) {
            continue;
        }
        if (r.height > o.sit_max && std::max(r.length, r.width) > o.bar_side) {
            continue; // high and wide: a table or a counter, not a bar stool
        }
        best_seat_height = std::max(best_seat_height, r.height);
        // Backrest: of 24 directions around the seat, the one behind which the object rises along
        // most of the edge and highest (a back stands higher than armrests). The body faces away.
        Eigen::Vector2d back_dir = r.axis_short;
        double back_value = 0, back_coverage = 0;
        for (int k = 0; k < 24; ++k) {
            const double th = 2 * std::numbers::pi * k / 24;
            const Eigen::Vector2d d(std::cos(th), std::sin(th));
            const Rise rs = rise_beyond(h, r, d, 0.2, o.back_rise);
            if (rs.coverage * rs.excess > back_value) {
                back_value = rs.coverage * rs.excess;
                back_coverage = rs.coverage;
                back_dir = d;
            }
        }
        const bool has_back = back_coverage > 0.5;
        if (has_back) {
            // Refine on the backrest itself: the high cells behind the seat, within 60° of that
            // direction, lie along a line; the body faces square to it.
            Eigen::Vector2d mean = Eigen::Vector2d::Zero();
            std::vector<Eigen::Vector2d> pts;
            const double reach = 0.5 * std::max(r.length, r.width) + 0.25;
            for (int j = 0; j < h.ny; ++j) {
                for (int i = 0; i < h.nx; ++i) {
                    const Eigen::Vector2d d = h.centre(i, j) - r.centre;
                    if (h.at(i, j) > r.height + o.back_rise && d.norm() < reach && d.norm() > 1e-9 &&
                        d.normalized().dot(back_dir) > 0.5) {
                        pts.push_back(h.centre(i, j));
                        mean += pts.back();
                    }
                }
            }
            if (pts.size() >= 10) {
                mean /= static_cast<double>(pts.size());
                Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
                for (const auto& q : pts) {
                    cov += (q - mean) * (q - mean).transpose();
                }
                const Eigen::Vector2d line =
                    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvectors().col(1);
                Eigen::Vector2d normal(-line.y(), line.x());
                if (normal.dot(back_dir) < 0) {
                    normal = -normal;
                }
                if (normal.dot(back_dir) > std::cos(30.0 * std::numbers::pi / 180)) {
                    back_dir = normal.normalized();
                }
            }
        }
        std::vector<Eigen::Vector2d> facings;
        if (has_back) {
            facings.push_back(-back_dir);
        } else if (r.length > 1.5 * r.width) {
            facings = {r.axis_short, -r.axis_short}; // a bench: either long side
        } else {
            facings = {r.axis_short, -r.axis_short, r.axis_long, -r.axis_long}; // a stool
        }
        // Along a long region, one seat every `spacing` (a sofa's places).
        const int places = std::max(1, static_cast<int>(std::floor((r.length - 0.1) / o.spacing)));
        for (const auto& facing : facings) {
            const bool across_short = std::abs(facing.dot(r.axis_short)) > 0.7;
            const Eigen::Vector2d along = across_short ? r.axis_long : r.axis_short;
            const double depth = across_short ? r.width : r.length;
            const int n = across_short ? places : 1;
            for (int k = 0; k < n; ++k) {
                const double offset =
                    (k - (n - 1) / 2.0) * (across_short ? std::min(o.spacing, r.length / n) : 0.0);
                // The pelvis sits back on the seat: a quarter of the depth behind the centre.
                const Eigen::Vector2d p = r.centre + along * offset - facing * (0.25 * std::min(depth, 0.6));
                Affordance a;
                a.action = Action::sit;
                a.pelvis = Eigen::Vector3d(p.x(), p.y(), r.height);
                a.facing = facing;
                a.surface_height = r.height;
                a.length = r.length;
                a.width = r.width;
                a.backrest = has_back;
                a.score = (0.5 + 0.5 * closeness(r.height, 0.45, 0.25)) * (has_back ? 1.0 : 0.8) *
                          (n > 1 && (k == 0 || k == n - 1) ? 0.95 : 1.0);
                out.sit.push_back(a);
            }
        }
    }
    if (out.sit.empty()) {
        out.sit_reason =
            best_seat_height == kNone
                ? fmt::format("no flat surface between {:.2f} and {:.2f} m high at least {:.2f} m across "
                              "(or a bar seat up to {:.2f} m) (the object's top is at {:.2f} m)",
                              o.sit_min, o.sit_max, o.min_seat_side, o.bar_max, top)
                : "no seat wide enough";
    }

    // Lying: long regions at bed or sofa height; the head toward the higher end (a headboard).
    for (const Region& r : regions(h, o.lie_min, o.lie_max, o.step)) {
        if (r.length < o.min_lie_length || r.width < o.min_lie_width) {
            continue;
        }
        const double head_fwd = rise_beyond(h, r, r.axis_long, 0.25, o.back_rise).coverage;
        const double head_back = rise_beyond(h, r, -r.axis_long, 0.25, o.back_rise).coverage;
        for (const double sign : {1.0, -1.0}) {
            const double rise = sign > 0 ? head_fwd : head_back;
            Affordance a;
            a.action = Action::lie;
            const Eigen::Vector2d head = sign * r.axis_long;
            // The pelvis a little toward the feet from the middle of a person-length body.
            const Eigen::Vector2d p = r.centre + head * std::max(0.0, (r.length - 1.9) / 2) - head * 0.05;
            a.pelvis = Eigen::Vector3d(p.x(), p.y(), r.height);
            a.facing = head;
            a.surface_height = r.height;
            a.length = r.length;
            a.width = r.width;
            a.backrest = rise > 0.5;
            a.score = (0.6 + 0.4 * closeness(r.height, 0.5, 0.3)) * std::clamp(r.width / 0.9, 0.6, 1.0) *
                      (a.backrest ? 1.0 : (std::max(head_fwd, head_back) > 0.5 ? 0.6 : 0.9));
            out.lie.push_back(a);
        }
    }
    if (out.lie.empty()) {
        out.lie_reason =
            fmt::format("no flat surface between {:.2f} and {:.2f} m high at least {:.1f} × {:.2f} m",
                        o.lie_min, o.lie_max, o.min_lie_length, o.min_lie_width);
    }
    const auto by_score = [](const Affordance& a, const Affordance& b) { return a.score > b.score; };
    std::stable_sort(out.sit.begin(), out.sit.end(), by_score);
    std::stable_sort(out.lie.begin(), out.lie.end(), by_score);
    return out;
}

} // namespace inhabit::geometry
