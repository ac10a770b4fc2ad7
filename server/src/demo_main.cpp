// inhabit-demo: the main job. Runs the pipeline as far as it exists today on the bundled demo
// scene and prints what it did: scene → loose and tight navmeshes → a collision-free path across
// the room → a walkability map along it → the signed distance fields of the objects a person can
// sit or lie on, built once and then loaded from the on-disk cache → the default body posed at the
// start of the path, checked against those SDFs and written with its markers to a .glb → a walk
// along the path with the locomotion policy and tree search → the same scene served by inhabitd,
// started as a separate process, with this program as its DDS client asking for a sequence of
// tasks and writing the frames as they stream in.
#include <inhabit/client/client.hpp>
#include <inhabit/client/recording.hpp>
#include <inhabit/geometry/affordance.hpp>
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/navmesh_cache.hpp>
#include <inhabit/geometry/path.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/geometry/sdf_cache.hpp>
#include <inhabit/geometry/walkability.hpp>
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/bvh.hpp>
#include <inhabit/motion/gltf.hpp>
#include <inhabit/motion/goal_body.hpp>
#include <inhabit/motion/interaction_eval.hpp>
#include <inhabit/motion/locomotion.hpp>
#include <inhabit/motion/primitives.hpp>
#include <inhabit/motion/retarget.hpp>
#include <inhabit/motion/topdown.hpp>
#include <inhabit/viewer/viewer.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <numbers>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace ig = inhabit::geometry;

