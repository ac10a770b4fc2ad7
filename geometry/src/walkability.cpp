#include <inhabit/geometry/walkability.hpp>

#include <cassert>

namespace inhabit::geometry {

const std::array<Eigen::Vector2d, kWalkMapCells>& walkability_cell_offsets()
{
    static const std::array<Eigen::Vector2d, kWalkMapCells> offsets = [] {
        std::array<Eigen::Vector2d, kWalkMapCells> o;
        const double step = 2.0 * kWalkMapHalfExtent / (kWalkMapSide - 1);
        for (std::size_t i = 0; i < kWalkMapSide; ++i) {     // lateral (body right)
            for (std::size_t j = 0; j < kWalkMapSide; ++j) { // forward
                o[i * kWalkMapSide + j] =
                    Eigen::Vector2d(-kWalkMapHalfExtent + static_cast<double>(i) * step,
                                    -kWalkMapHalfExtent + static_cast<double>(j) * step);
            }
        }
        return o;
    }();
    return offsets;
}

void walkability_map(const Navmesh& tight, const BodyFrame2& body, std::span<float> out)
{
    assert(out.size() >= static_cast<std::size_t>(kWalkMapCells));
    const auto& offsets = walkability_cell_offsets();
    const Eigen::Vector2d right = body.right.normalized();
    const Eigen::Vector2d forward(-right.y(), right.x());
    // Neighbouring cells are 11 cm apart, mostly in the same or an adjacent triangle: each cell
    // starts its search where the previous walkable one was found.
    int hint = -1;
    for (std::size_t c = 0; c < offsets.size(); ++c) {
        const Eigen::Vector2d p = body.pelvis + offsets[c].x() * right + offsets[c].y() * forward;
        const int t = tight.locate(p, hint);
        out[c] = t >= 0 ? 1.0f : -1.0f;
        hint = t >= 0 ? t : hint;
    }
}

void walkability_maps(const Navmesh& tight, std::span<const BodyFrame2> bodies, std::span<float> out)
{
    assert(out.size() >= bodies.size() * static_cast<std::size_t>(kWalkMapCells));
    for (std::size_t b = 0; b < bodies.size(); ++b) {
        walkability_map(tight, bodies[b], out.subspan(b * kWalkMapCells, kWalkMapCells));
    }
}

} // namespace inhabit::geometry
