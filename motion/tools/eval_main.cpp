// inhabit-eval: the paper's evaluation protocols.
//   inhabit-eval locomotion [--policy models/policy_locomotion.pt --policy models/policy_locomotion_nomap.pt]
//                           [--json out.json] [--markdown out.md]
//   inhabit-eval interaction [--action sit|lie] [--assets ../shared/data/scenes/assets] [--markdown out.md]
//   inhabit-eval sequence [--rooms N] [--markdown out.md]
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/interaction_eval.hpp>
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

std::string markdown(const std::vector<im::InteractionEvalRow>& rows)
{
    std::string s =
        "| method | objects | episodes | time [s] | contact | pene. mean | pene. max | pene. mean (SMPL-X "
        "scale) | pene. max (SMPL-X scale) | success (< 0.2 m) | pelvis on the goal's | stood up | final "
        "goal "
        "dist [m] | compute / motion s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : rows) {
        s += fmt::format("| {} | {} | {} | {:.2f} | {:.3f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.1f} % | "
                         "{:.1f} % | {:.1f} % | "
                         "{:.3f} | {:.3f} |\n",
                         r.name, r.objects, r.episodes, r.time, r.contact, r.penetration.mean,
                         r.penetration.max, r.penetration.mean_smplx, r.penetration.max_smplx,
                         100.0 * r.success, 100.0 * r.seated, 100.0 * r.stand_success, r.final_distance,
                         r.compute_per_motion_second);
    }
    return s;
}

std::string markdown(const std::vector<im::SequenceEvalRow>& rows)
{
    std::string s =
        "| method | sequences | activities | time [s] | contact | in-navmesh feet (walking) | pene. mean "
        "(SMPL-X scale) | pene. max (SMPL-X scale) | ran to the end | sat down | lay down | stood up | "
        "every goal reached | compute / motion s "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : rows) {
        s += fmt::format(
            "| {} | {} | {:.1f} | {:.2f} | {:.3f} | {:.3f} | {:.2f} | {:.2f} | {:.1f} % | {:.1f} % | "
            "{:.1f} % | {:.1f} % | {:.1f} % | {:.3f} |\n",
            r.name, r.sequences, r.activities, r.time, r.contact, r.in_navmesh, r.penetration.mean_smplx,
            r.penetration.max_smplx, 100.0 * r.finished, 100.0 * r.sat, 100.0 * r.lay, 100.0 * r.stood,
            100.0 * r.complete, r.compute_per_motion_second);
    }
    return s;
}

nlohmann::json to_json(const im::PenetrationStats& p)
{
    return {{"mean", p.mean}, {"max", p.max}, {"mean_smplx", p.mean_smplx}, {"max_smplx", p.max_smplx}};
}

nlohmann::json to_json(const im::InteractionEvalRow& r)
{
    return {{"method", r.name},
            {"objects", r.objects},
            {"episodes", r.episodes},
            {"time_s", r.time},
            {"contact", r.contact},
            {"penetration", to_json(r.penetration)},
            {"success", r.success},
            {"seated", r.seated},
            {"stand_success", r.stand_success},
            {"final_distance_m", r.final_distance},
            {"compute_per_motion_second", r.compute_per_motion_second}};
}

nlohmann::json to_json(const im::SequenceEvalRow& r)
{
    return {{"method", r.name},
            {"sequences", r.sequences},
            {"activities", r.activities},
            {"time_s", r.time},
            {"contact", r.contact},
            {"in_navmesh_walking", r.in_navmesh},
            {"penetration", to_json(r.penetration)},
            {"finished", r.finished},
            {"sat", r.sat},
            {"lay", r.lay},
            {"stood", r.stood},
            {"complete", r.complete},
            {"compute_per_motion_second", r.compute_per_motion_second}};
}

// Prints the table and writes it as markdown and the rows as JSON where asked.
template <class Row>
void write_rows(const std::vector<Row>& rows, const std::string& md_file, const std::string& json_file)
{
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
}

