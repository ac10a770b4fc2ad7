#include <inhabit/motion/error.hpp>
#include <inhabit/motion/policy.hpp>

#include <fmt/format.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace inhabit::motion {

namespace {

constexpr std::int64_t file_version = 1;

torch::nn::Sequential mlp(int in, int out)
{
    return torch::nn::Sequential(torch::nn::Linear(in, out), torch::nn::LeakyReLU(),
                                 torch::nn::Linear(out, out), torch::nn::LeakyReLU());
}

// Residual block of the reference's MLPBlock: x + lrelu(W2 lrelu(W1 x)).
struct ResBlockImpl : torch::nn::Module {
    explicit ResBlockImpl(int width) : body(register_module("body", mlp(width, width))) {}
    torch::Tensor forward(const torch::Tensor& x) { return x + body->forward(x); }
    torch::nn::Sequential body;
};
TORCH_MODULE(ResBlock);

torch::nn::Sequential head(int width, int blocks, int out)
{
    torch::nn::Sequential s;
    for (int b = 0; b < blocks; ++b) {
        s->push_back(ResBlock(width));
    }
    s->push_back(torch::nn::Linear(width, out));
    return s;
}

struct ActorCriticImpl : torch::nn::Module {
    explicit ActorCriticImpl(const PolicyConfig& c) : config(c)
    {
        body = register_module("body", mlp(c.state_dim, c.hidden));
        critic_body = register_module("critic_body", mlp(c.state_dim, c.hidden));
        const int width = c.map_dim > 0 ? 2 * c.hidden : c.hidden;
        if (c.map_dim > 0) {
            map = register_module("map", mlp(c.map_dim, c.hidden));
            map_res = register_module("map_res", ResBlock(c.hidden));
            critic_map = register_module("critic_map", mlp(c.map_dim, c.hidden));
        }
        actor = register_module("actor", head(width, c.blocks, 2 * c.action_dim));
        critic = register_module("critic", head(width, c.blocks, 1));
        // Start at the primitive model's prior: mean ≈ 0, log-variance ≈ 0, so the untrained policy
        // already produces natural motion and training only has to steer it.
        const torch::NoGradGuard no_grad;
        const auto last = actor->ptr<torch::nn::LinearImpl>(actor->size() - 1);
        last->weight.mul_(0.01);
        last->bias.zero_();
    }

    // → mean, log-variance (clamped), value.
    std::tuple<torch::Tensor, torch::Tensor, torch::Tensor> forward(const torch::Tensor& x)
    {
        const torch::Tensor state = x.narrow(1, 0, config.state_dim);
        torch::Tensor f = body->forward(state), fc = critic_body->forward(state);
        if (config.map_dim > 0) {
            const torch::Tensor m = x.narrow(1, config.state_dim, config.map_dim);
            f = torch::cat({f, map_res->forward(map->forward(m))}, 1);
            fc = torch::cat({fc, critic_map->forward(m)}, 1);
        }
        const torch::Tensor a = actor->forward(f);
        const torch::Tensor mean = a.narrow(1, 0, config.action_dim);
        const torch::Tensor logvar =
            a.narrow(1, config.action_dim, config.action_dim).clamp(config.min_logvar, config.max_logvar);
        return {mean, logvar, critic->forward(fc).squeeze(1)};
    }

    PolicyConfig config;
    // The critic has encoders of its own: shared ones (the reference) let the value loss, much
    // larger than the policy loss, reshape the actor's features (training measured unstable).
    torch::nn::Sequential body{nullptr}, map{nullptr}, actor{nullptr}, critic{nullptr}, critic_body{nullptr},
        critic_map{nullptr};
    ResBlock map_res{nullptr};
};
TORCH_MODULE(ActorCritic);

// Σ over action dims of log N(a; mean, exp(logvar)).
torch::Tensor log_prob(const torch::Tensor& a, const torch::Tensor& mean, const torch::Tensor& logvar)
{
    static const double log_2pi = std::log(2.0 * M_PI);
    return (-0.5 * ((a - mean).square() * torch::exp(-logvar) + logvar + log_2pi)).sum(1);
}

void check_config(const PolicyConfig& c)
{
    if (c.state_dim < 1 || c.state_dim > 100000 || c.map_dim < 0 || c.map_dim > 100000 || c.action_dim < 1 ||
        c.action_dim > 4096 || c.hidden < 4 || c.hidden > 8192 || c.blocks < 0 || c.blocks > 16 ||
        !(c.min_logvar < c.max_logvar)) {
        throw MotionError(fmt::format(
            "policy: configuration out of range (state {}, map {}, action {}, hidden {}, blocks {})",
            c.state_dim, c.map_dim, c.action_dim, c.hidden, c.blocks));
    }
}

} // namespace

