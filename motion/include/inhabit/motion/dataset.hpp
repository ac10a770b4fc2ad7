#pragma once
// The training dataset: every clip of a mocap folder retargeted onto the canonical body,
// resampled to 40 fps, cut into non-overlapping 10-frame (one primitive) and 100-frame windows,
// each canonicalised at its first frame (reference §1.1), labelled, and split by subject.
// Stored as one versioned, checksummed binary file.
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/retarget.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace inhabit::motion {

/// Motion categories, as bits (a window can be several).
namespace label {
enum : std::uint32_t {
    walk = 1u << 0,
    turn = 1u << 1,
    start_stop = 1u << 2,
    sit = 1u << 3,
    stand_up = 1u << 4,
    lie = 1u << 5,
};
} // namespace label
inline constexpr int kNumLabels = 6;
std::string_view label_name(int bit);
/// "walk", "sit", … → bit; 0 if unknown.
std::uint32_t parse_label(std::string_view name);
/// "sit,stand_up" → bits (unknown names ignored).
std::uint32_t parse_labels(std::string_view list);

struct ClipInfo {
    std::string file;    // relative to the mocap folder
    std::string variant; // empty for the clip as captured; "mirrored", "speed 0.90", … for augmented copies
    int subject = 0;
    std::uint32_t category = 0; // the index's primary category (one bit)
    std::uint32_t tags = 0;     // all labels the index gives the clip
    std::string mapping;        // retarget table used
    int frames = 0;             // at the dataset's frame rate
    bool validation = false;
    double foot_contact = 0.0; // reference §8 score of the retargeted clip
    double mean_floor_shift = 0.0;
};

struct WindowSet {
    int length = 0; // frames per window (10 or 100)
    struct Window {
        int clip = 0;
        int start = 0; // first frame in the clip (dataset frame rate)
        std::uint32_t labels = 0;
        bool validation = false;
        BodyFrame frame; // canonical frame of the first frame (world)
    };
    std::vector<Window> windows;
    // Per window, per frame, in the window's canonical frame; float32, row-major:
    std::vector<float> markers; // [windows][length][67][3]
    std::vector<float> joints;  // [windows][length][22][3]
    std::vector<float> poses;   // [windows][length][kPoseFeatures]: root, 6D local rotations
    std::size_t size() const { return windows.size(); }
    /// Frame `frame` of window `window` in the window's canonical frame, and in the world (floor at z = 0).
    Pose local_pose(std::size_t window, int frame) const;
    Pose world_pose(std::size_t window, int frame) const
    {
        return windows[window].frame.to_world(local_pose(window, frame));
    }
};

struct MocapDataset {
    static constexpr std::uint32_t format_version = 1;
    double fps = 40.0;
    BodyShape body;
    std::vector<ClipInfo> clips;
    WindowSet primitives{10, {}, {}, {}, {}}; // one motion primitive each
    WindowSet sequences{100, {}, {}, {}, {}}; // ten primitives each
    std::vector<std::string> rejected;        // "file: reason"

    /// Seconds of captured motion in primitive windows with the label (each window once per label it
    /// has; overlapping windows and augmented copies not counted again).
    double seconds(std::uint32_t label, bool validation) const;
};

struct DatasetOptions {
    BodyShape body;
    double fps = 40.0;
    std::vector<int> validation_subjects = {8, 13};
    int primitive_stride = 10; // frames between primitive windows (10: non-overlapping, as the reference)
    bool mirror = false;       // add each clip's left-right mirror image
    std::vector<double> speeds = {1.0}; // playback speed factors; 1.0 is the clip itself
    RetargetOptions retarget;
};

/// Reads every INDEX.tsv under `folder` (rows: file, subject, …, category[, tags]) and the BVH
/// files they name. Clips that fail to read or retarget are listed in `rejected` with the reason;
/// `log` (if given) hears one line per clip. Throws MotionError if there is no index at all.
MocapDataset build_dataset(const std::filesystem::path& folder, const DatasetOptions& options = {},
                           const std::function<void(const std::string&)>& log = {});

/// Window labels from the motion itself, restricted to the clip's tags (its category if none fit):
/// walk (pelvis speed), turn (heading rate), start_stop (speed crossing), sit / stand_up (pelvis
/// going down / up, or seated), lie (pelvis near the floor).
std::uint32_t window_labels(const Skeleton& skeleton, const std::vector<JointTransforms>& frames, double fps,
                            std::uint32_t clip_tags, std::uint32_t clip_category);

void write_dataset(const std::filesystem::path& file, const MocapDataset& data);
/// Throws MotionError if the file is unreadable, of another version, truncated or damaged.
MocapDataset read_dataset(const std::filesystem::path& file);

} // namespace inhabit::motion
