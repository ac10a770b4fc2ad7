// The service end to end: inhabitd and clients as separate processes on this host, talking DDS.
// Scene loading, synthesis streamed to two subscribers in order and without gaps, cancel, replay,
// every kind of bad request (the server answers each and keeps serving), back-pressure, a
// subscriber killed mid-stream, SIGTERM during a request, malformed samples, ROS 2 naming.
#include <inhabit/client/client.hpp>
#include <inhabit/idl/ServicePubSubTypes.h>
#include <inhabit/idl/dds.hpp>
#include <inhabit/motion/bvh.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>

#include "harness.hpp"

namespace fs = std::filesystem;
namespace ic = inhabit::client;
namespace msg = inhabit::msg;
using namespace inhabit::test;
using namespace std::chrono_literals;

namespace {

TEST(Service, LoadsASceneAndDescribesIt)
{
    const Domain d;
    Server server(d, {"--preload", "living_room.json"});
    auto client = connect(d);
    const msg::Heartbeat hb = *client->heartbeat();
    EXPECT_EQ(hb.api_version(), msg::CURRENT_API);
    EXPECT_EQ(hb.scenes_available(), std::vector<std::string>{"living_room.json"});

    auto f = client->load_scene("living_room.json");
    ASSERT_EQ(f.wait_for(60s), std::future_status::ready);
    const msg::SceneInfo info = f.get();
    ASSERT_TRUE(info.ok()) << info.error();
    EXPECT_TRUE(info.from_cache()); // preloaded
    std::map<std::string, msg::ObjectInfo> objects;
    for (const auto& o : info.objects()) {
        objects[o.id()] = o;
    }
    ASSERT_TRUE(objects.count("chair"));
    EXPECT_EQ(objects["chair"].category(), "chair");
    EXPECT_EQ(objects["chair"].affordances(), std::vector<std::string>{"sit"});
    EXPECT_EQ(objects["sofa"].affordances(), (std::vector<std::string>{"sit", "lie"}));
    EXPECT_TRUE(objects["coffee_table"].affordances().empty());
    EXPECT_GT(info.loose().area(), 5.0);
    EXPECT_GT(info.tight().area(), info.loose().area()); // a smaller agent reaches more floor
    EXPECT_EQ(info.loose().components(), 1u);

    auto bad = client->load_scene("../etc/passwd");
    ASSERT_EQ(bad.wait_for(20s), std::future_status::ready);
    const msg::SceneInfo b = bad.get();
    EXPECT_FALSE(b.ok());
    EXPECT_NE(b.error().find("outside the scene root"), std::string::npos) << b.error();

    // The CLI prints the same.
    Process cli({(bin / "inhabit").string(), "--domain", d.str(), "load", "living_room.json", "--json"},
                temp_dir("logs") / "load.log");
    ASSERT_EQ(cli.wait(30s), 0) << cli.output();
    const std::string out = cli.output();
    const auto j = nlohmann::json::parse(out.substr(out.find('{')));
    EXPECT_EQ(j["objects"].size(), info.objects().size());
}

TEST(Service, ReadsItsConfigFileAndFlagsWin)
{
    const Domain d;
    // The shipped example with this machine's paths: every key must be one inhabitd knows.
    std::ifstream in(source / "docker" / "inhabitd.toml");
    std::stringstream text;
    text << in.rdbuf();
    std::string config = text.str();
    auto quoted = [](const fs::path& p) { return nlohmann::json(p.string()).dump(); };
    auto set = [&](const std::string& key, const std::string& value) {
        std::string line = key; // (GCC 12 warns falsely on chained string + here)
        line.append(" = ");
        const auto at = config.find(line);
        ASSERT_NE(at, std::string::npos) << key;
        line.append(value);
        config.replace(at, config.find('\n', at) - at, line);
    };
    set("scene-root", quoted(source / "data" / "scenes"));
    set("models", quoted(source / "models"));
    set("cache-dir", quoted(temp_dir("config") / "cache"));
    set("workers", "3");
    set("queue", "5");
    const fs::path file = temp_dir("config") / "inhabitd.toml";
    std::ofstream(file) << config;
    Process server({(bin / "inhabitd").string(), "--config", file.string(), "--domain", d.str(),
                    "--server-id", "configured"},
                   temp_dir("config") / "inhabitd.log");
    auto client = connect(d);
    const msg::Heartbeat hb = *client->heartbeat();
    EXPECT_EQ(hb.server_id(), "configured");
    EXPECT_EQ(hb.workers(), 3u);
    EXPECT_EQ(hb.queue_capacity(), 5u);
    EXPECT_EQ(hb.scenes_in_memory(), std::vector<std::string>{"living_room.json"}); // preload from the file

    // A config key inhabitd does not know is an error a user sees, not a silent default.
    std::ofstream(temp_dir("config") / "bad.toml") << "wokers = 4\n";
    Process bad({(bin / "inhabitd").string(), "--config", (temp_dir("config") / "bad.toml").string(),
                 "--domain", d.str()},
                temp_dir("config") / "bad.log");
    EXPECT_NE(bad.wait(20s).value_or(0), 0);
    EXPECT_NE(bad.output().find("wokers"), std::string::npos) << bad.output();
}

TEST(Service, StreamsEveryFrameInOrderToTwoSubscribers)
{
    const Domain d;
    Server server(d);
    const fs::path dir = temp_dir("two-subscribers");
    // Subscriber 1: the CLI in its own process, writing files as the frames arrive.
    Process watcher({(bin / "inhabit").string(), "--domain", d.str(), "watch", "two-subs", "--jsonl",
                     (dir / "watch.jsonl").string(), "--bvh", (dir / "watch.bvh").string(), "--quiet"},
                    dir / "watch.log");
    ASSERT_TRUE(watcher.wait_for_output("watching two-subs", 30s)) << watcher.output();
    // Subscriber 2: this process, which also submits.
    auto client = connect(d);
    Stream s;
    msg::SynthesisRequest r = request({walk(5.5, 4.5),
                                       [] {
                                           msg::Task t;
                                           t.kind(msg::WAIT);
                                           t.seconds(0.5);
                                           return t;
                                       }(),
                                       [] {
                                           msg::Task t;
                                           t.kind(msg::WALK_TO);
                                           t.object_id("chair");
                                           return t;
                                       }()});
    r.request_id("two-subs");
    r.include_markers(true);
    auto first_frame = std::make_shared<std::promise<std::chrono::steady_clock::time_point>>();
    auto h = s.handlers();
    auto on_frame = h.on_frame;
    std::once_flag once;
    h.on_frame = [&, on_frame](const msg::MotionFrame& f) {
        std::call_once(once, [&] { first_frame->set_value(std::chrono::steady_clock::now()); });
        on_frame(f);
    };
    const auto t0 = std::chrono::steady_clock::now();
    auto done = client->synthesize(r, h);
    const msg::Status st = final_status(done);
    ASSERT_EQ(st.state(), msg::DONE) << st.message();
    EXPECT_GT(st.frames(), 200u); // > 5 s of motion
    s.expect_complete(st.frames());
    // Streamed while synthesized: the first frame came long before the last.
    const auto first = first_frame->get_future().get();
    EXPECT_LT(std::chrono::duration<double>(first - t0).count(),
              0.5 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    {
        const std::lock_guard lock(s.m);
        EXPECT_EQ(s.frames.front().markers().size(), 67u);
        EXPECT_EQ(s.frames.back().task_index(), 2u);
        // Continuous motion: no pelvis jump between frames, also across tasks.
        for (std::size_t i = 1; i < s.frames.size(); ++i) {
            const auto& a = s.frames[i - 1].root_position();
            const auto& b = s.frames[i].root_position();
            EXPECT_LT(std::hypot(a.x() - b.x(), a.y() - b.y(), a.z() - b.z()), 0.1) << "jump at frame " << i;
        }
        // The statuses progressed and ended once.
        double p = 0;
        for (const auto& x : s.statuses) {
            if (x.state() == msg::RUNNING) {
                EXPECT_GE(x.progress(), p - 1e-9);
                p = x.progress();
            }
        }
    }
    ASSERT_EQ(watcher.wait(30s), 0) << watcher.output();
    // The other process's files hold the same frames: JSON Lines line by line, and the BVH reads
    // back through the motion module's importer with the same pelvis path.
    std::ifstream in(dir / "watch.jsonl");
    std::string line;
    std::vector<nlohmann::json> lines;
    while (std::getline(in, line)) {
        lines.push_back(nlohmann::json::parse(line));
    }
    ASSERT_EQ(lines.size(), st.frames() + 2);
    EXPECT_TRUE(lines.front().contains("skeleton"));
    EXPECT_EQ(lines.back()["status"]["state"], "done");
    const inhabit::motion::BvhClip clip = inhabit::motion::read_bvh(dir / "watch.bvh");
    ASSERT_EQ(clip.num_frames(), static_cast<int>(st.frames()));
    const inhabit::motion::Motion m = inhabit::motion::bvh_to_motion(clip);
    const std::lock_guard lock(s.m);
    for (std::size_t i = 0; i < s.frames.size(); i += 37) {
        const auto& p = s.frames[i].root_position();
        EXPECT_NEAR(m.frames[i].root.x(), p.x(), 1e-4);
        EXPECT_NEAR(m.frames[i].root.y(), p.y(), 1e-4);
        EXPECT_NEAR(m.frames[i].root.z(), p.z(), 1e-4);
        const auto& q = s.frames[i].joint_rotations()[4];
        EXPECT_GT(std::abs(m.frames[i].local[4].dot(Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()))), 0.9999);
    }
}

TEST(Service, ReplaysAFinishedRequestForALateJoiner)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    msg::SynthesisRequest r = request({walk(4.0, 1.0)});
    r.request_id("to-replay");
    Stream live;
    auto done = client->synthesize(r, live.handlers());
    const msg::Status st = final_status(done);
    ASSERT_EQ(st.state(), msg::DONE) << st.message();

