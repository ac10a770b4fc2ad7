#pragma once
// The service behind inhabitd, without the transport: a bounded request queue, a pool of workers
// that synthesize several characters at once, scene loading off the request path, cancellation,
// the finished results kept for replay, and the status of everything. Every request ends with one
// final status (done, failed with a code and a message, or cancelled); nothing a client sends can
// make it throw.
#include <inhabit/idl/Heartbeat.h>
#include <inhabit/idl/Service.h>
#include <inhabit/server/scene_registry.hpp>
#include <inhabit/server/synthesizer.hpp>
#include <inhabit/server/validate.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace inhabit::server {

/// Where the service's messages go (DDS in inhabitd). Called from worker threads; must be
/// thread-safe.
class ServiceOutput {
public:
    virtual ~ServiceOutput() = default;
    virtual void status(const msg::Status& s) = 0;
    virtual void skeleton(const msg::SkeletonDescription& s) = 0;
    virtual void frame(const msg::MotionFrame& f) = 0;
    virtual void scene_info(const msg::SceneInfo& s) = 0;
    /// Before a request's first frame: wait, at most `timeout`, until the peer that sent it can
    /// receive frames (discovery is asynchronous; frames are not kept for late readers).
    virtual void await_peer(const std::string& /*peer*/, std::chrono::milliseconds /*timeout*/) {}
};

struct ServiceOptions {
    int workers = 2;                    ///< requests synthesized at once
    std::size_t queue_capacity = 64;    ///< waiting requests beyond this are answered BUSY
    std::size_t keep_results = 32;      ///< finished requests kept for replay (oldest dropped first)
    std::size_t keep_bytes = 512 << 20; ///< … and at most this much memory across them
    RequestLimits limits;
    std::chrono::milliseconds await_peer{5000}; // discovery on a loaded 2-core machine can take seconds
};

struct ServiceCounts {
    std::size_t queued = 0, running = 0, done = 0, failed = 0, cancelled = 0, rejected = 0, kept_results = 0;
};

class Service {
public:
    /// Starts the workers. The registry, synthesizer and output must outlive the service.
    Service(SceneRegistry& scenes, const Synthesizer& synthesizer, ServiceOutput& output,
            ServiceOptions options);
    ~Service();
    Service(const Service&) = delete;
    Service& operator=(const Service&) = delete;

    /// Checks the request, then queues it (status QUEUED) or fails it at once. `peer` is the
    /// sender's participant key: the request's owner (Status.owner), the one ServiceOutput::await_peer
    /// waits for, and the only one (with the request's cancel_key) that may cancel it. A request
    /// whose id is queued or running already is refused to its sender alone.
    void submit(const msg::SynthesisRequest& request, const std::string& peer = {});
    /// Answers with a SceneInfo, loading the scene in the background if it is not in memory.
    void load_scene(const msg::SceneLoadRequest& request);
    /// Cancels a queued or running request of `peer`'s (status CANCELLED); anyone else is answered
    /// NOT_OWNER, in a status addressed to them that leaves the request alone.
    void cancel(const msg::CancelRequest& request, const std::string& peer = {});
    /// Publishes a finished request's skeleton, frames and final status again, under the replay's
    /// own reply_id; errors go to the asker only.
    void replay(const msg::ReplayRequest& request, const std::string& peer = {});
    /// A participant left the domain (or its lease expired): its requests that were not sent with
    /// `detach` are cancelled.
    void requester_left(const std::string& peer);
    /// Loads scenes before any request names them; returns the ones that failed, with why.
    std::vector<std::string> preload(const std::vector<std::string>& scene_ids);

    /// Stops taking requests, ends queued and running ones with SHUTTING_DOWN and joins every
    /// thread. Idempotent; the destructor calls it.
    void shutdown();

    ServiceCounts counts() const;
    msg::Heartbeat heartbeat(const std::string& server_id, std::uint64_t beat, double uptime_s) const;
    const ServiceOptions& options() const { return options_; }

private:
    struct Job;
    struct Result;
    class Recorder;

    void worker_loop();
    void aux_loop();
    void run(Job& job);
    void post_aux(std::function<void()> f);
    void reject(const msg::SynthesisRequest& r, const Rejection& why, const std::string& to);
    /// Stops a queued or running job; true when it was queued (now removed; the caller publishes
    /// its CANCELLED status). Under mutex_.
    bool stop_locked(const std::shared_ptr<Job>& job, std::string reason);
    void keep_result(std::shared_ptr<const Result> result);

    SceneRegistry& scenes_;
    const Synthesizer& synthesizer_;
    ServiceOutput& out_;
    const ServiceOptions options_;

    mutable std::mutex mutex_;
    std::condition_variable work_cv_, aux_cv_;
    std::deque<std::shared_ptr<Job>> queue_;
    std::map<std::string, std::shared_ptr<Job>> active_; // queued or running, by request id
    std::deque<std::function<void()>> aux_queue_;        // scene loads, replays
    std::deque<std::shared_ptr<const Result>> results_;
    std::size_t result_bytes_ = 0;
    ServiceCounts counts_;
    bool accepting_ = true, stopping_ = false;
    std::vector<std::thread> workers_;
    std::thread aux_;
};

} // namespace inhabit::server
