// inhabit-primitives: trains the motion primitive models and measures them.
//   inhabit-primitives train --data mocap.inhds --task locomotion --out models/ [--epochs N] [--resume]
//   inhabit-primitives eval  --model models/primitives_locomotion.pt --data mocap.inhds
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/primitives.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>

#include "tool_util.hpp"

namespace im = inhabit::motion;
namespace fs = std::filesystem;

namespace {

using inhabit::tools::duration;

std::string eval_table(const im::EvalReport& e)
{
    return fmt::format(
        "| metric | value |\n|---|---|\n"
        "| held-out windows | {} |\n"
        "| reconstruction, one primitive: mean marker error [m] | {:.4f} |\n"
        "| rollout of 8 primitives on its own output: mean marker error [m] | {:.4f} |\n"
        "| random rollouts ({} primitives, z ~ N(0, I)): foot contact (§8) | {:.3f} |\n"
        "| random rollouts: foot skating [m/s] | {:.3f} |\n"
        "| random rollouts: pelvis height min / max [m] | {:.2f} / {:.2f} |\n"
        "| diversity: mean pairwise marker distance of 16 rollouts of 8 primitives [m] | {:.3f} |\n",
        e.windows, e.reconstruction, e.rollout, e.random_primitives, e.foot_contact, e.foot_skating,
        e.pelvis_min, e.pelvis_max, e.diversity);
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"Train and evaluate Inhabit's motion primitive models"};
    app.require_subcommand(1);
    auto* train = app.add_subcommand("train", "train a model on a dataset written by inhabit-dataset");
    auto* eval =
        app.add_subcommand("eval", "print the quality table of a model on a dataset's held-out subjects");
    std::string data_file, out_dir = "models", task_name = "locomotion", model_file;
    im::TrainOptions o;
    std::uint64_t eval_seed = 7;
    int hidden = 256, latent = 128;
    for (auto* c : {train, eval}) {
        c->add_option("--data", data_file, "dataset file (inhabit-dataset)")->required();
        c->add_option("--threads", o.threads, "CPU threads (0: all)")->capture_default_str();
    }
    train->add_option("--task", task_name, "locomotion or interaction")->capture_default_str();
    train->add_option("--out", out_dir, "folder for the weights, the model card and the checkpoint")
        ->capture_default_str();
    train->add_option("--epochs", o.epochs, "epochs")->check(CLI::Range(1, 100000))->capture_default_str();
    train->add_option("--batch", o.batch, "batch size")->check(CLI::Range(1, 4096))->capture_default_str();
    train->add_option("--lr", o.lr, "Adam learning rate")->capture_default_str();
    train
        ->add_option("--lr-constant", o.lr_constant_epochs, "epochs at the full rate before the linear decay")
        ->capture_default_str();
    train->add_option("--seed", o.seed, "random seed")->capture_default_str();
    train->add_option("--hidden", hidden, "GRU / MLP width (reference: 256)")
        ->check(CLI::Range(16, 1024))
        ->capture_default_str();
    train->add_option("--latent", latent, "latent size (reference: 128)")
        ->check(CLI::Range(4, 512))
        ->capture_default_str();
    train->add_option("--save-every", o.save_every, "epochs between checkpoints")->capture_default_str();
    train->add_flag("--resume", o.resume, "continue from the checkpoint in --out");
    std::string init_file;
    train->add_option("--init", init_file, "start from these weights (stage 2 starts from stage 1)");
    train->add_flag("--rollout", o.rollout,
                    "stage 2: fine-tune on chained primitives along 100-frame sequences");
    train->add_option("--rollout-primitives", o.rollout_primitives, "primitives chained per sequence")
        ->check(CLI::Range(1, 12))
        ->capture_default_str();
    eval->add_option("--model", model_file, "model weights (.pt)")->required();
    eval->add_option("--seed", eval_seed, "random seed of the rollouts")->capture_default_str();
    CLI11_PARSE(app, argc, argv);