    auto late = connect(d, false, "late-joiner");
    Stream again;
    auto replayed = late->replay("to-replay", again.handlers());
    const msg::Status rs = final_status(replayed);
    EXPECT_EQ(rs.state(), msg::DONE);
    again.expect_complete(st.frames());
    const std::lock_guard lock(live.m);
    ASSERT_EQ(again.size(), live.frames.size());
    for (std::size_t i = 0; i < live.frames.size(); ++i) {
        EXPECT_EQ(live.frames[i].root_position().x(), again.frames[i].root_position().x());
    }

    auto unknown = late->replay("never-was", {});
    const msg::Status us = final_status(unknown);
    EXPECT_EQ(us.state(), msg::FAILED);
    EXPECT_NE(us.message().find("no finished request"), std::string::npos) << us.message();
}

TEST(Service, AStreamEndsWithItsLastFrameEvenWhenTheBodyBarelyMoves)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    Stream s;
    auto f = client->synthesize(request({walk(3.0, 0.4)}), s.handlers()); // where it already stands
    const msg::Status st = final_status(f);
    ASSERT_EQ(st.state(), msg::DONE) << st.message();
    EXPECT_GE(st.frames(), 2u);
    s.expect_complete(st.frames());
}

TEST(Service, CancelsARunningRequest)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    msg::SynthesisRequest r = long_request();
    r.request_id("to-cancel");
    Stream s;
    auto done = client->synthesize(r, s.handlers());
    ASSERT_GE(s.wait_for(20), 20u);
    auto answer = client->cancel("to-cancel"); // the owner's cancel
    const msg::Status st = final_status(done, 30s);
    EXPECT_EQ(st.state(), msg::CANCELLED) << st.message();
    EXPECT_EQ(final_status(answer, 30s).state(), msg::CANCELLED);
    std::this_thread::sleep_for(300ms);
    const std::size_t n = s.size();
    std::this_thread::sleep_for(500ms);
    EXPECT_EQ(s.size(), n); // nothing after the cancel
    {
        const std::lock_guard lock(s.m);
        for (std::size_t i = 0; i < s.frames.size(); ++i) {
            ASSERT_EQ(s.frames[i].frame_index(), i);
        }
    }
    // The server serves the next request as usual.
    auto next = client->synthesize(request({walk(4.0, 1.0)}));
    EXPECT_EQ(final_status(next).state(), msg::DONE);
}

