// The service under the peers a demanding operator brings: independent processes that send what
// Inhabit's own code never would (malformed, foreign-encoded and huge samples), clients that reuse
// ids, cancel or replay what is not theirs, die mid-request or lose their server, frames that
// overtake their skeleton, coordinates a billion metres away, the largest request the server
// accepts, and command lines with nonsense in them.
#include <inhabit/client/client.hpp>
#include <inhabit/idl/ServicePubSubTypes.h>
#include <inhabit/idl/dds.hpp>
#include <inhabit/motion/bvh.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "harness.hpp"

using namespace inhabit::test;

namespace {

std::vector<unsigned char> header_only(unsigned char b0, unsigned char b1)
{
    std::vector<unsigned char> v(16, 0);
    v[0] = b0;
    v[1] = b1;
    return v;
}

std::uint64_t peak_rss_kib(pid_t pid)
{
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmHWM:", 0) == 0) {
            return std::stoull(line.substr(6));
        }
    }
    return 0;
}

Process cli(const Domain& d, std::vector<std::string> args, const std::string& log)
{
    args.insert(args.begin(), {(bin / "inhabit").string(), "--domain", d.str()});
    return Process(args, temp_dir("cli") / log);
}

// Case 1: one small sample used to abort the server or any CLI (Fast CDR's exceptions escaped the
// listener): a boolean byte other than 0/1, an XCDR2 header, a non-zero first header byte.
TEST(Reliability, NoSampleOnAnyTopicKillsTheServerOrAWatchingCli)
{
    const Domain d;
    Server server(d);
    Process watcher = cli(d, {"--timeout", "300", "watch", "after-the-noise", "--quiet"}, "noise-watch.log");
    ASSERT_TRUE(watcher.wait_for_output("watching after-the-noise", 30s)) << watcher.output();
    auto client = connect(d);

    msg::SynthesisRequest r = request({walk(4, 1)});
    r.api_version(msg::CURRENT_API);
    r.request_id("noise");
    const auto plain = wire(r);
    r.include_markers(true);
    const auto marked = wire(r);
    std::vector<unsigned char> bad_bool = marked;
    bad_bool[first_difference(plain, marked)] = 7;
    std::vector<unsigned char> xcdr2 = plain;
    xcdr2[1] = 0x07;

    msg::MotionFrame f;
    f.api_version(msg::CURRENT_API);
    f.request_id("after-the-noise");
    f.joint_rotations(std::vector<msg::Quat>(22));
    const auto frame = wire(f);
    f.left_foot_contact(true);
    std::vector<unsigned char> bad_frame = wire(f);
    bad_frame[first_difference(frame, bad_frame)] = 2;

    msg::SceneInfo info;
    info.request_id("x");
    const auto info_plain = wire(info);
    info.ok(true);
    std::vector<unsigned char> bad_info = wire(info);
    bad_info[first_difference(info_plain, bad_info)] = 0xff;

    const auto h7 = header_only(0, 7), h_first = header_only(1, 1), h_pl = header_only(0, 3);
    for (const std::string topic : {"cancel", "scene_load", "replay"}) {
        send_raw(d, topic, {h7, h_first, h_pl});
    }
    send_raw(d, "synthesis", {bad_bool, xcdr2, h7, h_first});
    send_raw(d, "frames", {bad_frame, h7, h_first});
    send_raw(d, "scene_info", {bad_info, h7});
    for (const std::string topic : {"status", "skeleton", "heartbeat"}) {
        send_raw(d, topic, {h7, h_first});
    }
    ASSERT_TRUE(server.process->running()) << server.process->output();
    ASSERT_TRUE(watcher.running()) << watcher.output();
    const std::string log = server.process->output();
    EXPECT_NE(log.find("dropped a sample on inhabit/cancel from peer"), std::string::npos) << log;
    EXPECT_NE(log.find("XCDR2"), std::string::npos) << log;
    EXPECT_FALSE(client->last_status("noise").has_value()); // the bad request was never half read
    // Both still work: the watching CLI receives a whole request.
    auto req = request({walk(4.0, 1.0)});
    req.request_id("after-the-noise");
    auto done = client->synthesize(req);
    EXPECT_EQ(final_status(done).state(), msg::DONE);
    EXPECT_EQ(watcher.wait(60s), 0) << watcher.output();
    EXPECT_NE(watcher.output().find("frames"), std::string::npos) << watcher.output();
}

