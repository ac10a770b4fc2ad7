#pragma once
// Furniture from an asset folder described by an INDEX.tsv (columns file, category, up_axis,
// scale_to_metres, ...; one row per model), so procedural rooms can use real third-party models.
#include <inhabit/geometry/scene.hpp>
#include <inhabit/geometry/scene_io.hpp>

#include <filesystem>
#include <vector>

namespace inhabit::geometry {

struct Asset {
    std::filesystem::path file; ///< absolute
    Category category = Category::other;
    UpAxis up = UpAxis::y;
    double scale = 1.0; ///< file units → metres
};

struct AssetIndex {
    std::vector<Asset> assets;
    std::size_t rows_skipped = 0; ///< unknown category, unreadable scale, or missing file
    std::vector<const Asset*> of(Category c) const;
};

/// Reads folder/INDEX.tsv. The scale column may read "1", "~0.7 (note)" or "~2.0 (e.g. ...)": the
/// first number counts. Throws GeometryError when the index is missing or lacks a needed column.
AssetIndex load_asset_index(const std::filesystem::path& folder);

} // namespace inhabit::geometry
