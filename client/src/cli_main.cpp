// inhabit: the command-line client of an Inhabit server.
//   inhabit scenes                         the server's scenes (available, in memory)
//   inhabit load living_room.json          load a scene; print its objects and navmeshes
//   inhabit synth --scene living_room.json --start 3,0.4 --task walk_to:chair --task wait:2 --bvh out.bvh
//   inhabit watch REQUEST_ID --jsonl out.jsonl [--replay]
//   inhabit status [REQUEST_ID]            server health, or a request's last status
//   inhabit cancel REQUEST_ID
#include <inhabit/client/client.hpp>
#include <inhabit/client/recording.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <unistd.h>

namespace ic = inhabit::client;
namespace msg = inhabit::msg;
using nlohmann::json;

namespace {

// Exit codes a script can act on.
constexpr int kExitFailed = 1;   // the request failed or was cancelled
constexpr int kExitNoServer = 3; // no server answered
constexpr int kExitBadInput = 2; // the command line or task file is wrong

struct Failure : std::runtime_error {
    int code;
    Failure(int c, const std::string& m) : std::runtime_error(m), code(c) {}
};

// A finite number and nothing else ("1abc", "nan", "inf" and "" are not numbers here).
std::optional<double> parse_number(const std::string& s)
{
    double v = 0;
    const char* end = s.data() + s.size();
    const auto [ptr, ec] = std::from_chars(s.data(), end, v);
    if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
        return std::nullopt;
    }
    return v;
}

msg::Vec2 parse_point(const std::string& s)
{
    const auto comma = s.find(',');
    if (comma != std::string::npos) {
        const auto x = parse_number(s.substr(0, comma));
        const auto y = parse_number(s.substr(comma + 1));
        if (x && y) {
            msg::Vec2 v;
            v.x(*x);
            v.y(*y);
            return v;
        }
    }
    throw Failure(kExitBadInput, fmt::format("'{}' is not a point: give x,y in metres (finite numbers)", s));
}

// Object ids have no commas; anything with one is meant as a point and must parse as one.
bool looks_like_point(const std::string& s)
{
    return s.find(',') != std::string::npos;
}

// A command-line number that must be finite and within [lo, hi] (CLI::Range lets NaN through).
CLI::Validator finite_in(double lo, double hi)
{
    return CLI::Validator(
        [lo, hi](std::string& in) -> std::string {
            const auto v = parse_number(in);
            if (!v || *v < lo || *v > hi) {
                return fmt::format("'{}' is not a number in {} … {}", in, lo, hi);
            }
            return {};
        },
        fmt::format("NUMBER in {} … {}", lo, hi));
}

// walk_to:X,Y | walk_to:OBJECT | sit_on:OBJECT | lie_on:OBJECT | stand_up | wait:SECONDS
msg::Task parse_task(const std::string& spec)
{
    const auto colon = spec.find(':');
    const std::string kind = spec.substr(0, colon);
    const std::string arg = colon == std::string::npos ? "" : spec.substr(colon + 1);
    msg::Task t;
    auto need = [&](const char* what) {
        if (arg.empty()) {
            throw Failure(kExitBadInput, fmt::format("task '{}': give {} after a colon", spec, what));
        }
    };
    if (kind == "walk_to") {
        t.kind(msg::WALK_TO);
        need("x,y or an object id");
        if (looks_like_point(arg)) {
            t.point(parse_point(arg));
        } else {
            t.object_id(arg);
        }
    } else if (kind == "sit_on" || kind == "lie_on") {
        t.kind(kind == "sit_on" ? msg::SIT_ON : msg::LIE_ON);
        need("an object id");
        t.object_id(arg);
    } else if (kind == "stand_up") {
        t.kind(msg::STAND_UP);
    } else if (kind == "wait") {
        t.kind(msg::WAIT);
        need("seconds");
        const auto seconds = parse_number(arg);
        if (!seconds || *seconds <= 0) {
            throw Failure(kExitBadInput,
                          fmt::format("task '{}': '{}' is not a number of seconds above 0", spec, arg));
        }
        t.seconds(*seconds);
    } else {
        throw Failure(kExitBadInput,
                      fmt::format("unknown task '{}': use walk_to:X,Y, walk_to:OBJECT, sit_on:OBJECT, "
                                  "lie_on:OBJECT, stand_up or wait:SECONDS",
                                  spec));
    }
    return t;
}

