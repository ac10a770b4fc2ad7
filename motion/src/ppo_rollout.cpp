#include "ppo_rollout.hpp"

#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/motion/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <fstream>

namespace inhabit::motion::detail {

std::size_t RolloutSamples::add(const RowMatrixf& states_in, const PolicyOutput& act, Eigen::Index b,
                                float reward)
{
    states.insert(states.end(), states_in.row(b).data(), states_in.row(b).data() + states_in.cols());
    actions.insert(actions.end(), act.action.row(b).data(), act.action.row(b).data() + act.action.cols());
    log_probs.push_back(act.log_prob[b]);
    values.push_back(act.value[b]);
    rewards.push_back(reward);
    return rewards.size() - 1;
}

double RolloutSamples::mean_reward() const
{
    double sum = 0.0;
    for (const float r : rewards) {
        sum += r;
    }
    return rewards.empty() ? 0.0 : sum / static_cast<double>(rewards.size());
}

double TrainingClock::steps_per_second(std::size_t primitives) const
{
    const double secs = std::chrono::duration<double>(Clock::now() - iteration_).count();
    return static_cast<double>(primitives) / std::max(secs, 1e-9);
}

double TrainingClock::eta(int iteration, int first_iteration, int iterations) const
{
    return seconds() / (iteration - first_iteration + 1) * (iterations - iteration);
}

PpoBatch ppo_batch(const RolloutSamples& s, int input_dim, int action_dim,
                   const std::vector<std::vector<std::size_t>>& episodes, const std::vector<float>& bootstrap,
                   float scale, float gamma, float lambda)
{
    PpoBatch pb;
    const auto n = static_cast<Eigen::Index>(s.size());
    pb.states = Eigen::Map<const RowMatrixf>(s.states.data(), n, input_dim);
    pb.actions = Eigen::Map<const RowMatrixf>(s.actions.data(), n, action_dim);
    pb.log_probs = Eigen::Map<const Eigen::VectorXf>(s.log_probs.data(), n);
    pb.advantages.resize(n);
    pb.returns.resize(n);
    std::vector<float> r, v, a, g;
    for (std::size_t k = 0; k < episodes.size(); ++k) {
        r.clear();
        v.clear();
        for (const std::size_t i : episodes[k]) {
            r.push_back(s.rewards[i] * scale);
            v.push_back(s.values[i]);
        }
        a.resize(r.size());
        g.resize(r.size());
        gae(r, v, k < bootstrap.size() ? bootstrap[k] : 0.0f, gamma, lambda, a, g);
        for (std::size_t j = 0; j < episodes[k].size(); ++j) {
            pb.advantages[static_cast<Eigen::Index>(episodes[k][j])] = a[j];
            pb.returns[static_cast<Eigen::Index>(episodes[k][j])] = g[j];
        }
    }
    return pb;
}

TrainingCheckpoint::TrainingCheckpoint(std::filesystem::path file, std::string_view task)
    : file_(std::move(file)), optim_(file_.string() + ".optim"), state_(file_.string() + ".state"),
      task_(task)
{
}

int TrainingCheckpoint::resume(GaussianPolicy& policy, bool resume) const
{
    if (!resume || file_.empty() || !std::filesystem::exists(file_)) {
        return 1;
    }
    GaussianPolicy loaded = GaussianPolicy::load(file_);
    const PolicyConfig &a = loaded.config(), &b = policy.config();
    if (a.state_dim != b.state_dim || a.map_dim != b.map_dim || a.hidden != b.hidden ||
        a.action_dim != b.action_dim) {
        throw MotionError(fmt::format(
            "{} training: cannot resume, checkpoint '{}' is of another policy shape", task_, file_.string()));
    }
    policy = std::move(loaded);
    std::ifstream in(state_);
    int done = 0;
    if (!(in >> done)) {
        throw MotionError(
            fmt::format("{} training: cannot resume, '{}' is missing or damaged", task_, state_.string()));
    }
    return done + 1;
}

void TrainingCheckpoint::resume(PpoTrainer& trainer, int first_iteration) const
{
    if (first_iteration > 1 && !file_.empty() && std::filesystem::exists(optim_)) {
        trainer.load(optim_);
    }
}

void TrainingCheckpoint::save(const GaussianPolicy& policy, const PpoTrainer& trainer, int iteration) const
{
    if (file_.empty()) {
        return;
    }
    policy.save(file_);
    trainer.save(optim_);
    geometry::write_atomically(state_, "training state", [&](std::ostream& s) { s << iteration << '\n'; });
}

} // namespace inhabit::motion::detail