struct GaussianPolicy::Impl {
    mutable ActorCritic net;
    explicit Impl(const PolicyConfig& c) : net(c) {}
};

struct PolicyAccess {
    static ActorCritic& net(GaussianPolicy& p) { return p.impl_->net; }
};

GaussianPolicy::GaussianPolicy(const PolicyConfig& config, std::uint64_t seed)
{
    check_config(config);
    torch::manual_seed(seed);
    impl_ = std::make_unique<Impl>(config);
    impl_->net->eval();
}

GaussianPolicy::~GaussianPolicy() = default;
GaussianPolicy::GaussianPolicy(GaussianPolicy&&) noexcept = default;
GaussianPolicy& GaussianPolicy::operator=(GaussianPolicy&&) noexcept = default;

const PolicyConfig& GaussianPolicy::config() const
{
    return impl_->net->config;
}

std::size_t GaussianPolicy::parameters() const
{
    std::size_t n = 0;
    for (const auto& p : impl_->net->parameters()) {
        n += static_cast<std::size_t>(p.numel());
    }
    return n;
}

void GaussianPolicy::save(const std::filesystem::path& file) const
{
    try {
        torch::serialize::OutputArchive a;
        impl_->net->save(a);
        const PolicyConfig& c = config();
        a.write("inhabit_policy",
                torch::tensor({static_cast<double>(file_version), static_cast<double>(c.state_dim),
                               static_cast<double>(c.map_dim), static_cast<double>(c.action_dim),
                               static_cast<double>(c.hidden), static_cast<double>(c.blocks), c.min_logvar,
                               c.max_logvar},
                              torch::kFloat64));
        std::vector<std::int64_t> name(c.task.begin(), c.task.end());
        a.write("inhabit_policy_task",
                torch::tensor(name.empty() ? std::vector<std::int64_t>{0} : name, torch::kInt64));
        a.save_to(file.string());
    } catch (const c10::Error& e) {
        throw MotionError(
            fmt::format("cannot write policy '{}': {}", file.string(), e.what_without_backtrace()));
    }
}

GaussianPolicy GaussianPolicy::load(const std::filesystem::path& file)
{
    if (!std::filesystem::exists(file)) {
        throw MotionError(fmt::format("policy '{}' does not exist", file.string()));
    }
    try {
        torch::serialize::InputArchive a;
        a.load_from(file.string());
        torch::Tensor t, name;
        if (!a.try_read("inhabit_policy", t) || t.numel() != 8 || !a.try_read("inhabit_policy_task", name)) {
            throw MotionError(fmt::format("'{}' is not an Inhabit policy (no configuration)", file.string()));
        }
        const auto c = t.to(torch::kFloat64);
        const auto version = static_cast<std::int64_t>(c[0].item<double>());
        if (version != file_version) {
            throw MotionError(fmt::format("policy '{}' has format version {}, this build reads {}",
                                          file.string(), version, file_version));
        }
        PolicyConfig pc;
        pc.state_dim = static_cast<int>(c[1].item<double>());
        pc.map_dim = static_cast<int>(c[2].item<double>());
        pc.action_dim = static_cast<int>(c[3].item<double>());
        pc.hidden = static_cast<int>(c[4].item<double>());
        pc.blocks = static_cast<int>(c[5].item<double>());
        pc.min_logvar = c[6].item<double>();
        pc.max_logvar = c[7].item<double>();
        const auto n = name.to(torch::kInt64).contiguous();
        for (std::int64_t i = 0; i < n.numel(); ++i) {
            if (const auto ch = n.data_ptr<std::int64_t>()[i]; ch > 0 && ch < 128) {
                pc.task.push_back(static_cast<char>(ch));
            }
        }
        GaussianPolicy p(pc);
        p.impl_->net->load(a);
        p.impl_->net->eval();
        return p;
    } catch (const c10::Error& e) {
        throw MotionError(fmt::format("policy '{}' is damaged or of another shape: {}", file.string(),
                                      e.what_without_backtrace()));
    }
}

