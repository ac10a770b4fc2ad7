#pragma once
// Learned motion primitives: a conditional VAE that, from a 1- or 2-frame seed (67 markers in the
// canonical frame of the first seed frame) and a latent z, generates the next 9 or 8 frames
// (0.25 s at 40 fps) as poses of the canonical body, with their markers. z ~ N(0, I) gives random
// plausible motion; the policies choose z. One network serves both seed lengths.
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/dataset.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string_view>
#include <vector>

namespace inhabit::motion {

enum class PrimitiveTask { locomotion, interaction };
std::string_view to_string(PrimitiveTask t);
/// Throws MotionError for an unknown name.
PrimitiveTask parse_task(std::string_view name);

inline constexpr int kPrimitiveFrames = 10; // seed + generated
using RowMatrixf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct TrainOptions;
struct TrainReport;
struct EpochReport;

class PrimitiveModel {
public:
    /// A new, randomly initialised model (deterministic given `seed`).
    explicit PrimitiveModel(PrimitiveTask task = PrimitiveTask::locomotion, const BodyShape& body = {},
                            int hidden = 256, int latent = 128, std::uint64_t seed = 1);
    /// Throws MotionError naming the file if it is missing, damaged or not a primitive model.
    static PrimitiveModel load(const std::filesystem::path& file);
    void save(const std::filesystem::path& file) const;
    ~PrimitiveModel();
    PrimitiveModel(PrimitiveModel&&) noexcept;
    PrimitiveModel& operator=(PrimitiveModel&&) noexcept;

    PrimitiveTask task() const;
    int latent_dim() const;
    int hidden_dim() const;
    const BodyModel& body() const;
    std::size_t parameters() const;
    /// Intra-op threads of the CPU kernels (process-wide).
    static void set_threads(int threads);

    struct Output {
        RowMatrixf poses;   // B × (T·135): pose features per generated frame
        RowMatrixf markers; // B × (T·201)
    };
    /// Decodes B primitives in one call. `seed_markers`: B × (S·201), S = seed_frames ∈ {1, 2};
    /// `seed_pose`: B × 135, the last seed frame's pose features; `z`: B × latent. Everything in
    /// the canonical frame of the first seed frame; T = 10 − S generated frames.
    void decode(const RowMatrixf& seed_markers, int seed_frames, const RowMatrixf& seed_pose,
                const RowMatrixf& z, Output& out) const;

    struct Impl; // opaque: libtorch stays out of this header

private:
    std::unique_ptr<Impl> impl_;
    friend TrainReport train_primitives(PrimitiveModel&, const MocapDataset&, const TrainOptions&,
                                        const std::function<void(const EpochReport&)>&);
    friend struct PrimitiveAccess;
};

struct TrainOptions {
    int epochs = 100;
    int batch = 64;
    double lr = 5e-4;
    int lr_constant_epochs = 20; // then linear decay to 0 (reference §1.4 shape)
    double weight_td = 3.0;      // frame-to-frame marker differences (reference)
    double weight_pose = 1.0;    // pose features (ours: the decoder predicts poses)
    double weight_kld = 1.0;     // robust KL (reference)
    int threads = 0;             // 0: all hardware threads
    std::uint64_t seed = 1;
    int save_every = 10;              // epochs between checkpoints
    std::filesystem::path checkpoint; // empty: no checkpoints
    bool resume = false;              // continue from `checkpoint` if it exists
    int max_steps_per_epoch = 0;      // 0: all batches (tests use a few)
    /// Stage 2 (reference §1.3): fine-tune on the 100-frame sequences, chaining `rollout_primitives`
    /// primitives, each seeded with the previous one's last two generated frames (detached) in
    /// their own canonical frame, against the true motion re-expressed in that frame.
    bool rollout = false;
    int rollout_primitives = 8;
};

struct EpochReport {
    int epoch = 0, epochs = 0;
    double loss = 0, rec = 0, td = 0, pose = 0, kld = 0; // training means
    double val_rec = 0;                                  // validation marker L1 (posterior mean z)
    double samples_per_second = 0;
    double eta_seconds = 0;
};

struct TrainReport {
    std::vector<EpochReport> epochs;
    std::size_t train_windows = 0, validation_windows = 0;
    double seconds = 0;
    int first_epoch = 1; // > 1 when resumed
};

/// Windows of the dataset a task trains on: locomotion — windows labelled neither sit, stand_up
/// nor lie; interaction — all of them (walking up to the seat is part of sitting).
std::vector<std::size_t> task_windows(const MocapDataset& data, PrimitiveTask task, bool validation);

/// Trains on the dataset's primitive windows (held-out subjects for validation). Deterministic
/// given the seed and the thread count. Throws MotionError if the task has no windows.
TrainReport train_primitives(PrimitiveModel& model, const MocapDataset& data, const TrainOptions& options,
                             const std::function<void(const EpochReport&)>& progress = {});

struct EvalReport {
    std::size_t windows = 0;
    double reconstruction = 0; // mean marker distance [m], one primitive, posterior mean z
    double rollout = 0;        // the same over 8 chained primitives fed their own output
    double foot_contact = 0;   // reference §8, random rollouts
    double foot_skating =
        0; // [m/s] mean horizontal speed of the lowest foot joint when it is within 5 cm of the floor
    double pelvis_min = 0, pelvis_max = 0; // [m] pelvis height over the random rollouts
    double diversity = 0;                  // [m] mean pairwise marker distance of rollouts from one seed
    int random_primitives = 0;
};

/// Quality on held-out subjects: reconstruction, 8-primitive rollouts, `random_primitives` random
/// primitives from real seeds, and the diversity of `diversity_samples` rollouts from one seed.
EvalReport evaluate_primitives(const PrimitiveModel& model, const MocapDataset& data, std::uint64_t seed,
                               int random_primitives = 400, int diversity_samples = 16);

/// Chains `primitives` primitives from a world-space seed (1 or 2 frames) with z ~ N(0, I);
/// returns the seed followed by the generated frames, world space, 40 fps.
Motion rollout(const PrimitiveModel& model, const std::vector<Pose>& seed, int primitives,
               std::uint64_t rng_seed);

} // namespace inhabit::motion
