#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/hash.hpp>
#include <inhabit/geometry/navmesh_cache.hpp>

#include <fmt/format.h>

#include <array>
#include <bit>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace inhabit::geometry {

static_assert(std::endian::native == std::endian::little, "the navmesh file format is little-endian");

namespace {

constexpr std::array<char, 8> magic{'I', 'N', 'H', 'B', 'N', 'A', 'V', '\0'};

// The payload: both meshes, each as config, vertices, triangles, build statistics.
void put_mesh(std::string& out, const Navmesh& n, const NavmeshBuildStats& stats)
{
    const auto put = [&](const void* p, std::size_t bytes) {
        out.append(static_cast<const char*>(p), bytes);
    };
    const NavmeshConfig c = n.config();
    put(&c, sizeof c);
    const std::uint64_t nv = n.vertices().size(), nt = n.triangles().size();
    put(&nv, sizeof nv);
    put(&nt, sizeof nt);
    put(n.vertices().data(), nv * sizeof(Eigen::Vector2d));
    put(n.triangles().data(), nt * sizeof(std::array<int, 3>));
    put(&stats, sizeof stats);
}

class Reader {
public:
    Reader(const std::string& data, const std::filesystem::path& file) : data_(data), file_(file) {}
    void get(void* p, std::size_t bytes)
    {
        if (at_ + bytes > data_.size()) {
            throw GeometryError(fmt::format("navmesh cache '{}' is truncated", file_.string()));
        }
        std::memcpy(p, data_.data() + at_, bytes);
        at_ += bytes;
    }
    std::pair<Navmesh, NavmeshBuildStats> mesh()
    {
        NavmeshConfig c;
        get(&c, sizeof c);
        std::uint64_t nv = 0, nt = 0;
        get(&nv, sizeof nv);
        get(&nt, sizeof nt);
        if (nv > (data_.size() - at_) / sizeof(Eigen::Vector2d) ||
            nt > (data_.size() - at_) / sizeof(std::array<int, 3>)) {
            throw GeometryError(
                fmt::format("navmesh cache '{}' is damaged (impossible sizes)", file_.string()));
        }
        std::vector<Eigen::Vector2d> v(nv);
        std::vector<std::array<int, 3>> t(nt);
        get(v.data(), nv * sizeof(Eigen::Vector2d));
        get(t.data(), nt * sizeof(std::array<int, 3>));
        for (const auto& tri : t) {
            for (const int k : tri) {
                if (k < 0 || static_cast<std::uint64_t>(k) >= nv) {
                    throw GeometryError(
                        fmt::format("navmesh cache '{}' is damaged (bad index)", file_.string()));
                }
            }
        }
        NavmeshBuildStats stats;
        get(&stats, sizeof stats);
        return {Navmesh(std::move(v), std::move(t), c), stats};
    }
    std::size_t at() const { return at_; }

private:
    const std::string& data_;
    const std::filesystem::path& file_;
    std::size_t at_ = 0;
};

std::uint64_t checksum(const std::string& payload)
{
    Hash64 h;
    h.bytes(payload.data(), payload.size());
    return h.digest();
}

} // namespace

std::filesystem::path default_cache_directory()
{
    namespace fs = std::filesystem;
    if (const char* env = std::getenv("INHABIT_CACHE_DIR"); env && *env) {
        return env;
    }
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
        return fs::path(xdg) / "inhabit";
    }
    if (const char* home = std::getenv("HOME"); home && *home) {
        return fs::path(home) / ".cache" / "inhabit";
    }
    return fs::temp_directory_path() / "inhabit-cache";
}

std::uint64_t navmesh_cache_key(const Scene& scene, double loose_radius, double tight_radius,
                                const NavmeshConfig& base)
{
    Hash64 h;
    h.value(navmesh_file_version);
    h.value(scene.objects.size());
    for (const auto& o : scene.objects) {
        h.value(o.mesh.vertices.size());
        h.bytes(o.mesh.vertices.data(), o.mesh.vertices.size() * sizeof(Eigen::Vector3d));
        h.value(o.mesh.faces.size());
        h.bytes(o.mesh.faces.data(), o.mesh.faces.size() * sizeof(Eigen::Vector3i));
    }
    h.value(scene.floor.size());
    for (const auto& p : scene.floor) {
        h.value(p.size());
        h.bytes(p.data(), p.size() * sizeof(Eigen::Vector2d));
    }
    h.value(loose_radius);
    h.value(tight_radius);
    // Field by field: the struct's padding bytes are not part of its value.
    for (const double v : {base.step_height, base.agent_height, base.floor_tolerance, base.floor_margin,
                           base.thin_wall_half_width, base.max_extent}) {
        h.value(v);
    }
    h.value(base.disc_segments);
    return h.digest();
}

