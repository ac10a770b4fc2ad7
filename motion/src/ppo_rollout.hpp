#pragma once
// Internal: what every PPO trainer of a task needs around GaussianPolicy and PpoTrainer — the
// samples of a rollout, their GAE batch and the checkpoint files (policy, optimiser, progress) —
// shared by the locomotion and interaction training.
#include <inhabit/motion/policy.hpp>

#include <chrono>
#include <filesystem>
#include <string_view>
#include <vector>

namespace inhabit::motion::detail {

struct RolloutSamples {
    std::vector<float> states, actions, log_probs, values, rewards;
    /// Appends row `b` of a policy step; returns the sample's index.
    std::size_t add(const RowMatrixf& states_in, const PolicyOutput& act, Eigen::Index b, float reward);
    std::size_t size() const { return rewards.size(); }
    double mean_reward() const;
};

/// Wall-clock rates of a training run, for the progress lines.
class TrainingClock {
public:
    TrainingClock() : start_(Clock::now()), iteration_(start_) {}
    void iteration_started() { iteration_ = Clock::now(); }
    /// Primitives per second in the current iteration.
    double steps_per_second(std::size_t primitives) const;
    /// Seconds left, from the mean time of the iterations done in this run.
    double eta(int iteration, int first_iteration, int iterations) const;
    double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

private:
    using Clock = std::chrono::steady_clock;
    Clock::time_point start_, iteration_;
};

/// The PPO batch: GAE(γ, λ) along each episode (its sample indices in order), rewards multiplied by
/// `scale`; `bootstrap` is V of where each episode stopped (0 when it terminated).
PpoBatch ppo_batch(const RolloutSamples& s, int input_dim, int action_dim,
                   const std::vector<std::vector<std::size_t>>& episodes, const std::vector<float>& bootstrap,
                   float scale, float gamma, float lambda);

/// A training run's checkpoint: `file` (the policy), `file.optim` and `file.state` (last iteration).
class TrainingCheckpoint {
public:
    TrainingCheckpoint(std::filesystem::path file, std::string_view task);
    /// With `resume` and a checkpoint on disk, loads the policy (which must have the shape of
    /// `policy`) and returns the iteration to continue from; otherwise 1.
    int resume(GaussianPolicy& policy, bool resume) const;
    /// Loads the optimiser state when continuing (`first_iteration` > 1) and there is one.
    void resume(PpoTrainer& trainer, int first_iteration) const;
    void save(const GaussianPolicy& policy, const PpoTrainer& trainer, int iteration) const;
    /// Saves every `every` iterations and after the last one.
    void save_if_due(const GaussianPolicy& policy, const PpoTrainer& trainer, int iteration, int every,
                     int last) const
    {
        if (every > 0 && (iteration % every == 0 || iteration == last)) {
            save(policy, trainer, iteration);
        }
    }

private:
    std::filesystem::path file_, optim_, state_;
    std::string task_;
};

} // namespace inhabit::motion::detail
