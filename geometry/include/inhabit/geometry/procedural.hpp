#pragma once
// Random furnished rooms for training and tests (paper Supp. A.1, reference §5.3): a rectangular
// room 2-7 m per side, random counts per category, random yaw and placement without overlaps,
// and floor around everything so people can walk around. A seed reproduces a scene exactly.
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/geometry/scene.hpp>

#include <cstdint>
#include <filesystem>
#include <map>

namespace inhabit::geometry {

struct ProceduralRoomConfig {
    double min_extent = 2.0;   ///< [m] room side drawn from U(min_extent, max_extent)
    double max_extent = 7.0;   ///< [m]
    double floor_margin = 1.2; ///< [m] floor beyond the furniture bounds (the reference's margin)
    bool walls = false;        ///< add walls around the floor (with one door gap)
    double wall_height = 2.5;  ///< [m]
    double min_gap = 0.1;      ///< [m] between pieces' footprints
    int attempts = 100;        ///< placement tries per piece before it is dropped
    /// Real models (folder with INDEX.tsv, see assets.hpp); empty = parametric furniture only.
    std::filesystem::path asset_folder;
    double asset_probability = 0.5; ///< chance that a piece is a real model of its category
    /// Maximum count per type; each count is drawn from U{0..max} (the reference's maxima).
    std::map<FurnitureType, int> max_counts{{FurnitureType::armchair, 4}, {FurnitureType::chair, 4},
                                            {FurnitureType::bed, 1},      {FurnitureType::sofa, 2},
                                            {FurnitureType::l_sofa, 1},   {FurnitureType::desk, 2},
                                            {FurnitureType::table, 2},    {FurnitureType::stool, 2}};
};

Scene generate_room(std::uint64_t seed, const ProceduralRoomConfig& config = {});

} // namespace inhabit::geometry