void write_navmesh_file(const std::filesystem::path& file, const SceneNavmeshes& n, std::uint64_t key)
{
    std::string payload;
    put_mesh(payload, n.loose, n.loose_stats);
    put_mesh(payload, n.tight, n.tight_stats);
    const std::uint64_t sum = checksum(payload), size = payload.size();
    write_atomically(file, "navmesh cache", [&](std::ostream& out) {
        out.write(magic.data(), magic.size());
        out.write(reinterpret_cast<const char*>(&navmesh_file_version), sizeof navmesh_file_version);
        out.write(reinterpret_cast<const char*>(&key), sizeof key);
        out.write(reinterpret_cast<const char*>(&size), sizeof size);
        out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
        out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    });
}

SceneNavmeshes read_navmesh_file(const std::filesystem::path& file, std::uint64_t expected_key)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        throw GeometryError(fmt::format("navmesh cache '{}' cannot be opened", file.string()));
    }
    std::array<char, 8> m{};
    std::uint32_t version = 0;
    std::uint64_t key = 0, size = 0, stored = 0;
    in.read(m.data(), m.size());
    in.read(reinterpret_cast<char*>(&version), sizeof version);
    in.read(reinterpret_cast<char*>(&key), sizeof key);
    in.read(reinterpret_cast<char*>(&size), sizeof size);
    if (!in || m != magic) {
        throw GeometryError(fmt::format("'{}' is not an Inhabit navmesh cache", file.string()));
    }
    if (version != navmesh_file_version) {
        throw GeometryError(fmt::format("navmesh cache '{}' has version {}, this build reads {}",
                                        file.string(), version, navmesh_file_version));
    }
    if (key != expected_key) {
        throw GeometryError(
            fmt::format("navmesh cache '{}' is of another scene or other options", file.string()));
    }
    std::error_code ec;
    const auto file_size = std::filesystem::file_size(file, ec);
    if (ec || size > file_size) {
        throw GeometryError(fmt::format("navmesh cache '{}' is truncated", file.string()));
    }
    std::string payload(size, '\0');
    in.read(payload.data(), static_cast<std::streamsize>(size));
    in.read(reinterpret_cast<char*>(&stored), sizeof stored);
    if (!in) {
        throw GeometryError(fmt::format("navmesh cache '{}' is truncated", file.string()));
    }
    if (checksum(payload) != stored) {
        throw GeometryError(fmt::format("navmesh cache '{}' fails its checksum (damaged)", file.string()));
    }
    Reader r(payload, file);
    SceneNavmeshes out;
    std::tie(out.loose, out.loose_stats) = r.mesh();
    std::tie(out.tight, out.tight_stats) = r.mesh();
    if (r.at() != payload.size()) {
        throw GeometryError(fmt::format("navmesh cache '{}' is damaged (trailing bytes)", file.string()));
    }
    return out;
}

NavmeshCacheResult cached_scene_navmeshes(const Scene& scene, double loose_radius, double tight_radius,
                                          const std::filesystem::path& directory, const NavmeshConfig& base)
{
    const auto t0 = std::chrono::steady_clock::now();
    NavmeshCacheResult r;
    const std::uint64_t key = navmesh_cache_key(scene, loose_radius, tight_radius, base);
    r.file = directory / fmt::format("{:016x}.navmesh", key);
    std::error_code ec;
    if (std::filesystem::exists(r.file, ec)) {
        try {
            r.navmeshes = read_navmesh_file(r.file, key);
            r.loaded = true;
        } catch (const GeometryError& e) {
            r.reason = e.what();
        }
    }
    if (!r.loaded) {
        r.navmeshes = build_scene_navmeshes(scene, loose_radius, tight_radius, base);
        try {
            std::filesystem::create_directories(directory);
            write_navmesh_file(r.file, r.navmeshes, key);
        } catch (const std::exception& e) {
            r.reason += (r.reason.empty() ? "" : "; ") + fmt::format("not cached: {}", e.what());
        }
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

} // namespace inhabit::geometry
