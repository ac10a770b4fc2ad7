#pragma once
// Runs one synthesis request: the character's task list as one continuous motion (motion/sequence.hpp:
// each task starts from the last two frames of the one before), handing every frame on as soon as
// the search has made it final. Knows nothing of DDS: the service publishes what it is given.
#include <inhabit/idl/Service.h>
#include <inhabit/motion/locomotion.hpp>
#include <inhabit/motion/sequence.hpp>
#include <inhabit/server/scene_registry.hpp>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

namespace inhabit::server {

/// Where the frames of a request go, in order, on the synthesizing thread.
class FrameOutput {
public:
    virtual ~FrameOutput() = default;
    /// Once, before the first frame.
    virtual void skeleton(const msg::SkeletonDescription& s) = 0;
    virtual void frame(const msg::MotionFrame& f) = 0;
    /// Now and then: the task being synthesized and the request's progress 0 … 1.
    virtual void progress(std::uint32_t task_index, double progress, std::uint32_t frames) = 0;
};

struct SynthesisOutcome {
    msg::RequestState state = msg::DONE; ///< DONE, FAILED or CANCELLED
    msg::ErrorCode error = msg::NONE;
    std::string message;
    std::uint32_t frames = 0;
    double motion_seconds = 0, compute_seconds = 0;
};

class Synthesizer {
public:
    /// Loads the models found in `models_dir` (motion::ActivityModels::load); tasks whose models
    /// are missing are reported unavailable, never faked.
    static Synthesizer load(const std::filesystem::path& models_dir);
    explicit Synthesizer(motion::ActivityModels models);

    /// Why this server cannot synthesize `kind`, or nothing when it can.
    std::optional<std::string> unavailable(msg::TaskKind kind) const;
    double fps() const { return 40.0; }
    bool has_locomotion() const { return models_.locomotion != nullptr; }
    const motion::ActivityModels& models() const { return models_; }

    /// Synthesizes the request (already validated against `scene`). `stop` is polled between
    /// frames: when it becomes true the run ends with state CANCELLED. Never throws for a request's
    /// content; an internal error becomes FAILED / INTERNAL with its message.
    SynthesisOutcome run(const LoadedScene& scene, const msg::SynthesisRequest& request, FrameOutput& out,
                         const std::atomic<bool>& stop) const;

    /// The skeleton of a request's character (its shape; the canonical joint set).
    static msg::SkeletonDescription skeleton(const msg::SynthesisRequest& request, double fps);

private:
    motion::ActivityModels models_;
};

/// Search options for a request's budget (0 fields keep the server's defaults).
motion::SearchOptions search_options(const msg::SearchBudget& budget);

} // namespace inhabit::server