// Runs a subcommand: its errors are printed for the user and become exit code 1.
template <class F> int guarded(F&& run)
{
    try {
        run();
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit-eval: {}\n", e.what());
        return 1;
    }
    return 0;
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

    auto* inter = app.add_subcommand(
        "interaction",
        "Table 2: sit (or lie) down on unseen objects, hold, stand up (time, contact, penetration, "
        "success, compute)");
    std::string inter_primitives = "models/primitives_interaction.pt", action_name = "sit", inter_policy;
    im::InteractionEvalOptions io;
    int parametric = 5, real = 5;
    inter->add_option("--action", action_name, "sit or lie")
        ->check(CLI::IsMember({"sit", "lie"}))
        ->capture_default_str();
    inter->add_option("--primitives", inter_primitives, "motion primitive model")->capture_default_str();
    inter->add_option("--policy", inter_policy, "policy (default models/policy_<action>.pt)");
    inter->add_option("--parametric", parametric, "parametric test objects (unseen seeds)")
        ->capture_default_str();
    inter->add_option("--real", real, "real models from --assets")->capture_default_str();
    inter->add_option("--assets", asset_folder, "real furniture (folder with INDEX.tsv)");
    inter->add_option("--starts", io.starts_per_object, "random starts per object")->capture_default_str();
    inter->add_option("--root-samples", io.settle.root_samples, "search: latents for the first primitive")
        ->capture_default_str();
    inter->add_option("--children", io.settle.children, "search: latents per kept node")
        ->capture_default_str();
    inter->add_option("--keep", io.settle.keep, "search: nodes kept per level")->capture_default_str();
    std::string goal_poses_file = "models/goal_poses.json";
    inter
        ->add_option("--goal-poses", goal_poses_file,
                     "mocap goal poses; \"none\" or a missing file: built poses")
        ->capture_default_str();
    inter->add_option("--threads", threads, "CPU threads")->capture_default_str();
    inter->add_option("--json", json_file, "write the rows as JSON");
    inter->add_option("--markdown", md_file, "write the table as markdown");

    auto* seq = app.add_subcommand(
        "sequence",
        "Table 3: walk, sit, stand up and lie down in unseen furnished rooms (contact, in-navmesh, "
        "penetration, completion)");
    std::string models_dir = "models";
    im::SequenceEvalOptions so;
    seq->add_option("--models", models_dir, "folder with the trained models")->capture_default_str();
    seq->add_option("--rooms", so.rooms, "random furnished test rooms")->capture_default_str();
    seq->add_option("--first-seed", so.first_seed, "seed of the first room")->capture_default_str();
    seq->add_option("--assets", asset_folder, "real furniture (folder with INDEX.tsv) mixed into the rooms");
    seq->add_option("--threads", threads, "CPU threads")->capture_default_str();
    seq->add_option("--json", json_file, "write the rows as JSON");
    seq->add_option("--markdown", md_file, "write the table as markdown");
    CLI11_PARSE(app, argc, argv);

    if (inter->parsed()) {
        return guarded([&] {
            im::PrimitiveModel::set_threads(threads);
            io.action =
                action_name == "sit" ? inhabit::geometry::Action::sit : inhabit::geometry::Action::lie;
            const im::InteractionPolicy policy = im::InteractionPolicy::load(
                inter_primitives,
                inter_policy.empty() ? "models/policy_" + action_name + ".pt" : inter_policy);
            im::GoalPoses goal_poses;
            if (goal_poses_file != "none" && fs::exists(goal_poses_file)) {
                goal_poses = im::read_goal_poses(goal_poses_file);
            }
            const std::vector<im::InteractionObject> objects = im::evaluation_objects(
                policy.primitives().body(), io.action, parametric, asset_folder, real, &goal_poses);
            fmt::print("{} test objects:", objects.size());
            for (const auto& ob : objects) {
                fmt::print(" {};", ob.name);
            }
            fmt::print("\n");
            std::fflush(stdout);
            std::vector<im::InteractionEvalRow> rows{
                im::evaluate_interaction(policy, objects, io, action_name + " + search")};
            im::InteractionEvalOptions single = io;
            single.settle.root_samples = single.settle.children = single.settle.keep = 1;
            single.stand.root_samples = single.stand.children = single.stand.keep = 1;
            rows.push_back(im::evaluate_interaction(policy, objects, single, action_name + ", policy only"));
            write_rows(rows, md_file, json_file);
        });
    }
    if (seq->parsed()) {
        return guarded([&] {
            im::PrimitiveModel::set_threads(threads);
            if (!asset_folder.empty()) {
                so.room.asset_folder = asset_folder;
            }
            const im::ActivityModels models = im::ActivityModels::load(models_dir);
            const std::vector<im::SequenceEvalRow> rows{im::evaluate_sequences(models, so, "ours + search")};
            write_rows(rows, md_file, json_file);
        });
    }

    return guarded([&] {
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
            fmt::print("{}", markdown(std::vector<im::LocomotionEvalRow>(
                                 rows.end() - (no_policy_only ? 1 : 2), rows.end())));
        }
        write_rows(rows, md_file, json_file);
    });
}