TEST(Service, AnswersEveryBadRequestAndKeepsServing)
{
    const Domain d;
    // A scene root with a damaged scene next to a good one.
    const fs::path root = temp_dir("bad-root");
    fs::copy_file(source / "data" / "scenes" / "living_room.json", root / "living_room.json",
                  fs::copy_options::overwrite_existing);
    std::ofstream(root / "broken.json")
        << R"({"name": "broken", "objects": [{"id": "x", "mesh": "missing.obj"}]})";
    std::ofstream(root / "garbage.obj") << "v 1 2\nf 1 2 3 4 5\nthis is not a mesh\n";
    Server server(d, {}, root);
    auto client = connect(d);

    struct Case {
        std::string name;
        msg::SynthesisRequest r;
        msg::ErrorCode code;
        std::string says;
    };
    std::vector<Case> cases;
    auto add = [&](std::string name, msg::SynthesisRequest r, msg::ErrorCode code, std::string says) {
        cases.push_back({std::move(name), std::move(r), code, std::move(says)});
    };
    add("unknown scene", request({walk(1, 1)}, "nowhere.json"), msg::UNKNOWN_SCENE, "no scene");
    add("outside root", request({walk(1, 1)}, "../../etc/passwd"), msg::SCENE_OUTSIDE_ROOT, "outside");
    add("damaged scene", request({walk(1, 1)}, "broken.json"), msg::BAD_REQUEST, "cannot be loaded");
    add("garbage mesh", request({walk(1, 1)}, "garbage.obj"), msg::BAD_REQUEST, "cannot be loaded");
    {
        msg::Task t;
        t.kind(msg::WALK_TO);
        t.object_id("piano");
        add("unknown object", request({t}), msg::UNKNOWN_OBJECT, "no object 'piano'");
    }
    add("unreachable", request({walk(30, 1)}), msg::UNREACHABLE, "closest reachable point");
    {
        auto r = request({walk(1, 1)});
        r.character().start().x(std::numeric_limits<double>::quiet_NaN());
        add("NaN start", r, msg::BAD_REQUEST, "NaN");
    }
    add("infinite goal", request({walk(std::numeric_limits<double>::infinity(), 1)}), msg::BAD_REQUEST,
        "NaN or infinite");
    add("no tasks", request({}), msg::BAD_REQUEST, "empty");
    add("too many tasks", request(std::vector<msg::Task>(msg::MAX_TASKS + 1, walk(4, 1))), msg::BAD_REQUEST,
        "at most");
    {
        auto r = request({walk(4, 1)});
        r.character().height(3.5);
        add("giant", r, msg::BAD_REQUEST, "height");
    }
    {
        auto r = request({walk(4, 1)});
        r.budget().root_samples(1u << 30);
        add("huge budget", r, msg::BAD_REQUEST, "limits");
    }
    {
        msg::Task t;
        t.kind(msg::SIT_ON);
        t.object_id("dining_table");
        add("not afforded", request({t}), msg::NOT_AFFORDED, "cannot be sat on");
    }
    {
        auto r = request({walk(4, 1)});
        r.character().start().x(0.9); // on the bed
        r.character().start().y(1.6);
        add("start off the floor", r, msg::BAD_REQUEST, "not on the walkable floor");
    }
    {
        auto r = request({walk(4, 1)});
        r.request_id(std::string(100'000, 'x'));
        add("oversized id", r, msg::BAD_REQUEST, "characters");
    }
    for (auto& c : cases) {
        SCOPED_TRACE(c.name);
        auto f = client->synthesize(c.r);
        const msg::Status s = final_status(f, 60s);
        EXPECT_EQ(s.state(), msg::FAILED);
        EXPECT_EQ(s.error(), c.code) << ic::to_string(s.error()) << ": " << s.message();
        EXPECT_NE(s.message().find(c.says), std::string::npos) << s.message();
        EXPECT_FALSE(s.message().empty());
        EXPECT_EQ(s.message().find(root.string()), std::string::npos)
            << "shows the server's paths: " << s.message();
        if (c.name == "unreachable") {
            EXPECT_GT(std::hypot(s.closest_reachable().x(), s.closest_reachable().y()), 0.0);
        }
    }
    // Another version of the protocol: the client library always stamps its own, so send raw.
    {
        inhabit::dds::Participant raw(d.id(), "raw");
        auto w = raw.writer<msg::SynthesisRequest>();
        std::promise<msg::Status> got;
        auto reader = raw.reader<msg::Status>([&](const msg::Status& s, const auto&) {
            if (s.request_id() == "old-client" && s.state() == msg::FAILED) {
                got.set_value(s);
            }
        });
        for (int i = 0; i < 500 && (w.matched() == 0 || reader.matched() == 0); ++i) {
            std::this_thread::sleep_for(10ms);
        }
        auto r = request({walk(4, 1)});
        r.api_version(msg::CURRENT_API + 7);
        r.request_id("old-client");
        w.write(r);
        auto fut = got.get_future();
        ASSERT_EQ(fut.wait_for(20s), std::future_status::ready);
        EXPECT_NE(fut.get().message().find("api_version"), std::string::npos);
    }
    // What the client library refuses before sending, the server refuses too (a peer of our own).
    {
        inhabit::dds::Participant raw(d.id(), "raw");
        auto w = raw.writer<msg::SynthesisRequest>();
        std::mutex m;
        std::map<std::string, msg::Status> got;
        auto reader = raw.reader<msg::Status>([&](const msg::Status& s, const auto&) {
            const std::lock_guard lock(m);
            if (s.state() == msg::FAILED &&
                (s.request_id() == "too-many" || s.request_id().rfind("long-id-", 0) == 0)) {
                got[s.request_id().substr(0, 8)] = s; // (the kept statuses of the cases above arrive too)
            }
        });
        for (int i = 0; i < 500 && (w.matched() == 0 || reader.matched() == 0); ++i) {
            std::this_thread::sleep_for(10ms);
        }
        auto many = request(std::vector<msg::Task>(msg::MAX_TASKS + 1, walk(4, 1)));
        many.api_version(msg::CURRENT_API);
        many.request_id("too-many");
        w.write(many);
        auto long_id = request({walk(4, 1)});
        long_id.api_version(msg::CURRENT_API);
        long_id.request_id("long-id-" + std::string(1000, 'x'));
        w.write(long_id);
        for (int i = 0; i < 2000; ++i) {
            {
                const std::lock_guard lock(m);
                if (got.size() == 2) {
                    break;
                }
            }
            std::this_thread::sleep_for(10ms);
        }
        const std::lock_guard lock(m);
        ASSERT_EQ(got.size(), 2u);
        EXPECT_NE(got["too-many"].message().find("at most"), std::string::npos) << got["too-many"].message();
        EXPECT_NE(got["long-id-"].message().find("characters"), std::string::npos)
            << got["long-id-"].message();
    }
    // A duplicate id from the same client while the first is still running: refused by the client
    // library itself (its two streams could not be told apart); from another client, the server
    // refuses it to that client alone (Reliability.OthersCannotDisturbARequest).
    {
        auto r = long_request();
        r.request_id("twice");
        auto first = client->synthesize(r);
        auto second = client->synthesize(r);
        const msg::Status s2 = final_status(second, 5s);
        EXPECT_EQ(s2.state(), msg::FAILED);
        EXPECT_NE(s2.message().find("already in flight"), std::string::npos) << s2.message();
        EXPECT_EQ(client->cancel("twice").get().state(), msg::CANCELLED);
        EXPECT_EQ(final_status(first).state(), msg::CANCELLED);
    }
    // After all that, the server is alive and synthesizes.
    auto ok = client->synthesize(request({walk(4.0, 1.0)}));
    EXPECT_EQ(final_status(ok).state(), msg::DONE);
    EXPECT_TRUE(server.process->running());
}

msg::Task task(msg::TaskKind kind, const std::string& object = {}, double seconds = 0)
{
    msg::Task t;
    t.kind(kind);
    t.object_id(object);
    t.seconds(seconds);
    return t;
}

TEST(Service, SitsDownHoldsAndStandsUp)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    Stream s;
    // From the door: the walk to the chair is implied by sit_on.
    auto f = client->synthesize(
        request({task(msg::SIT_ON, "chair"), task(msg::WAIT, {}, 1.0), task(msg::STAND_UP)}), s.handlers());
    const msg::Status st = final_status(f);
    ASSERT_EQ(st.state(), msg::DONE) << st.message();
    s.expect_complete(st.frames());
    const std::lock_guard lock(s.m);
    double lowest = 10;
    std::size_t lowest_at = 0;
    for (std::size_t i = 0; i < s.frames.size(); ++i) {
        const auto& p = s.frames[i].root_position();
        if (p.z() < lowest) {
            lowest = p.z();
            lowest_at = i;
        }
        if (i > 0) {
            const auto& a = s.frames[i - 1].root_position();
            EXPECT_LT(std::hypot(a.x() - p.x(), a.y() - p.y(), a.z() - p.z()), 0.1) << "jump at frame " << i;
        }
    }
    const double standing = s.frames.front().root_position().z();
    EXPECT_LT(lowest, standing - 0.2) << "never sat down";
    EXPECT_LE(s.frames[lowest_at].task_index(), 1u) << "lowest while sitting down or holding";
    EXPECT_GT(s.frames.back().root_position().z(), standing - 0.15) << "standing at the end";
    EXPECT_EQ(s.frames.back().task_index(), 2u);
}

TEST(Service, AnswersUnavailableWithoutTheInteractionModels)
{
    const Domain d;
    const fs::path models = temp_dir("locomotion-only-models");
    for (const char* f : {"primitives_locomotion.pt", "policy_locomotion.pt"}) {
        fs::copy_file(source / "models" / f, models / f, fs::copy_options::overwrite_existing);
    }
    Server server(d, {"--models", models.string()});
    auto client = connect(d);
    auto f = client->synthesize(request({task(msg::SIT_ON, "chair")}));
    const msg::Status st = final_status(f);
    EXPECT_EQ(st.state(), msg::FAILED);
    EXPECT_EQ(st.error(), msg::UNAVAILABLE);
    EXPECT_NE(st.message().find("policy_sit.pt"), std::string::npos) << st.message();
    // Walking still works.
    auto w = client->synthesize(request({walk(4.0, 1.0)}));
    EXPECT_EQ(final_status(w).state(), msg::DONE);
}

TEST(Service, AFullQueueAnswersBusy)
{
    const Domain d;
    Server server(d, {"--workers", "1", "--queue", "1"});
    auto client = connect(d);
    std::vector<std::future<msg::Status>> futures;
    for (int i = 0; i < 4; ++i) {
        auto r = long_request();
        r.request_id("busy-" + std::to_string(i));
        futures.push_back(client->synthesize(r));
        for (int k = 0; i == 0 && k < 2000; ++k) { // the first one running: the queue is empty again
            if (auto st = client->last_status("busy-0"); st && st->state() == msg::RUNNING) {
                break;
            }
            std::this_thread::sleep_for(10ms);
        }
    }
    int busy = 0;
    for (std::size_t i = 2; i < futures.size(); ++i) {
        const msg::Status s = final_status(futures[i], 30s);
        EXPECT_EQ(s.state(), msg::FAILED);
        EXPECT_EQ(s.error(), msg::BUSY) << s.message();
        EXPECT_NE(s.message().find("retry"), std::string::npos);
        busy += s.error() == msg::BUSY;
    }
    EXPECT_EQ(busy, 2);       // one running, one waiting, the rest turned away
    client->cancel("busy-1"); // the waiting one, then the running one
    client->cancel("busy-0");
    for (std::size_t i = 0; i < 2; ++i) {
        const msg::Status s = final_status(futures[i], 30s);
        EXPECT_EQ(s.state(), msg::CANCELLED) << s.request_id() << ": " << s.message();
    }
    // With room in the queue again, requests are taken.
    auto next = client->synthesize(request({walk(4.0, 1.0)}));
    EXPECT_EQ(final_status(next).state(), msg::DONE);
}

TEST(Service, ASubscriberKilledMidStreamLeavesTheOthersWhole)
{
    const Domain d;
    Server server(d);
    const fs::path dir = temp_dir("killed");
    Process victim({(bin / "inhabit").string(), "--domain", d.str(), "watch", "kill-one", "--jsonl",
                    (dir / "victim.jsonl").string(), "--quiet"},
                   dir / "victim.log");
    ASSERT_TRUE(victim.wait_for_output("watching kill-one", 30s)) << victim.output();
    auto other = connect(d, false, "other");
    Stream survivor;
    auto w = other->watch("kill-one", survivor.handlers());
    auto client = connect(d);
    auto r = long_request();
    r.request_id("kill-one");
    auto done = client->synthesize(r);
    survivor.wait_for(40);
    victim.kill(SIGKILL);
    EXPECT_EQ(victim.wait(10s), -SIGKILL);
    const msg::Status st = final_status(done, 300s);
    ASSERT_EQ(st.state(), msg::DONE) << st.message();
    std::this_thread::sleep_for(200ms);
    survivor.expect_complete(st.frames());
}

TEST(Service, SigtermDuringARequestEndsItWithAStatus)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    Stream s;
    auto done = client->synthesize(long_request(), s.handlers());
    auto queued = client->synthesize(long_request()); // 2 workers: this one runs too
    auto third = client->synthesize(long_request());  // … and this one waits
    s.wait_for(10);
    server.process->kill(SIGTERM);
    for (auto* f : {&done, &queued, &third}) {
        const msg::Status st = final_status(*f, 30s);
        EXPECT_EQ(st.state(), msg::FAILED);
        EXPECT_EQ(st.error(), msg::SHUTTING_DOWN) << st.message();
    }
    EXPECT_EQ(server.process->wait(20s), 0) << server.process->output();
    EXPECT_NE(server.process->output().find("shutting down"), std::string::npos);
}

