#include <inhabit/motion/error.hpp>
#include <inhabit/motion/primitives.hpp>
#include <inhabit/motion/retarget.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <dlfcn.h>
#include <random>
#include <thread>

#include "primitive_net.hpp"
#include "seed.hpp"

namespace inhabit::motion {

namespace {
constexpr std::int64_t file_version = 1;
using Clock = std::chrono::steady_clock;
using torch::indexing::Slice;
} // namespace

std::string_view to_string(PrimitiveTask t)
{
    return t == PrimitiveTask::locomotion ? "locomotion" : "interaction";
}

PrimitiveTask parse_task(std::string_view name)
{
    if (name == "locomotion") {
        return PrimitiveTask::locomotion;
    }
    if (name == "interaction") {
        return PrimitiveTask::interaction;
    }
    throw MotionError(fmt::format("unknown primitive task '{}' (locomotion or interaction)", name));
}

struct PrimitiveModel::Impl {
    PrimitiveTask task;
    BodyModel body;
    mutable detail::PrimitiveNet net; // torch's forward is non-const; inference changes nothing
    detail::BodyFk fk;
    Impl(PrimitiveTask t, const BodyShape& shape, const detail::NetConfig& c)
        : task(t), body(shape), net(c), fk(body)
    {
    }
};

// Internal access for the training and evaluation code in this file.
struct PrimitiveAccess {
    static PrimitiveModel::Impl& impl(PrimitiveModel& m) { return *m.impl_; }
    static const PrimitiveModel::Impl& impl(const PrimitiveModel& m) { return *m.impl_; }
};

PrimitiveModel::PrimitiveModel(PrimitiveTask task, const BodyShape& body, int hidden, int latent,
                               std::uint64_t seed)
{
    if (hidden < 8 || hidden > 4096 || latent < 1 || latent > 1024) {
        throw MotionError(
            fmt::format("primitive model: hidden {} and latent {} are out of range", hidden, latent));
    }
    torch::manual_seed(seed);
    impl_ = std::make_unique<Impl>(task, body, detail::NetConfig{hidden, latent});
    impl_->net->eval();
}

PrimitiveModel::~PrimitiveModel() = default;
PrimitiveModel::PrimitiveModel(PrimitiveModel&&) noexcept = default;
PrimitiveModel& PrimitiveModel::operator=(PrimitiveModel&&) noexcept = default;

PrimitiveTask PrimitiveModel::task() const
{
    return impl_->task;
}
int PrimitiveModel::latent_dim() const
{
    return impl_->net->config.latent;
}
int PrimitiveModel::hidden_dim() const
{
    return impl_->net->config.hidden;
}
const BodyModel& PrimitiveModel::body() const
{
    return impl_->body;
}

std::size_t PrimitiveModel::parameters() const
{
    std::size_t n = 0;
    for (const auto& p : impl_->net->parameters()) {
        n += static_cast<std::size_t>(p.numel());
    }
    return n;
}

void PrimitiveModel::set_threads(int threads)
{
    // libtorch parallelises with OpenMP and Debian's libtorch calls OpenBLAS, which keeps a thread
    // pool of its own: together they oversubscribe the cores (training measured 4-10x slower).
    // OpenBLAS gets one thread per caller; it is looked up at run time so nothing links to it.
    using SetThreads = void (*)(int);
    if (auto* f = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
        f(1);
    }
    torch::set_num_threads(threads > 0 ? threads
                                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
}

void PrimitiveModel::save(const std::filesystem::path& file) const
{
    try {
        torch::serialize::OutputArchive a;
        impl_->net->save(a);
        const BodyShape& s = impl_->body.skeleton().shape;
        a.write("inhabit_config",
                torch::tensor({static_cast<double>(file_version), static_cast<double>(impl_->task),
                               static_cast<double>(hidden_dim()), static_cast<double>(latent_dim()), s.height,
                               s.build},
                              torch::kFloat64));
        a.save_to(file.string());
    } catch (const c10::Error& e) {
        throw MotionError(
            fmt::format("cannot write primitive model '{}': {}", file.string(), e.what_without_backtrace()));
    }
}

PrimitiveModel PrimitiveModel::load(const std::filesystem::path& file)
{
    if (!std::filesystem::exists(file)) {
        throw MotionError(fmt::format("primitive model '{}' does not exist", file.string()));
    }
    try {
        torch::serialize::InputArchive a;
        a.load_from(file.string());
        torch::Tensor config;
        if (!a.try_read("inhabit_config", config) || config.numel() != 6) {
            throw MotionError(
                fmt::format("'{}' is not an Inhabit primitive model (no configuration)", file.string()));
        }
        const auto c = config.to(torch::kFloat64);
        const auto version = static_cast<std::int64_t>(c[0].item<double>());
        if (version != file_version) {
            throw MotionError(fmt::format("primitive model '{}' has format version {}, this build reads {}",
                                          file.string(), version, file_version));
        }
        const int task = static_cast<int>(c[1].item<double>());
        if (task != 0 && task != 1) {
            throw MotionError(fmt::format("primitive model '{}' names an unknown task", file.string()));
        }
        PrimitiveModel m(static_cast<PrimitiveTask>(task),
                         BodyShape{c[4].item<double>(), c[5].item<double>()},
                         static_cast<int>(c[2].item<double>()), static_cast<int>(c[3].item<double>()));
        m.impl_->net->load(a);
        m.impl_->net->eval();
        return m;
    } catch (const c10::Error& e) {
        throw MotionError(fmt::format("primitive model '{}' is damaged or of another shape: {}",
                                      file.string(), e.what_without_backtrace()));
    }
}

void PrimitiveModel::decode(const RowMatrixf& seed_markers, int seed_frames, const RowMatrixf& seed_pose,
                            const RowMatrixf& z, Output& out) const
{
    const Eigen::Index b = seed_markers.rows();
    if (seed_frames != 1 && seed_frames != 2) {
        throw MotionError(fmt::format("primitive decode: {} seed frames (1 or 2)", seed_frames));
    }
    if (seed_markers.cols() != seed_frames * detail::kMarkerFeatures || seed_pose.rows() != b ||
        seed_pose.cols() != kPoseFeatures || z.rows() != b || z.cols() != latent_dim()) {
        throw MotionError(fmt::format(
            "primitive decode: shapes {}x{}, {}x{}, {}x{} do not fit {} seed frame(s) and latent {}",
            seed_markers.rows(), seed_markers.cols(), seed_pose.rows(), seed_pose.cols(), z.rows(), z.cols(),
            seed_frames, latent_dim()));
    }
    if (!seed_markers.allFinite() || !seed_pose.allFinite() || !z.allFinite()) {
        throw MotionError("primitive decode: NaN or infinite input");
    }
    const int t = kPrimitiveFrames - seed_frames;
    const torch::NoGradGuard no_grad;
    const c10::InferenceMode inference;
    auto& net = impl_->net;
    const torch::Tensor sm =
        torch::from_blob(const_cast<float*>(seed_markers.data()), {b, seed_frames, detail::kMarkerFeatures});
    const torch::Tensor sp = torch::from_blob(const_cast<float*>(seed_pose.data()), {b, kPoseFeatures});
    const torch::Tensor zz = torch::from_blob(const_cast<float*>(z.data()), {b, latent_dim()});
    const torch::Tensor hx = net->seed_state(sm);
    const torch::Tensor poses = net->decode(hx, zz, sp, t).contiguous(); // [B, T, 135]
    const torch::Tensor markers =
        impl_->fk.markers(poses.reshape({b * t, kPoseFeatures})).contiguous(); // [B·T, 67, 3]
    out.poses.resize(b, t * kPoseFeatures);
    out.markers.resize(b, t * detail::kMarkerFeatures);
    std::copy_n(poses.data_ptr<float>(), out.poses.size(), out.poses.data());
    std::copy_n(markers.data_ptr<float>(), out.markers.size(), out.markers.data());
}

// ---------------------------------------------------------------------------------------------
// Training

namespace {

// Which windows a task learns from: locomotion leaves out sitting, standing up and lying.
bool in_task(PrimitiveTask task, std::uint32_t labels)
{
    return task != PrimitiveTask::locomotion || !(labels & (label::sit | label::stand_up | label::lie));
}

} // namespace

std::vector<std::size_t> task_windows(const MocapDataset& data, PrimitiveTask task, bool validation)
{
    std::vector<std::size_t> out;
    for (std::size_t w = 0; w < data.primitives.windows.size(); ++w) {
        const auto& win = data.primitives.windows[w];
        if (win.validation == validation && in_task(task, win.labels)) {
            out.push_back(w);
        }
    }
    return out;
}

namespace {

struct WindowTensors {
    torch::Tensor markers; // [N, 10, 201]
    torch::Tensor poses;   // [N, 10, 135]
};

WindowTensors gather(const MocapDataset& data, const std::vector<std::size_t>& ids)
{
    const auto n = static_cast<std::int64_t>(ids.size());
    WindowTensors t{torch::empty({n, kPrimitiveFrames, detail::kMarkerFeatures}),
                    torch::empty({n, kPrimitiveFrames, kPoseFeatures})};
    const std::size_t mstride = static_cast<std::size_t>(kPrimitiveFrames * detail::kMarkerFeatures);
    const std::size_t pstride = static_cast<std::size_t>(kPrimitiveFrames * kPoseFeatures);
    float* m = t.markers.data_ptr<float>();
    float* p = t.poses.data_ptr<float>();
    for (std::size_t i = 0; i < ids.size(); ++i) {
        std::copy_n(data.primitives.markers.data() + ids[i] * mstride, mstride, m + i * mstride);
        std::copy_n(data.primitives.poses.data() + ids[i] * pstride, pstride, p + i * pstride);
    }
    return t;
}

struct Losses {
    torch::Tensor total, rec, td, pose, kld;
    torch::Tensor predicted; // [B, T, 135] generated pose features
};

Losses loss_of(PrimitiveModel::Impl& m, const torch::Tensor& markers, const torch::Tensor& poses,
               int seed_frames, const TrainOptions& o, bool sample)
{
    const int t = kPrimitiveFrames - seed_frames;
    const auto b = markers.size(0);
    const torch::Tensor seed = markers.index({Slice(), Slice(0, seed_frames)});
    const torch::Tensor future = markers.index({Slice(), Slice(seed_frames, torch::indexing::None)});
    const torch::Tensor future_pose = poses.index({Slice(), Slice(seed_frames, torch::indexing::None)});
    const torch::Tensor last_pose = poses.select(1, seed_frames - 1);
    const torch::Tensor hx = m.net->seed_state(seed);
    const auto [mu, logvar] = m.net->posterior(hx, future);
    const torch::Tensor z = sample ? mu + torch::randn_like(mu) * torch::exp(0.5 * logvar) : mu;
    const torch::Tensor pred_pose = m.net->decode(hx, z, last_pose, t);
    const torch::Tensor pred =
        m.fk.markers(pred_pose.reshape({b * t, kPoseFeatures})).reshape({b, t, detail::kMarkerFeatures});
    Losses l;
    l.rec = (pred - future).abs().mean();
    const torch::Tensor last = seed.select(1, seed_frames - 1).unsqueeze(1);
    const torch::Tensor d_pred = torch::diff(torch::cat({last, pred}, 1), 1, 1);
    const torch::Tensor d_true = torch::diff(torch::cat({last, future}, 1), 1, 1);
    l.td = (d_pred - d_true).abs().mean();
    l.pose = (pred_pose - future_pose).abs().mean();
    const torch::Tensor kl = 0.5 * (-1 - logvar + mu.pow(2) + logvar.exp()).mean();
    l.kld = torch::sqrt(1 + kl.pow(2)) - 1; // robust KL, as the reference
    l.total = l.rec + o.weight_td * l.td + o.weight_pose * l.pose + o.weight_kld * l.kld;
    l.predicted = pred_pose;
    return l;
}

// Canonical frames (reference §0.1) of a batch from joint positions [B, 22, 3]: R [B, 3, 3] with
// columns x, y, z, and the origin T [B, 3].
std::pair<torch::Tensor, torch::Tensor> canonical_frames(const torch::Tensor& joints)
{
    const torch::Tensor t = joints.select(1, index(Joint::pelvis));
    torch::Tensor x = joints.select(1, index(Joint::right_hip)) - joints.select(1, index(Joint::left_hip));
    x = x * torch::tensor({1.0f, 1.0f, 0.0f});
    x = torch::nn::functional::normalize(x, torch::nn::functional::NormalizeFuncOptions().dim(-1).eps(1e-8));
    const torch::Tensor z = torch::tensor({0.0f, 0.0f, 1.0f}).expand_as(x);
    const torch::Tensor y = torch::cross(z, x, -1);
    return {torch::stack({x, y, z}, -1), t};
}

// Points [B, F, K, 3] into the frames: Rᵀ(p − T).
torch::Tensor points_to_local(const torch::Tensor& p, const torch::Tensor& r, const torch::Tensor& t)
{
    const auto b = p.size(0);
    return torch::matmul((p - t.view({b, 1, 1, 3})).unsqueeze(-2), r.view({b, 1, 1, 3, 3})).squeeze(-2);
}

// Pose features [B, F, 135] between frames: only the root position and rotation change.
torch::Tensor poses_to_frame(const torch::Tensor& poses, const torch::Tensor& r, const torch::Tensor& t,
                             bool to_local)
{
    const auto b = poses.size(0);
    const torch::Tensor root = poses.index({Slice(), Slice(), Slice(0, 3)});
    const torch::Tensor rot = detail::rotation_from_6d(poses.index({Slice(), Slice(), Slice(3, 9)}));
    const torch::Tensor rv = r.view({b, 1, 3, 3});
    torch::Tensor new_root, new_rot;
    if (to_local) {
        new_root = torch::matmul((root - t.view({b, 1, 3})).unsqueeze(-2), rv).squeeze(-2);
        new_rot = torch::matmul(rv.transpose(-1, -2), rot);
    } else {
        new_root = torch::matmul(rv, root.unsqueeze(-1)).squeeze(-1) + t.view({b, 1, 3});
        new_rot = torch::matmul(rv, rot);
    }
    const torch::Tensor r6 = torch::cat({new_rot.select(-1, 0), new_rot.select(-1, 1)}, -1);
    return torch::cat({new_root, r6, poses.index({Slice(), Slice(), Slice(9, torch::indexing::None)})}, -1);
}

// Stage 2 (reference §1.3): chained primitives along 100-frame sequences; each is seeded with the
// previous one's last two generated frames (detached) in their own canonical frame.
Losses rollout_loss(PrimitiveModel::Impl& m, const torch::Tensor& markers, const torch::Tensor& poses,
                    int primitives, const TrainOptions& o, bool sample)
{
    const auto b = markers.size(0);
    const auto length = markers.size(1);
    torch::Tensor seed = poses.index({Slice(), Slice(0, 2)}); // sequence frame
    Losses sum;
    int count = 0;
    for (int k = 0; k < primitives; ++k) {
        const std::int64_t t0 = static_cast<std::int64_t>(k) * 8;
        if (t0 + kPrimitiveFrames > length) {
            break;
        }
        const auto [seed_markers, seed_joints] =
            m.fk.markers_and_joints(seed.reshape({b * 2, kPoseFeatures}));
        const auto [r, t] = canonical_frames(seed_joints.reshape({b, 2, kNumJoints, 3}).select(1, 0));
        const torch::Tensor sm = points_to_local(seed_markers.reshape({b, 2, kNumMarkers, 3}), r, t)
                                     .reshape({b, 2, detail::kMarkerFeatures});
        const torch::Tensor sp = poses_to_frame(seed, r, t, true);
        const torch::Tensor fm =
            points_to_local(markers.index({Slice(), Slice(t0 + 2, t0 + kPrimitiveFrames)})
                                .reshape({b, 8, kNumMarkers, 3}),
                            r, t)
                .reshape({b, 8, detail::kMarkerFeatures});
        const torch::Tensor fp =
            poses_to_frame(poses.index({Slice(), Slice(t0 + 2, t0 + kPrimitiveFrames)}), r, t, true);
        const Losses l = loss_of(m, torch::cat({sm, fm}, 1), torch::cat({sp, fp}, 1), 2, o, sample);
        if (count == 0) {
            sum = l;
        } else {
            sum.total = sum.total + l.total;
            sum.rec = sum.rec + l.rec;
            sum.td = sum.td + l.td;
            sum.pose = sum.pose + l.pose;
            sum.kld = sum.kld + l.kld;
        }
        ++count;
        seed = poses_to_frame(l.predicted.index({Slice(), Slice(6, 8)}), r, t, false).detach();
    }
    for (torch::Tensor* v : {&sum.total, &sum.rec, &sum.td, &sum.pose, &sum.kld}) {
        *v = *v / count;
    }
    return sum;
}

WindowTensors gather_sequences(const MocapDataset& data, PrimitiveTask task, bool validation)
{
    std::vector<std::size_t> ids;
    for (std::size_t w = 0; w < data.sequences.windows.size(); ++w) {
        const auto& win = data.sequences.windows[w];
        if (win.validation == validation && in_task(task, win.labels)) {
            ids.push_back(w);
        }
    }
    const auto n = static_cast<std::int64_t>(ids.size());
    const std::int64_t len = data.sequences.length;
    WindowTensors t{torch::empty({n, len, detail::kMarkerFeatures}), torch::empty({n, len, kPoseFeatures})};
    const std::size_t ms = static_cast<std::size_t>(len * detail::kMarkerFeatures);
    const std::size_t ps = static_cast<std::size_t>(len * kPoseFeatures);
    for (std::size_t i = 0; i < ids.size(); ++i) {
        std::copy_n(data.sequences.markers.data() + ids[i] * ms, ms, t.markers.data_ptr<float>() + i * ms);
        std::copy_n(data.sequences.poses.data() + ids[i] * ps, ps, t.poses.data_ptr<float>() + i * ps);
    }
    return t;
}

} // namespace

TrainReport train_primitives(PrimitiveModel& model, const MocapDataset& data, const TrainOptions& o,
                             const std::function<void(const EpochReport&)>& progress)
{
    if (o.epochs < 1 || o.batch < 1 || !(o.lr > 0.0)) {
        throw MotionError(
            fmt::format("training: epochs {}, batch {} and lr {} must be positive", o.epochs, o.batch, o.lr));
    }
    auto& m = *model.impl_;
    const std::vector<std::size_t> train_ids = task_windows(data, m.task, false);
    const std::vector<std::size_t> val_ids = task_windows(data, m.task, true);
    if (train_ids.empty()) {
        throw MotionError(
            fmt::format("training: the dataset has no {} windows for training", to_string(m.task)));
    }
    PrimitiveModel::set_threads(o.threads);
    const WindowTensors train = o.rollout ? gather_sequences(data, m.task, false) : gather(data, train_ids);
    const WindowTensors val = o.rollout ? gather_sequences(data, m.task, true) : gather(data, val_ids);
    if (train.markers.size(0) == 0) {
        throw MotionError(
            fmt::format("training: the dataset has no {} sequences for rollout training", to_string(m.task)));
    }
    // A rollout step decodes `rollout_primitives` primitives per sequence: fewer sequences per batch.
    const int batch = o.rollout ? std::max(1, o.batch / std::max(1, o.rollout_primitives)) : o.batch;
    TrainReport report;
    report.train_windows = static_cast<std::size_t>(train.markers.size(0));
    report.validation_windows = static_cast<std::size_t>(val.markers.size(0));

    torch::optim::Adam opt(m.net->parameters(), torch::optim::AdamOptions(o.lr));
    int first = 1;
    if (o.resume && !o.checkpoint.empty() && std::filesystem::exists(o.checkpoint)) {
        try {
            torch::serialize::InputArchive a;
            a.load_from(o.checkpoint.string());
            m.net->load(a);
            torch::serialize::InputArchive oa;
            a.read("optimizer", oa);
            opt.load(oa);
            torch::Tensor ep;
            a.read("epoch", ep);
            first = static_cast<int>(ep.item<std::int64_t>()) + 1;
        } catch (const c10::Error& e) {
            throw MotionError(fmt::format("cannot resume from checkpoint '{}': {}", o.checkpoint.string(),
                                          e.what_without_backtrace()));
        }
    }
    report.first_epoch = first;
    const auto start = Clock::now();
    const auto n = train.markers.size(0);
    const std::int64_t steps_all = (n + batch - 1) / batch;
    const std::int64_t steps =
        o.max_steps_per_epoch > 0 ? std::min<std::int64_t>(steps_all, o.max_steps_per_epoch) : steps_all;
    for (int epoch = first; epoch <= o.epochs; ++epoch) {
        const double factor = 1.0 - std::max(0, epoch - 1 - o.lr_constant_epochs) /
                                        static_cast<double>(o.epochs - o.lr_constant_epochs + 1);
        for (auto& g : opt.param_groups()) {
            static_cast<torch::optim::AdamOptions&>(g.options()).lr(o.lr * factor);
        }
        // The same shuffle for an epoch whether or not the run was resumed.
        torch::manual_seed(o.seed * 1000003u + static_cast<std::uint64_t>(epoch));
        const torch::Tensor order = torch::randperm(n, torch::kLong);
        m.net->train();
        EpochReport r;
        r.epoch = epoch;
        r.epochs = o.epochs;
        const auto e0 = Clock::now();
        std::size_t seen = 0;
        for (std::int64_t s = 0; s < steps; ++s) {
            const torch::Tensor idx =
                order.index({Slice(s * batch, std::min<std::int64_t>(n, (s + 1) * batch))});
            const int seed_frames = 1 + static_cast<int>(s % 2); // both seed lengths, alternating
            const torch::Tensor bm = train.markers.index_select(0, idx),
                                bp = train.poses.index_select(0, idx);
            const Losses l = o.rollout ? rollout_loss(m, bm, bp, o.rollout_primitives, o, true)
                                       : loss_of(m, bm, bp, seed_frames, o, true);
            opt.zero_grad();
            l.total.backward();
            torch::nn::utils::clip_grad_norm_(m.net->parameters(), 10.0);
            opt.step();
            const double w = static_cast<double>(idx.size(0));
            r.loss += l.total.item<double>() * w;
            r.rec += l.rec.item<double>() * w;
            r.td += l.td.item<double>() * w;
            r.pose += l.pose.item<double>() * w;
            r.kld += l.kld.item<double>() * w;
            seen += static_cast<std::size_t>(idx.size(0));
        }
        for (double* v : {&r.loss, &r.rec, &r.td, &r.pose, &r.kld}) {
            *v /= static_cast<double>(std::max<std::size_t>(1, seen));
        }
        m.net->eval();
        if (val.markers.size(0) > 0) {
            const torch::NoGradGuard no_grad;
            double sum = 0.0;
            if (o.rollout) {
                sum = rollout_loss(m, val.markers, val.poses, o.rollout_primitives, o, false)
                          .rec.item<double>();
            } else {
                for (const int sf : {1, 2}) {
                    sum += loss_of(m, val.markers, val.poses, sf, o, false).rec.item<double>() / 2.0;
                }
            }
            r.val_rec = sum;
        }
        const double dt = std::chrono::duration<double>(Clock::now() - e0).count();
        seen *= static_cast<std::size_t>(o.rollout ? o.rollout_primitives : 1);
        r.samples_per_second = static_cast<double>(seen) / std::max(dt, 1e-9);
        const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
        r.eta_seconds = elapsed / (epoch - first + 1) * (o.epochs - epoch);
        report.epochs.push_back(r);
        if (progress) {
            progress(r);
        }
        if (!o.checkpoint.empty() && (epoch % std::max(1, o.save_every) == 0 || epoch == o.epochs)) {
            try {
                torch::serialize::OutputArchive a;
                m.net->save(a);
                torch::serialize::OutputArchive oa;
                opt.save(oa);
                a.write("optimizer", oa);
                a.write("epoch", torch::tensor(static_cast<std::int64_t>(epoch)));
                const std::string tmp = o.checkpoint.string() + ".tmp";
                a.save_to(tmp);
                std::filesystem::rename(tmp, o.checkpoint);
            } catch (const std::exception& e) {
                throw MotionError(
                    fmt::format("cannot write checkpoint '{}': {}", o.checkpoint.string(), e.what()));
            }
        }
    }
    m.net->eval();
    report.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    return report;
}

// ---------------------------------------------------------------------------------------------
// Rollouts and evaluation

namespace detail {

SeedInput seed_input(const BodyModel& body, const std::vector<Pose>& seed)
{
    SeedInput s;
    s.frame = BodyFrame::from_joints(body.joints(seed.front()));
    s.markers.resize(static_cast<Eigen::Index>(seed.size()) * detail::kMarkerFeatures);
    s.joints.resize(static_cast<Eigen::Index>(seed.size()) * 3 * kNumJoints);
    for (std::size_t k = 0; k < seed.size(); ++k) {
        const Pose local = s.frame.to_local(seed[k]);
        const JointTransforms j = body.joints(local);
        const Markers mk = body.markers(j);
        for (int i = 0; i < kNumJoints; ++i) {
            s.joints.segment<3>(static_cast<Eigen::Index>(k) * 3 * kNumJoints + 3 * i) =
                j.position[static_cast<std::size_t>(i)].cast<float>().transpose();
        }
        for (int i = 0; i < kNumMarkers; ++i) {
            for (int c = 0; c < 3; ++c) {
                s.markers[static_cast<Eigen::Index>(k) * detail::kMarkerFeatures + 3 * i + c] =
                    static_cast<float>(mk(c, i));
            }
        }
        if (k + 1 == seed.size()) {
            s.pose = pose_to_features(local).cast<float>().transpose();
        }
    }
    return s;
}

std::vector<Pose> to_world(const BodyFrame& f, const Eigen::Ref<const Eigen::RowVectorXf>& poses, int frames)
{
    std::vector<Pose> out;
    for (int t = 0; t < frames; ++t) {
        const Eigen::VectorXd feat =
            poses.segment(t * kPoseFeatures, kPoseFeatures).transpose().cast<double>();
        out.push_back(f.to_world(pose_from_features(feat)));
    }
    return out;
}

} // namespace detail

using detail::seed_input;
using detail::SeedInput;
using detail::to_world;

namespace {

// The first two frames of a primitive window, back in the world (floor at z = 0) where the
// contact and height metrics are defined.
std::vector<Pose> world_seed(const MocapDataset& data, std::size_t window)
{
    return {data.primitives.world_pose(window, 0), data.primitives.world_pose(window, 1)};
}

double mean_marker_distance(const Eigen::Ref<const Eigen::RowVectorXf>& a,
                            const Eigen::Ref<const Eigen::RowVectorXf>& b)
{
    double sum = 0.0;
    const Eigen::Index n = a.size() / 3;
    for (Eigen::Index i = 0; i < n; ++i) {
        sum += (a.segment<3>(3 * i) - b.segment<3>(3 * i)).norm();
    }
    return sum / static_cast<double>(n);
}

} // namespace

Motion rollout(const PrimitiveModel& model, const std::vector<Pose>& seed, int primitives,
               std::uint64_t rng_seed)
{
    if (seed.empty() || seed.size() > 2) {
        throw MotionError(fmt::format("rollout: the seed has {} frames (1 or 2)", seed.size()));
    }
    if (primitives < 0) {
        throw MotionError("rollout: negative primitive count");
    }
    std::mt19937_64 rng(rng_seed);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    Motion m;
    m.fps = 40.0;
    m.frames = seed;
    std::vector<Pose> current = seed;
    const int s = static_cast<int>(seed.size());
    PrimitiveModel::Output out;
    RowMatrixf z(1, model.latent_dim());
    for (int p = 0; p < primitives; ++p) {
        const SeedInput in = seed_input(model.body(), current);
        for (Eigen::Index i = 0; i < z.cols(); ++i) {
            z(0, i) = normal(rng);
        }
        model.decode(in.markers, s, in.pose, z, out);
        const std::vector<Pose> frames = to_world(in.frame, out.poses.row(0), kPrimitiveFrames - s);
        m.frames.insert(m.frames.end(), frames.begin(), frames.end());
        current.assign(m.frames.end() - s, m.frames.end());
    }
    return m;
}

EvalReport evaluate_primitives(const PrimitiveModel& model, const MocapDataset& data, std::uint64_t seed,
                               int random_primitives, int diversity_samples)
{
    EvalReport r;
    r.random_primitives = random_primitives;
    const BodyModel& body = model.body();
    std::vector<std::size_t> ids = task_windows(data, model.task(), true);
    if (ids.empty()) {
        ids =
            task_windows(data, model.task(), false); // no held-out subject for this task: say so via windows
    }
    r.windows = ids.size();
    if (ids.empty()) {
        throw MotionError(fmt::format("evaluation: the dataset has no {} windows", to_string(model.task())));
    }
    auto& impl = PrimitiveAccess::impl(model);
    const torch::NoGradGuard no_grad;

    // 1. Reconstruction of one primitive (both seed lengths), posterior mean z.
    {
        const WindowTensors w = gather(data, ids);
        double sum = 0.0;
        for (const int sf : {1, 2}) {
            const int t = kPrimitiveFrames - sf;
            const torch::Tensor seedm = w.markers.index({Slice(), Slice(0, sf)});
            const torch::Tensor future = w.markers.index({Slice(), Slice(sf, torch::indexing::None)});
            const torch::Tensor hx = impl.net->seed_state(seedm);
            const torch::Tensor mu = impl.net->posterior(hx, future).first;
            const torch::Tensor pose = impl.net->decode(hx, mu, w.poses.select(1, sf - 1), t);
            const auto b = w.markers.size(0);
            const torch::Tensor pred =
                impl.fk.markers(pose.reshape({b * t, kPoseFeatures})).reshape({b, t, kNumMarkers, 3});
            sum += (pred - future.reshape({b, t, kNumMarkers, 3})).norm(2, -1).mean().item<double>() / 2.0;
        }
        r.reconstruction = sum;
    }

    // 2. Rollouts of 8 primitives along held-out 100-frame sequences: 2-frame seeds taken from the
    // model's own output, latents from the posterior of the true future in each new frame.
    {
        const std::size_t L = static_cast<std::size_t>(data.sequences.length);
        const std::size_t mstride = static_cast<std::size_t>(kNumMarkers * 3);
        double sum = 0.0;
        int count = 0;
        for (std::size_t w = 0; w < data.sequences.windows.size(); ++w) {
            const auto& win = data.sequences.windows[w];
            if (!win.validation || !in_task(model.task(), win.labels)) {
                continue;
            }
            std::vector<Pose> current = {data.sequences.local_pose(w, 0), data.sequences.local_pose(w, 1)};
            for (int p = 0; p < 8; ++p) {
                const std::size_t t0 = static_cast<std::size_t>(p) * 8;
                if (t0 + kPrimitiveFrames > L) {
                    break;
                }
                const SeedInput in = seed_input(body, current);
                // True future markers, re-expressed in the rollout's current frame.
                torch::Tensor future = torch::empty({1, 8, detail::kMarkerFeatures});
                Eigen::RowVectorXf truth(8 * detail::kMarkerFeatures);
                for (int f = 0; f < 8; ++f) {
                    const float* src =
                        &data.sequences.markers[(w * L + t0 + 2 + static_cast<std::size_t>(f)) * mstride];
                    for (int i = 0; i < kNumMarkers; ++i) {
                        const Eigen::Vector3d local =
                            in.frame.to_local(Eigen::Vector3d(src[3 * i], src[3 * i + 1], src[3 * i + 2]));
                        for (int c = 0; c < 3; ++c) {
                            truth[f * detail::kMarkerFeatures + 3 * i + c] = static_cast<float>(local[c]);
                            future[0][f][3 * i + c] = static_cast<float>(local[c]);
                        }
                    }
                }
                const torch::Tensor sm =
                    torch::from_blob(const_cast<float*>(in.markers.data()), {1, 2, detail::kMarkerFeatures})
                        .clone();
                const torch::Tensor sp =
                    torch::from_blob(const_cast<float*>(in.pose.data()), {1, kPoseFeatures}).clone();
                const torch::Tensor hx = impl.net->seed_state(sm);
                const torch::Tensor mu = impl.net->posterior(hx, future).first;
                const torch::Tensor pose = impl.net->decode(hx, mu, sp, 8).contiguous();
                const torch::Tensor pred = impl.fk.markers(pose.reshape({8, kPoseFeatures})).contiguous();
                const Eigen::Map<const Eigen::RowVectorXf> pm(pred.data_ptr<float>(),
                                                              8 * detail::kMarkerFeatures);
                sum += mean_marker_distance(pm, truth);
                ++count;
                const Eigen::Map<const Eigen::RowVectorXf> pp(pose.data_ptr<float>(), 8 * kPoseFeatures);
                const std::vector<Pose> frames = to_world(in.frame, pp, 8);
                current = {frames[6], frames[7]};
            }
        }
        r.rollout = count ? sum / count : 0.0;
    }

    // 3. Random rollouts from real seeds: contact, skating, pelvis height.
    {
        std::mt19937_64 pick(seed);
        const int per = 50; // primitives per rollout
        const int rollouts = std::max(1, random_primitives / per);
        double contact = 0.0, skating = 0.0;
        int skate_frames = 0;
        r.pelvis_min = INFINITY;
        r.pelvis_max = -INFINITY;
        const std::array<int, 4> feet = {index(Joint::left_ankle), index(Joint::left_foot),
                                         index(Joint::right_ankle), index(Joint::right_foot)};
        for (int k = 0; k < rollouts; ++k) {
            const std::vector<Pose> seed_poses = world_seed(data, ids[pick() % ids.size()]);
            const Motion m = rollout(model, seed_poses, std::min(per, random_primitives - k * per), pick());
            contact += foot_contact_score(body.skeleton(), m) / rollouts;
            std::vector<JointTransforms> j;
            for (const auto& p : m.frames) {
                j.push_back(body.joints(p));
                r.pelvis_min = std::min(r.pelvis_min, p.root.z());
                r.pelvis_max = std::max(r.pelvis_max, p.root.z());
            }
            for (std::size_t f = 1; f < j.size(); ++f) {
                int low = feet[0];
                for (const int q : feet) {
                    if (j[f].position[static_cast<std::size_t>(q)].z() <
                        j[f].position[static_cast<std::size_t>(low)].z()) {
                        low = q;
                    }
                }
                const auto lu = static_cast<std::size_t>(low);
                if (j[f].position[lu].z() < 0.05) {
                    skating += (j[f].position[lu] - j[f - 1].position[lu]).head<2>().norm() * m.fps;
                    ++skate_frames;
                }
            }
        }
        r.foot_contact = contact;
        r.foot_skating = skate_frames ? skating / skate_frames : 0.0;
    }

    // 4. Diversity: rollouts of 8 primitives from one seed, mean pairwise marker distance.
    {
        const std::vector<Pose> seed_poses = world_seed(data, ids.front());
        std::vector<std::vector<Markers>> runs;
        for (int k = 0; k < diversity_samples; ++k) {
            const Motion m = rollout(model, seed_poses, 8, seed + 7919u * static_cast<std::uint64_t>(k + 1));
            std::vector<Markers> mk;
            for (const auto& p : m.frames) {
                mk.push_back(body.markers(body.joints(p)));
            }
            runs.push_back(std::move(mk));
        }
        double sum = 0.0;
        int pairs = 0;
        for (std::size_t a = 0; a < runs.size(); ++a) {
            for (std::size_t b = a + 1; b < runs.size(); ++b) {
                double d = 0.0;
                for (std::size_t f = 0; f < runs[a].size(); ++f) {
                    d += (runs[a][f] - runs[b][f]).colwise().norm().mean();
                }
                sum += d / static_cast<double>(runs[a].size());
                ++pairs;
            }
        }
        r.diversity = pairs ? sum / pairs : 0.0;
    }
    return r;
}

} // namespace inhabit::motion
