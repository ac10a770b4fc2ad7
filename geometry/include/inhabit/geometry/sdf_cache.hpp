#pragma once
// SDF grids on disk: one versioned, checksummed binary file per (mesh, options), named by a hash of
// both. A missing, stale or damaged file is rebuilt and rewritten; nothing read is trusted unchecked.
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/sdf.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace inhabit::geometry {

/// Raised by read_sdf_file; the message says what is wrong with the file.
class SdfFileError : public GeometryError {
public:
    enum class Kind { unreadable, stale, damaged };
    SdfFileError(Kind kind, const std::string& message) : GeometryError(message), kind_(kind) {}
    Kind kind() const { return kind_; }

private:
    Kind kind_;
};

/// Bumped whenever the file layout or the build algorithm changes; older files are then stale.
inline constexpr std::uint32_t sdf_file_version = 1;

/// Hash of everything the grid depends on: vertices, faces, layout, resolution, margin, band.
std::uint64_t sdf_cache_key(const TriangleMesh& mesh, const SdfOptions& options);

/// Writes atomically (a temporary file renamed into place).
void write_sdf_file(const std::filesystem::path& file, const SdfGrid& grid, std::uint64_t key);
/// Reads and verifies a file; throws SdfFileError if it is unreadable, truncated, of another
/// version, for another key, or fails its checksum.
SdfGrid read_sdf_file(const std::filesystem::path& file, std::uint64_t expected_key);

enum class SdfCacheStatus {
    loaded,        // a valid file was there
    built_missing, // no file yet
    built_stale,   // a file of another version or key
    built_corrupt, // a truncated or damaged file
};
std::string_view to_string(SdfCacheStatus s);

struct SdfCacheResult {
    SdfGrid grid;
    SdfCacheStatus status = SdfCacheStatus::built_missing;
    std::string reason;          // why a file was not used (empty when loaded or missing)
    std::filesystem::path file;
    SdfBuildStats stats;         // build statistics when built
    double seconds = 0.0;        // wall time of get_or_build, loading included
};

class SdfCache {
public:
    /// Creates the directory if needed. If it cannot, grids are still built, just not kept
    /// (`usable()` is false and every result's `reason` says why).
    explicit SdfCache(std::filesystem::path directory);
    bool usable() const { return problem_.empty(); }
    const std::filesystem::path& directory() const { return directory_; }
    std::filesystem::path file_for(std::uint64_t key) const;

    /// The grid of this mesh with these options: from the cache when a valid file is there,
    /// otherwise built and written. A failure to write is not an error (the grid is still returned;
    /// `reason` says why it was not cached).
    SdfCacheResult get_or_build(const TriangleMesh& mesh, const SdfOptions& options, std::string_view what = "mesh");

private:
    std::filesystem::path directory_;
    std::string problem_;
};

} // namespace inhabit::geometry