void GaussianPolicy::act(const RowMatrixf& states, const RowMatrixf& noise, PolicyOutput& out) const
{
    const Eigen::Index b = states.rows();
    const PolicyConfig& c = config();
    if (states.cols() != input_dim() ||
        (noise.size() > 0 && (noise.rows() != b || noise.cols() != c.action_dim))) {
        throw MotionError(fmt::format("policy: states {}x{} / noise {}x{} do not fit input {} and action {}",
                                      states.rows(), states.cols(), noise.rows(), noise.cols(), input_dim(),
                                      c.action_dim));
    }
    if (!states.allFinite() || !noise.allFinite()) {
        throw MotionError("policy: NaN or infinite state");
    }
    const torch::NoGradGuard no_grad;
    const c10::InferenceMode inference;
    const torch::Tensor x = torch::from_blob(const_cast<float*>(states.data()), {b, states.cols()});
    const auto [mean, logvar, value] = impl_->net->forward(x);
    torch::Tensor action = mean;
    if (noise.size() > 0) {
        const torch::Tensor eps = torch::from_blob(const_cast<float*>(noise.data()), {b, c.action_dim});
        action = mean + torch::exp(0.5 * logvar) * eps;
    }
    const torch::Tensor lp = log_prob(action, mean, logvar).contiguous();
    const torch::Tensor a = action.contiguous(), m = mean.contiguous(), v = value.contiguous();
    out.action.resize(b, c.action_dim);
    out.mean.resize(b, c.action_dim);
    out.log_prob.resize(b);
    out.value.resize(b);
    std::copy_n(a.data_ptr<float>(), out.action.size(), out.action.data());
    std::copy_n(m.data_ptr<float>(), out.mean.size(), out.mean.data());
    std::copy_n(lp.data_ptr<float>(), b, out.log_prob.data());
    std::copy_n(v.data_ptr<float>(), b, out.value.data());
}

void gae(std::span<const float> rewards, std::span<const float> values, float bootstrap, float gamma,
         float lambda, std::span<float> advantages, std::span<float> returns)
{
    const std::size_t n = rewards.size();
    if (values.size() != n || advantages.size() != n || returns.size() != n) {
        throw MotionError("gae: rewards, values, advantages and returns differ in length");
    }
    float next_value = bootstrap, running = 0.0f;
    for (std::size_t k = n; k-- > 0;) {
        const float delta = rewards[k] + gamma * next_value - values[k];
        running = delta + gamma * lambda * running;
        advantages[k] = running;
        returns[k] = running + values[k];
        next_value = values[k];
    }
}

struct PpoTrainer::Impl {
    GaussianPolicy& policy;
    PpoOptions options;
    torch::optim::AdamW optimizer;
    Impl(GaussianPolicy& p, const PpoOptions& o)
        : policy(p), options(o), optimizer(PolicyAccess::net(p)->parameters(),
                                           torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay))
    {
    }
};

PpoTrainer::PpoTrainer(GaussianPolicy& policy, const PpoOptions& options)
    : impl_(std::make_unique<Impl>(policy, options))
{
}

PpoTrainer::~PpoTrainer() = default;

void PpoTrainer::save(const std::filesystem::path& file) const
{
    torch::save(impl_->optimizer, file.string());
}

void PpoTrainer::load(const std::filesystem::path& file)
{
    try {
        torch::load(impl_->optimizer, file.string());
    } catch (const c10::Error& e) {
        throw MotionError(
            fmt::format("optimiser state '{}' is damaged: {}", file.string(), e.what_without_backtrace()));
    }
}

