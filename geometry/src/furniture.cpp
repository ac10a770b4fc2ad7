#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/furniture.hpp>

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <utility>

#include "rng.hpp"

namespace inhabit::geometry {

namespace {

constexpr std::array<std::pair<FurnitureType, std::string_view>, 8> kTypes{{
    {FurnitureType::chair, "chair"},
    {FurnitureType::stool, "stool"},
    {FurnitureType::armchair, "armchair"},
    {FurnitureType::sofa, "sofa"},
    {FurnitureType::l_sofa, "l_sofa"},
    {FurnitureType::bed, "bed"},
    {FurnitureType::table, "table"},
    {FurnitureType::desk, "desk"},
}};

using detail::Rng;

/// Realistic size ranges per type [m]; {0, 0} = not drawn (0, or derived).
struct SizeRanges {
    double width[2], depth[2], seat[2], back[2];
};

SizeRanges size_ranges(FurnitureType t)
{
    switch (t) {
    case FurnitureType::chair:
        return {{0.42, 0.50}, {0.44, 0.52}, {0.43, 0.48}, {0.80, 0.95}};
    case FurnitureType::stool: // round: depth = width
        return {{0.32, 0.40}, {0, 0}, {0.45, 0.65}, {0, 0}};
    case FurnitureType::armchair:
        return {{0.75, 0.95}, {0.75, 0.90}, {0.40, 0.45}, {0.75, 0.95}};
    case FurnitureType::sofa:
        return {{1.8, 2.4}, {0.85, 1.0}, {0.40, 0.45}, {0.75, 0.90}};
    case FurnitureType::l_sofa:
        return {{2.2, 2.8}, {0.85, 1.0}, {0.40, 0.45}, {0.75, 0.90}};
    case FurnitureType::bed:
        return {{0.9, 1.8}, {2.0, 2.1}, {0.45, 0.55}, {0.9, 1.1}};
    case FurnitureType::table:
        return {{0.8, 1.6}, {0.7, 0.9}, {0.72, 0.76}, {0, 0}};
    case FurnitureType::desk:
        return {{1.2, 1.6}, {0.6, 0.75}, {0.72, 0.76}, {0, 0}};
    }
    return {};
}

/// Fills the sizes not given, drawing in the order width, depth, seat, back.
void draw_sizes(FurnitureType t, FurnitureParams& p, Rng& rng)
{
    const SizeRanges r = size_ranges(t);
    auto draw = [&rng](double& v, const double(&range)[2]) {
        if (range[1] == 0.0) {
            v = 0.0;
        } else if (!(v > 0.0)) {
            v = rng.uniform(range[0], range[1]);
        }
    };
    draw(p.width, r.width);
    if (t == FurnitureType::stool) {
        p.depth = p.width;
    } else {
        draw(p.depth, r.depth);
    }
    draw(p.seat_height, r.seat);
    draw(p.back_height, r.back);
}

void box(TriangleMesh& m, double x0, double y0, double z0, double x1, double y1, double z1)
{
    m.append(make_box({x0, y0, z0}, {x1, y1, z1}));
}

void legs(TriangleMesh& m, double w, double d, double top, double size, double inset = 0.0)
{
    const double hx = w / 2 - inset, hy = d / 2 - inset;
    for (const double sx : {-1.0, 1.0}) {
        for (const double sy : {-1.0, 1.0}) {
            const double cx = sx * (hx - size / 2), cy = sy * (hy - size / 2);
            box(m, cx - size / 2, cy - size / 2, 0.0, cx + size / 2, cy + size / 2, top);
        }
    }
}

/// Upholstered seat (armchair, sofa): plinth, cushion up to the seat height, back, arms.
void upholstered(TriangleMesh& m, double w, double d, double seat, double back, double arm_w, double back_d)
{
    box(m, -w / 2, -d / 2, 0.05, w / 2, d / 2, seat - 0.12);                          // plinth
    box(m, -w / 2 + arm_w, -d / 2, seat - 0.12, w / 2 - arm_w, d / 2 - back_d, seat); // cushion
    box(m, -w / 2, d / 2 - back_d, seat - 0.12, w / 2, d / 2, back);                  // back
    box(m, -w / 2, -d / 2, seat - 0.12, -w / 2 + arm_w, d / 2 - back_d, seat + 0.2);  // arms
    box(m, w / 2 - arm_w, -d / 2, seat - 0.12, w / 2, d / 2 - back_d, seat + 0.2);
    legs(m, w, d, 0.05, 0.06, 0.03);
}

} // namespace

std::string to_string(FurnitureType t)
{
    for (const auto& [type, name] : kTypes) {
        if (type == t) {
            return std::string(name);
        }
    }
    return "unknown";
}

std::optional<FurnitureType> furniture_type_from_string(std::string_view name)
{
    for (const auto& [type, n] : kTypes) {
        if (n == name) {
            return type;
        }
    }
    return std::nullopt;
}

Category category_of(FurnitureType t)
{
    switch (t) {
    case FurnitureType::chair:
        return Category::chair;
    case FurnitureType::stool:
        return Category::stool;
    case FurnitureType::armchair:
        return Category::armchair;
    case FurnitureType::sofa:
    case FurnitureType::l_sofa:
        return Category::sofa;
    case FurnitureType::bed:
        return Category::bed;
    case FurnitureType::table:
        return Category::table;
    case FurnitureType::desk:
        return Category::desk;
    }
    return Category::other;
}

FurnitureModel make_furniture(FurnitureType type, std::uint64_t seed, FurnitureParams p)
{
    for (const double v : {p.width, p.depth, p.seat_height, p.back_height}) {
        if (!std::isfinite(v) || v < 0.0 || v > 10.0) {
            throw GeometryError(fmt::format("{}: size parameters must be in [0, 10] m (0 = random), got {}",
                                            to_string(type), v));
        }
    }
    Rng rng(seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(type));
    draw_sizes(type, p, rng);
    TriangleMesh m;
    switch (type) {
    case FurnitureType::chair: {
        const double w = p.width, d = p.depth, s = p.seat_height;
        legs(m, w, d, s - 0.04, 0.04);
        box(m, -w / 2, -d / 2, s - 0.04, w / 2, d / 2, s);            // seat
        box(m, -w / 2, d / 2 - 0.03, s, w / 2, d / 2, p.back_height); // backrest
        break;
    }
    case FurnitureType::stool: {
        legs(m, p.width * 0.9, p.depth * 0.9, p.seat_height - 0.04, 0.035);
        m.append(make_cylinder({0, 0, p.seat_height - 0.04}, p.width / 2, 0.04, 24));
        break;
    }
    case FurnitureType::armchair:
        upholstered(m, p.width, p.depth, p.seat_height, p.back_height, 0.15, 0.18);
        break;
    case FurnitureType::sofa:
        upholstered(m, p.width, p.depth, p.seat_height, p.back_height, 0.18, 0.2);
        break;
    case FurnitureType::l_sofa: {
        upholstered(m, p.width, p.depth, p.seat_height, p.back_height, 0.18, 0.2);
        // Chaise on the left end, reaching forward.
        const double chaise = rng.uniform(0.7, 0.9), cw = 0.8;
        const double x0 = -p.width / 2, y0 = -p.depth / 2 - chaise;
        box(m, x0, y0, 0.05, x0 + cw, -p.depth / 2, p.seat_height);
        box(m, x0, y0, p.seat_height - 0.12, x0 + 0.18, -p.depth / 2, p.seat_height + 0.2);
        p.depth += chaise;
        m.transform(Eigen::Isometry3d(Eigen::Translation3d(0, chaise / 2, 0))); // re-centre in y
        break;
    }
    case FurnitureType::bed: {
        const double w = p.width, d = p.depth;
        legs(m, w, d, 0.12, 0.06);
        box(m, -w / 2, -d / 2, 0.12, w / 2, d / 2, 0.3);                                      // frame
        box(m, -w / 2 + 0.02, -d / 2 + 0.02, 0.3, w / 2 - 0.02, d / 2 - 0.06, p.seat_height); // mattress
        box(m, -w / 2, d / 2 - 0.06, 0.12, w / 2, d / 2, p.back_height); // headboard at +y
        break;
    }
    case FurnitureType::table: {
        legs(m, p.width, p.depth, p.seat_height - 0.04, 0.05, 0.04);
        box(m, -p.width / 2, -p.depth / 2, p.seat_height - 0.04, p.width / 2, p.depth / 2, p.seat_height);
        break;
    }
    case FurnitureType::desk: {
        const double w = p.width, d = p.depth, h = p.seat_height;
        box(m, -w / 2, -d / 2, 0.0, -w / 2 + 0.03, d / 2, h - 0.03); // side panels
        box(m, w / 2 - 0.03, -d / 2, 0.0, w / 2, d / 2, h - 0.03);
        box(m, -w / 2, d / 2 - 0.02, 0.3, w / 2, d / 2, h - 0.03); // modesty panel
        box(m, -w / 2, -d / 2, h - 0.03, w / 2, d / 2, h);         // top
        break;
    }
    }
    return {std::move(m), p};
}

TriangleMesh make_walls(const Polygon2& line, bool closed, double thickness, double height,
                        const std::vector<DoorGap>& doors)
{
    if (line.size() < 2 || !(thickness > 0) || !(height > 0)) {
        throw GeometryError("walls: need >= 2 points, thickness > 0 and height > 0");
    }
    TriangleMesh m;
    const std::size_t nseg = closed ? line.size() : line.size() - 1;
    for (std::size_t i = 0; i < nseg; ++i) {
        const Eigen::Vector2d& a = line[i];
        const Eigen::Vector2d& b = line[(i + 1) % line.size()];
        const double len = (b - a).norm();
        if (len < 1e-9) {
            continue;
        }
        const Eigen::Vector2d d = (b - a) / len, n(-d.y(), d.x());
        // Pieces of [0, len] left after cutting the door gaps of this segment.
        std::vector<std::pair<double, double>> pieces{{-thickness / 2, len + thickness / 2}};
        for (const auto& door : doors) {
            if (door.segment != static_cast<int>(i)) {
                continue;
            }
            const double g0 = door.offset - door.width / 2, g1 = door.offset + door.width / 2;
            std::vector<std::pair<double, double>> next;
            for (const auto& [s0, s1] : pieces) {
                if (g1 <= s0 || g0 >= s1) {
                    next.emplace_back(s0, s1);
                    continue;
                }
                if (g0 > s0) {
                    next.emplace_back(s0, g0);
                }
                if (g1 < s1) {
                    next.emplace_back(g1, s1);
                }
            }
            pieces = std::move(next);
        }
        for (const auto& [s0, s1] : pieces) {
            TriangleMesh wall = make_box({0.0, -thickness / 2, 0.0}, {s1 - s0, thickness / 2, height});
            Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
            t.linear().block<2, 2>(0, 0) << d.x(), n.x(), d.y(), n.y();
            const Eigen::Vector2d origin = a + s0 * d;
            t.translation() = Eigen::Vector3d(origin.x(), origin.y(), 0.0);
            wall.transform(t);
            m.append(wall);
        }
    }
    return m;
}

} // namespace inhabit::geometry