namespace {

void print_stats(const char* name, const ig::NavmeshBuildStats& s)
{
    fmt::print("  {:5} navmesh: {:5} triangles, {} component(s), walkable {:6.2f} m^2, built in {:7.1f} ms "
               "(footprints {:.1f}, dilation {:.1f}, triangulation {:.1f}, index {:.1f})\n",
               name, s.triangles, s.components, s.walkable_area, s.ms_total, s.ms_footprints, s.ms_dilation,
               s.ms_triangulation, s.ms_index);
}

/// A bundled file: $<env_var>, then <exe>/../<folder> (installed layout), then the source tree.
std::filesystem::path find_bundled(const char* argv0, const char* env_var, const char* folder,
                                   const std::filesystem::path& source_dir, const std::filesystem::path& rel)
{
    namespace fs = std::filesystem;
    std::vector<fs::path> dirs;
    if (const char* env = std::getenv(env_var); env && *env) {
        dirs.emplace_back(env);
    }
    std::error_code ec;
    dirs.push_back(fs::weakly_canonical(fs::path(argv0), ec).parent_path().parent_path() / folder);
    dirs.push_back(source_dir);
    for (const auto& d : dirs) {
        if (fs::exists(d / rel)) {
            return d / rel;
        }
    }
    return dirs.back() / rel;
}

struct ObjectSdf {
    std::string id;
    ig::SdfGrid grid;
};

/// The default body walks the path with the locomotion policy and the tree search: frames to BVH.
void walk_path(const std::filesystem::path& primitives_file, const std::filesystem::path& policy_file,
               const ig::Scene& scene, const ig::SceneNavmeshes& nav, const inhabit::motion::Pose& start,
               const Eigen::Vector2d& goal, const std::filesystem::path& bvh,
               const std::vector<ObjectSdf>& sdfs)
{
    namespace im = inhabit::motion;
    for (const auto& f : {primitives_file, policy_file}) {
        if (!std::filesystem::exists(f)) {
            fmt::print("Walk: no trained model at {} (see models/README.md)\n", f.string());
            return;
        }
    }
    im::PrimitiveModel::set_threads(1);
    const im::Locomotion loco = im::Locomotion::load(primitives_file, policy_file);
    const im::WalkResult w = loco.walk(nav, {start}, goal, im::SearchOptions{}, 2026);
    if (w.motion.frames.size() < 2) {
        fmt::print("Walk: {}\n", w.message);
        return;
    }
    const im::BodyModel& body = loco.primitives().body();
    int feet_on = 0;
    for (const auto& p : w.motion.frames) {
        const im::JointTransforms j = body.joints(p);
        feet_on += nav.tight.is_walkable(j.position[im::index(im::Joint::left_foot)].head<2>()) &&
                   nav.tight.is_walkable(j.position[im::index(im::Joint::right_foot)].head<2>());
    }
    im::write_bvh(bvh, im::motion_to_bvh(body.skeleton(), w.motion));
    const std::filesystem::path svg = std::filesystem::path(bvh).replace_filename("inhabit-demo-topdown.svg");
    // Where the skin went more than 1 cm into a piece of furniture (its SDF), frame by frame.
    std::vector<Eigen::Vector3d> penetrations;
    for (const auto& p : w.motion.frames) {
        const Eigen::Matrix3Xf v = body.vertices(body.joints(p)).cast<float>();
        double depth = 0;
        for (const auto& o : sdfs) {
            depth = std::max(depth, o.grid.penetration(v).max_depth);
        }
        if (depth > 0.01) {
            penetrations.emplace_back(p.root.x(), p.root.y(), depth);
        }
    }
    im::write_topdown_svg(svg, {&scene, &nav, w.waypoints, &w.motion, &body.skeleton(), penetrations,
                                fmt::format("{}: walk, {:.1f} s", scene.name, w.motion.duration())});
    fmt::print(
        "Walk ({} + {}): {} after {} primitives, {} frames ({:.1f} s of motion) in {:.2f} s on one core "
        "({:.0f}x real time); {:.2f} m from the goal; feet on the tight navmesh in {:.1f} % of frames, foot "
        "contact {:.3f}; wrote {}\n",
        primitives_file.filename().string(), policy_file.filename().string(),
        w.reached ? "reached the goal" : "did NOT reach the goal (" + w.message + ")", w.primitives,
        w.motion.frames.size(), w.motion.duration(), w.seconds,
        w.motion.duration() / std::max(w.seconds, 1e-9), w.final_distance,
        100.0 * feet_on / static_cast<double>(w.motion.frames.size()),
        im::foot_contact_score(body.skeleton(), w.motion), bvh.string());
    const std::filesystem::path png = std::filesystem::path(svg).replace_extension(".png");
    const std::string png_error = im::svg_to_png(svg, png, 1.0);
    fmt::print("  top-down plot: {}{}\n", svg.string(),
               png_error.empty() ? " and " + png.string() : " (no PNG: " + png_error + ")");
    // The walk to open anywhere: a .glb (Blender, Unity, Unreal, three.js) and the viewer page.
    const std::filesystem::path glb = std::filesystem::path(bvh).replace_extension(".glb");
    im::write_motion_glb(glb, body, w.motion, {&scene, "inhabit-demo walk"});
    std::vector<Eigen::Vector2d> path;
    for (const auto& p : w.waypoints) {
        path.emplace_back(p.head<2>());
    }
    // Where a body could sit or lie (the pelvis of each place the affordance finder offers).
    std::vector<Eigen::Vector3d> goals;
    fmt::print("Affordances (from each interactable object's geometry):\n");
    for (const auto& o : scene.objects) {
        if (!o.interactable) {
            continue;
        }
        const ig::Affordances a = ig::find_affordances(o.mesh);
        for (const auto* list : {&a.sit, &a.lie}) {
            for (const auto& g : *list) {
                goals.push_back(g.pelvis + Eigen::Vector3d(0, 0, 0.1)); // pelvis rests 10 cm over the surface
            }
        }
        fmt::print("  {:14} sit: {} place(s){}; lie: {}\n", o.id, a.sit.size(),
                   a.sit.empty() ? ""
                                 : fmt::format(" at {:.2f} m{}", a.sit.front().surface_height,
                                               a.sit.front().backrest ? ", with a backrest" : ""),
                   a.lie.empty() ? "no (" + a.lie_reason + ")" : fmt::format("{} way(s)", a.lie.size()));
    }
    const std::filesystem::path page = std::filesystem::path(bvh).replace_filename("inhabit-demo-view.html");
    inhabit::viewer::write_viewer(
        page, {fmt::format("{}: walk from the door, {:.1f} s", scene.name, w.motion.duration()),
               &scene,
               &nav,
               path,
               w.waypoints,
               goals,
               &body,
               &w.motion,
               {}});
    fmt::print("  {} (the walk with the scene) and {} (open it in a browser: scene, navmeshes, path, the "
               "animated body)\n",
               glb.string(), page.string());
}

std::vector<ObjectSdf> build_sdfs(const ig::Scene& scene, const std::filesystem::path& cache_dir,
                                  int resolution)
{
    std::vector<ObjectSdf> out;
    ig::SdfCache cache(cache_dir / "sdf");
    ig::SdfOptions options;
    options.resolution = resolution;
    fmt::print("Signed distance fields ({}^3 along the longest axis, margin {} m; cache {}):\n", resolution,
               options.margin, cache.directory().string());
    double total = 0.0;
    for (const auto& o : scene.objects) {
        if (!o.interactable) {
            continue;
        }
        const ig::SdfCacheResult r = cache.get_or_build(o.mesh, options, o.id);
        total += r.seconds;
        const auto& s = r.grid.spec();
        // A probe a user can check by eye: 0.3 m above the middle of the object's bounds (over a
        // seat that is lower than the back, the distance is larger).
        const ig::AABB b = o.mesh.bounds();
        const Eigen::Vector3f above(static_cast<float>(b.center().x()), static_cast<float>(b.center().y()),
                                    static_cast<float>(b.max.z() + 0.3));
        fmt::print("  {:14} {:3}x{:3}x{:3} voxels of {:4.1f} mm, {:22} in {:7.1f} ms", o.id, s.dims.x(),
                   s.dims.y(), s.dims.z(), 1000.0 * s.spacing, ig::to_string(r.status), 1000.0 * r.seconds);
        if (r.status != ig::SdfCacheStatus::loaded) {
            fmt::print(" (band {:.1f}%, {} part(s))",
                       100.0 * static_cast<double>(r.stats.exact_voxels) / static_cast<double>(s.size()),
                       r.stats.parts);
        }
        fmt::print("; sdf 0.3 m over its bounds: {:.3f} m\n", r.grid.value(above));
        if (!r.reason.empty()) {
            fmt::print("    note: {}\n", r.reason);
        }
        out.push_back({o.id, r.grid});
    }
    fmt::print("  all SDFs ready in {:.1f} ms\n", 1000.0 * total);
    return out;
}

/// The default body standing at `at`, facing `facing`, arms relaxed; checked against the object
/// SDFs and written (scene + body mesh + markers as small spheres) to `file`, its pose to a .bvh.
inhabit::motion::Pose pose_body(const ig::Scene& scene, const std::vector<ObjectSdf>& sdfs,
                                const Eigen::Vector2d& at, const Eigen::Vector2d& facing,
                                const std::filesystem::path& file)
{
    namespace im = inhabit::motion;
    const im::BodyModel body;
    const double yaw = std::atan2(facing.y(), facing.x()) - 0.5 * std::numbers::pi; // rest faces +y
    const im::Pose pose = im::standing_pose(body.skeleton(), at.x(), at.y(), yaw);
    const im::JointTransforms joints = body.joints(pose);
    const ig::TriangleMesh mesh = body.posed_mesh(joints);
    const im::Markers markers = body.markers(joints);

    ig::Scene out = scene;
    out.name = scene.name + " + body";
    ig::SceneObject b;
    b.id = "body";
    b.mesh = mesh;
    b.source = "inhabit body model";
    out.objects.push_back(b);
    ig::SceneObject m;
    m.id = "markers";
    m.source = "SSM2 markers";
    for (int k = 0; k < im::kNumMarkers; ++k) {
        m.mesh.append(ig::make_sphere(markers.col(k), 0.012, 4, 8));
    }
    out.objects.push_back(m);
    ig::export_scene(out, file);
    const std::filesystem::path bvh = std::filesystem::path(file).replace_extension(".bvh");
    im::Motion still;
    still.fps = 40;
    still.frames.assign(40, pose);
    im::write_bvh(bvh, im::motion_to_bvh(body.skeleton(), still));

    Eigen::Matrix3Xf vertices = body.vertices(joints).cast<float>();
    fmt::print(
        "Body: {:.2f} m, {} vertices, {} triangles, {} markers, standing at ({:.2f}, {:.2f}); lowest skin "
        "point z = {:.3f} m\n",
        body.skeleton().shape.height, mesh.vertices.size(), mesh.faces.size(), im::kNumMarkers, at.x(),
        at.y(), vertices.row(2).minCoeff());
    for (const auto& o : sdfs) {
        bool near = false;
        for (Eigen::Index c = 0; c < vertices.cols() && !near; ++c) {
            near = o.grid.covers(vertices.col(c));
        }
        if (!near) {
            fmt::print("  {:14} beyond its SDF grid (more than the 0.5 m margin away)\n", o.id);
            continue;
        }
        Eigen::VectorXf d(vertices.cols());
        o.grid.sample(vertices, d);
        const ig::Penetration p = o.grid.penetration(vertices);
        fmt::print("  {:14} nearest skin point {:.2f} m away, {} vertices inside\n", o.id, d.minCoeff(),
                   p.penetrating);
    }
    fmt::print("  wrote {} (scene, body, markers) and {} (the pose)\n", file.string(), bvh.string());
    return pose;
}

// Goal bodies: where a body ends sitting or lying on each interactable object, settled on its SDF;
// written as a viewer page that holds each one for a second.
void goal_bodies(const ig::Scene& scene, const ig::SceneNavmeshes& nav, const std::vector<ObjectSdf>& sdfs,
                 const std::filesystem::path& models, const std::filesystem::path& out_dir)
{
    namespace im = inhabit::motion;
    const im::BodyModel body;
    im::Motion holds;
    im::GoalPoses poses;
    if (const auto file = models / "goal_poses.json"; std::filesystem::exists(file)) {
        poses = im::read_goal_poses(file);
    }
    fmt::print("Goal bodies ({} poses settled on each object's SDF):\n",
               poses.empty() ? "built seated / lying" : "mocap seated / lying");
    for (const auto& o : sdfs) {
        const ig::SceneObject* obj = scene.find(o.id);
        const ig::Affordances a = ig::find_affordances(obj->mesh);
        for (const auto action : {ig::Action::sit, ig::Action::lie}) {
            const auto goals = im::goal_bodies(body, a, o.grid, action, {2, 0.005, &poses});
            if (goals.empty()) {
                continue;
            }
            const im::GoalBody& g = goals.front();
            fmt::print("  {:14} {}: pelvis ({:.2f}, {:.2f}, {:.2f}), deepest vertex {:.1f} cm in, seat gap "
                       "{:.1f} cm, "
                       "score {:.2f}\n",
                       o.id, ig::to_string(action), g.pose.root.x(), g.pose.root.y(), g.pose.root.z(),
                       100 * g.penetration, 100 * g.gap, g.score);
            for (int k = 0; k < 40; ++k) {
                holds.frames.push_back(g.pose);
            }
        }
    }
    if (holds.frames.empty()) {
        return;
    }
    const std::filesystem::path page = out_dir / "inhabit-demo-goals.html";
    inhabit::viewer::write_viewer(
        page, {fmt::format("{}: goal bodies", scene.name), &scene, &nav, {}, {}, {}, &body, &holds, {}});
    fmt::print("  {} (each goal body for a second)\n", page.string());
}

// Step 7: inhabitd in its own process on a private DDS domain, this program as its client.
bool run_service(const char* argv0, const std::filesystem::path& scene_file, const ig::Scene& scene,
                 const ig::SceneNavmeshes& nav, const std::vector<ObjectSdf>& sdfs,
                 const std::filesystem::path& models, int domain, const std::filesystem::path& out_dir)
{
    namespace im = inhabit::motion;
    namespace fs = std::filesystem;
    namespace ic = inhabit::client;
    namespace msg = inhabit::msg;
    std::error_code ec;
    const fs::path daemon = fs::weakly_canonical(fs::path(argv0), ec).parent_path() / "inhabitd";
    if (!fs::exists(daemon)) {
        fmt::print(stderr, "no inhabitd next to inhabit-demo ({}): build the inhabitd target\n",
                   daemon.string());
        return false;
    }
    const std::string dom = std::to_string(domain);
    const std::vector<std::string> args{daemon.string(),
                                        "--domain",
                                        dom,
                                        "--scene-root",
                                        scene_file.parent_path().string(),
                                        "--models",
                                        models.string(),
                                        "--preload",
                                        scene_file.filename().string(),
                                        "--log-level",
                                        "warn"};
    std::vector<char*> argv;
    for (const auto& a : args) {
        argv.push_back(const_cast<char*>(a.c_str()));
    }
    argv.push_back(nullptr);
    pid_t pid = -1;
    if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
        fmt::print(stderr, "could not start {}\n", daemon.string());
        return false;
    }
    fmt::print("Service: started inhabitd (pid {}) on DDS domain {}, scene root {}\n", pid, domain,
               scene_file.parent_path().string());
    bool ok = false;
    try {
        ic::Client client({domain, false, "inhabit-demo"});
        if (!client.wait_for_server(std::chrono::seconds(30))) {
            throw std::runtime_error("inhabitd did not answer within 30 s");
        }
        const msg::SceneInfo info = client.load_scene(scene_file.filename().string()).get();
        if (!info.ok()) {
            throw std::runtime_error(info.error());
        }
        fmt::print("  scene {}: {} objects, loose navmesh {:.1f} m² ({})\n", info.scene_id(),
                   info.objects().size(), info.loose().area(),
                   info.from_cache() ? "preloaded" : "loaded now");
        // The paper's teaser: sit on the stool, then on the chair, then lie down — on the bed: the
        // demo sofa's cushions are too short between the armrests for a clean lying goal body.
        msg::SynthesisRequest r;
        r.scene_id(info.scene_id());
        r.character().character_id("demo");
        r.character().height(1.75);
        r.character().start().x(3.0);
        r.character().start().y(0.4);
        r.seed(2026);
        auto task = [](msg::TaskKind k, const std::string& object, double seconds = 0) {
            msg::Task t;
            t.kind(k);
            t.object_id(object);
            t.seconds(seconds);
            return t;
        };
        r.tasks({task(msg::WALK_TO, "stool"), task(msg::SIT_ON, "stool"), task(msg::WAIT, "", 2.0),
                 task(msg::STAND_UP, ""), task(msg::WALK_TO, "chair"), task(msg::SIT_ON, "chair"),
                 task(msg::WAIT, "", 2.0), task(msg::STAND_UP, ""), task(msg::WALK_TO, "bed"),
                 task(msg::LIE_ON, "bed"), task(msg::WAIT, "", 2.0)});
        fmt::print("  request (the teaser): walk_to stool, sit_on stool, wait 2 s, stand_up, walk_to chair, "
                   "sit_on chair, wait 2 s, stand_up, walk_to bed, lie_on bed, wait 2 s\n");
        im::Motion teaser; // the streamed frames as poses, for the viewer and the plot
        ic::StreamFiles files(out_dir / "inhabit-demo-service.bvh", out_dir / "inhabit-demo-service.jsonl");
        std::mutex m;
        std::optional<std::chrono::steady_clock::time_point> first;
        ic::Handlers h;
        h.on_skeleton = [&](const msg::SkeletonDescription& s) {
            const std::lock_guard lock(m);
            files.skeleton(s);
        };
        h.on_frame = [&](const msg::MotionFrame& f) {
            const std::lock_guard lock(m);
            if (!first) {
                first = std::chrono::steady_clock::now();
            }
            files.frame(f);
            im::Pose p;
            p.root = Eigen::Vector3d(f.root_position().x(), f.root_position().y(), f.root_position().z());
            for (std::size_t j = 0; j < f.joint_rotations().size() && j < p.local.size(); ++j) {
                const auto& q = f.joint_rotations()[j];
                p.local[j] = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
            }
            teaser.frames.push_back(p);
        };
        const auto t0 = std::chrono::steady_clock::now();
        const msg::Status st = client.synthesize(r, h).get();
        const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::lock_guard lock(m);
        files.finish(st);
        ok = st.state() == msg::DONE && files.frames() == st.frames();
        fmt::print(
            "  {}: {} — {} frames ({:.1f} s of motion) streamed, first after {:.1f} ms, all after {:.2f} s; "
            "written to inhabit-demo-service.bvh and .jsonl\n",
            ic::to_string(st.state()), st.message(), files.frames(), files.frames() / 40.0,
            first ? std::chrono::duration<double>(*first - t0).count() * 1e3 : 0.0, total);
        if (teaser.frames.size() >= 2) {
            const im::BodyModel body; // the request's character is the default 1.75 m body
            std::vector<const ig::SdfGrid*> grids;
            for (const auto& o : sdfs) {
                grids.push_back(&o.grid);
            }
            const im::PenetrationStats pen = im::motion_penetration(body, grids, teaser);
            fmt::print(
                "  teaser: foot contact {:.3f}, penetration per frame mean {:.2f} / max {:.2f} (SMPL-X "
                "scale)\n",
                im::foot_contact_score(body.skeleton(), teaser), pen.mean_smplx, pen.max_smplx);
            const fs::path glb = out_dir / "inhabit-demo-teaser.glb",
                           page = out_dir / "inhabit-demo-teaser.html",
                           svg = out_dir / "inhabit-demo-teaser.svg";
            im::write_motion_glb(glb, body, teaser, {&scene, "inhabit-demo teaser"});
            const std::string title =
                fmt::format("{}: sit, sit, lie (the teaser), {:.1f} s", scene.name, teaser.duration());
            inhabit::viewer::write_viewer(page, {title, &scene, &nav, {}, {}, {}, &body, &teaser, {}});
            im::write_topdown_svg(svg, {&scene, &nav, {}, &teaser, &body.skeleton(), {}, title});
            const std::string png_error = im::svg_to_png(svg, fs::path(svg).replace_extension(".png"), 1.0);
            fmt::print("  wrote {}, {} and {}{}\n", glb.string(), page.string(), svg.string(),
                       png_error.empty() ? " (+ .png)" : " (no PNG: " + png_error + ")");
        }
    } catch (const std::exception& e) {
        fmt::print(stderr, "  service step failed: {}\n", e.what());
    }
    ::kill(pid, SIGTERM);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    fmt::print("  inhabitd stopped on SIGTERM ({})\n", clean ? "exit 0" : "NOT a clean exit");
    return ok && clean;
}

