// inhabit-view: writes the viewer page (and the .glb) of a motion in a scene.
//   inhabit-view --scene data/scenes/living_room.json --motion walk.bvh -o walk.html
//   inhabit-view --scene data/scenes/living_room.json --walk 3,0.4:5.5,4.5 -o walk.html
// A motion is a BVH of the canonical body (what inhabit-demo, inhabit-eval and `inhabit watch
// --bvh` write); --walk synthesizes one with the locomotion models first.
#include <inhabit/client/client.hpp>
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/path.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/motion/bvh.hpp>
#include <inhabit/motion/gltf.hpp>
#include <inhabit/motion/locomotion.hpp>
#include <inhabit/motion/topdown.hpp>
#include <inhabit/viewer/viewer.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <fstream>
#include <httplib.h>
#include <mutex>
#include <thread>

namespace fs = std::filesystem;
namespace ig = inhabit::geometry;
namespace im = inhabit::motion;

namespace {

Eigen::Vector2d point(const std::string& s)
{
    const auto c = s.find(',');
    if (c == std::string::npos) {
        throw std::invalid_argument("'" + s + "' is not x,y");
    }
    return {std::stod(s.substr(0, c)), std::stod(s.substr(c + 1))};
}

// Frames of one request, as the page polls for them.
struct LiveStream {
    std::mutex m;
    std::vector<std::string> frames; // live_frame_json, by frame index
    std::string status = "waiting for the request";
    bool done = false;
    std::uint64_t generation = 0; // bumped when the stream starts over (a replay)
};

int serve_live(const std::string& page, const std::string& request_id, int domain, bool ros2,
               const std::string& bind, int port)
{
    namespace msg = inhabit::msg;
    LiveStream live;
    inhabit::client::Client client({domain, ros2, "inhabit-view"});
    if (!client.wait_for_server(std::chrono::seconds(10))) {
        fmt::print("no server on DDS domain {} yet; waiting for it and for request {}\n", domain, request_id);
    }
    bool asked_replay = false;
    inhabit::client::Handlers h;
    h.on_frame = [&](const msg::MotionFrame& f) {
        const std::lock_guard lock(live.m);
        if (f.frame_index() < live.frames.size()) {
            if (f.frame_index() == 0) { // a replay from the start
                live.frames.clear();
                ++live.generation;
            } else {
                return;
            }
        }
        if (f.frame_index() > live.frames.size()) { // joined late: ask for the whole stream again
            if (!asked_replay) {
                asked_replay = true;
                live.status = "joined late; asking for a replay";
                std::thread([&client, request_id] { client.replay(request_id); }).detach();
            }
            return;
        }
        std::vector<double> q;
        for (const auto& r : f.joint_rotations()) {
            q.insert(q.end(), {r.w(), r.x(), r.y(), r.z()});
        }
        live.frames.push_back(inhabit::viewer::live_frame_json(
            f.frame_index(), {f.root_position().x(), f.root_position().y(), f.root_position().z()}, q));
    };
    h.on_status = [&](const msg::Status& s) {
        const std::lock_guard lock(live.m);
        live.status = inhabit::client::to_string(s.state());
        if (s.state() == msg::RUNNING) {
            live.status += fmt::format(" {:.0f} %", 100 * s.progress());
        }
        if (!s.message().empty()) {
            live.status += ": " + s.message();
        }
        live.done = s.state() == msg::DONE || s.state() == msg::FAILED || s.state() == msg::CANCELLED;
    };
    const inhabit::client::Watch watch = client.watch(request_id, h);
    if (const auto s = client.last_status(request_id); s && s->state() == msg::DONE) {
        client.replay(request_id); // finished before we came: play it from the start
    }

    httplib::Server server;
    server.Get("/",
               [&](const httplib::Request&, httplib::Response& res) { res.set_content(page, "text/html"); });
    std::uint64_t seen_generation = 0;
    server.Get("/frames", [&](const httplib::Request& req, httplib::Response& res) {
        std::size_t from = 0;
        try {
            from = req.has_param("from") ? std::stoul(req.get_param_value("from")) : 0;
        } catch (const std::exception&) {
            res.status = 400;
            return;
        }
        const std::lock_guard lock(live.m);
        const bool reset = seen_generation != live.generation;
        seen_generation = live.generation;
        if (reset) {
            from = 0;
        }
        std::string body = "{\"frames\":[";
        for (std::size_t i = from; i < live.frames.size() && i < from + 2000; ++i) {
            body += (i == from ? "" : ",") + live.frames[i];
        }
        body += fmt::format("],\"status\":{},\"done\":{},\"reset\":{}}}", nlohmann::json(live.status).dump(),
                            live.done && from + 2000 >= live.frames.size() ? "true" : "false",
                            reset ? "true" : "false");
        res.set_content(body, "application/json");
    });
    const int bound =
        port == 0 ? server.bind_to_any_port(bind) : (server.bind_to_port(bind, port) ? port : -1);
    if (bound <= 0) {
        throw std::runtime_error(fmt::format("cannot listen on {}:{}", bind, port));
    }
    fmt::print("serving http://{}:{}/ (following request {} on DDS domain {}; Ctrl-C to stop)\n", bind, bound,
               request_id, domain);
    std::fflush(stdout);
    // SIGINT / SIGTERM stop the server from a thread of our own.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    std::thread stopper([&] {
        int sig = 0;
        sigwait(&signals, &sig);
        server.stop();
    });
    stopper.detach();
    server.listen_after_bind();
    return 0;
}

