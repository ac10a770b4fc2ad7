#pragma once
// The 16x16 walkability map of the locomotion policy (reference §5.1): cells over 1.6 m x 1.6 m
// centred at the pelvis, in the body frame (x = body right, y = body forward), evaluated on the
// tight navmesh. Flattened as index = i * 16 + j, x_i lateral, y_j forward, both -0.8..0.8 m.
#include <inhabit/geometry/navmesh.hpp>

#include <Eigen/Core>

#include <array>
#include <span>

namespace inhabit::geometry {

inline constexpr int kWalkMapSide = 16;
inline constexpr int kWalkMapCells = kWalkMapSide * kWalkMapSide;
inline constexpr double kWalkMapHalfExtent = 0.8; ///< [m]

/// A body's placement on the floor: pelvis position and the body's right axis (unit, xy).
struct BodyFrame2 {
    Eigen::Vector2d pelvis = Eigen::Vector2d::Zero();
    Eigen::Vector2d right = Eigen::Vector2d::UnitX();
    Eigen::Vector2d forward() const { return {-right.y(), right.x()}; }
};

/// Cell centres in the body frame, in flattening order.
const std::array<Eigen::Vector2d, kWalkMapCells>& walkability_cell_offsets();

/// Writes +1 (walkable) or -1 (not) per cell into out (kWalkMapCells values).
void walkability_map(const Navmesh& tight, const BodyFrame2& body, std::span<float> out);

/// Many bodies at once: out has bodies.size() * kWalkMapCells values, body-major.
void walkability_maps(const Navmesh& tight, std::span<const BodyFrame2> bodies, std::span<float> out);

} // namespace inhabit::geometry