// Case 1, memory: a 10 MB request used to take ~880 MB of the server (and bad_alloc under a
// container's limit). It is refused by size before it is read.
TEST(Reliability, AHugeRequestIsRefusedBeforeItTakesMemory)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    auto warm = client->synthesize(request({walk(4.0, 1.0)}));
    ASSERT_EQ(final_status(warm).state(), msg::DONE);
    const std::uint64_t before = peak_rss_kib(server.process->pid());
    msg::SynthesisRequest huge = request({walk(4, 1)});
    huge.api_version(msg::CURRENT_API);
    huge.request_id(std::string(10 << 20, 'h'));
    send_raw(d, "synthesis", {wire(huge)});
    std::this_thread::sleep_for(1s);
    ASSERT_TRUE(server.process->running()) << server.process->output();
    const std::uint64_t after = peak_rss_kib(server.process->pid());
    EXPECT_LT(after, before + 100 * 1024)
        << "peak RSS grew from " << before / 1024 << " to " << after / 1024 << " MiB";
    auto next = client->synthesize(request({walk(4.0, 1.0)}));
    EXPECT_EQ(final_status(next).state(), msg::DONE);
}

// Case 2: a replay of someone's running request, a cancel from someone else and the same id from
// another client used to fail or cancel the owner's request.
TEST(Reliability, OthersCannotDisturbARequest)
{
    const Domain d;
    Server server(d);
    auto owner = connect(d, false, "owner");
    Stream s;
    auto r = long_request();
    r.request_id("mine");
    auto done = owner->synthesize(r, s.handlers());
    ASSERT_GE(s.wait_for(20), 20u);

    Process replay = cli(d, {"watch", "mine", "--replay", "--quiet"}, "replay-running.log");
    EXPECT_EQ(replay.wait(30s), 1) << replay.output();
    EXPECT_NE(replay.output().find("still being synthesized"), std::string::npos) << replay.output();

    Process cancel = cli(d, {"cancel", "mine"}, "cancel-other.log");
    EXPECT_EQ(cancel.wait(30s), 1) << cancel.output();
    EXPECT_NE(cancel.output().find("belongs to another client"), std::string::npos) << cancel.output();

    auto other = connect(d, false, "other");
    Stream os;
    auto dup = other->synthesize(r, os.handlers());
    const msg::Status ds = final_status(dup, 30s);
    EXPECT_EQ(ds.state(), msg::FAILED);
    EXPECT_NE(ds.message().find("already queued or running"), std::string::npos) << ds.message();
    EXPECT_EQ(os.size(), 0u) << "the other client was handed the owner's frames";

    const msg::Status st = final_status(done, 300s);
    ASSERT_EQ(st.state(), msg::DONE) << st.message();
    s.expect_complete(st.frames());
    const std::lock_guard lock(s.m);
    for (const auto& x : s.statuses) {
        EXPECT_NE(x.state(), msg::FAILED) << x.message();
        EXPECT_EQ(x.owner(), owner->key());
    }
}

