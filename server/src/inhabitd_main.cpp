// inhabitd: the long-running synthesis server. Loads scenes from its scene root on request (once),
// queues synthesis requests, synthesizes several characters at once and streams their frames over
// DDS while they are searched. SIGTERM / SIGINT: stop taking requests, end the ones in flight with
// a status, wait for subscribers to acknowledge, exit 0.
#include <inhabit/geometry/navmesh_cache.hpp>
#include <inhabit/motion/primitives.hpp>
#include <inhabit/server/dds_server.hpp>
#include <inhabit/server/service.hpp>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <csignal>
#include <filesystem>
#include <thread>

namespace fs = std::filesystem;
namespace is = inhabit::server;

int main(int argc, char** argv)
{
    CLI::App app{"inhabitd — the Inhabit synthesis server (DDS)"};
    app.set_config("--config", "", "config file (TOML or INI: every long flag name as a key)");
    app.allow_config_extras(CLI::config_extras_mode::error); // a misspelt key is an error, not a default
    std::string scene_root = INHABIT_SOURCE_DATA_DIR "/scenes";
    std::string models = INHABIT_SOURCE_MODELS_DIR;
    std::vector<std::string> preload;
    int domain = 0;
    bool ros2 = false;
    std::string server_id;
    std::string log_level = "info";
    is::ServiceOptions so;
    int torch_threads = 0;
    std::string cache_dir = inhabit::geometry::default_cache_directory().string();
    bool no_cache = false;
    is::RegistryOptions ro;
    int exit_after = 0;
    app.add_option("--scene-root", scene_root, "directory requests name scenes in (nothing outside it)")
        ->capture_default_str();
    app.add_option("--models", models, "directory with the trained models")->capture_default_str();
    app.add_option("--preload", preload, "scenes to load at start (ids relative to the scene root)");
    app.add_option("--domain", domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 232));
    app.add_flag("--ros2", ros2, "ROS 2 naming: rt/ topic prefix, inhabit::msg::dds_::Type_ type names");
    app.add_option("--server-id", server_id, "name in heartbeats (default host:pid)");
    app.add_option("--workers", so.workers, "requests synthesized at once")
        ->capture_default_str()
        ->check(CLI::Range(1, 256));
    app.add_option("--queue", so.queue_capacity, "waiting requests before new ones are answered BUSY")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    app.add_option("--keep-results", so.keep_results, "finished requests kept for replay")
        ->capture_default_str();
    std::size_t keep_mb = so.keep_bytes >> 20;
    app.add_option("--keep-mb", keep_mb, "memory for the results kept for replay [MiB]")
        ->capture_default_str()
        ->check(CLI::Range(1, 1 << 20));
    app.add_option("--max-frames", so.limits.max_frames,
                   "frames one request may make (the default streams completely to a live subscriber)")
        ->capture_default_str()
        ->check(CLI::Range(100, 10'000'000));
    app.add_option("--max-primitives", so.limits.max_primitives,
                   "largest search budget a request may ask for")
        ->capture_default_str();
    app.add_option("--cache-dir", cache_dir, "where navmeshes and SDFs are kept across restarts")
        ->capture_default_str();
    app.add_flag("--no-cache", no_cache, "keep derived scene data in memory only");
    app.add_option("--sdf-resolution", ro.sdf_resolution,
                   "SDF samples along an object's longest axis (0: no SDFs)")
        ->capture_default_str()
        ->check(CLI::Range(0, 512));
    app.add_option("--torch-threads", torch_threads, "CPU threads per network call (0: cores / workers)")
        ->capture_default_str();
    app.add_option("--exit-after", exit_after, "exit after this many seconds (0: run until SIGTERM)")
        ->capture_default_str();
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    spdlog::set_level(spdlog::level::from_str(log_level));
    spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
    so.keep_bytes = keep_mb << 20;
    inhabit::dds::set_drop_reporter([](const std::string& line) { spdlog::warn("{}", line); });

    // Signals are taken by sigtimedwait below, never by a handler on a random thread: block them
    // before any thread starts so every thread inherits the mask.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGINT);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    try {
        const int cores = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
        inhabit::motion::PrimitiveModel::set_threads(torch_threads > 0 ? torch_threads
                                                                       : std::max(1, cores / so.workers));
        ro.cache_dir = no_cache ? std::filesystem::path() : std::filesystem::path(cache_dir);
        is::SceneRegistry scenes(scene_root, ro);
        const is::Synthesizer synthesizer = is::Synthesizer::load(models);
        for (const auto kind : {inhabit::msg::WALK_TO, inhabit::msg::SIT_ON, inhabit::msg::LIE_ON}) {
            if (const auto why = synthesizer.unavailable(kind)) {
                spdlog::warn("{} requests will be answered UNAVAILABLE: {}", inhabit::dds::task_name(kind),
                             *why);
            }
        }
        is::DdsServer dds({domain, {ros2}, server_id});
        is::Service service(scenes, synthesizer, dds, so);
        for (const auto& failure : service.preload(preload)) {
            spdlog::error("preload: {}", failure);
        }
        dds.listen(service);
        spdlog::info(
            "inhabitd {} serving scene root '{}' on DDS domain {}{} with {} workers, queue {}; scenes: {}",
            dds.server_id(), scenes.root().string(), domain, ros2 ? " (ROS 2 naming)" : "", so.workers,
            so.queue_capacity, scenes.available().size());
        const auto started = std::chrono::steady_clock::now();
        int received = 0;
        for (;;) {
            dds.publish_heartbeat(service);
            timespec one_second{1, 0};
            received = sigtimedwait(&signals, nullptr, &one_second);
            if (received == SIGTERM || received == SIGINT) {
                break;
            }
            if (exit_after > 0 &&
                std::chrono::steady_clock::now() - started > std::chrono::seconds(exit_after)) {
                break;
            }
        }
        spdlog::info("{}: shutting down", received > 0 ? strsignal(received) : "time is up");
        dds.stop_listening();
        service.shutdown();
        dds.publish_heartbeat(service);
        dds.flush(std::chrono::milliseconds(2000));
        const is::ServiceCounts c = service.counts();
        spdlog::info("done: {} requests completed, {} failed, {} cancelled, {} rejected; {} frames published",
                     c.done, c.failed, c.cancelled, c.rejected, dds.frames_published());
        return 0;
    } catch (const std::exception& e) {
        spdlog::critical("{}", e.what());
        return 1;
    }
}