TEST(Service, SurvivesTruncatedAndMalformedSamples)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    // A well-formed request, serialized, to cut short.
    msg::SynthesisRequest r = request({walk(4, 1), walk(5, 4)});
    r.api_version(msg::CURRENT_API);
    r.request_id("cut");
    const std::vector<unsigned char> whole = wire(r);
    std::vector<std::vector<unsigned char>> samples;
    for (std::size_t cut : {4ul, 9ul, whole.size() / 3, whole.size() / 2, whole.size() - 3}) {
        samples.emplace_back(whole.begin(), whole.begin() + static_cast<long>(cut));
    }
    std::vector<unsigned char> lies = whole; // a string length far beyond the sample
    lies[4 + 4] = 0xff;
    lies[4 + 5] = 0xff;
    lies[4 + 6] = 0xff;
    lies[4 + 7] = 0x7f;
    samples.push_back(lies);
    std::vector<unsigned char> noise(4096);
    for (std::size_t i = 0; i < noise.size(); ++i) {
        noise[i] = static_cast<unsigned char>((i * 2654435761u) >> 13);
    }
    noise[0] = 0;
    noise[1] = 1;
    samples.push_back(noise);
    send_raw(d, "synthesis", samples);
    EXPECT_TRUE(server.process->running());
    EXPECT_FALSE(client->last_status("cut").has_value()); // dropped, never half-read
    auto ok = client->synthesize(request({walk(4.0, 1.0)}));
    EXPECT_EQ(final_status(ok).state(), msg::DONE);
}