// A request ends with its owner unless it was sent detached; a detached one is cancelled with its key.
TEST(Reliability, ARequestEndsWithItsClientUnlessDetached)
{
    const Domain d;
    Server server(d);
    auto observer = connect(d, false, "observer");
    Stream orphan;
    auto w = observer->watch("orphan", orphan.handlers());
    const std::vector<std::string> walks{
        "--scene", "living_room.json", "--start",  "3,0.4",         "--task", "walk_to:5.5,4.5",
        "--task",  "walk_to:0.6,4.5",  "--task",   "walk_to:3,0.4", "--task", "walk_to:5.5,4.5",
        "--task",  "walk_to:0.6,4.5",  "--budget", "64,12,4,0",     "--quiet"};
    auto args = walks;
    args.insert(args.begin(), {"synth", "--id", "orphan"});
    Process requester = cli(d, args, "orphan.log");
    ASSERT_GE(orphan.wait_for(10), 10u) << requester.output();
    requester.kill(SIGKILL);
    std::optional<msg::Status> end;
    for (int i = 0; i < 300 && !end; ++i) { // the lease of a killed participant is 4 s
        std::this_thread::sleep_for(50ms);
        const std::lock_guard lock(orphan.m);
        for (const auto& st : orphan.statuses) {
            if (st.state() == msg::CANCELLED) {
                end = st;
            }
        }
    }
    ASSERT_TRUE(end) << "the orphaned request was not cancelled";
    EXPECT_NE(end->message().find("left the DDS domain"), std::string::npos) << end->message();

    args = walks;
    args.insert(args.begin(), {"synth", "--id", "kept", "--detach"});
    args[args.size() - 2] = "1024,24,8,0"; // long enough to outlive the checks below
    Process detached = cli(d, args, "detached.log");
    ASSERT_EQ(detached.wait(30s), 0) << detached.output();
    std::smatch key;
    const std::string out = detached.output();
    ASSERT_TRUE(std::regex_search(out, key, std::regex("inhabit cancel kept --key ([0-9a-f]+)"))) << out;
    // The CLI has exited (its participant said goodbye, which the server hears at once).
    std::this_thread::sleep_for(1500ms);
    const auto running = observer->last_status("kept");
    ASSERT_TRUE(running);
    EXPECT_TRUE(running->state() == msg::RUNNING || running->state() == msg::QUEUED)
        << ic::to_string(running->state()) << ": " << running->message();
    Process stranger = cli(d, {"cancel", "kept"}, "cancel-nokey.log");
    EXPECT_EQ(stranger.wait(30s), 1) << stranger.output();
    Process holder = cli(d, {"cancel", "kept", "--key", key[1]}, "cancel-key.log");
    EXPECT_EQ(holder.wait(30s), 0) << holder.output();
    EXPECT_NE(holder.output().find("cancelled"), std::string::npos) << holder.output();
}

// Case 3: a client used to wait forever when its server died mid-request (52 s and counting, with a
// restarted server already up).
TEST(Reliability, AClientWhoseServerDiesGetsAFailedStatus)
{
    const Domain d;
    auto server = std::make_unique<Server>(d);
    ic::ClientOptions o{d.id(), false, "abandoned"};
    o.server_timeout = 3000ms;
    ic::Client client(o);
    ASSERT_TRUE(client.wait_for_server(20s));
    Stream s;
    auto done = client.synthesize(long_request(), s.handlers());
    // Like the library client: lost after 3 s without a heartbeat.
    const std::vector<std::string> args{"--timeout",       "20",      "--server-timeout", "3",
                                        "synth",           "--scene", "living_room.json", "--start",
                                        "3,0.4",           "--task",  "walk_to:5.5,4.5",  "--task",
                                        "walk_to:0.6,4.5", "--task",  "walk_to:3,0.4",    "--budget",
                                        "64,12,4,0",       "--quiet"};
    Process follower = cli(d, args, "abandoned-cli.log");
    ASSERT_GE(s.wait_for(10), 10u);
    ASSERT_TRUE(follower.wait_for_output("request ", 30s)) << follower.output();
    std::this_thread::sleep_for(1s); // its request is running too
    server->process->kill(SIGKILL);
    EXPECT_EQ(server->process->wait(10s), -SIGKILL);
    Server restarted(d); // another server on the domain is no answer for the dead one's requests
    const msg::Status st = final_status(done, 30s);
    EXPECT_EQ(st.state(), msg::FAILED);
    EXPECT_EQ(st.error(), msg::SERVER_LOST) << st.message();
    EXPECT_NE(st.message().find("stopped answering"), std::string::npos) << st.message();
    EXPECT_EQ(follower.wait(30s), 1) << follower.output();
    EXPECT_NE(follower.output().find("server_lost"), std::string::npos) << follower.output();
}

