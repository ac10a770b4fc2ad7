// The service's numbers (issue targets: p99 ≤ 1 ms on this host, no loss, first frame ≤ 50 ms):
//  1. transport: frames/s and publish → receive latency (p50 / p99) for 1, 8 and 32 characters
//     streamed at 40 fps to 1 and 4 subscribers, through the real writers and readers (intra-process
//     delivery off: every sample goes through the transport), with the ratio to the 1 × 1 baseline;
//  2. first-frame latency of a request through the whole service (client → inhabitd's DDS side →
//     queue → worker → synthesizer → DDS → client) on a cached scene, against the synthesizer
//     alone producing its first frame in the same run;
//  3. resident memory with 4 scenes loaded, against the server before any scene.
// Prints markdown tables.
//   build/release/bin/inhabit-bench-service [--seconds 3] [--domain 77]
// Inhabit's participants use UDP only by default; FASTRTPS_DEFAULT_PROFILES_FILE=docker/fastdds-shm.xml
// measures shared memory + UDP instead.
#include <inhabit/client/client.hpp>
#include <inhabit/geometry/procedural.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/idl/dds.hpp>
#include <inhabit/motion/primitives.hpp>
#include <inhabit/server/dds_server.hpp>
#include <inhabit/server/service.hpp>

#include <CLI/CLI.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
namespace msg = inhabit::msg;
namespace is = inhabit::server;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

double since_epoch(Clock::time_point t)
{
    return std::chrono::duration<double>(t.time_since_epoch()).count();
}

