// The scene registry (root confinement, load once, concurrent loads, bad files) and request
// validation (every bad request gets a code and a message), on the bundled living room.
#include <inhabit/server/scene_registry.hpp>
#include <inhabit/server/validate.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
namespace is = inhabit::server;
namespace msg = inhabit::msg;

namespace {

const fs::path scenes_root = fs::path(INHABIT_SOURCE_DIR) / "data" / "scenes";

TEST(SceneRegistry, LoadsOnceAndSharesTheScene)
{
    is::SceneRegistry reg(scenes_root);
    EXPECT_EQ(reg.available(), std::vector<std::string>{"living_room.json"});
    std::vector<is::SceneLookup> results(3);
    std::vector<std::thread> threads;
    for (auto& r : results) {
        threads.emplace_back([&] { r = reg.get("living_room.json"); });
    }
    for (auto& t : threads) {
        t.join();
    }
    for (const auto& r : results) {
        ASSERT_TRUE(r.ok()) << r.message;
        EXPECT_EQ(r.scene, results[0].scene); // one load, shared
    }
    EXPECT_EQ(std::count_if(results.begin(), results.end(), [](const auto& r) { return !r.from_cache; }), 1);
    EXPECT_EQ(reg.loaded(), 1u);
    EXPECT_TRUE(reg.get("./living_room.json").from_cache);

    const msg::SceneInfo info = is::scene_info(*results[0].scene, "r1", false);
    EXPECT_TRUE(info.ok());
    EXPECT_GT(info.loose().triangles(), 0u);
    EXPECT_DOUBLE_EQ(info.tight().agent_radius(), 0.05);
    auto find = [&](const std::string& id) {
        return *std::find_if(info.objects().begin(), info.objects().end(),
                             [&](const auto& o) { return o.id() == id; });
    };
    EXPECT_EQ(find("sofa").affordances(), (std::vector<std::string>{"sit", "lie"}));
    EXPECT_EQ(find("chair").affordances(), std::vector<std::string>{"sit"});
    EXPECT_TRUE(find("coffee_table").affordances().empty());
}

TEST(SceneRegistry, RefusesNamesOutsideTheRootAndReportsBadFiles)
{
    const fs::path root = fs::temp_directory_path() / ("inhabit_registry_" + std::to_string(::getpid()));
    fs::create_directories(root / "sub");
    std::ofstream(root / "broken.json") << "{ not json";
    std::ofstream(root.parent_path() / "outside.json") << "{}";
    is::SceneRegistry reg(root);
    EXPECT_EQ(reg.get("../outside.json").error, msg::SCENE_OUTSIDE_ROOT);
    EXPECT_EQ(reg.get("sub/../../outside.json").error, msg::SCENE_OUTSIDE_ROOT);
    EXPECT_EQ(reg.get((root.parent_path() / "outside.json").string()).error, msg::SCENE_OUTSIDE_ROOT);
    fs::create_symlink(root.parent_path() / "outside.json", root / "link.json");
    EXPECT_EQ(reg.get("link.json").error, msg::SCENE_OUTSIDE_ROOT);
    EXPECT_EQ(reg.get("missing.json").error, msg::UNKNOWN_SCENE);
    EXPECT_EQ(reg.get("").error, msg::UNKNOWN_SCENE);
    EXPECT_EQ(reg.get(std::string(300, 'a')).error, msg::BAD_REQUEST);
    const is::SceneLookup broken = reg.get("broken.json");
    EXPECT_EQ(broken.error, msg::BAD_REQUEST);
    EXPECT_NE(broken.message.find("broken.json"), std::string::npos) << broken.message;
    EXPECT_EQ(reg.loaded(), 0u); // failures are not kept
    fs::remove_all(root);
    fs::remove(root.parent_path() / "outside.json");
    EXPECT_THROW(is::SceneRegistry(root / "nope"), std::invalid_argument);
}

msg::SynthesisRequest good_request()
{
    msg::SynthesisRequest r;
    r.api_version(msg::CURRENT_API);
    r.request_id("req");
    r.client_id("test");
    r.scene_id("living_room.json");
    r.character().height(1.75);
    r.character().start().x(3.0);
    r.character().start().y(0.4);
    msg::Task walk;
    walk.kind(msg::WALK_TO);
    walk.point().x(5.5);
    walk.point().y(4.5);
    msg::Task sit;
    sit.kind(msg::SIT_ON);
    sit.object_id("chair");
    msg::Task wait;
    wait.kind(msg::WAIT);
    wait.seconds(2.0);
    r.tasks({walk, sit, wait});
    return r;
}

TEST(Validate, EveryBadRequestGetsACodeAndAMessage)
{
    EXPECT_FALSE(is::validate_request(good_request()));
    auto expect = [](const msg::SynthesisRequest& r, msg::ErrorCode code, const char* needle) {
        const auto why = is::validate_request(r);
        ASSERT_TRUE(why) << needle;
        EXPECT_EQ(why->code, code);
        EXPECT_NE(why->message.find(needle), std::string::npos) << why->message;
        const msg::Status st = is::failed_status(r, *why);
        EXPECT_EQ(st.state(), msg::FAILED);
        EXPECT_EQ(st.message(), why->message);
    };
    auto r = good_request();
    r.api_version(msg::CURRENT_API + 1);
    expect(r, msg::BAD_REQUEST, "api_version");
    r = good_request();
    r.request_id("");
    expect(r, msg::BAD_REQUEST, "request_id");
    r = good_request();
    r.tasks({});
    expect(r, msg::BAD_REQUEST, "empty");
    r = good_request();
    r.tasks(std::vector<msg::Task>(msg::MAX_TASKS + 1, r.tasks()[2]));
    expect(r, msg::BAD_REQUEST, "at most");
    r = good_request();
    r.character().height(std::nan(""));
    expect(r, msg::BAD_REQUEST, "character");
    r = good_request();
    r.character().height(3.5);
    expect(r, msg::BAD_REQUEST, "character");
    r = good_request();
    r.character().start().x(INFINITY);
    expect(r, msg::BAD_REQUEST, "NaN or infinite");
    r = good_request();
    r.tasks()[0].point().y(std::nan(""));
    expect(r, msg::BAD_REQUEST, "task 0");
    r = good_request();
    r.tasks()[1].object_id("");
    expect(r, msg::BAD_REQUEST, "name the object");
    r = good_request();
    r.tasks()[2].seconds(-1.0);
    expect(r, msg::BAD_REQUEST, "seconds");
    r = good_request();
    r.tasks()[0].kind(static_cast<msg::TaskKind>(77)); // a malformed sample
    expect(r, msg::BAD_REQUEST, "unknown task kind");
    r = good_request();
    r.budget().root_samples(1u << 20);
    expect(r, msg::BAD_REQUEST, "limits");
}

TEST(Validate, AgainstTheScene)
{
    is::SceneRegistry reg(scenes_root);
    const is::SceneLookup s = reg.get("living_room.json");
    ASSERT_TRUE(s.ok()) << s.message;
    EXPECT_FALSE(is::validate_in_scene(good_request(), *s.scene));

    auto r = good_request();
    r.tasks()[1].object_id("throne");
    auto why = is::validate_in_scene(r, *s.scene);
    ASSERT_TRUE(why);
    EXPECT_EQ(why->code, msg::UNKNOWN_OBJECT);
    EXPECT_NE(why->message.find("sofa"), std::string::npos) << why->message; // lists the objects

    r = good_request();
    r.tasks()[1].kind(msg::LIE_ON);
    why = is::validate_in_scene(r, *s.scene);
    ASSERT_TRUE(why);
    EXPECT_EQ(why->code, msg::NOT_AFFORDED);

    r = good_request();
    r.character().start().x(-5.0);
    why = is::validate_in_scene(r, *s.scene);
    ASSERT_TRUE(why);
    EXPECT_NE(why->message.find("closest walkable point"), std::string::npos) << why->message;

    r = good_request();
    r.tasks()[0].point().x(40.0); // far outside the room
    why = is::validate_in_scene(r, *s.scene);
    ASSERT_TRUE(why);
    EXPECT_EQ(why->code, msg::UNREACHABLE);
}

} // namespace