// Case 4: frames and the skeleton travel on different topics; a frame that overtook the skeleton
// used to reach the handlers first (the CLI failed ~1 % of requests with "frame 0 arrived before the
// skeleton description"). A peer that sends the skeleton last proves they wait for it.
TEST(Reliability, FramesThatOvertakeTheSkeletonWaitForIt)
{
    const Domain d;
    ic::Client client({d.id(), false, "early-frames"});
    std::mutex m;
    std::vector<std::string> order;
    ic::Handlers h;
    h.on_skeleton = [&](const msg::SkeletonDescription&) {
        const std::lock_guard lock(m);
        order.push_back("skeleton");
    };
    h.on_frame = [&](const msg::MotionFrame& f) {
        const std::lock_guard lock(m);
        order.push_back(std::to_string(f.frame_index()));
    };
    auto w = client.watch("early", h);
    Process peer({peer_bin.string(), d.str(), "frames-first", "early", "50"}, temp_dir("peer") / "early.log");
    ASSERT_EQ(peer.wait(60s), 0) << peer.output();
    std::this_thread::sleep_for(500ms);
    const std::lock_guard lock(m);
    ASSERT_EQ(order.size(), 51u);
    EXPECT_EQ(order.front(), "skeleton");
    for (std::size_t i = 1; i < order.size(); ++i) {
        EXPECT_EQ(order[i], std::to_string(i - 1));
    }
}

// Case 5: coordinates around 1e9 m used to answer "closest reachable point (0.00, 0.00)" and tie a
// worker up for seconds each.
TEST(Reliability, FarAwayCoordinatesGetAnAnswerThatHelps)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    // Beyond ±10 km: refused as out of range, before any scene is looked at.
    for (const double x : {1e9, 1e20}) {
        auto absurd = client->synthesize(request({walk(x, 1)}));
        const msg::Status a = final_status(absurd, 30s);
        EXPECT_EQ(a.error(), msg::BAD_REQUEST);
        EXPECT_NE(a.message().find("out of range"), std::string::npos) << a.message();
    }
    // Within range but far outside the room: unreachable, and where the body could go instead.
    std::vector<std::future<msg::Status>> far;
    for (int i = 0; i < 4; ++i) {
        far.push_back(client->synthesize(request({walk(5000, 5000 + i)})));
    }
    for (auto& f : far) {
        const msg::Status s = final_status(f, 30s);
        EXPECT_EQ(s.error(), msg::UNREACHABLE) << s.message();
        EXPECT_NE(s.message().find("outside the scene"), std::string::npos) << s.message();
        // The closest reachable point is in the room's far corner, not the origin.
        EXPECT_GT(s.closest_reachable().x(), 4.0);
        EXPECT_GT(s.closest_reachable().y(), 3.0);
    }
    auto r = request({walk(4, 1)});
    r.character().start().x(-500);
    auto off = client->synthesize(r);
    const msg::Status o = final_status(off, 30s);
    EXPECT_EQ(o.error(), msg::BAD_REQUEST);
    EXPECT_NE(o.message().find("closest walkable point"), std::string::npos) << o.message();
    auto ok = client->synthesize(request({walk(4.0, 1.0)}));
    EXPECT_EQ(final_status(ok).state(), msg::DONE);
}