// The task file: {"scene": ..., "character": {"id", "height", "build", "start": [x, y], "heading_deg"},
// "tasks": ["stand_up", {"walk_to": [x, y]}, {"walk_to": "chair"}, {"wait": 2}, ...], "seed": 1}
void read_task_file(const std::string& file, msg::SynthesisRequest& r, double& heading_deg)
{
    std::ifstream in(file);
    if (!in) {
        throw Failure(kExitBadInput, "cannot read task file " + file);
    }
    json j;
    try {
        j = json::parse(in);
        if (j.contains("scene")) {
            r.scene_id(j.at("scene").get<std::string>());
        }
        if (j.contains("seed")) {
            r.seed(j.at("seed").get<std::uint64_t>());
        }
        if (j.contains("markers")) {
            r.include_markers(j.at("markers").get<bool>());
        }
        if (j.contains("character")) {
            const json& c = j.at("character");
            if (c.contains("id")) {
                r.character().character_id(c.at("id").get<std::string>());
            }
            if (c.contains("height")) {
                r.character().height(c.at("height").get<double>());
            }
            if (c.contains("build")) {
                r.character().build(c.at("build").get<double>());
            }
            if (c.contains("start")) {
                const auto p = c.at("start").get<std::vector<double>>();
                if (p.size() != 2) {
                    throw Failure(kExitBadInput, file + ": character.start must be [x, y]");
                }
                r.character().start().x(p[0]);
                r.character().start().y(p[1]);
            }
            if (c.contains("heading_deg")) {
                heading_deg = c.at("heading_deg").get<double>();
            }
        }
        for (const json& t : j.value("tasks", json::array())) {
            if (t.is_string()) {
                r.tasks().push_back(parse_task(t.get<std::string>()));
                continue;
            }
            if (!t.is_object() || t.size() != 1) {
                throw Failure(kExitBadInput, file + ": each task is a string or an object with one key");
            }
            const auto& [kind, arg] = *t.items().begin();
            if (arg.is_array()) {
                const auto p = arg.get<std::vector<double>>();
                if (p.size() != 2) {
                    throw Failure(kExitBadInput, file + ": a point is [x, y]");
                }
                r.tasks().push_back(parse_task(fmt::format("{}:{},{}", kind, p[0], p[1])));
            } else if (arg.is_number()) {
                r.tasks().push_back(parse_task(fmt::format("{}:{}", kind, arg.get<double>())));
            } else if (arg.is_string()) {
                r.tasks().push_back(parse_task(kind + ":" + arg.get<std::string>()));
            } else {
                r.tasks().push_back(parse_task(kind));
            }
        }
    } catch (const json::exception& e) {
        throw Failure(kExitBadInput, fmt::format("{}: {}", file, e.what()));
    }
}

// A one-line progress bar on a terminal; a line every 10 % otherwise (logs, CI).
class Progress {
public:
    explicit Progress(std::string label) : label_(std::move(label)), tty_(::isatty(STDERR_FILENO) != 0) {}
    void update(double p, std::uint32_t frames, std::uint32_t task)
    {
        const std::lock_guard lock(mutex_);
        p = std::clamp(p, 0.0, 1.0);
        if (tty_) {
            const int width = 30, filled = static_cast<int>(std::lround(p * width));
            std::fprintf(stderr, "\r%s [%s%s] %3.0f%%  task %u  %u frames", label_.c_str(),
                         std::string(static_cast<std::size_t>(filled), '#').c_str(),
                         std::string(static_cast<std::size_t>(width - filled), '.').c_str(), p * 100, task,
                         frames);
        } else if (p >= next_) {
            std::fprintf(stderr, "%s %3.0f%%  task %u  %u frames\n", label_.c_str(), p * 100, task, frames);
            next_ = std::floor(p * 10 + 1) / 10;
        }
        std::fflush(stderr);
    }
    void done()
    {
        if (tty_) {
            std::fprintf(stderr, "\n");
        }
    }

private:
    std::string label_;
    bool tty_;
    double next_ = 0;
    std::mutex mutex_;
};

