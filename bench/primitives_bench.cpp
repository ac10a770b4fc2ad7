// Motion primitive decode benchmark: one batched decode of 128 latents for one primitive (seed
// encoding, 8 decoder steps, forward kinematics to markers) — the unit of the tree search — on one
// core, against 128 decodes of one latent each measured in the same run. Prints a markdown table.
//   build/release/bin/inhabit-bench-primitives [--model models/primitives_locomotion.pt] [--reps 50]
#include <inhabit/motion/primitives.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <vector>

namespace im = inhabit::motion;
using Clock = std::chrono::steady_clock;

namespace {
double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}
} // namespace

int main(int argc, char** argv)
{
    CLI::App app("Motion primitive decode benchmark");
    std::string model_file = INHABIT_SOURCE_DIR "/models/primitives_locomotion.pt";
    int reps = 50;
    app.add_option("--model", model_file, "weights; a fresh model of the default size if missing")->capture_default_str();
    app.add_option("--reps", reps, "repetitions (median reported)")->check(CLI::Range(3, 10000));
    CLI11_PARSE(app, argc, argv);

    const bool trained = std::filesystem::exists(model_file);
    const im::PrimitiveModel model = trained ? im::PrimitiveModel::load(model_file) : im::PrimitiveModel();
    const im::BodyModel& body = model.body();
    const im::Pose rest = im::Pose::rest(body.skeleton());
    const im::Markers m = body.markers(body.joints(rest));
    const int batch = 128;
    im::RowMatrixf seed(batch, 2 * 201), pose(batch, im::kPoseFeatures);
    for (int r = 0; r < batch; ++r) {
        for (int k = 0; k < 2; ++k) {
            for (int i = 0; i < 67; ++i) {
                for (int c = 0; c < 3; ++c) {
                    seed(r, k * 201 + 3 * i + c) = static_cast<float>(m(c, i));
                }
            }
        }
        pose.row(r) = im::pose_to_features(rest).cast<float>().transpose();
    }
    const im::RowMatrixf z = im::RowMatrixf::Random(batch, model.latent_dim());
    im::PrimitiveModel::Output out;

    fmt::print("Model: {} ({} parameters, hidden {}, latent {})\n\n", trained ? model_file : "fresh (untrained) default-size model",
               model.parameters(), model.hidden_dim(), model.latent_dim());
    fmt::print("| threads | batched: 128 latents, one call [ms] | 128 calls of one latent [ms] | sequential / batched | per latent [µs] |\n");
    fmt::print("|---|---|---|---|---|\n");
    for (const int threads : {1, 2}) {
        im::PrimitiveModel::set_threads(threads);
        model.decode(seed, 2, pose, z, out); // warm up
        std::vector<double> batched, single;
        for (int r = 0; r < reps; ++r) {
            const auto t0 = Clock::now();
            model.decode(seed, 2, pose, z, out);
            batched.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        }
        for (int r = 0; r < std::max(3, reps / 10); ++r) {
            const auto t0 = Clock::now();
            for (int b = 0; b < batch; ++b) {
                model.decode(seed.row(b), 2, pose.row(b), z.row(b), out);
            }
            single.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        }
        const double mb = median(batched), ms = median(single);
        fmt::print("| {} | {:.2f} | {:.1f} | {:.1f}x | {:.1f} |\n", threads, mb, ms, ms / mb, 1000.0 * mb / batch);
    }
    return 0;
}