// The largest request the server accepts streams completely to the project's own CLI (16 × wait
// 600 s used to fail in the CLI 3 of 3 times: 8,192-deep histories overflowed); larger ones are
// refused with what to do.
TEST(Reliability, TheLargestAcceptedRequestStreamsCompletelyToTheCli)
{
    const Domain d;
    Server server(d);
    const fs::path out = temp_dir("largest") / "largest.bvh";
    std::vector<std::string> args{"synth",   "--scene", "living_room.json", "--start", "3,0.4",
                                  "--quiet", "--bvh",   out.string()};
    for (int i = 0; i < 16; ++i) {
        args.insert(args.end(), {"--task", "wait:74.5"}); // 1,192 s: the frame budget less 2 s of seams
    }
    Process largest = cli(d, args, "largest.log");
    ASSERT_EQ(largest.wait(300s), 0) << largest.output();
    std::smatch n;
    const std::string text = largest.output();
    ASSERT_TRUE(std::regex_search(text, n, std::regex("([0-9]+) frames \\(")));
    EXPECT_GT(std::stoi(n[1]), 47'000);
    EXPECT_EQ(inhabit::motion::read_bvh(out).num_frames(), std::stoi(n[1]));

    args.erase(args.begin() + 8, args.end());
    for (int i = 0; i < 16; ++i) {
        args.insert(args.end(), {"--task", "wait:600"});
    }
    Process too_large = cli(d, args, "too-large.log");
    EXPECT_EQ(too_large.wait(60s), 1) << too_large.output();
    EXPECT_NE(too_large.output().find("split it"), std::string::npos) << too_large.output();
}

// The CLI checks numbers as the server does, before it joins the domain: no silent defaults.
TEST(Reliability, TheCliRefusesNumbersTheServerWould)
{
    const Domain d; // no server: nothing may get as far as looking for one
    const std::vector<std::vector<std::string>> cases{
        {"--height", "0"},    {"--height", "-1"},          {"--height", "nan"},   {"--build", "nan"},
        {"--build", "3"},     {"--task", "walk_to:nan,1"}, {"--start", "1abc,2"}, {"--task", "wait:inf"},
        {"--heading", "nan"}, {"--task", "walk_to:1,2,3"},
    };
    int i = 0;
    for (const auto& c : cases) {
        std::vector<std::string> args{"--timeout", "2", "synth", "--scene", "living_room.json"};
        args.insert(args.end(), c.begin(), c.end());
        if (c.front() != "--task") {
            args.insert(args.end(), {"--task", "walk_to:4,1"});
        }
        Process p = cli(d, args, "numbers-" + std::to_string(i++) + ".log");
        const auto code = p.wait(20s);
        ASSERT_TRUE(code);
        EXPECT_EQ(*code, 2) << c.front() << " " << c.back() << " (3: it got as far as looking for a server)\n"
                            << p.output();
    }
}

// Ids from the wire go into the log bounded and escaped: an id cannot forge log lines or flood it.
TEST(Reliability, LogsShowIdsEscapedAndBounded)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    auto r = request({walk(4, 1)}, "nowhere.json");
    r.request_id("evil\n2026-01-01 00:00:00.000 critical forged line " + std::string(150, 'x'));
    auto f = client->synthesize(r);
    EXPECT_EQ(final_status(f, 30s).state(), msg::FAILED);
    std::this_thread::sleep_for(300ms);
    const std::string log = server.process->output();
    EXPECT_EQ(log.find("\n2026-01-01 00:00:00.000 critical forged"), std::string::npos) << log;
    EXPECT_NE(log.find("evil\\x0a2026"), std::string::npos) << log;
    EXPECT_EQ(log.find(std::string(100, 'x')), std::string::npos) << "an id logged in full";
}

// A CLI killed mid-stream leaves nothing behind that keeps the next one from the server.
TEST(Reliability, AKilledCliDoesNotBlockTheNextOne)
{
    const Domain d;
    Server server(d);
    auto client = connect(d);
    for (int round = 0; round < 3; ++round) {
        auto r = long_request();
        r.request_id("watched-" + std::to_string(round));
        Process watcher =
            cli(d, {"watch", r.request_id(), "--quiet"}, "killed-" + std::to_string(round) + ".log");
        ASSERT_TRUE(watcher.wait_for_output("watching", 30s)) << watcher.output();
        Stream s;
        auto done = client->synthesize(r, s.handlers());
        s.wait_for(40);
        watcher.kill(SIGKILL);
        watcher.wait(10s);
        Process next = cli(d, {"--timeout", "20", "status"}, "after-kill-" + std::to_string(round) + ".log");
        EXPECT_EQ(next.wait(40s), 0) << next.output();
        client->cancel(r.request_id()).wait_for(30s);
        final_status(done, 60s);
    }
}

} // namespace