int run(const std::filesystem::path& scene_file, double loose_radius, double tight_radius,
        const std::filesystem::path& cache_dir, int sdf_resolution, const std::filesystem::path& body_file,
        const std::filesystem::path& model_file, const char* argv0, int service_domain)
{
    const ig::Scene scene = ig::load_manifest(scene_file, scene_file.parent_path());
    fmt::print("Scene '{}' from {}: {} objects, {} triangles\n", scene.name, scene_file.string(),
               scene.objects.size(), scene.num_triangles());
    for (const auto& o : scene.objects) {
        const ig::AABB b = o.mesh.bounds();
        fmt::print("  {:14} {:9} {:4} tris  x [{:5.2f}, {:5.2f}] y [{:5.2f}, {:5.2f}] top {:4.2f} m{}\n",
                   o.id, ig::to_string(o.category), o.mesh.num_triangles(), b.min.x(), b.max.x(), b.min.y(),
                   b.max.y(), b.max.z(), o.interactable ? "  (interactable)" : "");
    }

    const ig::SceneNavmeshes nav = ig::build_scene_navmeshes(scene, loose_radius, tight_radius);
    fmt::print("Navmeshes (loose r = {} m for paths, tight r = {} m for walkability maps):\n", loose_radius,
               tight_radius);
    print_stats("loose", nav.loose_stats);
    print_stats("tight", nav.tight_stats);

    // From just inside the door (south wall) to the far corner behind the sofa's end.
    const Eigen::Vector2d start(3.0, 0.4), goal(5.5, 4.5);
    ig::PathQuery query(nav.loose);
    ig::PathOptions options;
    options.resample_spacing = 1.0; // the reference's waypoint spacing
    const ig::PathResult path = query.find(start, goal, options);
    if (!path.found()) {
        fmt::print(stderr, "no path: {}\n", path.message);
        return 1;
    }
    fmt::print("Path from ({:.2f}, {:.2f}) to ({:.2f}, {:.2f}): {:.2f} m, {} waypoints\n", start.x(),
               start.y(), goal.x(), goal.y(), path.length, path.waypoints.size());
    // Check it the way a user would: every point along the path stays on the loose navmesh.
    int samples = 0, off_mesh = 0;
    for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
        const Eigen::Vector2d a = path.waypoints[i - 1], b = path.waypoints[i];
        const int n = std::max(1, static_cast<int>((b - a).norm() / 0.01));
        for (int k = 0; k <= n; ++k, ++samples) {
            off_mesh += nav.loose.is_walkable(a + (b - a) * (static_cast<double>(k) / n), 1e-7) ? 0 : 1;
        }
    }
    for (const auto& w : path.waypoints) {
        fmt::print("  ({:5.2f}, {:5.2f})\n", w.x(), w.y());
    }
    fmt::print("Collision check: {} of {} points along the path are off the loose navmesh ({})\n", off_mesh,
               samples, off_mesh == 0 ? "collision-free" : "NOT collision-free");

    // The walkability map a body would see at the first waypoint, facing along the path.
    ig::BodyFrame2 body;
    body.pelvis = path.waypoints.front();
    const Eigen::Vector2d fwd = (path.waypoints[1] - path.waypoints[0]).normalized();
    body.right = Eigen::Vector2d(fwd.y(), -fwd.x());
    std::vector<float> map(ig::kWalkMapCells);
    ig::walkability_map(nav.tight, body, map);
    fmt::print("Walkability map at the start (rows = forward, from front to back; # = walkable):\n");
    for (int j = ig::kWalkMapSide - 1; j >= 0; --j) {
        std::string row = "  ";
        for (int i = 0; i < ig::kWalkMapSide; ++i) {
            row += map[static_cast<std::size_t>(i) * ig::kWalkMapSide + static_cast<std::size_t>(j)] > 0
                       ? '#'
                       : '.';
        }
        fmt::print("{}\n", row);
    }

    const std::vector<ObjectSdf> sdfs = build_sdfs(scene, cache_dir, sdf_resolution);
    const inhabit::motion::Pose standing = pose_body(scene, sdfs, path.waypoints.front(), fwd, body_file);
    walk_path(model_file, std::filesystem::path(model_file).replace_filename("policy_locomotion.pt"), scene,
              nav, standing, goal, std::filesystem::path(body_file).replace_filename("inhabit-demo-walk.bvh"),
              sdfs);
    const std::filesystem::path models = std::filesystem::path(model_file).parent_path();
    goal_bodies(scene, nav, sdfs, models, std::filesystem::absolute(body_file).parent_path());
    bool service_ok = true;
    if (service_domain >= 0) {
        service_ok = run_service(argv0, scene_file, scene, nav, sdfs, models, service_domain,
                                 std::filesystem::absolute(body_file).parent_path());
    }
    return off_mesh == 0 && service_ok ? 0 : 1;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"Inhabit demo: runs the pipeline on the bundled demo scene and prints what it did"};
    double loose = 0.2, tight = 0.05;
    std::string scene =
        find_bundled(argv[0], "INHABIT_DATA_DIR", "data", INHABIT_SOURCE_DATA_DIR, "scenes/living_room.json")
            .string();
    app.add_option("--scene", scene, "scene manifest (JSON); its folder is the scene root")
        ->capture_default_str();
    app.add_option("--loose-radius", loose, "agent radius of the path-finding navmesh [m]")
        ->check(CLI::Range(0.0, 1.0));
    app.add_option("--tight-radius", tight, "agent radius of the walkability navmesh [m]")
        ->check(CLI::Range(0.0, 1.0));
    std::string cache = ig::default_cache_directory().string();
    int sdf_resolution = 128;
    app.add_option("--cache-dir", cache, "where SDFs and other derived data are cached")
        ->capture_default_str();
    app.add_option("--sdf-resolution", sdf_resolution, "SDF samples along an object's longest axis")
        ->check(CLI::Range(8, 512))
        ->capture_default_str();
    std::string body_file = "inhabit-demo-body.glb";
    app.add_option("--body-out", body_file,
                   "where to write the posed body with the scene (.glb, .gltf, .ply, .obj)")
        ->capture_default_str();
    std::string model = find_bundled(argv[0], "INHABIT_MODELS_DIR", "models", INHABIT_SOURCE_MODELS_DIR,
                                     "primitives_locomotion.pt")
                            .string();
    app.add_option("--model", model, "locomotion primitive weights")->capture_default_str();
    int service_domain = 0;
    bool no_service = false;
    app.add_option("--service-domain", service_domain,
                   "DDS domain for the service step (default: a private one from the process id)")
        ->check(CLI::Range(0, 232));
    app.add_flag("--no-service", no_service, "skip the service step (inhabitd + client)");
    CLI11_PARSE(app, argc, argv);
    if (app.count("--service-domain") == 0) {
        service_domain = 160 + static_cast<int>(::getpid() % 60); // not a real deployment's domain 0
    }
    try {
        return run(scene, loose, tight, cache, sdf_resolution, body_file, model, argv[0],
                   no_service ? -1 : service_domain);
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit-demo: {}\n", e.what());
        return 1;
    }
}
