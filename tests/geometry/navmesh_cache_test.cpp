// The navmesh disk cache: a file round-trips both navmeshes exactly, a second load comes from the
// file, and a stale, truncated or damaged file is refused and rebuilt.
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/navmesh_cache.hpp>
#include <inhabit/geometry/procedural.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;
namespace ig = inhabit::geometry;

namespace {

fs::path temp(const std::string& name)
{
    const fs::path d =
        fs::temp_directory_path() / ("inhabit-navmesh-cache-" + std::to_string(::getpid())) / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

void expect_same(const ig::Navmesh& a, const ig::Navmesh& b)
{
    ASSERT_EQ(a.triangles().size(), b.triangles().size());
    ASSERT_EQ(a.vertices().size(), b.vertices().size());
    EXPECT_EQ(a.triangles(), b.triangles());
    for (std::size_t i = 0; i < a.vertices().size(); ++i) {
        EXPECT_EQ(a.vertices()[i], b.vertices()[i]);
    }
    EXPECT_EQ(a.num_components(), b.num_components());
    EXPECT_DOUBLE_EQ(a.area(), b.area());
    EXPECT_DOUBLE_EQ(a.config().agent_radius, b.config().agent_radius);
    for (const Eigen::Vector2d& p :
         {Eigen::Vector2d(1.0, 1.0), Eigen::Vector2d(2.5, 3.1), Eigen::Vector2d(-5, 0)}) {
        EXPECT_EQ(a.locate(p), b.locate(p));
    }
}

TEST(NavmeshCache, SecondLoadComesFromTheFileAndIsIdentical)
{
    ig::ProceduralRoomConfig rc;
    rc.walls = true;
    const ig::Scene scene = ig::generate_room(11, rc);
    const fs::path dir = temp("roundtrip");
    const ig::NavmeshCacheResult first = ig::cached_scene_navmeshes(scene, 0.2, 0.05, dir);
    EXPECT_FALSE(first.loaded);
    EXPECT_TRUE(first.reason.empty()) << first.reason;
    ASSERT_TRUE(fs::exists(first.file));
    const ig::NavmeshCacheResult second = ig::cached_scene_navmeshes(scene, 0.2, 0.05, dir);
    EXPECT_TRUE(second.loaded) << second.reason;
    expect_same(first.navmeshes.loose, second.navmeshes.loose);
    expect_same(first.navmeshes.tight, second.navmeshes.tight);
    EXPECT_EQ(first.navmeshes.loose_stats.triangles, second.navmeshes.loose_stats.triangles);

    // Another radius or another scene is another key, another file.
    EXPECT_NE(ig::navmesh_cache_key(scene, 0.25, 0.05, {}), ig::navmesh_cache_key(scene, 0.2, 0.05, {}));
    EXPECT_NE(ig::navmesh_cache_key(ig::generate_room(12, rc), 0.2, 0.05, {}),
              ig::navmesh_cache_key(scene, 0.2, 0.05, {}));
    EXPECT_EQ(ig::navmesh_cache_key(scene, 0.2, 0.05, {}), ig::navmesh_cache_key(scene, 0.2, 0.05, {}));
}

TEST(NavmeshCache, RefusesStaleTruncatedAndDamagedFilesAndRebuilds)
{
    const ig::Scene scene = ig::generate_room(13);
    const fs::path dir = temp("bad");
    const ig::NavmeshCacheResult built = ig::cached_scene_navmeshes(scene, 0.2, 0.05, dir);
    const std::uint64_t key = ig::navmesh_cache_key(scene, 0.2, 0.05, {});
    EXPECT_THROW(ig::read_navmesh_file(built.file, key + 1), ig::GeometryError); // another scene's

    const auto size = fs::file_size(built.file);
    std::string bytes(size, '\0');
    std::ifstream(built.file, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));
    const auto write = [&](const std::string& b) {
        std::ofstream(built.file, std::ios::binary | std::ios::trunc) << b;
    };

    write(bytes.substr(0, size / 2)); // truncated
    EXPECT_THROW(ig::read_navmesh_file(built.file, key), ig::GeometryError);
    std::string flipped = bytes;
    flipped[size / 2] = static_cast<char>(flipped[size / 2] ^ 0x40); // one bit in the payload
    write(flipped);
    try {
        ig::read_navmesh_file(built.file, key);
        ADD_FAILURE() << "a damaged file was read";
    } catch (const ig::GeometryError& e) {
        EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
    }
    write("not a navmesh at all");
    EXPECT_THROW(ig::read_navmesh_file(built.file, key), ig::GeometryError);

    // The cache rebuilds over the bad file, says why, and the next load is good again.
    const ig::NavmeshCacheResult again = ig::cached_scene_navmeshes(scene, 0.2, 0.05, dir);
    EXPECT_FALSE(again.loaded);
    EXPECT_FALSE(again.reason.empty());
    expect_same(built.navmeshes.loose, again.navmeshes.loose);
    EXPECT_TRUE(ig::cached_scene_navmeshes(scene, 0.2, 0.05, dir).loaded);
}

} // namespace
