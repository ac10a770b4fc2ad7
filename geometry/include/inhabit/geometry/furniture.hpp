#pragma once
// Parametric furniture the project authors itself (no third-party meshes): chairs, stools,
// armchairs, sofas, L-sofas, beds, tables, desks and walls, built from boxes and cylinders at
// realistic sizes. Object frame: z-up, metres, resting on z = 0, centred in xy, front = -y
// (a person sitting faces -y), so yaw in a scene turns the front.
#include <inhabit/geometry/mesh.hpp>
#include <inhabit/geometry/scene.hpp>

#include <cstdint>
#include <string>

namespace inhabit::geometry {

enum class FurnitureType { chair, stool, armchair, sofa, l_sofa, bed, table, desk };

std::string to_string(FurnitureType t);
std::optional<FurnitureType> furniture_type_from_string(std::string_view name);
Category category_of(FurnitureType t);

/// Size parameters; zero means "draw from the realistic range with the seed".
struct FurnitureParams {
    double width = 0.0;       ///< [m] along x (side to side)
    double depth = 0.0;       ///< [m] along y (front to back)
    double seat_height = 0.0; ///< [m] top of the seat / mattress / table top
    double back_height = 0.0; ///< [m] top of the backrest / headboard (0 = none for stools/tables)
};

struct FurnitureModel {
    TriangleMesh mesh;
    FurnitureParams params; ///< the sizes actually used
};

/// Builds one piece. Same type, params and seed ⇒ the same mesh, bit for bit.
FurnitureModel make_furniture(FurnitureType type, std::uint64_t seed, FurnitureParams params = {});

/// Straight wall segments along a closed or open polyline, with door gaps given as
/// (segment index, centre offset along the segment [m], width [m]).
struct DoorGap {
    int segment = 0;
    double offset = 0.0;
    double width = 0.9;
};
TriangleMesh make_walls(const Polygon2& polyline, bool closed, double thickness, double height,
                        const std::vector<DoorGap>& doors = {});

} // namespace inhabit::geometry