TEST(Service, Ros2NamingIsASwitch)
{
    const Domain d;
    Server server(d, {"--ros2"});
    EXPECT_EQ(inhabit::dds::topic_name(inhabit::dds::Channel::frames, {true}), "rt/inhabit/frames");
    EXPECT_EQ(inhabit::dds::type_name(inhabit::dds::Channel::frames, {true}),
              "inhabit::msg::dds_::MotionFrame_");
    {
        ic::Client plain({d.id(), false, "plain"});
        EXPECT_FALSE(plain.wait_for_server(3s)); // other topic and type names: no match
    }
    auto client = connect(d, true);
    Stream s;
    auto f = client->synthesize(request({walk(4.0, 1.0)}), s.handlers());
    const msg::Status st = final_status(f);
    ASSERT_EQ(st.state(), msg::DONE);
    s.expect_complete(st.frames());
}

TEST(Service, ACycloneDdsSubscriberReceivesTheFramesOverUdp)
{
#ifndef INHABIT_CYCLONE_LISTEN
    GTEST_SKIP() << "built without Cyclone DDS (apt-get install cyclonedds-dev cyclonedds-tools)";
#else
    const Domain d;
    // UDP only on the server: the peer cannot use Fast DDS's shared memory.
    Server server(d, {}, source / "data" / "scenes",
                  {"FASTRTPS_DEFAULT_PROFILES_FILE=" + (source / "docker" / "fastdds-udp.xml").string()});
    const fs::path dir = temp_dir("cyclone");
    Process peer({INHABIT_CYCLONE_LISTEN, d.str(), "cyclone-1", "60"}, dir / "cyclone.log");
    ASSERT_TRUE(peer.wait_for_output("ready", 30s)) << peer.output();
    auto client = connect(d);
    auto r = request({walk(5.5, 4.5), walk(4.0, 1.0)});
    r.request_id("cyclone-1");
    auto f = client->synthesize(r);
    const msg::Status st = final_status(f);
    ASSERT_EQ(st.state(), msg::DONE);
    ASSERT_EQ(peer.wait(30s), 0) << peer.output();
    EXPECT_NE(peer.output().find("received " + std::to_string(st.frames()) + " frames in order"),
              std::string::npos)
        << peer.output();
#endif
}

} // namespace
