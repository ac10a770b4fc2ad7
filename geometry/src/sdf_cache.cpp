#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/hash.hpp>
#include <inhabit/geometry/sdf_cache.hpp>

#include <fmt/format.h>

#include <array>
#include <bit>
#include <chrono>
#include <cstring>
#include <fstream>
#include <system_error>

namespace inhabit::geometry {

static_assert(std::endian::native == std::endian::little, "the SDF file format is little-endian");

namespace {

// Algorithm revision folded into the key: a builder change must not reuse old grids.
constexpr std::uint64_t algorithm_revision = 1;
constexpr std::array<char, 8> magic{'I', 'N', 'H', 'B', 'S', 'D', 'F', '\0'};

struct Header {
    std::array<char, 8> magic;
    std::uint32_t version;
    std::uint32_t reserved;
    std::uint64_t key;
    std::int32_t dims[3];
    std::int32_t pad;
    double origin[3];
    double spacing;
    std::uint64_t count;
};
static_assert(sizeof(Header) == 80);

std::uint64_t checksum(const Header& header, const std::vector<float>& values, const std::vector<Eigen::Vector3f>& grads)
{
    Hash64 h;
    h.value(header);
    h.bytes(values.data(), values.size() * sizeof(float));
    h.bytes(grads.data(), grads.size() * sizeof(Eigen::Vector3f));
    return h.digest();
}

} // namespace

std::uint64_t sdf_cache_key(const TriangleMesh& mesh, const SdfOptions& options)
{
    Hash64 h;
    h.value(algorithm_revision);
    h.value(mesh.vertices.size());
    h.bytes(mesh.vertices.data(), mesh.vertices.size() * sizeof(Eigen::Vector3d));
    h.value(mesh.faces.size());
    h.bytes(mesh.faces.data(), mesh.faces.size() * sizeof(Eigen::Vector3i));
    h.value(static_cast<int>(options.layout));
    h.value(options.resolution);
    h.value(options.margin);
    h.value(options.band);
    return h.digest();
}

void write_sdf_file(const std::filesystem::path& file, const SdfGrid& grid, std::uint64_t key)
{
    static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float));
    const SdfGridSpec& s = grid.spec();
    Header header{};
    header.magic = magic;
    header.version = sdf_file_version;
    header.key = key;
    for (int a = 0; a < 3; ++a) {
        header.dims[a] = s.dims[a];
        header.origin[a] = s.origin[a];
    }
    header.spacing = s.spacing;
    header.count = grid.values().size();
    const std::uint64_t sum = checksum(header, grid.values(), grid.gradients());

    write_atomically(file, "SDF file", [&](std::ostream& out) {
        out.write(reinterpret_cast<const char*>(&header), sizeof header);
        out.write(reinterpret_cast<const char*>(grid.values().data()),
                  static_cast<std::streamsize>(grid.values().size() * sizeof(float)));
        out.write(reinterpret_cast<const char*>(grid.gradients().data()),
                  static_cast<std::streamsize>(grid.gradients().size() * sizeof(Eigen::Vector3f)));
        out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    });
}

