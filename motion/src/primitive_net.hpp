#pragma once
// The motion primitive CVAE in libtorch (internal: torch never reaches a public header).
// Architecture after the reference's GAMMA MPVAE (§1.2) with one change: the decoder predicts the
// body's pose (root + 6D joint rotations, residual per frame) and the markers come from a
// differentiable forward kinematics of our body, so every generated frame is a valid pose with
// constant bone lengths, and the marker losses still train it as the reference's do.
#include <inhabit/motion/body.hpp>

#include <torch/torch.h>

namespace inhabit::motion::detail {

struct NetConfig {
    int hidden = 256;
    int latent = 128;
};

inline constexpr int kMarkerFeatures = 3 * kNumMarkers;

/// Differentiable FK of the body: pose features [N, 135] → markers [N, 67, 3].
class BodyFk {
public:
    explicit BodyFk(const BodyModel& body);
    torch::Tensor markers(const torch::Tensor& poses) const;
    /// Markers [N, 67, 3] and joint positions [N, 22, 3].
    std::pair<torch::Tensor, torch::Tensor> markers_and_joints(const torch::Tensor& poses) const;

private:
    std::array<int, kNumJoints> parents_{};
    torch::Tensor offsets_;        // [22, 3]
    torch::Tensor marker_joint_;   // [67] long
    torch::Tensor marker_offset_;  // [67, 3]
};

/// Gram–Schmidt of the 6D rotation features [..., 6] → rotation matrices [..., 3, 3] (columns).
torch::Tensor rotation_from_6d(const torch::Tensor& r6);

struct PrimitiveNetImpl : torch::nn::Module {
    explicit PrimitiveNetImpl(const NetConfig& c = {});

    /// Seed markers [B, S, 201] → seed state [B, hidden].
    torch::Tensor seed_state(const torch::Tensor& seed_markers);
    /// Posterior of the latent given the seed state and the true future markers [B, T, 201].
    std::pair<torch::Tensor, torch::Tensor> posterior(const torch::Tensor& hx, const torch::Tensor& future_markers);
    /// T frames of pose features [B, T, 135] from the seed state, latents [B, latent] and the last seed pose [B, 135].
    torch::Tensor decode(const torch::Tensor& hx, const torch::Tensor& z, const torch::Tensor& last_pose, int frames);

    NetConfig config;
    torch::nn::GRU x_enc{nullptr}, e_rnn{nullptr};
    torch::nn::Sequential e_mlp{nullptr}, drnn_mlp{nullptr}, d_mlp{nullptr};
    torch::nn::Linear e_mu{nullptr}, e_logvar{nullptr}, d_out{nullptr};
    torch::nn::GRUCell d_rnn{nullptr};
};
TORCH_MODULE(PrimitiveNet);

} // namespace inhabit::motion::detail
