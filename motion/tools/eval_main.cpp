// inhabit-eval: the paper's evaluation protocols.
//   inhabit-eval locomotion [--policy models/policy_locomotion.pt --policy models/policy_locomotion_nomap.pt]
//                           [--json out.json] [--markdown out.md]
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <exception>
#include <filesystem>
#include <fstream>

namespace im = inhabit::motion;
namespace fs = std::filesystem;

namespace {

std::string markdown(const std::vector<im::LocomotionEvalRow>& rows)
{
    std::string s =
        "| method | episodes | time [s] | final dist [m] | min dist [m] | contact | in-navmesh feet | "
        "in-navmesh vertices | success | compute / motion s |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : rows) {
        s += fmt::format(
            "| {} | {} | {:.2f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.1f} % | {:.3f} |\n", r.name,
            r.episodes, r.time, r.final_distance, r.min_distance, r.contact, r.in_navmesh_feet,
            r.in_navmesh_vertices, 100.0 * r.success, r.compute_per_motion_second);
    }
    return s;
}

nlohmann::json to_json(const im::LocomotionEvalRow& r)
{
    return {{"method", r.name},
            {"episodes", r.episodes},
            {"time_s", r.time},
            {"final_distance_m", r.final_distance},
            {"min_distance_m", r.min_distance},
            {"contact", r.contact},
            {"in_navmesh_feet", r.in_navmesh_feet},
            {"in_navmesh_vertices", r.in_navmesh_vertices},
            {"success", r.success},
            {"compute_per_motion_second", r.compute_per_motion_second}};
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"Evaluate Inhabit's motion synthesis with the paper's protocols"};
    app.require_subcommand(1);
    auto* loco =
        app.add_subcommand("locomotion", "Table 1: walking in unseen random rooms (time, distance, contact, "
                                         "in-navmesh, success, compute)");
    std::string primitives_file = "models/primitives_locomotion.pt", json_file, md_file, asset_folder;
    std::vector<std::string> policies{"models/policy_locomotion.pt", "models/policy_locomotion_nomap.pt"};
    im::LocomotionEvalOptions o;
    bool no_policy_only = false;
    int threads = 1;
    loco->add_option("--primitives", primitives_file, "motion primitive model")->capture_default_str();
    loco->add_option("--policy", policies, "policies to evaluate (each: with the search and policy only)")
        ->capture_default_str();
    loco->add_option("--scenes", o.scenes.scenes, "random test rooms")->capture_default_str();
    loco->add_option("--pairs", o.pairs_per_scene, "start/goal pairs per room")->capture_default_str();
    loco->add_option("--first-seed", o.scenes.first_seed, "seed of the first test room (training uses 1000…)")
        ->capture_default_str();
    loco->add_option("--assets", asset_folder, "real furniture (folder with INDEX.tsv) mixed into the rooms");
    loco->add_option("--root-samples", o.search.root_samples, "search: latents for the first primitive")
        ->capture_default_str();
    loco->add_option("--children", o.search.children, "search: latents per kept node")->capture_default_str();
    loco->add_option("--keep", o.search.keep, "search: nodes kept per level")->capture_default_str();
    loco->add_option("--goal-threshold", o.search.goal_threshold, "search: stop this close to the goal [m]")
        ->capture_default_str();
    loco->add_option("--w-penetration", o.search.weights.penetration,
                     "search: weight of the walkability term")
        ->capture_default_str();
    loco->add_option("--w-skate", o.search.weights.skate, "search: weight of the foot-skating term")
        ->capture_default_str();
    loco->add_option("--w-floor", o.search.weights.floor, "search: weight of the foot-floor term")
        ->capture_default_str();
    loco->add_flag("--no-policy-only", no_policy_only, "skip the rows without search");
    bool no_lock = false;
    loco->add_flag("--no-foot-lock", no_lock, "leave the synthesized feet as they are (no foot-locking IK)");
    loco->add_option("--threads", threads, "CPU threads (the compute column is per this many)")
        ->capture_default_str();
    loco->add_option("--json", json_file, "write the rows as JSON");
    loco->add_option("--markdown", md_file, "write the table as markdown");
    CLI11_PARSE(app, argc, argv);

    try {
        im::PrimitiveModel::set_threads(threads);
        if (!asset_folder.empty()) {
            o.scenes.room.asset_folder = asset_folder;
        }
        o.search.lock_feet = !no_lock;
        std::vector<im::LocomotionEvalRow> rows;
        for (const std::string& file : policies) {
            const im::Locomotion model = im::Locomotion::load(primitives_file, file);
            const std::string base = model.uses_map() ? "walkability map" : "no map (GAMMA)";
            fmt::print("evaluating {} ({}) ...\n", file, base);
            std::fflush(stdout);
            rows.push_back(im::evaluate_locomotion(model, o, base + " + search"));
            if (!no_policy_only) {
                im::LocomotionEvalOptions single = o;
                single.search.root_samples = single.search.children = single.search.keep = 1;
                rows.push_back(im::evaluate_locomotion(model, single, base + ", policy only"));
            }
            fmt::print("{}", markdown({rows.end() - (no_policy_only ? 1 : 2), rows.end()}));
        }
        const std::string table = markdown(rows);
        fmt::print("\n{}", table);
        if (!md_file.empty()) {
            std::ofstream(md_file) << table;
        }
        if (!json_file.empty()) {
            nlohmann::json j = nlohmann::json::array();
            for (const auto& r : rows) {
                j.push_back(to_json(r));
            }
            std::ofstream(json_file) << j.dump(2) << '\n';
        }
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit-eval: {}\n", e.what());
        return 1;
    }
    return 0;
}
