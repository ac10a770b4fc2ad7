#include <inhabit/client/client.hpp>
#include <inhabit/client/recording.hpp>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <functional>
#include <numbers>
#include <vector>

namespace inhabit::client {

namespace {

using nlohmann::json;

json vec(const msg::Vec3& v)
{
    return json::array({v.x(), v.y(), v.z()});
}

// Ours: z up, facing +y, right +x. BVH: y up, facing +z (the inverse of motion::BvhAxes::basis()).
Eigen::Matrix3d file_from_ours()
{
    Eigen::Matrix3d c;
    c << -1, 0, 0, 0, 0, 1, 0, 1, 0; // its own inverse
    return c;
}

} // namespace

std::string to_json(const msg::SkeletonDescription& s)
{
    json offsets = json::array();
    for (const auto& o : s.rest_offsets()) {
        offsets.push_back(vec(o));
    }
    return json{{"skeleton",
                 {{"request_id", s.request_id()},
                  {"character_id", s.character_id()},
                  {"fps", s.fps()},
                  {"joint_names", s.joint_names()},
                  {"parents", s.parents()},
                  {"rest_offsets", offsets},
                  {"marker_names", s.marker_names()}}}}
        .dump();
}

std::string to_json(const msg::MotionFrame& f)
{
    json rotations = json::array();
    for (const auto& q : f.joint_rotations()) {
        rotations.push_back(json::array({q.w(), q.x(), q.y(), q.z()}));
    }
    json markers = json::array();
    for (const auto& m : f.markers()) {
        markers.push_back(vec(m));
    }
    return json{{"frame",
                 {{"index", f.frame_index()},
                  {"time", f.time()},
                  {"task_index", f.task_index()},
                  {"root_position", vec(f.root_position())},
                  {"joint_rotations_wxyz", rotations},
                  {"markers", markers},
                  {"foot_contact", json::array({f.left_foot_contact(), f.right_foot_contact()})},
                  {"last", f.last()}}}}
        .dump();
}

std::string to_json(const msg::Status& s)
{
    return json{{"status",
                 {{"request_id", s.request_id()},
                  {"state", to_string(s.state())},
                  {"error", to_string(s.error())},
                  {"message", s.message()},
                  {"frames", s.frames()},
                  {"progress", s.progress()}}}}
        .dump();
}

StreamFiles::StreamFiles(const std::filesystem::path& bvh, const std::filesystem::path& jsonl)
    : bvh_path_(bvh), jsonl_path_(jsonl)
{
    if (!bvh.empty()) {
        bvh_.open(bvh, std::ios::binary | std::ios::trunc);
        if (!bvh_) {
            throw ClientError("cannot write " + bvh.string());
        }
    }
    if (!jsonl.empty()) {
        jsonl_.open(jsonl, std::ios::binary | std::ios::trunc);
        if (!jsonl_) {
            throw ClientError("cannot write " + jsonl.string());
        }
    }
}

StreamFiles::~StreamFiles() = default;

void StreamFiles::skeleton(const msg::SkeletonDescription& s)
{
    if (skeleton_) {
        return; // a replay sends it again
    }
    const auto n = s.joint_names().size();
    if (n == 0 || s.parents().size() != n || s.rest_offsets().size() != n || !(s.fps() > 0)) {
        throw ClientError("the skeleton description is incomplete");
    }
    skeleton_ = s;
    if (jsonl_.is_open()) {
        jsonl_ << to_json(s) << '\n' << std::flush;
    }
    if (!bvh_.is_open()) {
        return;
    }
    const Eigen::Matrix3d c = file_from_ours();
    std::vector<std::vector<std::size_t>> children(n);
    for (std::size_t j = 1; j < n; ++j) {
        children[static_cast<std::size_t>(s.parents()[j])].push_back(j);
    }
    std::string out = "HIERARCHY\n";
    // Depth-first, as BVH nests joints; the channel order of the MOTION lines is the same walk,
    // which for the canonical skeleton (parents before children, listed depth-first) is joint order.
    const std::function<void(std::size_t, int)> emit = [&](std::size_t j, int depth) {
        const std::string pad(static_cast<std::size_t>(depth) * 2, ' ');
        const Eigen::Vector3d o =
            j == 0 ? Eigen::Vector3d::Zero()
                   : Eigen::Vector3d(c *
                                     Eigen::Vector3d(s.rest_offsets()[j].x(), s.rest_offsets()[j].y(),
                                                     s.rest_offsets()[j].z()) *
                                     100.0);
        fmt::format_to(std::back_inserter(out),
                       "{0}{1} {2}\n{0}{{\n{0}  OFFSET {3:.6f} {4:.6f} {5:.6f}\n{0}  {6}\n", pad,
                       j == 0 ? "ROOT" : "JOINT", s.joint_names()[j], o.x(), o.y(), o.z(),
                       j == 0 ? "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
                              : "CHANNELS 3 Zrotation Xrotation Yrotation");
        if (children[j].empty()) {
            const Eigen::Vector3d e = 0.3 * o;
            fmt::format_to(std::back_inserter(out),
                           "{0}  End Site\n{0}  {{\n{0}    OFFSET {1:.6f} {2:.6f} {3:.6f}\n{0}  }}\n", pad,
                           e.x(), e.y(), e.z());
        }
        for (const auto k : children[j]) {
            order_.push_back(k);
            emit(k, depth + 1);
        }
        fmt::format_to(std::back_inserter(out), "{}}}\n", pad);
    };
    order_ = {0};
    emit(0, 0);
    out += "MOTION\nFrames: ";
    bvh_ << out;
    bvh_count_at_ = bvh_.tellp();
    bvh_ << fmt::format("          \nFrame Time: {:.8f}\n", 1.0 / s.fps()) << std::flush;
}

void StreamFiles::frame(const msg::MotionFrame& f)
{
    if (!skeleton_) {
        throw ClientError(fmt::format("frame {} arrived before the skeleton description", f.frame_index()));
    }
    if (f.frame_index() != frames_) {
        if (f.frame_index() < frames_) {
            return; // a repeat (a replay of frames already written)
        }
        throw ClientError(
            fmt::format("frames {}…{} are missing (the subscriber fell behind or joined late: ask for a "
                        "replay)",
                        frames_, f.frame_index() - 1));
    }
    if (f.joint_rotations().size() != skeleton_->joint_names().size()) {
        throw ClientError(fmt::format("frame {} has {} joint rotations, the skeleton {}", f.frame_index(),
                                      f.joint_rotations().size(), skeleton_->joint_names().size()));
    }
    ++frames_;
    if (jsonl_.is_open()) {
        jsonl_ << to_json(f) << '\n';
    }
    if (bvh_.is_open()) {
        const Eigen::Matrix3d c = file_from_ours();
        const Eigen::Vector3d root =
            c * Eigen::Vector3d(f.root_position().x(), f.root_position().y(), f.root_position().z()) * 100.0;
        std::string line = fmt::format("{:.6f} {:.6f} {:.6f}", root.x(), root.y(), root.z());
        for (const auto j : order_) {
            const auto& q = f.joint_rotations()[j];
            const Eigen::Matrix3d r =
                c * Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix() * c;
            const Eigen::Vector3d e = r.eulerAngles(2, 0, 1) * 180.0 / std::numbers::pi;
            fmt::format_to(std::back_inserter(line), " {:.6f} {:.6f} {:.6f}", e.x(), e.y(), e.z());
        }
        bvh_ << line << '\n';
    }
    if (f.last()) {
        bvh_.flush();
        jsonl_.flush();
    }
}

void StreamFiles::finish(const msg::Status& final_status)
{
    if (finished_) {
        return;
    }
    finished_ = true;
    if (jsonl_.is_open()) {
        jsonl_ << to_json(final_status) << '\n';
        jsonl_.close();
    }
    if (bvh_.is_open()) {
        bvh_.seekp(bvh_count_at_);
        bvh_ << frames_;
        bvh_.close();
    }
}

} // namespace inhabit::client