void print_status(const msg::Status& s)
{
    fmt::print("{}: {}", s.request_id(), ic::to_string(s.state()));
    if (s.state() == msg::RUNNING) {
        fmt::print(" {:.0f} % (task {}, {} frames)", s.progress() * 100, s.task_index(), s.frames());
    }
    if (s.error() != msg::NONE) {
        fmt::print(" [{}]", ic::to_string(s.error()));
    }
    if (!s.message().empty()) {
        fmt::print(" — {}", s.message());
    }
    if (s.error() == msg::UNREACHABLE && (s.closest_reachable().x() != 0 || s.closest_reachable().y() != 0)) {
        fmt::print(" (closest reachable point: {:.2f},{:.2f})", s.closest_reachable().x(),
                   s.closest_reachable().y());
    }
    fmt::print("\n");
}

// Follows one request's stream into files until its final status; returns that status.
msg::Status follow(ic::Client& client, const std::string& id, const std::string& bvh,
                   const std::string& jsonl,
                   const std::function<std::future<msg::Status>(ic::Handlers)>& start, bool quiet)
{
    ic::StreamFiles files(bvh, jsonl);
    Progress bar(id);
    std::mutex m;
    std::string stream_error;
    double fps = 40.0;
    ic::Handlers h;
    h.on_skeleton = [&](const msg::SkeletonDescription& s) {
        const std::lock_guard lock(m);
        fps = s.fps();
        files.skeleton(s);
    };
    h.on_frame = [&](const msg::MotionFrame& f) {
        const std::lock_guard lock(m);
        if (!stream_error.empty()) {
            return;
        }
        try {
            files.frame(f);
        } catch (const ic::ClientError& e) {
            stream_error = e.what();
        }
    };
    h.on_status = [&](const msg::Status& s) {
        if (!quiet && s.state() == msg::RUNNING) {
            bar.update(s.progress(), s.frames(), s.task_index());
        }
    };
    (void)client;
    msg::Status final_status = start(std::move(h)).get();
    if (!quiet) {
        if (final_status.state() == msg::DONE) {
            bar.update(1.0, final_status.frames(), final_status.task_index());
        }
        bar.done();
    }
    const std::lock_guard lock(m);
    files.finish(final_status);
    print_status(final_status);
    if (!stream_error.empty()) {
        throw Failure(kExitFailed, "the stream was incomplete: " + stream_error);
    }
    if (final_status.state() == msg::DONE && files.frames() != final_status.frames()) {
        throw Failure(kExitFailed,
                      fmt::format("received {} of {} frames", files.frames(), final_status.frames()));
    }
    if (final_status.state() == msg::DONE) {
        fmt::print("{} frames ({:.2f} s of motion){}{}\n", files.frames(),
                   files.frames() > 0 ? (files.frames() - 1) / fps : 0.0, bvh.empty() ? "" : " → " + bvh,
                   jsonl.empty() ? "" : " → " + jsonl);
    }
    return final_status;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"inhabit — client of an Inhabit synthesis server"};
    app.require_subcommand(1);
    ic::ClientOptions co;
    double timeout_s = 10;
    app.add_option("--domain", co.domain, "DDS domain id")->capture_default_str();
    app.add_flag("--ros2", co.ros2, "the server uses ROS 2 naming (--ros2)");
    app.add_option("--client-id", co.client_id, "name sent with requests (default host:pid)");
    app.add_option("--timeout", timeout_s, "seconds to wait for a server to answer")
        ->capture_default_str()
        ->check(finite_in(0.1, 86400));
    double server_timeout_s = 6;
    app.add_option("--server-timeout", server_timeout_s,
                   "seconds without a heartbeat after which a request's server counts as lost")
        ->capture_default_str()
        ->check(finite_in(1, 86400));

    auto* scenes = app.add_subcommand("scenes", "list the server's scenes");

    auto* load = app.add_subcommand("load", "load a scene and print its objects");
    std::string load_scene;
    bool load_json = false;
    load->add_option("scene", load_scene, "scene id (relative to the server's scene root)")->required();
    load->add_flag("--json", load_json, "print the scene info as JSON");

    auto* synth = app.add_subcommand("synth", "synthesize a character's tasks and follow the stream");
    msg::SynthesisRequest req;
    req.character().height(1.75);
    req.character().character_id("character");
    std::string scene_id, start = "", task_file, bvh, jsonl, request_id;
    std::vector<std::string> tasks;
    double heading_deg = 0;
    std::optional<double> height, build;
    std::uint64_t seed = 0;
    bool markers = false, detach = false, quiet = false;
    std::vector<std::uint32_t> budget;
    synth->add_option("--tasks", task_file, "JSON task file (scene, character, tasks; flags override it)");
    synth->add_option("--scene", scene_id, "scene id");
    synth->add_option("--start", start, "start x,y on the floor [m]");
    synth->add_option("--heading", heading_deg, "start heading [degrees], 0 = facing +y, counter-clockwise")
        ->check(finite_in(-3600, 3600));
    synth->add_option("--height", height, "body height [m], 1.40 … 2.10 (default 1.75)")
        ->check(finite_in(1.4, 2.1));
    synth->add_option("--build", build, "body build, −1 slim … +1 heavy (default 0)")
        ->check(finite_in(-1, 1));
    synth->add_option("--character", req.character().character_id(), "character id")->capture_default_str();
    synth->add_option("--task", tasks,
                      "a task, in order: walk_to:X,Y  walk_to:OBJECT  sit_on:OBJECT  lie_on:OBJECT  stand_up "
                      " wait:SECONDS");
    synth->add_option("--seed", seed, "random seed (same seed, same motion)");
    synth
        ->add_option("--budget", budget,
                     "search budget: root samples, children, keep, max primitives (0: default)")
        ->expected(4)
        ->delimiter(',');
    synth->add_flag("--markers", markers, "frames carry the 67 markers");
    synth->add_option("--id", request_id, "request id (default: made up)");
    synth->add_option("--bvh", bvh, "write the frames to this BVH file as they arrive");
    synth->add_option("--jsonl", jsonl, "write skeleton, frames and status to this JSON Lines file");
    synth->add_flag("--detach", detach,
                    "print the request id and a cancel key and exit; the request keeps running without this "
                    "client");
    synth->add_flag("--quiet", quiet, "no progress bar");

    auto* watch = app.add_subcommand("watch", "follow a request's stream into files");
    std::string watch_id;
    bool replay = false;
    watch->add_option("request", watch_id, "request id")->required();
    watch->add_option("--bvh", bvh, "BVH file");
    watch->add_option("--jsonl", jsonl, "JSON Lines file");
    watch->add_flag("--replay", replay, "ask the server to publish a finished request again from frame 0");
    watch->add_flag("--quiet", quiet, "no progress bar");

    auto* status = app.add_subcommand("status", "the server's health, or a request's last status");
    std::string status_id;
    status->add_option("request", status_id, "request id");

    auto* cancel = app.add_subcommand("cancel", "cancel a queued or running request of yours");
    std::string cancel_id, cancel_key;
    cancel->add_option("request", cancel_id, "request id")->required();
    cancel->add_option("--key", cancel_key, "the cancel key `synth --detach` printed");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e); // prints the help, or the error
        return code == 0 ? 0 : kExitBadInput;
    }
    try {
        // The request is built, and bad input refused, before joining the domain.
        if (*synth) {
            if (!task_file.empty()) {
                read_task_file(task_file, req, heading_deg);
            }
            if (!scene_id.empty()) {
                req.scene_id(scene_id);
            }
            if (!start.empty()) {
                req.character().start(parse_point(start));
            }
            if (height) {
                req.character().height(*height);
            }
            if (build) {
                req.character().build(*build);
            }
            for (const auto& t : tasks) {
                req.tasks().push_back(parse_task(t));
            }
            if (seed != 0) {
                req.seed(seed);
            }
            if (markers) {
                req.include_markers(true);
            }
            if (budget.size() == 4) {
                req.budget().root_samples(budget[0]);
                req.budget().children(budget[1]);
                req.budget().keep(budget[2]);
                req.budget().max_primitives(budget[3]);
            }
            req.character().heading(heading_deg * std::numbers::pi / 180.0);
            if (req.scene_id().empty() || req.tasks().empty()) {
                throw Failure(kExitBadInput, "give a --scene and at least one --task (or a --tasks file)");
            }
        }
        const auto timeout = std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
        co.ack_timeout = std::max(co.ack_timeout, timeout);
        co.server_timeout = std::chrono::milliseconds(static_cast<long>(server_timeout_s * 1000));
        ic::Client client(co);
        if (!client.wait_for_server(timeout)) {
            throw Failure(
                kExitNoServer,
                fmt::format(
                    "no Inhabit server answered on DDS domain {} within {:.0f} s (is inhabitd running "
                    "with the same --domain{}?)",
                    co.domain, timeout_s, co.ros2 ? " and --ros2" : ""));
        }
        const msg::Heartbeat hb = *client.heartbeat();
        if (hb.api_version() != msg::CURRENT_API) {
            throw Failure(kExitBadInput, fmt::format("the server speaks api_version {}, this client {}",
                                                     hb.api_version(), msg::CURRENT_API));
        }
        if (*scenes) {
            fmt::print("server {} (up {:.0f} s): {} scenes available, {} in memory\n", hb.server_id(),
                       hb.uptime_s(), hb.scenes_available().size(), hb.scenes_in_memory().size());
            for (const auto& s : hb.scenes_available()) {
                const bool in = std::find(hb.scenes_in_memory().begin(), hb.scenes_in_memory().end(), s) !=
                                hb.scenes_in_memory().end();
                fmt::print("  {}{}\n", s, in ? "  (in memory)" : "");
            }
        } else if (*load) {
            auto f = client.load_scene(load_scene);
            if (f.wait_for(std::chrono::seconds(300)) != std::future_status::ready) {
                throw Failure(kExitFailed, "the server did not answer the scene load within 300 s");
            }
            const msg::SceneInfo info = f.get();
            if (!info.ok()) {
                throw Failure(kExitFailed, fmt::format("scene '{}': {}", load_scene, info.error()));
            }
            if (load_json) {
                json objects = json::array();
                for (const auto& o : info.objects()) {
                    objects.push_back(
                        {{"id", o.id()},
                         {"category", o.category()},
                         {"interactable", o.interactable()},
                         {"affordances", o.affordances()},
                         {"bounds_min", {o.bounds_min().x(), o.bounds_min().y(), o.bounds_min().z()}},
                         {"bounds_max", {o.bounds_max().x(), o.bounds_max().y(), o.bounds_max().z()}}});
                }
                fmt::print("{}\n", json{{"scene_id", info.scene_id()},
                                        {"objects", objects},
                                        {"loose_area", info.loose().area()},
                                        {"tight_area", info.tight().area()},
                                        {"load_seconds", info.load_seconds()},
                                        {"from_cache", info.from_cache()}}
                                       .dump(2));
            } else {
                fmt::print("scene {}: {} objects; {} ({:.2f} s)\n", info.scene_id(), info.objects().size(),
                           info.from_cache() ? "was in memory" : "loaded", info.load_seconds());
                for (const auto& o : info.objects()) {
                    std::string aff;
                    for (const auto& a : o.affordances()) {
                        aff += (aff.empty() ? "" : ",") + a;
                    }
                    fmt::print("  {:<16} {:<8} x {:.2f}…{:.2f}  y {:.2f}…{:.2f}  {}\n", o.id(), o.category(),
                               o.bounds_min().x(), o.bounds_max().x(), o.bounds_min().y(), o.bounds_max().y(),
                               aff.empty() ? "" : "can: " + aff);
                }
                for (const auto& [name, n] : {std::pair{"loose", &info.loose()}, {"tight", &info.tight()}}) {
                    fmt::print(
                        "  navmesh {} (agent radius {:.2f} m): {:.1f} m², {} triangles, {} components\n",
                        name, n->agent_radius(), n->area(), n->triangles(), n->components());
                }
            }
        } else if (*synth) {
            req.request_id(request_id.empty() ? ic::new_request_id(client.client_id()) : request_id);
            fmt::print("request {}: {} tasks in {}\n", req.request_id(), req.tasks().size(), req.scene_id());
            std::fflush(stdout);
            if (detach) {
                req.detach(true);
                std::random_device rd;
                req.cancel_key(fmt::format("{:08x}{:08x}{:08x}{:08x}", rd(), rd(), rd(), rd()));
                // Wait for the first answer meant for this request so a rejection is reported here.
                auto first = std::make_shared<std::promise<msg::Status>>();
                auto once = std::make_shared<std::once_flag>();
                ic::Handlers h;
                h.on_status = [first, once](const msg::Status& st) {
                    std::call_once(*once, [&] { first->set_value(st); });
                };
                auto done = client.synthesize(req, std::move(h));
                auto answer = first->get_future();
                if (answer.wait_for(timeout) != std::future_status::ready) {
                    throw Failure(kExitFailed, "the server did not acknowledge the request");
                }
                const msg::Status st = answer.get();
                print_status(st);
                if (st.state() != msg::FAILED) {
                    fmt::print("cancel it with: inhabit cancel {} --key {}\n", req.request_id(),
                               req.cancel_key());
                }
                return st.state() == msg::FAILED ? kExitFailed : 0;
            }
            const msg::Status s = follow(
                client, req.request_id(), bvh, jsonl,
                [&](ic::Handlers h) { return client.synthesize(req, std::move(h)); }, quiet);
            return s.state() == msg::DONE ? 0 : kExitFailed;
        } else if (*watch) {
            const msg::Status s = follow(
                client, watch_id, bvh, jsonl,
                [&](ic::Handlers h) {
                    if (replay) {
                        return client.replay(watch_id, std::move(h));
                    }
                    // Resolve with the request's final status: a watch has no promise of its own.
                    auto done = std::make_shared<std::promise<msg::Status>>();
                    auto w = std::make_shared<ic::Watch>();
                    auto on_status = h.on_status;
                    auto fired = std::make_shared<std::once_flag>();
                    h.on_status = [done, on_status, fired](const msg::Status& st) {
                        if (on_status) {
                            on_status(st);
                        }
                        if (st.state() == msg::DONE || st.state() == msg::FAILED ||
                            st.state() == msg::CANCELLED) {
                            std::call_once(*fired, [&] { done->set_value(st); });
                        }
                    };
                    auto seen = std::make_shared<std::atomic<bool>>(false);
                    auto inner = h.on_status;
                    h.on_status = [seen, inner](const msg::Status& st) {
                        seen->store(true);
                        inner(st);
                    };
                    *w = client.watch(watch_id, std::move(h));
                    fmt::print("watching {}\n", watch_id);
                    std::fflush(stdout);
                    auto fut = done->get_future();
                    // A request nobody knows (no status from any server) is an error, not a wait forever;
                    // a known one's server going quiet ends it through the client's SERVER_LOST status.
                    return std::async(std::launch::deferred, [fut = std::move(fut), w, seen, timeout,
                                                              watch_id]() mutable {
                        const auto since = std::chrono::steady_clock::now();
                        while (fut.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
                            if (!seen->load() && std::chrono::steady_clock::now() - since > timeout) {
                                msg::Status st;
                                st.request_id(watch_id);
                                st.state(msg::FAILED);
                                st.error(msg::BAD_REQUEST);
                                st.message("no server has a status of this request (is the id right?)");
                                return st;
                            }
                        }
                        return fut.get();
                    });
                },
                quiet);
            return s.state() == msg::DONE ? 0 : kExitFailed;
        } else if (*status) {
            if (status_id.empty()) {
                fmt::print("server {} api {}: up {:.0f} s, {} workers, {} running, {} queued (capacity {}), "
                           "{} scenes in "
                           "memory of {}\n",
                           hb.server_id(), hb.api_version(), hb.uptime_s(), hb.workers(),
                           hb.requests_running(), hb.requests_queued(), hb.queue_capacity(),
                           hb.scenes_in_memory().size(), hb.scenes_available().size());
            } else {
                std::this_thread::sleep_for(
                    std::chrono::milliseconds(300)); // kept statuses arrive on joining
                const auto s = client.last_status(status_id);
                if (!s) {
                    throw Failure(kExitFailed, fmt::format("the server has no status of '{}'", status_id));
                }
                print_status(*s);
            }
        } else if (*cancel) {
            auto answer = client.cancel(cancel_id, cancel_key);
            const msg::Status s = answer.get(); // bounded: the client fails it when no server answers
            print_status(s);
            return s.state() == msg::CANCELLED ? 0 : kExitFailed;
        }
        return 0;
    } catch (const Failure& e) {
        fmt::print(stderr, "inhabit: {}\n", e.what());
        return e.code;
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit: {}\n", e.what());
        return kExitFailed;
    }
}
