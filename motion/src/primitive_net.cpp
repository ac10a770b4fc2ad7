#include "primitive_net.hpp"

namespace inhabit::motion::detail {

namespace {
// Every Linear followed by tanh, including the last, as the reference's MLP does.
torch::nn::Sequential tanh_mlp(std::initializer_list<int> dims)
{
    torch::nn::Sequential s;
    const std::vector<int> d(dims);
    for (std::size_t i = 0; i + 1 < d.size(); ++i) {
        s->push_back(torch::nn::Linear(d[i], d[i + 1]));
        s->push_back(torch::nn::Tanh());
    }
    return s;
}
} // namespace

torch::Tensor rotation_from_6d(const torch::Tensor& r6)
{
    using torch::indexing::Slice;
    const torch::Tensor a = r6.index({"...", Slice(0, 3)});
    const torch::Tensor b = r6.index({"...", Slice(3, 6)});
    const torch::Tensor x = torch::nn::functional::normalize(a, torch::nn::functional::NormalizeFuncOptions().dim(-1).eps(1e-8));
    const torch::Tensor y = torch::nn::functional::normalize(b - (x * b).sum(-1, true) * x,
                                                            torch::nn::functional::NormalizeFuncOptions().dim(-1).eps(1e-8));
    const torch::Tensor z = torch::cross(x, y, -1);
    return torch::stack({x, y, z}, -1);
}

BodyFk::BodyFk(const BodyModel& body) : parents_(joint_parents())
{
    const Skeleton& s = body.skeleton();
    offsets_ = torch::empty({kNumJoints, 3});
    for (int j = 0; j < kNumJoints; ++j) {
        for (int k = 0; k < 3; ++k) {
            offsets_[j][k] = static_cast<float>(s.offset[static_cast<std::size_t>(j)][k]);
        }
    }
    marker_joint_ = torch::empty({kNumMarkers}, torch::kLong);
    marker_offset_ = torch::empty({kNumMarkers, 3});
    for (int m = 0; m < kNumMarkers; ++m) {
        marker_joint_[m] = body.marker_joint(m);
        for (int k = 0; k < 3; ++k) {
            marker_offset_[m][k] = static_cast<float>(body.marker_offset(m)[k]);
        }
    }
}

torch::Tensor BodyFk::markers(const torch::Tensor& poses) const
{
    return markers_and_joints(poses).first;
}

std::pair<torch::Tensor, torch::Tensor> BodyFk::markers_and_joints(const torch::Tensor& poses) const
{
    using torch::indexing::Slice;
    const auto n = poses.size(0);
    const torch::Tensor root = poses.index({Slice(), Slice(0, 3)});
    const torch::Tensor rot = rotation_from_6d(poses.index({Slice(), Slice(3, torch::indexing::None)}).reshape({n, kNumJoints, 6}));
    std::vector<torch::Tensor> global(kNumJoints), position(kNumJoints);
    for (int j = 0; j < kNumJoints; ++j) {
        const torch::Tensor r = rot.select(1, j);
        const int p = parents_[static_cast<std::size_t>(j)];
        if (p < 0) {
            global[static_cast<std::size_t>(j)] = r;
            position[static_cast<std::size_t>(j)] = root;
        } else {
            const auto pu = static_cast<std::size_t>(p);
            global[static_cast<std::size_t>(j)] = torch::matmul(global[pu], r);
            position[static_cast<std::size_t>(j)] = position[pu] + torch::matmul(global[pu], offsets_[j]);
        }
    }
    const torch::Tensor joints = torch::stack(position, 1);                              // [N, 22, 3]
    const torch::Tensor g = torch::stack(global, 1).index_select(1, marker_joint_);     // [N, 67, 3, 3]
    const torch::Tensor pos = joints.index_select(1, marker_joint_);                    // [N, 67, 3]
    return {pos + torch::matmul(g, marker_offset_.unsqueeze(-1)).squeeze(-1), joints};
}

PrimitiveNetImpl::PrimitiveNetImpl(const NetConfig& c) : config(c)
{
    const int h = c.hidden;
    x_enc = register_module("x_enc", torch::nn::GRU(torch::nn::GRUOptions(kMarkerFeatures, h).batch_first(true)));
    e_rnn = register_module("e_rnn", torch::nn::GRU(torch::nn::GRUOptions(kMarkerFeatures, h).batch_first(true)));
    e_mlp = register_module("e_mlp", tanh_mlp({2 * h, 2 * h, h}));
    e_mu = register_module("e_mu", torch::nn::Linear(h, c.latent));
    e_logvar = register_module("e_logvar", torch::nn::Linear(h, c.latent));
    drnn_mlp = register_module("drnn_mlp", tanh_mlp({h, 2 * h, h, h}));
    d_rnn = register_module("d_rnn", torch::nn::GRUCell(torch::nn::GRUCellOptions(h + c.latent + kPoseFeatures, h)));
    d_mlp = register_module("d_mlp", tanh_mlp({h, 2 * h, h}));
    d_out = register_module("d_out", torch::nn::Linear(h, kPoseFeatures));
}

torch::Tensor PrimitiveNetImpl::seed_state(const torch::Tensor& seed_markers)
{
    return std::get<1>(x_enc->forward(seed_markers)).squeeze(0);
}

std::pair<torch::Tensor, torch::Tensor> PrimitiveNetImpl::posterior(const torch::Tensor& hx, const torch::Tensor& future_markers)
{
    const torch::Tensor hy = std::get<1>(e_rnn->forward(future_markers)).squeeze(0);
    const torch::Tensor e = e_mlp->forward(torch::cat({hx, hy}, -1));
    return {e_mu->forward(e), e_logvar->forward(e)};
}

torch::Tensor PrimitiveNetImpl::decode(const torch::Tensor& hx, const torch::Tensor& z, const torch::Tensor& last_pose, int frames)
{
    torch::Tensor h = drnn_mlp->forward(hx);
    torch::Tensor y = last_pose;
    std::vector<torch::Tensor> out;
    out.reserve(static_cast<std::size_t>(frames));
    for (int t = 0; t < frames; ++t) {
        h = d_rnn->forward(torch::cat({hx, z, y}, -1), h);
        y = y + d_out->forward(d_mlp->forward(h)); // residual, as the reference
        out.push_back(y);
    }
    return torch::stack(out, 1);
}

} // namespace inhabit::motion::detail
