// Scene loading: files the tests write themselves, manifests, bad input, and (when present) the
// third-party models in ../shared.
#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/procedural.hpp>
#include <inhabit/geometry/scene_io.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace ig = inhabit::geometry;
namespace fs = std::filesystem;

namespace {

class SceneIo : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::temp_directory_path() / ("inhabit_scene_io_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_ / "meshes");
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path write(const std::string& name, const std::string& text)
    {
        const fs::path p = dir_ / name;
        std::ofstream(p) << text;
        return p;
    }
    /// An OBJ box [0,a]x[0,b]x[0,c] written with the given up axis (y-up swaps the roles).
    std::string obj_box(double a, double b, double c)
    {
        std::ostringstream o;
        const ig::TriangleMesh m = ig::make_box({0, 0, 0}, {a, b, c});
        for (const auto& v : m.vertices) {
            o << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
        }
        for (const auto& f : m.faces) {
            o << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
        }
        return o.str();
    }
    fs::path dir_;
};

TEST_F(SceneIo, LoadsObjWithUpAxisScaleAndRecentre)
{
    const fs::path f = write("meshes/box.obj", obj_box(1.0, 3.0, 2.0)); // y = 3 is "up" in a y-up file
    ig::MeshLoadOptions opt;
    opt.up = ig::UpAxis::y;
    opt.scale = 0.5;
    opt.recentre = true;
    const ig::LoadedMesh m = ig::load_mesh_file(f, opt);
    const ig::AABB b = m.mesh.bounds();
    EXPECT_NEAR(b.size().z(), 1.5, 1e-6);
    EXPECT_NEAR(b.size().x(), 0.5, 1e-6);
    EXPECT_NEAR(b.size().y(), 1.0, 1e-6);
    EXPECT_NEAR(b.min.z(), 0.0, 1e-9);
    EXPECT_NEAR(b.center().x(), 0.0, 1e-9);
    EXPECT_EQ(m.mesh.num_triangles(), 12u);
}

TEST_F(SceneIo, BadFilesGiveErrorsThatNameTheFile)
{
    auto expect_error = [](const fs::path& p, const std::string& needle) {
        try {
            ig::load_mesh_file(p);
            ADD_FAILURE() << "no error for " << p;
        } catch (const ig::GeometryError& e) {
            EXPECT_NE(std::string(e.what()).find(p.filename().string()), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    expect_error(dir_ / "missing.obj", "no such file");
    expect_error(write("empty.obj", ""), "empty");
    expect_error(write("garbage.glb", "glTF\x02\x00\x00\x00 truncated"), "cannot read");
    {
        // Text parsers never produce NaN; a binary STL can carry one.
        std::string stl(80, ' ');
        const std::uint32_t count = 1;
        stl.append(reinterpret_cast<const char*>(&count), 4);
        const float tri[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, std::nanf(""), 1, 0};
        stl.append(reinterpret_cast<const char*>(tri), sizeof(tri));
        stl.append(2, '\0');
        std::ofstream(dir_ / "nan.stl", std::ios::binary) << stl;
        expect_error(dir_ / "nan.stl", "not finite");
    }
    expect_error(write("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n"), "no triangles");
    expect_error(write("huge.obj", obj_box(1000.0, 1.0, 1.0)), "unit scale");
}

TEST_F(SceneIo, OpenAndNonManifoldMeshesLoadAndBlock)
{
    // An open box (no lid, no bottom) whose rim shares one edge among three faces (non-manifold).
    const fs::path f =
        write("open.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                          "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nv 0.5 -0.5 1\n"
                          "f 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n"
                          "f 5 6 9\n");
    ig::MeshLoadOptions opt;
    opt.recentre = true;
    ig::Scene s;
    s.floor.push_back({{-2, -2}, {2, -2}, {2, 2}, {-2, 2}});
    ig::SceneObject o;
    o.id = "open";
    o.mesh = ig::load_mesh_file(f, opt).mesh;
    s.objects.push_back(o);
    const ig::Navmesh nav = ig::build_navmesh(s, {});
    EXPECT_FALSE(nav.is_walkable({0.45, 0.0})); // just outside the walls, within r
    // Its walls are zero-thickness quads: they still block, and the inside is an enclosed island.
    EXPECT_TRUE(nav.is_walkable({0.0, 0.0}));
    EXPECT_EQ(nav.num_components(), 2u);
    EXPECT_FALSE(nav.is_walkable({0.35, 0.0})); // within r of a wall, inside
    EXPECT_TRUE(nav.is_walkable({1.5, 1.5}));
}

TEST_F(SceneIo, DuplicateAndDegenerateTrianglesAreCleaned)
{
    const fs::path f = write("dup.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 2 3 1\nf 1 2 4\n");
    const ig::LoadedMesh m = ig::load_mesh_file(f);
    EXPECT_EQ(m.mesh.num_triangles(), 1u);
    EXPECT_EQ(m.cleaned.duplicates_removed + m.cleaned.degenerate_removed, 2u);
}

TEST_F(SceneIo, ManifestComposesFilesGeneratorsAndWalls)
{
    write("meshes/crate.obj", obj_box(0.5, 0.5, 0.5));
    const fs::path manifest = write("room.json", R"({
      "name": "test_room",
      "floor": [[0, 0], [5, 0], [5, 4], [0, 4]],
      "objects": [
        {"id": "crate", "category": "other", "file": "meshes/crate.obj", "position": [1.0, 1.0], "yaw_deg": 45},
        {"id": "chair", "category": "chair", "generator": {"type": "chair", "seed": 3}, "position": [3, 2]},
        {"id": "walls", "category": "room", "walls": {"polyline": [[-0.05, -0.05], [5.05, -0.05], [5.05, 4.05], [-0.05, 4.05]],
         "thickness": 0.1, "height": 2.5, "doors": [{"segment": 0, "offset": 2.5, "width": 0.9}]}}
      ]})");
    const ig::Scene s = ig::load_manifest(manifest, dir_);
    ASSERT_EQ(s.objects.size(), 3u);
    EXPECT_EQ(s.name, "test_room");
    EXPECT_TRUE(s.find("chair")->interactable);
    EXPECT_FALSE(s.find("crate")->interactable);
    EXPECT_NEAR(s.find("crate")->mesh.bounds().center().x(), 1.0, 1e-9);
    EXPECT_NEAR(s.find("crate")->mesh.bounds().size().x(), 0.5 * std::sqrt(2.0), 1e-6); // rotated 45°
    const ig::Navmesh nav = ig::build_navmesh(s, {});
    EXPECT_EQ(nav.num_components(), 1u);
    EXPECT_FALSE(nav.is_walkable({1.0, 1.0}));
    EXPECT_TRUE(nav.is_walkable({2.5, 3.5}));

    // Export and load back: same triangle count, same bounds (the glTF y-up round trip included).
    for (const char* ext : {".glb", ".ply"}) {
        const fs::path out = dir_ / (std::string("export") + ext);
        ig::export_scene(s, out);
        ig::MeshLoadOptions opt;
        opt.up = std::string(ext) == ".glb" ? ig::UpAxis::y : ig::UpAxis::z;
        const ig::LoadedMesh back = ig::load_mesh_file(out, opt);
        EXPECT_EQ(back.mesh.num_triangles(), s.num_triangles()) << ext;
        EXPECT_TRUE(back.mesh.bounds().max.isApprox(s.bounds().max, 1e-5)) << ext;
    }
}

TEST_F(SceneIo, ManifestErrorsAreClear)
{
    fs::create_directories(dir_ / "root");
    write("outside.obj", obj_box(1, 1, 1));
    auto expect_error = [&](const std::string& body, const std::string& needle) {
        const fs::path m = write("root/m.json", body);
        try {
            ig::load_manifest(m, dir_ / "root");
            ADD_FAILURE() << "no error for " << body;
        } catch (const ig::GeometryError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("m.json"), std::string::npos) << e.what();
        }
    };
    expect_error(R"({"objects": [{"file": "../outside.obj"}]})", "outside the scene root");
    expect_error(R"({"objects": [{"file": "/etc/passwd"}]})", "relative");
    expect_error(R"({"objects": [{"file": "a.obj", "category": "spaceship"}]})", "unknown category");
    expect_error(R"({"objects": [{"generator": {"type": "throne"}}]})", "unknown generator");
    expect_error(
        R"({"objects": [{"id": "a", "generator": {"type": "chair"}}, {"id": "a", "generator": {"type": "stool"}}]})",
        "duplicate id");
    expect_error(R"({"objects": [ {"file": )", "not valid JSON");
    expect_error(R"({"objects": [{"generator": {"type": "chair"}, "position": [1, "x"]}]})", "position");
    expect_error(R"({"floor": [[0, 0], [1, 1]], "objects": []})", "floor");
    expect_error(R"({"things": []})", "objects");
}

TEST_F(SceneIo, SceneFileDetectsTheFloor)
{
    // A floor slab whose top is at z = 0.3, and a box standing on it.
    ig::Scene src;
    ig::SceneObject slab, box;
    slab.id = "floor";
    slab.mesh = ig::make_box({-3, -3, 0.1}, {3, 3, 0.3});
    box.id = "box";
    box.mesh = ig::make_box({0, 0, 0.3}, {1, 1, 1.3});
    src.objects = {slab, box};
    const fs::path f = dir_ / "room.ply";
    ig::export_scene(src, f);
    const ig::Scene s = ig::load_scene_file(f);
    EXPECT_NEAR(s.bounds().min.z(), -0.2, 1e-5);             // the floor's top moved to z = 0
    EXPECT_EQ(s.objects.size(), 1u + 0u * s.objects.size()); // PLY merges everything into one mesh
    ig::SceneFileOptions given;
    given.floor_height = 0.1;
    EXPECT_NEAR(ig::load_scene_file(f, given).bounds().min.z(), 0.0, 1e-5);
}

TEST_F(SceneIo, AssetIndexFeedsProceduralRooms)
{
    // A y-up chair-sized box at 2x scale, as an asset kit would ship it.
    write("meshes/kit_chair.obj", obj_box(0.25, 0.45, 0.25));
    write("INDEX.tsv", "file\tsource\tcategory\tup_axis\tscale_to_metres\n"
                       "meshes/kit_chair.obj\tme\tchair\tY (glTF)\t~2.0 (kit units)\n"
                       "meshes/missing.obj\tme\tchair\tY\t1\n"
                       "meshes/kit_chair.obj\tme\tspaceship\tY\t1\n");
    const ig::AssetIndex index = ig::load_asset_index(dir_);
    ASSERT_EQ(index.assets.size(), 1u);
    EXPECT_EQ(index.rows_skipped, 2u);
    EXPECT_DOUBLE_EQ(index.assets[0].scale, 2.0);
    EXPECT_EQ(index.assets[0].up, ig::UpAxis::y);

    ig::ProceduralRoomConfig cfg;
    cfg.max_counts = {{ig::FurnitureType::chair, 4}};
    cfg.asset_folder = dir_;
    cfg.asset_probability = 1.0;
    int from_assets = 0;
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
        for (const auto& o : ig::generate_room(seed, cfg).objects) {
            EXPECT_EQ(o.source, (dir_ / "meshes/kit_chair.obj").string());
            EXPECT_NEAR(o.mesh.bounds().size().z(), 0.9, 1e-6); // y-up 0.45 at 2x scale
            EXPECT_NEAR(o.mesh.bounds().min.z(), 0.0, 1e-9);
            ++from_assets;
        }
    }
    EXPECT_GT(from_assets, 0);
    EXPECT_THROW(ig::load_asset_index(dir_ / "nowhere"), ig::GeometryError);
}

// Real third-party furniture from ../shared (skips without it).
TEST(SharedAssets, RealFurnitureLoadsAtRealisticSizeAndBuildsANavmesh)
{
    const fs::path root = fs::path(INHABIT_SHARED_DIR) / "data/scenes/assets";
    if (!fs::exists(root / "INDEX.tsv")) {
        GTEST_SKIP() << "../shared/data/scenes/assets not present: skipping the real-furniture test";
    }
    struct Item {
        const char* file;
        double scale;
        ig::Category cat;
    };
    const Item items[] = {{"kenney_furniture_kit/chair.glb", 2.0, ig::Category::chair},
                          {"kaykit_furniture_bits/couch.glb", 0.7, ig::Category::sofa},
                          {"kaykit_furniture_bits/bed_double_a.glb", 0.7, ig::Category::bed}};
    ig::Scene scene;
    scene.name = "shared_assets";
    double x = 0.0;
    for (const auto& it : items) {
        if (!fs::exists(root / it.file)) {
            GTEST_SKIP() << it.file << " not present";
        }
        ig::MeshLoadOptions opt;
        opt.up = ig::UpAxis::y;
        opt.scale = it.scale;
        opt.recentre = true;
        ig::SceneObject o;
        o.id = fs::path(it.file).stem().string();
        o.category = it.cat;
        o.mesh = ig::load_mesh_file(root / it.file, opt).mesh;
        const ig::AABB b = o.mesh.bounds();
        EXPECT_GT(b.size().z(), 0.3) << it.file;
        EXPECT_LT(b.size().z(), 1.6) << it.file;
        x += b.size().x() / 2 + 0.8;
        o.mesh.transform(Eigen::Isometry3d(Eigen::Translation3d(x, 0, 0)));
        x += b.size().x() / 2;
        scene.objects.push_back(std::move(o));
    }
    const ig::Navmesh nav = ig::build_navmesh(scene, {});
    EXPECT_EQ(nav.num_components(), 1u);
    // And a procedural room furnished from the whole index.
    ig::ProceduralRoomConfig cfg;
    cfg.asset_folder = root;
    cfg.asset_probability = 1.0;
    const ig::Scene real_room = ig::generate_room(5, cfg);
    EXPECT_FALSE(ig::build_navmesh(real_room, {}).empty());
    for (const auto& o : scene.objects) {
        const Eigen::Vector3d c = o.mesh.bounds().center();
        EXPECT_FALSE(nav.is_walkable(c.head<2>())) << o.id << " centre should be blocked";
    }
}

} // namespace