PpoStats PpoTrainer::update(const PpoBatch& batch, std::uint64_t seed)
{
    const PpoOptions& o = impl_->options;
    auto& net = PolicyAccess::net(impl_->policy);
    const Eigen::Index n = batch.states.rows();
    const int action_dim = impl_->policy.config().action_dim;
    if (n == 0) {
        return {};
    }
    if (batch.states.cols() != impl_->policy.input_dim() || batch.actions.rows() != n ||
        batch.actions.cols() != action_dim || batch.log_probs.size() != n || batch.advantages.size() != n ||
        batch.returns.size() != n) {
        throw MotionError("ppo: batch arrays do not match");
    }
    const torch::Tensor states =
        torch::from_blob(const_cast<float*>(batch.states.data()), {n, batch.states.cols()}).clone();
    const torch::Tensor actions =
        torch::from_blob(const_cast<float*>(batch.actions.data()), {n, action_dim}).clone();
    const torch::Tensor old_lp = torch::from_blob(const_cast<float*>(batch.log_probs.data()), {n}).clone();
    const torch::Tensor adv = torch::from_blob(const_cast<float*>(batch.advantages.data()), {n}).clone();
    const torch::Tensor ret = torch::from_blob(const_cast<float*>(batch.returns.data()), {n}).clone();

    net->train();
    std::mt19937_64 rng(seed);
    std::vector<std::int64_t> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    PpoStats s;
    int steps = 0;
    for (int pass = 0; pass < o.passes; ++pass) {
        std::shuffle(order.begin(), order.end(), rng);
        const torch::Tensor perm = torch::tensor(order, torch::kInt64);
        double pass_kl = 0.0;
        int pass_steps = 0;
        for (Eigen::Index begin = 0; begin < n; begin += o.minibatch) {
            const std::int64_t len = std::min<std::int64_t>(o.minibatch, n - begin);
            const torch::Tensor idx = perm.narrow(0, begin, len);
            // States, actions, old log-probabilities, advantages and returns are indexed together.
            const torch::Tensor x = states.index_select(0, idx), a = actions.index_select(0, idx);
            const torch::Tensor lp_old = old_lp.index_select(0, idx), g = ret.index_select(0, idx);
            torch::Tensor A = adv.index_select(0, idx);
            if (len > 1) {
                A = (A - A.mean()) / (A.std() + 1e-8);
            }
            const auto [mean, logvar, value] = net->forward(x);
            const torch::Tensor lp = log_prob(a, mean, logvar);
            const torch::Tensor ratio = torch::exp(lp - lp_old);
            const torch::Tensor surrogate =
                torch::min(ratio * A, ratio.clamp(1.0 - o.clip, 1.0 + o.clip) * A);
            const torch::Tensor policy_loss = -surrogate.mean();
            const torch::Tensor value_loss = (value - g).square().mean();
            const torch::Tensor k = 0.5 * (-1.0 - logvar + mean.square() + torch::exp(logvar)).mean();
            const torch::Tensor kl_prior = torch::sqrt(1.0 + k.square()) - 1.0;
            const torch::Tensor loss =
                policy_loss + o.value_weight * value_loss + o.kl_prior_weight * kl_prior;
            impl_->optimizer.zero_grad();
            loss.backward();
            torch::nn::utils::clip_grad_norm_(net->parameters(), o.max_grad_norm);
            impl_->optimizer.step();

            const torch::NoGradGuard no_grad;
            s.policy_loss += policy_loss.item<double>();
            s.value_loss += value_loss.item<double>();
            s.kl_prior += kl_prior.item<double>();
            s.clip_fraction += ((ratio - 1.0).abs() > o.clip).to(torch::kFloat32).mean().item<double>();
            pass_kl += (lp_old - lp).mean().item<double>();
            ++steps;
            ++pass_steps;
        }
        s.approx_kl = pass_kl / std::max(1, pass_steps);
        s.passes = pass + 1;
        if (s.approx_kl > o.target_kl) {
            break;
        }
    }
    net->eval();
    s.policy_loss /= steps;
    s.value_loss /= steps;
    s.kl_prior /= steps;
    s.clip_fraction /= steps;
    return s;
}

} // namespace inhabit::motion
