// inhabit-train: trains the scene-aware policies with PPO.
//   inhabit-train locomotion --primitives models/primitives_locomotion.pt --data build/data/mocap_train.inhds
//                            [--no-map] [--iterations N] [--resume]
//   inhabit-train interaction --action sit|lie --primitives models/primitives_interaction.pt
//                            --data build/data/mocap_train.inhds [--iterations N] [--resume]
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/interaction.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>

#include "tool_util.hpp"

namespace im = inhabit::motion;
namespace fs = std::filesystem;

namespace {

using inhabit::tools::duration;

// Start poses: first frames of training-subject locomotion windows.
std::vector<im::Pose> start_poses(const fs::path& data_file, std::size_t count, std::uint64_t seed)
{
    const im::MocapDataset data = im::read_dataset(data_file);
    std::vector<std::size_t> ids = im::task_windows(data, im::PrimitiveTask::locomotion, false);
    std::mt19937_64 rng(seed);
    std::shuffle(ids.begin(), ids.end(), rng);
    ids.resize(std::min(ids.size(), count));
    std::vector<im::Pose> out;
    for (const std::size_t w : ids) {
        out.push_back(data.primitives.world_pose(w, 0));
    }
    return out;
}

// Keeps the policy of the best 20-iteration mean of a distance (PPO's return is noisy): saves it
// to `file` whenever that mean improves, and at the end when no window was ever full.
class BestPolicy {
public:
    BestPolicy(const im::GaussianPolicy& policy, fs::path file) : policy_(policy), file_(std::move(file)) {}
    void offer(double distance, int iteration)
    {
        window_.push_back(distance);
        if (window_.size() > 20) {
            window_.erase(window_.begin());
        }
        const double mean =
            std::accumulate(window_.begin(), window_.end(), 0.0) / static_cast<double>(window_.size());
        if (window_.size() == 20 && mean < best_) {
            best_ = mean;
            iteration_ = iteration;
            policy_.save(file_);
        }
    }
    void finish(const char* what, double seconds, std::size_t iterations) const
    {
        if (iteration_ == 0) {
            policy_.save(file_);
            fmt::print("wrote {} (the last iteration: too few for a 20-iteration mean) after {}\n",
                       file_.string(), duration(seconds));
        } else {
            fmt::print("wrote {} (iteration {}, 20-iteration mean {} {:.3f} m) after {} ({} iterations)\n",
                       file_.string(), iteration_, what, best_, duration(seconds), iterations);
        }
    }

private:
    const im::GaussianPolicy& policy_;
    fs::path file_;
    std::vector<double> window_;
    double best_ = std::numeric_limits<double>::max();
    int iteration_ = 0;
};

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"Train Inhabit's scene-aware policies (PPO)"};
    app.require_subcommand(1);
    auto* loco = app.add_subcommand(
        "locomotion", "the walkability-map locomotion policy (or --no-map: the GAMMA baseline)");
    std::string primitives_file = "models/primitives_locomotion.pt", data_file, out_dir = "models",
                asset_folder;
    bool no_map = false;
    int hidden = 256;
    im::LocomotionTrainOptions o;
    im::SceneSetOptions scenes;
    loco->add_option("--primitives", primitives_file, "motion primitive model")->capture_default_str();
    loco->add_option("--data", data_file,
                     "dataset (inhabit-dataset) whose walking poses start the episodes; "
                     "without it episodes start standing");
    loco->add_option("--out", out_dir, "folder for the weights, the training curve and the checkpoint")
        ->capture_default_str();
    loco->add_flag("--no-map", no_map, "train without the walkability map (the paper's GAMMA baseline)");
    loco->add_option("--iterations", o.iterations, "PPO iterations")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    loco->add_option("--agents", o.agents, "episodes per iteration")
        ->check(CLI::Range(1, 4096))
        ->capture_default_str();
    loco->add_option("--steps", o.max_steps, "primitives per episode")
        ->check(CLI::Range(1, 200))
        ->capture_default_str();
    loco->add_option("--hidden", hidden, "policy width")->check(CLI::Range(16, 2048))->capture_default_str();
    loco->add_option("--lr", o.ppo.lr, "AdamW learning rate")->capture_default_str();
    loco->add_option("--kl-prior", o.ppo.kl_prior_weight, "weight of the KL to the primitive prior")
        ->capture_default_str();
    loco->add_option("--w-distance", o.weights.distance, "weight of the goal-distance reward")
        ->capture_default_str();
    loco->add_option("--w-success", o.weights.success, "weight of the success reward")->capture_default_str();
    loco->add_option("--gamma", o.gamma, "discount")->capture_default_str();
    loco->add_flag("--bootstrap", o.bootstrap_truncated,
                   "bootstrap episodes cut at --steps with the critic's value");
    loco->add_option("--scenes", scenes.scenes, "procedural training rooms")->capture_default_str();
    loco->add_option("--assets", asset_folder, "real furniture (folder with INDEX.tsv) mixed into the rooms");
    loco->add_option("--seed", o.seed, "random seed")->capture_default_str();
    loco->add_option("--threads", o.threads, "CPU threads")->capture_default_str();
    loco->add_option("--save-every", o.save_every, "iterations between checkpoints")->capture_default_str();
    loco->add_flag("--resume", o.resume, "continue from the checkpoint in --out");

    auto* inter = app.add_subcommand(
        "interaction", "a sit or lie policy (it also learns to stand up again) on parametric furniture");
    std::string inter_primitives = "models/primitives_interaction.pt", action_name = "sit";
    im::InteractionTrainOptions io;
    im::InteractionObjectOptions objects;
    inter->add_option("--action", action_name, "sit or lie")
        ->check(CLI::IsMember({"sit", "lie"}))
        ->capture_default_str();
    inter->add_option("--primitives", inter_primitives, "motion primitive model")->capture_default_str();
    inter->add_option("--data", data_file, "dataset whose walking poses start the episodes");
    inter->add_option("--out", out_dir, "folder for the weights, the training curve and the checkpoint")
        ->capture_default_str();
    inter->add_option("--iterations", io.iterations, "PPO iterations")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    inter->add_option("--agents", io.agents, "episodes per iteration")
        ->check(CLI::Range(1, 4096))
        ->capture_default_str();
    inter->add_option("--steps", io.max_steps, "primitives per episode")
        ->check(CLI::Range(1, 200))
        ->capture_default_str();
    inter->add_option("--hidden", hidden, "policy width")->check(CLI::Range(16, 2048))->capture_default_str();
    inter->add_option("--lr", io.ppo.lr, "AdamW learning rate")->capture_default_str();
    inter->add_option("--reverse", io.reverse_probability, "share of stand-up episodes")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    double w_target = 3.0;
    inter
        ->add_option("--w-target", w_target,
                     "weight of the goal-marker reward (the reference's 1; see the model card)")
        ->capture_default_str();
    inter
        ->add_option("--near", io.near_probability,
                     "share of sit / lie episodes that start close with the back to the goal (curriculum)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    inter->add_option("--objects", objects.objects, "parametric training objects")->capture_default_str();
    inter
        ->add_option("--vertex-stride", io.vertex_stride, "every n-th body vertex for the penetration reward")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    inter->add_option("--seed", io.seed, "random seed")->capture_default_str();
    inter->add_option("--threads", io.threads, "CPU threads")->capture_default_str();
    inter->add_option("--save-every", io.save_every, "iterations between checkpoints")->capture_default_str();
    inter->add_flag("--resume", io.resume, "continue from the checkpoint in --out");
    std::string goal_poses_file = "models/goal_poses.json";
    inter
        ->add_option("--goal-poses", goal_poses_file,
                     "mocap goal poses (inhabit-train goal-poses); \"none\" or a missing file: built poses")
        ->capture_default_str();

    auto* poses = app.add_subcommand("goal-poses", "extract the seated and lying end poses of the dataset's "
                                                   "sit and lie clips (the goal bodies' poses)");
    std::string poses_out = "models/goal_poses.json";
    poses->add_option("--data", data_file, "dataset (inhabit-dataset)")->required();
    poses->add_option("--out", poses_out, "JSON file to write")->capture_default_str();
    CLI11_PARSE(app, argc, argv);

    if (poses->parsed()) {
        try {
            const im::MocapDataset data = im::read_dataset(data_file);
            const im::GoalPoses g = im::extract_goal_poses(data, im::BodyModel(data.body));
            im::write_goal_poses(poses_out, g);
            fmt::print("wrote {}: {} seated and {} lying poses\n", poses_out, g.sit.size(), g.lie.size());
        } catch (const std::exception& e) {
            fmt::print(stderr, "inhabit-train: {}\n", e.what());
            return 1;
        }
        return 0;
    }

    if (inter->parsed()) {
        try {
            io.action =
                action_name == "sit" ? inhabit::geometry::Action::sit : inhabit::geometry::Action::lie;
            objects.action = io.action;
            io.weights = im::InteractionRewardWeights::training(io.action);
            io.weights->target = w_target;
            const std::string name = "policy_" + action_name;
            fs::create_directories(out_dir);
            const fs::path out = fs::path(out_dir) / (name + ".pt");
            const fs::path curve = fs::path(out_dir) / (name + ".train.tsv");
            io.checkpoint = fs::path(out_dir) / (name + ".ckpt");
            const im::PrimitiveModel primitives = im::PrimitiveModel::load(inter_primitives);
            if (!data_file.empty()) {
                io.start_poses = start_poses(data_file, 4000, io.seed);
                fmt::print("{} start poses from {}\n", io.start_poses.size(), data_file);
            }
            im::GoalPoses goal_poses;
            if (goal_poses_file != "none" && fs::exists(goal_poses_file)) {
                goal_poses = im::read_goal_poses(goal_poses_file);
                objects.poses = &goal_poses;
                fmt::print("goal poses from {}: {} seated, {} lying\n", goal_poses_file,
                           goal_poses.sit.size(), goal_poses.lie.size());
            }
            const auto t0 = std::chrono::steady_clock::now();
            const std::vector<im::InteractionObject> objs =
                im::make_interaction_objects(primitives.body(), objects);
            std::size_t goals = 0;
            for (const auto& ob : objs) {
                goals += ob.goals.size();
            }
            fmt::print("{} training objects, {} goal bodies ({:.1f} s)\n", objs.size(), goals,
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            im::GaussianPolicy policy(
                im::interaction_policy_config(io.action, primitives.latent_dim(), hidden), io.seed);
            fmt::print("policy {}: {} parameters\n", policy.config().task, policy.parameters());
            std::ofstream tsv(curve, io.resume ? std::ios::app : std::ios::trunc);
            if (!io.resume) {
                tsv << "iteration\tmean_reward\tmean_return\tsuccess\tfinal_distance\tstand_up_success\t"
                       "contact_feet\ttarget\tpenetration\tapprox_kl\tkl_prior\tvalue_loss\n";
            }
            BestPolicy best(policy, out);
            const im::InteractionTrainReport report =
                im::train_interaction(policy, primitives, objs, io, [&](const im::InteractionIteration& r) {
                    fmt::print(
                        "iter {:5}/{}  reward {:6.3f}  return {:7.2f}  success {:5.1f}%  (stand up "
                        "{:5.1f}%)  final dist {:5.3f} m  kl {:.4f}  {:5.0f} prim/s  ETA {}  [feet {:.2f} "
                        "target {:.2f} pene {:.2f}]\n",
                        r.iteration, r.iterations, r.mean_reward, r.mean_return, 100.0 * r.success_rate,
                        100.0 * r.reverse_success, r.mean_final_distance, r.ppo.approx_kl, r.steps_per_second,
                        duration(r.eta_seconds), r.terms.contact_feet, r.terms.target, r.terms.penetration);
                    std::fflush(stdout);
                    tsv << fmt::format("{}\t{:.4f}\t{:.3f}\t{:.4f}\t{:.4f}\t{:.4f}\t{:.4f}\t{:.4f}\t{:.4f}\t{"
                                       ":.5f}\t{:.5f}\t{:.4f}\n",
                                       r.iteration, r.mean_reward, r.mean_return, r.success_rate,
                                       r.mean_final_distance, r.reverse_success, r.terms.contact_feet,
                                       r.terms.target, r.terms.penetration, r.ppo.approx_kl, r.ppo.kl_prior,
                                       r.ppo.value_loss);
                    tsv.flush();
                    best.offer(r.mean_final_distance, r.iteration);
                });
            best.finish("final distance", report.seconds, report.iterations.size());
        } catch (const std::exception& e) {
            fmt::print(stderr, "inhabit-train: {}\n", e.what());
            return 1;
        }
        return 0;
    }

    try {
        const std::string name = no_map ? "policy_locomotion_nomap" : "policy_locomotion";
        fs::create_directories(out_dir);
        const fs::path out = fs::path(out_dir) / (name + ".pt");
        const fs::path curve = fs::path(out_dir) / (name + ".train.tsv");
        o.checkpoint = fs::path(out_dir) / (name + ".ckpt");
        const im::PrimitiveModel primitives = im::PrimitiveModel::load(primitives_file);
        if (!data_file.empty()) {
            o.start_poses = start_poses(data_file, 4000, o.seed);
            fmt::print("{} start poses from {}\n", o.start_poses.size(), data_file);
        }
        if (!asset_folder.empty()) {
            scenes.room.asset_folder = asset_folder;
        }
        const auto t0 = std::chrono::steady_clock::now();
        const std::vector<im::TrainingScene> rooms = im::make_training_scenes(scenes);
        std::size_t legs = 0;
        for (const auto& r : rooms) {
            legs += r.legs.size();
        }
        fmt::print("{} training rooms, {} path legs ({:.1f} s)\n", rooms.size(), legs,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        im::GaussianPolicy policy(im::locomotion_policy_config(!no_map, primitives.latent_dim(), hidden),
                                  o.seed);
        fmt::print("policy {}: {} parameters\n", policy.config().task, policy.parameters());
        std::ofstream tsv(curve, o.resume ? std::ios::app : std::ios::trunc);
        if (!o.resume) {
            tsv << "iteration\tmean_reward\tmean_return\tsuccess\tmin_distance\tsteps\tapprox_kl\tkl_"
                   "prior\tvalue_loss\n";
        }
        BestPolicy best(policy, out);
        const im::LocomotionTrainReport report =
            im::train_locomotion(policy, primitives, rooms, o, [&](const im::LocomotionIteration& r) {
                fmt::print("iter {:5}/{}  reward {:6.3f}  return {:7.2f}  success {:5.1f}%  min dist {:5.2f} "
                           "m  steps {:4.1f}  "
                           "kl {:.4f}  {:5.0f} prim/s  ETA {}  [floor {:.2f} skate {:.2f} prior {:.2f} pene "
                           "{:.2f} dist {:.2f} "
                           "face {:.2f}]\n",
                           r.iteration, r.iterations, r.mean_reward, r.mean_return, 100.0 * r.success_rate,
                           r.mean_min_distance, r.mean_steps, r.ppo.approx_kl, r.steps_per_second,
                           duration(r.eta_seconds), r.terms.floor, r.terms.skate, r.terms.prior,
                           r.terms.penetration, r.terms.distance, r.terms.facing);
                std::fflush(stdout);
                tsv << fmt::format("{}\t{:.4f}\t{:.3f}\t{:.4f}\t{:.4f}\t{:.2f}\t{:.5f}\t{:.5f}\t{:.4f}\n",
                                   r.iteration, r.mean_reward, r.mean_return, r.success_rate,
                                   r.mean_min_distance, r.mean_steps, r.ppo.approx_kl, r.ppo.kl_prior,
                                   r.ppo.value_loss);
                tsv.flush();
                best.offer(r.mean_min_distance, r.iteration);
            });
        best.finish("goal distance", report.seconds, report.iterations.size());
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit-train: {}\n", e.what());
        return 1;
    }
    return 0;
}