// The JSON Lines an `inhabit watch --jsonl` or `inhabit synth --jsonl` wrote: skeleton, frames, status.
im::Motion read_jsonl(const fs::path& file)
{
    std::ifstream in(file);
    if (!in) {
        throw std::runtime_error("cannot read " + file.string());
    }
    im::Motion m;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.empty()) {
            continue;
        }
        const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_discarded()) {
            throw std::runtime_error(fmt::format("{}:{}: not JSON", file.string(), n));
        }
        if (j.contains("skeleton")) {
            m.fps = j["skeleton"].value("fps", 40.0);
        } else if (j.contains("frame")) {
            const auto& f = j["frame"];
            const auto r = f.at("root_position").get<std::vector<double>>();
            const auto q = f.at("joint_rotations_wxyz").get<std::vector<std::vector<double>>>();
            if (r.size() != 3 || q.size() != static_cast<std::size_t>(im::kNumJoints)) {
                throw std::runtime_error(
                    fmt::format("{}:{}: a frame needs a root and 22 rotations", file.string(), n));
            }
            im::Pose p;
            p.root = Eigen::Vector3d(r[0], r[1], r[2]);
            for (int k = 0; k < im::kNumJoints; ++k) {
                const auto& w = q[static_cast<std::size_t>(k)];
                p.local[static_cast<std::size_t>(k)] =
                    Eigen::Quaterniond(w.at(0), w.at(1), w.at(2), w.at(3)).normalized();
            }
            m.frames.push_back(p);
        }
    }
    if (m.frames.empty()) {
        throw std::runtime_error(file.string() + " has no frames");
    }
    return m;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"inhabit-view: a self-contained HTML viewer (and .glb) of a motion in a scene"};
    std::string scene_file, motion_file, walk, out = "inhabit-view.html", glb, svg, title;
    std::string models = INHABIT_SOURCE_MODELS_DIR;
    std::uint64_t seed = 1;
    app.add_option("--scene", scene_file, "scene manifest (.json) or room file")->required();
    app.add_option("--motion", motion_file,
                   "BVH of the canonical body, or the .jsonl an inhabit client wrote");
    app.add_option("--walk", walk, "synthesize a walk START:GOAL (x,y:x,y) instead");
    app.add_option("--models", models, "folder with the locomotion models (for --walk)")
        ->capture_default_str();
    app.add_option("--seed", seed, "random seed of --walk")->capture_default_str();
    app.add_option("-o,--out", out, "the HTML page")->capture_default_str();
    app.add_option("--glb", glb, "also write the motion with the scene as .glb");
    std::string png;
    app.add_option("--svg", svg, "also write the top-down plot");
    app.add_option("--png", png, "… and rasterise it to PNG (needs --svg and rsvg-convert)");
    app.add_option("--title", title, "page title");
    std::string live;
    int domain = 0, port = 8765;
    bool ros2 = false;
    std::string bind = "127.0.0.1";
    app.add_option("--live", live,
                   "follow this request on the DDS domain and serve the viewer (the live bridge)");
    app.add_option("--domain", domain, "DDS domain of the server (--live)")->capture_default_str();
    app.add_flag("--ros2", ros2, "the server uses ROS 2 naming (--live)");
    app.add_option("--port", port, "HTTP port of the bridge (0: any free one)")->capture_default_str();
    app.add_option("--bind", bind, "address the bridge listens on")->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    try {
        if ((motion_file.empty() ? 0 : 1) + (walk.empty() ? 0 : 1) + (live.empty() ? 0 : 1) != 1) {
            throw std::invalid_argument(
                "give one of --motion FILE.bvh, --walk START:GOAL, --live REQUEST_ID");
        }
        for (const auto& f : {out, glb, svg, png}) { // outputs may go to folders that do not exist yet
            if (!f.empty() && fs::path(f).has_parent_path()) {
                fs::create_directories(fs::path(f).parent_path());
            }
        }
        const fs::path sf(scene_file);
        const ig::Scene scene =
            sf.extension() == ".json" ? ig::load_manifest(sf, sf.parent_path()) : ig::load_scene_file(sf);
        const ig::SceneNavmeshes nav = ig::build_scene_navmeshes(scene, 0.2, 0.05);
        const im::BodyModel body;
        im::Motion motion;
        std::vector<Eigen::Vector2d> path;
        std::vector<Eigen::Vector3d> waypoints;
        if (!walk.empty()) {
            const auto colon = walk.find(':');
            if (colon == std::string::npos) {
                throw std::invalid_argument("--walk START:GOAL, e.g. 3,0.4:5.5,4.5");
            }
            const Eigen::Vector2d start = point(walk.substr(0, colon)), goal = point(walk.substr(colon + 1));
            const im::Locomotion loco = im::Locomotion::load(fs::path(models) / "primitives_locomotion.pt",
                                                             fs::path(models) / "policy_locomotion.pt");
            const Eigen::Vector2d dir = goal - start;
            const im::Pose first = im::standing_pose(loco.primitives().body().skeleton(), start.x(),
                                                     start.y(), std::atan2(-dir.x(), dir.y()));
            const im::WalkResult w = loco.walk(nav, {first}, goal, im::SearchOptions{}, seed);
            if (w.motion.frames.empty()) {
                throw std::runtime_error("no walk: " + w.message);
            }
            motion = w.motion;
            waypoints = w.waypoints;
            for (const auto& p : w.waypoints) {
                path.emplace_back(p.head<2>());
            }
            fmt::print("walk: {} ({} frames, {:.2f} m from the goal)\n",
                       w.reached ? "reached the goal" : w.message, motion.frames.size(), w.final_distance);
        } else if (!live.empty()) {
            // The body's first pose until frames arrive; signals go to the bridge's own thread.
            sigset_t signals;
            sigemptyset(&signals);
            sigaddset(&signals, SIGINT);
            sigaddset(&signals, SIGTERM);
            pthread_sigmask(SIG_BLOCK, &signals, nullptr);
            motion.frames.push_back(im::standing_pose(body.skeleton(), 0, 0, 0));
            inhabit::viewer::ViewerPage page{title.empty() ? scene.name + " (live)" : title,
                                             &scene,
                                             &nav,
                                             {},
                                             {},
                                             {},
                                             &body,
                                             &motion,
                                             "/frames"};
            return serve_live(inhabit::viewer::viewer_html(page), live, domain, ros2, bind, port);
        } else {
            motion = fs::path(motion_file).extension() == ".jsonl"
                         ? read_jsonl(motion_file)
                         : im::bvh_to_motion(im::read_bvh(motion_file));
        }
        inhabit::viewer::write_viewer(
            out, {title.empty() ? scene.name : title, &scene, &nav, path, waypoints, {}, &body, &motion, {}});
        fmt::print("wrote {} ({} frames, {:.1f} s)\n", out, motion.frames.size(), motion.duration());
        if (!glb.empty()) {
            im::write_motion_glb(glb, body, motion, {&scene, "inhabit"});
            fmt::print("wrote {}\n", glb);
        }
        if (!svg.empty()) {
            im::write_topdown_svg(svg, {&scene, &nav, waypoints, &motion, &body.skeleton(), {}, title});
            fmt::print("wrote {}\n", svg);
            if (!png.empty()) {
                const std::string why = im::svg_to_png(svg, png, 1.0);
                if (!why.empty()) {
                    throw std::runtime_error(why);
                }
                fmt::print("wrote {}\n", png);
            }
        }
        return 0;
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit-view: {}\n", e.what());
        return 1;
    }
}
