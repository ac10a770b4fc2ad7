// inhabit-view: writes the viewer page (and the .glb) of a motion in a scene.
//   inhabit-view --scene data/scenes/living_room.json --motion walk.bvh -o walk.html
//   inhabit-view --scene data/scenes/living_room.json --walk 3,0.4:5.5,4.5 -o walk.html
// A motion is a BVH of the canonical body (what inhabit-demo, inhabit-eval and `inhabit watch
// --bvh` write); --walk synthesizes one with the locomotion models first.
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

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"inhabit-view: a self-contained HTML viewer (and .glb) of a motion in a scene"};
    std::string scene_file, motion_file, walk, out = "inhabit-view.html", glb, svg, title;
    std::string models = INHABIT_SOURCE_MODELS_DIR;
    std::uint64_t seed = 1;
    app.add_option("--scene", scene_file, "scene manifest (.json) or room file")->required();
    app.add_option("--motion", motion_file, "BVH of the canonical body");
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
    CLI11_PARSE(app, argc, argv);
    try {
        if (motion_file.empty() == walk.empty()) {
            throw std::invalid_argument("give either --motion FILE.bvh or --walk START:GOAL");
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
        } else {
            motion = im::bvh_to_motion(im::read_bvh(motion_file));
        }
        inhabit::viewer::write_viewer(
            out, {title.empty() ? scene.name : title, &scene, &nav, path, waypoints, {}, &body, &motion});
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
