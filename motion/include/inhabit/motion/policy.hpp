#pragma once
// A Gaussian actor-critic over the motion primitives' latent space and its PPO update (reference
// §2.2-2.3), independent of any task: the locomotion and interaction policies give it their state
// vectors. Two fixes against the reference: returns are shuffled together with their states, and
// advantages come from GAE(γ, λ) with value bootstrapping instead of plain discounted returns.
#include <inhabit/motion/primitives.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

namespace inhabit::motion {

struct PolicyConfig {
    int state_dim = 0; ///< body features (markers, goal directions, ...)
    int map_dim = 0;   ///< > 0: the last map_dim state values go through a map encoder of their own
    int action_dim = 128;
    int hidden = 256; ///< encoder width (the reference's 512; see the model card for why less)
    int blocks = 2;   ///< residual blocks in each head
    double min_logvar = -2.5, max_logvar = 2.5;
    std::string task; ///< free text saved with the weights ("locomotion", "locomotion-nomap", ...)
};

struct PolicyOutput {
    RowMatrixf action; ///< B × action_dim
    RowMatrixf mean;   ///< B × action_dim
    Eigen::VectorXf log_prob, value;
};

class GaussianPolicy {
public:
    explicit GaussianPolicy(const PolicyConfig& config, std::uint64_t seed = 1);
    /// Throws MotionError naming the file if it is missing, damaged or not a policy.
    static GaussianPolicy load(const std::filesystem::path& file);
    void save(const std::filesystem::path& file) const;
    ~GaussianPolicy();
    GaussianPolicy(GaussianPolicy&&) noexcept;
    GaussianPolicy& operator=(GaussianPolicy&&) noexcept;

    const PolicyConfig& config() const;
    int input_dim() const { return config().state_dim + config().map_dim; }
    std::size_t parameters() const;

    /// states: B × input_dim. `noise` (B × action_dim, standard normal) samples action = mean +
    /// std·noise; an empty `noise` returns the mean. Log-probabilities are of the returned actions.
    void act(const RowMatrixf& states, const RowMatrixf& noise, PolicyOutput& out) const;

    struct Impl;

private:
    std::unique_ptr<Impl> impl_;
    friend struct PolicyAccess;
};

/// Generalised advantage estimation over one trajectory: rewards r_0..r_{n−1}, values V(s_0)..V(s_{n−1}),
/// `bootstrap` = V(s_n) (0 when the episode terminated). Writes advantages and returns (A + V).
void gae(std::span<const float> rewards, std::span<const float> values, float bootstrap, float gamma,
         float lambda, std::span<float> advantages, std::span<float> returns);

struct PpoBatch {
    RowMatrixf states;  ///< N × input_dim
    RowMatrixf actions; ///< N × action_dim
    Eigen::VectorXf log_probs, advantages, returns;
};

struct PpoOptions {
    double clip = 0.2;
    double lr = 3e-4;
    double weight_decay = 0.01; ///< AdamW (reference locomotion)
    double max_grad_norm = 0.5;
    double value_weight = 0.5;
    double kl_prior_weight = 10.0; ///< robust KL of the action distribution to N(0, I) (reference README)
    int passes = 4;                ///< over the batch per update
    int minibatch = 512;
    double target_kl = 0.02; ///< stop the passes once mean(old − new log-prob) exceeds it
};

struct PpoStats {
    double policy_loss = 0, value_loss = 0, kl_prior = 0, approx_kl = 0, clip_fraction = 0;
    int passes = 0;
};

/// Keeps the optimiser state between updates.
class PpoTrainer {
public:
    PpoTrainer(GaussianPolicy& policy, const PpoOptions& options);
    ~PpoTrainer();
    PpoStats update(const PpoBatch& batch, std::uint64_t seed);
    /// Optimiser state, for resuming.
    void save(const std::filesystem::path& file) const;
    void load(const std::filesystem::path& file);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace inhabit::motion