SdfGrid read_sdf_file(const std::filesystem::path& file, std::uint64_t expected_key)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        throw SdfFileError(SdfFileError::Kind::unreadable, fmt::format("'{}' cannot be opened", file.string()));
    }
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    Header header{};
    if (ec || size < sizeof header || !in.read(reinterpret_cast<char*>(&header), sizeof header)) {
        throw SdfFileError(SdfFileError::Kind::damaged, fmt::format("'{}' is truncated (no complete header)", file.string()));
    }
    if (header.magic != magic) {
        throw SdfFileError(SdfFileError::Kind::damaged, fmt::format("'{}' is not an Inhabit SDF file", file.string()));
    }
    if (header.version != sdf_file_version) {
        throw SdfFileError(SdfFileError::Kind::stale,
            fmt::format("'{}' has format version {}, this build reads {}", file.string(), header.version, sdf_file_version));
    }
    if (header.key != expected_key) {
        throw SdfFileError(SdfFileError::Kind::stale, fmt::format("'{}' was built from another mesh or other options", file.string()));
    }
    const auto dims_ok = [&] {
        std::uint64_t n = 1;
        for (const auto d : header.dims) {
            if (d < 2 || d > 4096) {
                return false;
            }
            n *= static_cast<std::uint64_t>(d);
        }
        return n == header.count;
    }();
    const std::uint64_t expected_size = sizeof header + header.count * 4 * sizeof(float) + sizeof(std::uint64_t);
    if (!dims_ok || !(header.spacing > 0.0) || size != expected_size) {
        throw SdfFileError(SdfFileError::Kind::damaged, fmt::format("'{}' is damaged or truncated ({} bytes, header says {})", file.string(), size,
                                       dims_ok ? expected_size : 0));
    }
    std::vector<float> values(header.count);
    std::vector<Eigen::Vector3f> grads(header.count);
    std::uint64_t stored = 0;
    in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(float)));
    in.read(reinterpret_cast<char*>(grads.data()), static_cast<std::streamsize>(grads.size() * sizeof(Eigen::Vector3f)));
    in.read(reinterpret_cast<char*>(&stored), sizeof stored);
    if (!in) {
        throw SdfFileError(SdfFileError::Kind::damaged, fmt::format("'{}' is truncated", file.string()));
    }
    if (checksum(header, values, grads) != stored) {
        throw SdfFileError(SdfFileError::Kind::damaged, fmt::format("'{}' fails its checksum (damaged)", file.string()));
    }
    SdfGridSpec spec;
    spec.dims = Eigen::Vector3i(header.dims[0], header.dims[1], header.dims[2]);
    spec.origin = Eigen::Vector3d(header.origin[0], header.origin[1], header.origin[2]);
    spec.spacing = header.spacing;
    return SdfGrid(spec, std::move(values), std::move(grads));
}

std::string_view to_string(SdfCacheStatus s)
{
    switch (s) {
    case SdfCacheStatus::loaded: return "loaded";
    case SdfCacheStatus::built_missing: return "built (not cached yet)";
    case SdfCacheStatus::built_stale: return "rebuilt (stale file)";
    case SdfCacheStatus::built_corrupt: return "rebuilt (damaged file)";
    }
    return "?";
}

SdfCache::SdfCache(std::filesystem::path directory) : directory_(std::move(directory))
{
    std::error_code ec;
    std::filesystem::create_directories(directory_, ec);
    if (ec || !std::filesystem::is_directory(directory_, ec)) {
        problem_ = fmt::format("SDF cache: cannot create directory '{}': {}", directory_.string(),
                               ec ? ec.message() : "a file is in the way");
    }
}

std::filesystem::path SdfCache::file_for(std::uint64_t key) const
{
    return directory_ / fmt::format("{:016x}.sdf", key);
}

SdfCacheResult SdfCache::get_or_build(const TriangleMesh& mesh, const SdfOptions& options, std::string_view what)
{
    const auto start = std::chrono::steady_clock::now();
    SdfCacheResult r;
    const std::uint64_t key = sdf_cache_key(mesh, options);
    r.file = file_for(key);
    std::error_code ec;
    if (std::filesystem::exists(r.file, ec)) {
        try {
            r.grid = read_sdf_file(r.file, key);
            r.status = SdfCacheStatus::loaded;
        } catch (const SdfFileError& e) {
            r.reason = e.what();
            r.status = e.kind() == SdfFileError::Kind::stale ? SdfCacheStatus::built_stale : SdfCacheStatus::built_corrupt;
        }
    }
    if (r.status != SdfCacheStatus::loaded) {
        r.grid = build_sdf(mesh, options, what, &r.stats);
        if (!problem_.empty()) {
            r.reason = problem_;
        } else {
            try {
                write_sdf_file(r.file, r.grid, key);
            } catch (const GeometryError& e) {
                r.reason += (r.reason.empty() ? "" : "; ") + std::string(e.what());
            }
        }
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

} // namespace inhabit::geometry
