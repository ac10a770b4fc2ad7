#pragma once
// Writes a request's stream to files while it arrives: BVH (y up, centimetres, Z·X·Y Euler angles:
// the convention of Blender's, Unity's and Unreal's importers, and of `inhabit-demo`'s exports)
// and JSON Lines (one object a line: the skeleton, then every frame, then the final status), so a
// file being written can already be read. Frames must come in order; a gap is an error.
#include <inhabit/idl/Service.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace inhabit::client {

class StreamFiles {
public:
    /// Either path may be empty (not written). Throws ClientError if a file cannot be created.
    StreamFiles(const std::filesystem::path& bvh, const std::filesystem::path& jsonl);
    ~StreamFiles();
    StreamFiles(const StreamFiles&) = delete;
    StreamFiles& operator=(const StreamFiles&) = delete;

    void skeleton(const msg::SkeletonDescription& s);
    /// Throws ClientError when the frame is not the next one (gap, repeat) or comes before the skeleton.
    void frame(const msg::MotionFrame& f);
    /// Completes the files (the BVH frame count, the JSON status line).
    void finish(const msg::Status& final_status);

    std::uint32_t frames() const { return frames_; }
    bool has_skeleton() const { return skeleton_.has_value(); }

private:
    std::filesystem::path bvh_path_, jsonl_path_;
    std::ofstream bvh_, jsonl_;
    std::streampos bvh_count_at_{};
    std::optional<msg::SkeletonDescription> skeleton_;
    std::vector<std::size_t> order_; // BVH channel order of the joints (depth-first)
    std::uint32_t frames_ = 0;
    bool finished_ = false;
};

/// One JSON object per message (the JSON Lines records).
std::string to_json(const msg::SkeletonDescription& s);
std::string to_json(const msg::MotionFrame& f);
std::string to_json(const msg::Status& s);

} // namespace inhabit::client
