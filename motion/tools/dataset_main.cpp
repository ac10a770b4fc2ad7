// inhabit-dataset: reads a folder of BVH clips with INDEX.tsv files (../shared/data/mocap or your
// own), retargets them onto the canonical body and writes the training dataset; prints what it
// read, hours per category, the foot-contact score of the ground truth, and what it rejected.
#include <inhabit/motion/dataset.hpp>
#include <inhabit/motion/error.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <bit>
#include <exception>
#include <filesystem>

namespace im = inhabit::motion;

int main(int argc, char** argv)
{
    CLI::App app{"Build the motion-primitive training dataset from BVH mocap clips"};
    std::string folder = INHABIT_SHARED_DIR "/data/mocap";
    std::string out = "mocap.inhds";
    im::DatasetOptions options;
    app.add_option("--mocap", folder, "folder with BVH files and INDEX.tsv files (searched recursively)")
        ->capture_default_str();
    app.add_option("-o,--out", out, "dataset file to write")->capture_default_str();
    app.add_option("--validation-subjects", options.validation_subjects,
                   "subjects held out for validation, comma-separated")
        ->delimiter(',')
        ->capture_default_str();
    app.add_option("--height", options.body.height, "canonical body height [m]")
        ->check(CLI::Range(1.4, 2.1))
        ->capture_default_str();
    app.add_option("--build", options.body.build, "canonical body build, -1 slim .. 1 heavy")
        ->check(CLI::Range(-1.0, 1.0))
        ->capture_default_str();
    app.add_option("--stride", options.primitive_stride, "frames between primitive windows (10: no overlap)")
        ->check(CLI::Range(1, 10))
        ->capture_default_str();
    app.add_flag("--mirror", options.mirror, "add each clip's left-right mirror image");
    app.add_option("--speeds", options.speeds,
                   "playback speed factors, comma-separated (1 is the clip itself)")
        ->delimiter(',')
        ->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    try {
        fmt::print("Reading {}\n", folder);
        const im::MocapDataset d =
            im::build_dataset(folder, options, [](const std::string& line) { fmt::print("  {}\n", line); });
        fmt::print("\n{} clips read, {} rejected; {} primitive windows (10 frames), {} sequence windows (100 "
                   "frames) at {} fps\n",
                   d.clips.size(), d.rejected.size(), d.primitives.size(), d.sequences.size(), d.fps);
        fmt::print("\n| category | train [h] | validation [h] | train [min] | validation [min] "
                   "|\n|---|---|---|---|---|\n");
        for (int b = 0; b < im::kNumLabels; ++b) {
            const double t = d.seconds(1u << b, false), v = d.seconds(1u << b, true);
            fmt::print("| {} | {:.4f} | {:.4f} | {:.1f} | {:.1f} |\n", im::label_name(b), t / 3600, v / 3600,
                       t / 60, v / 60);
        }
        double contact = 0.0, frames = 0.0;
        for (const auto& c : d.clips) {
            contact += c.foot_contact * c.frames;
            frames += c.frames;
        }
        fmt::print("\nFoot contact (reference §8) of the retargeted clips, frame-weighted mean: {:.3f}\n",
                   frames > 0 ? contact / frames : 0.0);
        for (int b = 0; b < im::kNumLabels; ++b) {
            double c = 0.0, n = 0.0;
            for (const auto& clip : d.clips) {
                if (clip.category == (1u << b)) {
                    c += clip.foot_contact * clip.frames;
                    n += clip.frames;
                }
            }
            if (n > 0) {
                fmt::print("  clips of category {:10}: {:.3f}\n", im::label_name(b), c / n);
            }
        }
        if (!d.rejected.empty()) {
            fmt::print("\nRejected:\n");
            for (const auto& r : d.rejected) {
                fmt::print("  {}\n", r);
            }
        }
        im::write_dataset(out, d);
        fmt::print("\nWrote {} ({:.1f} MB)\n", out,
                   static_cast<double>(std::filesystem::file_size(out)) / 1e6);
        return d.clips.empty() ? 1 : 0;
    } catch (const std::exception& e) {
        fmt::print(stderr, "inhabit-dataset: {}\n", e.what());
        return 1;
    }
}