    try {
        const auto t0 = std::chrono::steady_clock::now();
        const im::MocapDataset data = im::read_dataset(data_file);
        if (*eval) {
            im::PrimitiveModel::set_threads(o.threads);
            const im::PrimitiveModel model = im::PrimitiveModel::load(model_file);
            fmt::print("{} model {} on {} (held-out subjects)\n\n", im::to_string(model.task()), model_file,
                       data_file);
            fmt::print("{}", eval_table(im::evaluate_primitives(model, data, eval_seed)));
            return 0;
        }
        const im::PrimitiveTask task = im::parse_task(task_name);
        fs::create_directories(out_dir);
        const fs::path weights = fs::path(out_dir) / fmt::format("primitives_{}.pt", task_name);
        o.checkpoint =
            fs::path(out_dir) / fmt::format("primitives_{}{}.ckpt", task_name, o.rollout ? "_rollout" : "");
        im::PrimitiveModel model = init_file.empty()
                                       ? im::PrimitiveModel(task, data.body, hidden, latent, o.seed)
                                       : im::PrimitiveModel::load(init_file);
        if (model.task() != task) {
            throw im::MotionError(fmt::format("--init {} is a {} model, not {}", init_file,
                                              im::to_string(model.task()), task_name));
        }
        hidden = model.hidden_dim();
        latent = model.latent_dim();
        // Stage 2 keeps the record of stage 1: its card's command goes into the new card.
        std::string stage1;
        if (!init_file.empty()) {
            std::ifstream in(fs::path(init_file).replace_extension(".md"));
            const std::string text((std::istreambuf_iterator<char>(in)), {});
            const auto a = text.find("```sh\n");
            const auto b = a == std::string::npos ? a : text.find("```", a + 6);
            if (b != std::string::npos) {
                stage1 = text.substr(a + 6, b - a - 6);
            }
            const auto c = text.find("## Training\n");
            if (c != std::string::npos && text.find("Stage 1", c) != std::string::npos) {
                stage1 = text.substr(a + 6, b - a - 6); // already a two-stage card: keep its first command
            }
        }
        fmt::print("Training the {} primitive model ({} parameters) on {}\n", task_name, model.parameters(),
                   data_file);
        const im::TrainReport r = im::train_primitives(model, data, o, [](const im::EpochReport& e) {
            fmt::print(
                "epoch {:4}/{}  loss {:.4f} (rec {:.4f} td {:.4f} pose {:.4f} kl {:.4f})  val rec {:.4f}  "
                "{:6.0f} samples/s  ETA {}\n",
                e.epoch, e.epochs, e.loss, e.rec, e.td, e.pose, e.kld, e.val_rec, e.samples_per_second,
                duration(e.eta_seconds));
            std::fflush(stdout);
        });
        model.save(weights);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        fmt::print("Wrote {} ({:.1f} MB) after {}; evaluating…\n", weights.string(),
                   static_cast<double>(fs::file_size(weights)) / 1e6, duration(wall));
        const im::EvalReport e = im::evaluate_primitives(model, data, eval_seed);
        const std::string table = eval_table(e);
        fmt::print("\n{}", table);

        // The model card: what it was trained on, how, and how good it is.
        std::string cmd;
        for (int i = 0; i < argc; ++i) {
            cmd += (i ? " " : "") + std::string(argv[i]);
        }
        std::size_t clips = 0, mirrored = 0;
        for (const auto& c : data.clips) {
            clips += c.variant.empty();
            mirrored += !c.variant.empty();
        }
        std::ofstream card(fs::path(out_dir) / fmt::format("primitives_{}.md", task_name));
        card << fmt::format(
            "# Motion primitive model: {task}\n\n"
            "A conditional VAE over one motion primitive (10 frames at 40 fps): from a 1- or 2-frame seed of "
            "67 SSM2\n"
            "markers in the canonical body frame and a {latent}-d latent, it generates the next 9 or 8 "
            "frames as poses of\n"
            "the canonical body (root + 6D joint rotations), whose markers follow by forward kinematics. "
            "Architecture\n"
            "after the reference's GAMMA MPVAE (GRU seed and future encoders, residual GRU decoder; hidden "
            "{hidden},\n"
            "latent {latent}); one network serves both seed lengths. Weights: `primitives_{task}.pt` "
            "({params} parameters).\n\n"
            "## Data\n\n"
            "`{data}`: CMU motion capture (mocap.cs.cmu.edu; see ../shared/data/mocap/README.md), {clips} "
            "clips\n"
            "retargeted onto the default body (1.75 m) plus {aug} augmented copies (left-right mirror, "
            "playback\n"
            "speed); {units}, held-out subjects for validation.\n"
            "Task selection: {sel}.\n\n"
            "## Command\n\n{stage1}```sh\n{cmd}\n```\n\n"
            "Epochs {epochs}, batch {batch}, Adam lr {lr} (constant for {fix} epochs, then linear to 0), "
            "losses: marker L1\n"
            "+ {wtd} × frame-difference L1 + {wp} × pose-feature L1 + {wk} × robust KL; seed {seed}; wall "
            "time {wall}.\n"
            "Final training loss {loss:.4f}, validation marker L1 {vrec:.4f} m.\n\n"
            "## Quality (`inhabit-primitives eval --model primitives_{task}.pt --data {data}`)\n\n{table}\n"
            "## What it cannot do\n\n"
            "- It has seen about {minutes:.1f} minutes of captured motion: mostly straight walking by a few "
            "subjects, walking\n"
            "  turns, sitting on stools and one chair, one lie-down on the floor. Running, stairs, "
            "carrying,\n"
            "  sitting on sofas or beds and lying on furniture are outside its data.\n"
            "{rollout_note}"
            "- The body is the project's own (no SMPL-X); shapes other than the default are untested.\n",
            fmt::arg("task", task_name), fmt::arg("params", model.parameters()), fmt::arg("hidden", hidden),
            fmt::arg("latent", latent), fmt::arg("data", data_file), fmt::arg("clips", clips),
            fmt::arg("aug", mirrored),
            fmt::arg(
                "units",
                o.rollout
                    ? fmt::format(
                          "{} training and {} validation sequences of 100 frames (8 chained primitives each)",
                          r.train_windows, r.validation_windows)
                    : fmt::format("{} training and {} validation windows of 10 frames", r.train_windows,
                                  r.validation_windows)),
            fmt::arg("sel", task == im::PrimitiveTask::locomotion
                                ? "windows labelled neither sit, stand_up nor lie"
                                : "all windows (walking to the seat is part of sitting)"),
            fmt::arg(
                "stage1",
                stage1.empty()
                    ? std::string()
                    : "Stage 1 (one primitive at a time):\n\n```sh\n" + stage1 +
                          "```\n\nStage 2 (chained primitives, reference §1.3 rollout fine-tuning):\n\n"),
            fmt::arg("cmd", cmd), fmt::arg("epochs", o.epochs), fmt::arg("batch", o.batch),
            fmt::arg("lr", o.lr), fmt::arg("fix", o.lr_constant_epochs), fmt::arg("wtd", o.weight_td),
            fmt::arg("wp", o.weight_pose), fmt::arg("wk", o.weight_kld), fmt::arg("seed", o.seed),
            fmt::arg("wall", duration(wall)), fmt::arg("loss", r.epochs.empty() ? 0.0 : r.epochs.back().loss),
            fmt::arg("vrec", r.epochs.empty() ? 0.0 : r.epochs.back().val_rec), fmt::arg("table", table),
            fmt::arg("rollout_note",
                     o.rollout ? std::string("- Long random rollouts still drift (see the pelvis range "
                                             "above): nothing in the model knows where the floor is.\n")
                               : std::string("- No rollout fine-tuning (reference §1.3): long random "
                                             "rollouts drift more than the reference's.\n")),
            fmt::arg("minutes", (data.seconds(0x3f, false) + data.seconds(0x3f, true)) / 60.0));
        return 0;
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit-primitives: {}\n", e.what());
        return 1;
    }
}
