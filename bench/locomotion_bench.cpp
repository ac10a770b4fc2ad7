// Locomotion synthesis speed on one core: seconds of motion per second of compute for the tree
// search at several sizes, against the policy alone (one sample per primitive) measured in the
// same run on the same walks. Prints a markdown table.
//   build/release/bin/inhabit-bench-locomotion [--walks 8]
#include <inhabit/geometry/path.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <vector>

namespace ig = inhabit::geometry;
namespace im = inhabit::motion;

int main(int argc, char** argv)
{
    CLI::App app("Locomotion synthesis benchmark");
    std::string models = INHABIT_SOURCE_DIR "/models";
    int walks = 8;
    app.add_option("--models", models, "folder with primitives_locomotion.pt and policy_locomotion.pt")
        ->capture_default_str();
    app.add_option("--walks", walks, "walks per configuration")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    CLI11_PARSE(app, argc, argv);

    im::PrimitiveModel::set_threads(1);
    const im::Locomotion loco =
        im::Locomotion::load(std::filesystem::path(models) / "primitives_locomotion.pt",
                             std::filesystem::path(models) / "policy_locomotion.pt");
    // Unseen procedural rooms; fixed start/goal pairs about 2-6 m apart.
    struct Walk {
        const ig::SceneNavmeshes* nav;
        Eigen::Vector2d start, goal;
    };
    std::vector<ig::SceneNavmeshes> rooms;
    for (std::uint64_t s = 0; s < 4; ++s) {
        rooms.push_back(ig::build_scene_navmeshes(ig::generate_room(800001 + s), 0.2, 0.05));
    }
    std::vector<Walk> plan;
    std::mt19937_64 rng(5);
    for (int w = 0; static_cast<int>(plan.size()) < walks && w < 100 * walks; ++w) {
        const ig::SceneNavmeshes& nav = rooms[static_cast<std::size_t>(w) % rooms.size()];
        if (nav.loose.empty()) {
            continue;
        }
        const auto& v = nav.loose.vertices();
        const Eigen::Vector2d a = v[rng() % v.size()], b = v[rng() % v.size()];
        ig::PathQuery q(nav.loose);
        const ig::PathResult p = q.find(a, b);
        if (p.found() && p.length > 2.0 && p.length < 6.0) {
            plan.push_back({&nav, p.start, p.goal});
        }
    }
    const im::Skeleton& sk = loco.primitives().body().skeleton();

    struct Config {
        const char* name;
        int roots, children, keep;
    };
    const std::vector<Config> configs{{"policy only (baseline)", 1, 1, 1},
                                      {"search 16 / 4 × 2", 16, 4, 2},
                                      {"search 24 / 6 × 4 (default)", 24, 6, 4},
                                      {"search 32 / 8 × 4", 32, 8, 4},
                                      {"search 128 / 16 × 8 (reference demo sizes)", 128, 16, 8}};
    fmt::print("{} walks of 2-6 m in 4 unseen rooms, one core\n\n", plan.size());
    fmt::print("| configuration | reached | motion [s] | compute [s] | motion s per compute s | compute vs "
               "baseline |\n");
    fmt::print("|---|---|---|---|---|---|\n");
    double baseline = 0.0;
    for (const Config& c : configs) {
        im::SearchOptions o;
        o.root_samples = c.roots;
        o.children = c.children;
        o.keep = c.keep;
        double motion = 0.0, compute = 0.0;
        int reached = 0;
        for (std::size_t i = 0; i < plan.size(); ++i) {
            const auto t0 = std::chrono::steady_clock::now();
            const im::WalkResult w =
                loco.walk(*plan[i].nav, {im::standing_pose(sk, plan[i].start.x(), plan[i].start.y(), 0.0)},
                          plan[i].goal, o, i + 1);
            compute += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            motion += w.motion.duration();
            reached += w.reached ? 1 : 0;
        }
        const double per_primitive = compute / std::max(motion, 1e-9); // compute per motion second
        if (baseline == 0.0) {
            baseline = per_primitive;
        }
        fmt::print("| {} | {}/{} | {:.1f} | {:.2f} | {:.1f} | {:.1f}x |\n", c.name, reached, plan.size(),
                   motion, compute, motion / std::max(compute, 1e-9), per_primitive / baseline);
    }
    return 0;
}