namespace {

TEST(SceneRegistry, KeepsNavmeshesAndSdfsOnDiskAcrossRestarts)
{
    const fs::path cache =
        fs::temp_directory_path() / ("inhabit-registry-cache-" + std::to_string(::getpid()));
    fs::remove_all(cache);
    is::RegistryOptions o;
    o.cache_dir = cache;
    o.sdf_resolution = 32;
    const auto first = is::SceneRegistry(scenes_root, o).get("living_room.json");
    ASSERT_TRUE(first.ok()) << first.message;
    EXPECT_FALSE(first.scene->navmeshes_from_disk);
    EXPECT_EQ(first.scene->sdfs.size(), 4u); // sofa, bed, chair, stool
    EXPECT_TRUE(first.scene->sdfs.count("chair"));
    // A new registry (a restarted server) reads what the first one wrote.
    const auto second = is::SceneRegistry(scenes_root, o).get("living_room.json");
    ASSERT_TRUE(second.ok());
    EXPECT_TRUE(second.scene->navmeshes_from_disk);
    EXPECT_EQ(second.scene->sdfs_from_disk, 4u);
    EXPECT_EQ(second.scene->navmeshes.loose.triangles(), first.scene->navmeshes.loose.triangles());
    const Eigen::Vector3f above_seat(4.6f, 2.45f, 0.9f);
    EXPECT_FLOAT_EQ(second.scene->sdfs.at("chair").value(above_seat),
                    first.scene->sdfs.at("chair").value(above_seat));
    fs::remove_all(cache);
}

} // namespace

namespace {

// The scene list names scenes as they stand under the root: a link's own name, never where it
// points, and nothing that resolves outside the root (the heartbeat carries this list to anyone).
TEST(SceneRegistry, ListsScenesByTheirNamesUnderTheRootOnly)
{
    const fs::path base =
        fs::temp_directory_path() / ("inhabit-registry-links-" + std::to_string(::getpid()));
    fs::remove_all(base);
    const fs::path root = base / "root";
    const fs::path secret = base / "elsewhere";
    fs::create_directories(root / "sub");
    fs::create_directories(secret);
    fs::copy_file(scenes_root / "living_room.json", root / "sub" / "room.json");
    std::ofstream(secret / "private.json") << "{}";
    fs::create_symlink(root / "sub" / "room.json", root / "alias.json"); // inside: listed as alias.json
    fs::create_symlink(secret / "private.json", root / "leak.json");     // outside: not listed
    fs::create_directory_symlink(secret, root / "linked-dir");           // not followed
    const is::SceneRegistry reg(root);
    EXPECT_EQ(reg.available(), (std::vector<std::string>{"alias.json", "sub/room.json"}));
    for (const auto& id : reg.available()) {
        EXPECT_EQ(id.find("elsewhere"), std::string::npos) << id;
        EXPECT_EQ(id.find(".."), std::string::npos) << id;
    }
    fs::remove_all(base);
}

} // namespace