double percentile(std::vector<double> v, double p)
{
    if (v.empty()) {
        return 0;
    }
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

double rss_mib()
{
    std::ifstream in("/proc/self/statm");
    long pages = 0, resident = 0;
    in >> pages >> resident;
    return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

struct TransportResult {
    double frames_per_s = 0, p50_ms = 0, p99_ms = 0, max_ms = 0;
    long expected = 0, received = 0;
};

// A stream shaped like the server's (22 joint rotations, no markers); the bench carries the send
// time in `time` to measure latency on one clock.
TransportResult transport(int domain, int characters, int subscribers, double seconds)
{
    inhabit::dds::Participant pub(domain, "bench publisher");
    auto writer = pub.writer<msg::MotionFrame>();
    std::mutex m;
    std::vector<double> latencies;
    std::atomic<long> received{0};
    std::vector<std::unique_ptr<inhabit::dds::Participant>> subs;
    std::vector<inhabit::dds::Reader<msg::MotionFrame>> readers;
    for (int s = 0; s < subscribers; ++s) {
        subs.push_back(std::make_unique<inhabit::dds::Participant>(domain, "bench subscriber"));
        readers.push_back(subs.back()->reader<msg::MotionFrame>([&](const msg::MotionFrame& f, const auto&) {
            const double l = since_epoch(Clock::now()) - f.time();
            const std::lock_guard lock(m);
            latencies.push_back(l);
            ++received;
        }));
    }
    const auto deadline = Clock::now() + 10s;
    while (writer.matched() < subscribers && Clock::now() < deadline) {
        std::this_thread::sleep_for(5ms);
    }
    std::this_thread::sleep_for(200ms);
    msg::MotionFrame f;
    f.api_version(msg::CURRENT_API);
    f.joint_rotations(std::vector<msg::Quat>(22));
    std::vector<std::string> ids;
    for (int c = 0; c < characters; ++c) {
        ids.push_back(fmt::format("bench-request-{}", c));
    }
    const int ticks = static_cast<int>(seconds * 40);
    const auto start = Clock::now();
    for (int t = 0; t < ticks; ++t) {
        std::this_thread::sleep_until(start + std::chrono::microseconds(25'000L * t));
        for (int c = 0; c < characters; ++c) {
            f.request_id(ids[static_cast<std::size_t>(c)]);
            f.frame_index(static_cast<std::uint32_t>(t));
            f.time(since_epoch(Clock::now()));
            writer.write(f);
        }
    }
    const double elapsed = ticks / 40.0; // the stream's own duration: the rate it was published at
    writer.flush(5000ms);
    std::this_thread::sleep_for(200ms);
    TransportResult r;
    r.expected = static_cast<long>(ticks) * characters * subscribers;
    r.received = received;
    const std::lock_guard lock(m);
    r.frames_per_s = static_cast<double>(r.received) / elapsed;
    r.p50_ms = percentile(latencies, 0.5) * 1e3;
    r.p99_ms = percentile(latencies, 0.99) * 1e3;
    r.max_ms = latencies.empty() ? 0 : *std::max_element(latencies.begin(), latencies.end()) * 1e3;
    return r;
}

class FirstFrame : public is::FrameOutput {
public:
    void skeleton(const msg::SkeletonDescription&) override {}
    void frame(const msg::MotionFrame& f) override
    {
        if (f.frame_index() < 2) {
            at[f.frame_index()] = Clock::now();
        }
    }
    void progress(std::uint32_t, double, std::uint32_t) override {}
    Clock::time_point at[2];
};

msg::SynthesisRequest walk_request(double x, double y)
{
    msg::SynthesisRequest r;
    r.api_version(msg::CURRENT_API);
    r.scene_id("living_room.json");
    r.character().character_id("bench");
    r.character().height(1.75);
    r.character().start().x(3.0);
    r.character().start().y(0.4);
    msg::Task t;
    t.kind(msg::WALK_TO);
    t.point().x(x);
    t.point().y(y);
    r.tasks({t});
    return r;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app("Service benchmark: transport, first frame, memory");
    double seconds = 3;
    int domain = 77;
    int requests = 10;
    app.add_option("--seconds", seconds, "seconds of streaming per transport configuration")
        ->capture_default_str();
    app.add_option("--domain", domain, "DDS domain id to use (nothing else should be on it)")
        ->capture_default_str();
    app.add_option("--requests", requests, "requests for the first-frame latency")->capture_default_str();
    CLI11_PARSE(app, argc, argv);

    // Same process, separate participants: without this Fast DDS hands samples over in memory.
    eprosima::fastrtps::LibrarySettingsAttributes lib;
    lib.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(lib);
    const char* profile = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    fmt::print("Transport: {}\n\n", profile != nullptr ? profile : "Inhabit's default (UDPv4 only)");

    fmt::print("| characters × 40 fps | subscribers | frames/s received | loss | p50 [ms] | p99 [ms] | max "
               "[ms] | p99 / baseline |\n");
    fmt::print("|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    double baseline = 0;
    for (const int subscribers : {1, 4}) {
        for (const int characters : {1, 8, 32}) {
            const TransportResult r = transport(domain, characters, subscribers, seconds);
            if (baseline == 0) {
                baseline = r.p99_ms;
            }
            fmt::print("| {} | {} | {:.0f} | {} | {:.3f} | {:.3f} | {:.3f} | {:.2f} |\n", characters,
                       subscribers, r.frames_per_s, r.expected - r.received, r.p50_ms, r.p99_ms, r.max_ms,
                       r.p99_ms / baseline);
            std::fflush(stdout);
        }
    }

    // 2 + 3: the whole service in this process (its own participants), a client beside it.
    const double rss_start = rss_mib();
    inhabit::motion::PrimitiveModel::set_threads(1);
    const fs::path root = fs::temp_directory_path() / fmt::format("inhabit-bench-service-{}", ::getpid());
    fs::create_directories(root);
    fs::copy_file(INHABIT_SOURCE_DIR "/data/scenes/living_room.json", root / "living_room.json",
                  fs::copy_options::overwrite_existing);
    for (int i = 0; i < 3; ++i) {
        inhabit::geometry::ProceduralRoomConfig rc;
        rc.walls = true;
        inhabit::geometry::export_scene(inhabit::geometry::generate_room(500 + i, rc),
                                        root / fmt::format("room_{}.glb", i));
    }
    is::SceneRegistry scenes(root);
    const is::Synthesizer synthesizer = is::Synthesizer::load(INHABIT_SOURCE_DIR "/models");
    is::DdsServer dds({domain, {}, "bench"});
    is::ServiceOptions so;
    so.workers = 1;
    is::Service service(scenes, synthesizer, dds, so);
    dds.listen(service);
    dds.publish_heartbeat(service);
    const double rss_server = rss_mib();
    service.preload({"living_room.json"});

    std::vector<double> alone[2], through[2];
    const auto cached = scenes.get("living_room.json");
    const std::atomic<bool> never{false};
    for (int i = 0; i < requests; ++i) {
        FirstFrame out;
        const auto t0 = Clock::now();
        (void)synthesizer.run(*cached.scene, walk_request(4.0 + 0.1 * i, 1.0), out, never);
        for (int k = 0; k < 2; ++k) {
            alone[k].push_back(std::chrono::duration<double>(out.at[k] - t0).count() * 1e3);
        }
    }
    {
        inhabit::client::Client client({domain, false, "bench-client"});
        if (!client.wait_for_server(20s)) {
            fmt::print(stderr, "the in-process server did not match the client\n");
            return 1;
        }
        for (int i = 0; i < requests; ++i) {
            std::promise<Clock::time_point> first[2];
            inhabit::client::Handlers h;
            h.on_frame = [&](const msg::MotionFrame& f) {
                if (f.frame_index() < 2) {
                    first[f.frame_index()].set_value(Clock::now());
                }
            };
            auto f0 = first[0].get_future();
            auto f1 = first[1].get_future();
            const auto t0 = Clock::now();
            auto done = client.synthesize(walk_request(4.0 + 0.1 * i, 1.0), h);
            through[0].push_back(std::chrono::duration<double>(f0.get() - t0).count() * 1e3);
            through[1].push_back(std::chrono::duration<double>(f1.get() - t0).count() * 1e3);
            done.wait();
        }
    }
    fmt::print("\nFirst frame after a request ({} requests, scene in memory, walk of ~1.5 m):\n\n", requests);
    auto max = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    fmt::print("| frame | synthesizer alone p50 / max [ms] | through the service p50 / max [ms] | service / "
               "alone (p50) |\n");
    fmt::print("|---|---:|---:|---:|\n");
    for (int k = 0; k < 2; ++k) {
        fmt::print("| {} | {:.1f} / {:.1f} | {:.1f} / {:.1f} | {:.2f} |\n",
                   k == 0 ? "0 (the start pose)" : "1 (the first one out of the search)",
                   percentile(alone[k], 0.5), max(alone[k]), percentile(through[k], 0.5), max(through[k]),
                   percentile(through[k], 0.5) / percentile(alone[k], 0.5));
    }

    service.preload({"room_0.glb", "room_1.glb", "room_2.glb"});
    const double rss_scenes = rss_mib();
    fmt::print("\nResident memory (MiB):\n\n| state | RSS | / server without scenes |\n|---|---:|---:|\n");
    fmt::print("| process start (transport runs done) | {:.0f} | {:.2f} |\n", rss_start,
               rss_start / rss_server);
    fmt::print("| server up: models, DDS, workers | {:.0f} | 1.00 |\n", rss_server);
    fmt::print("| 4 scenes loaded, navmeshes built, {} results kept | {:.0f} | {:.2f} |\n",
               service.counts().kept_results, rss_scenes, rss_scenes / rss_server);
    dds.stop_listening();
    service.shutdown();

    // 4: loading the 4 scenes with the disk cache cold (build navmeshes and SDFs, write them) and
    // warm (a restarted server reads them).
    const fs::path cache = root / "cache";
    is::RegistryOptions ro;
    ro.cache_dir = cache;
    double cold = 0, warm = 0;
    for (double* total : {&cold, &warm}) {
        is::SceneRegistry reg(root, ro);
        const auto t0 = Clock::now();
        for (const char* id : {"living_room.json", "room_0.glb", "room_1.glb", "room_2.glb"}) {
            if (!reg.get(id).ok()) {
                fmt::print(stderr, "could not load {}\n", id);
                return 1;
            }
        }
        *total = std::chrono::duration<double>(Clock::now() - t0).count();
    }
    fmt::print("\nLoading the 4 scenes (navmeshes + SDFs at {}³ of every interactable object):\n\n",
               ro.sdf_resolution);
    fmt::print(
        "| disk cache | seconds | / cold |\n|---|---:|---:|\n| cold (built and written) | {:.2f} | 1.00 |\n"
        "| warm (read back, as after a restart) | {:.2f} | {:.2f} |\n",
        cold, warm, warm / cold);
    fs::remove_all(root);
    return 0;
}
