#pragma once
// inhabitd's DDS side: publishes what the service produces (status, skeletons, frames, scene
// info, the heartbeat) and feeds it what clients send (scene loads, synthesis requests, cancels,
// replays). Topics and QoS: inhabit/idl/dds.hpp.
#include <inhabit/idl/dds.hpp>
#include <inhabit/server/service.hpp>

#include <atomic>
#include <chrono>
#include <memory>
#include <shared_mutex>
#include <string>

namespace inhabit::server {

struct DdsServerOptions {
    int domain = 0;
    dds::Naming naming;
    std::string server_id; ///< empty: host name + pid
};

class DdsServer : public ServiceOutput {
public:
    /// Creates the participant and the writers. Throws dds::DdsError.
    explicit DdsServer(DdsServerOptions options);
    ~DdsServer() override;

    /// Starts taking requests for `service` (which must outlive stop_listening()).
    void listen(Service& service);
    /// Stops handing requests to the service; later requests are answered SHUTTING_DOWN.
    void stop_listening();
    void publish_heartbeat(const Service& service);
    /// Waits until subscribers acknowledged everything (bounded), before the process exits.
    void flush(std::chrono::milliseconds timeout);

    void status(const msg::Status& s) override;
    void skeleton(const msg::SkeletonDescription& s) override;
    void frame(const msg::MotionFrame& f) override;
    void scene_info(const msg::SceneInfo& s) override;
    void await_peer(const std::string& peer, std::chrono::milliseconds timeout) override;

    const std::string& server_id() const { return server_id_; }
    double uptime() const;
    std::uint64_t frames_published() const { return frames_published_; }

private:
    DdsServerOptions options_;
    std::string server_id_;
    std::chrono::steady_clock::time_point started_;
    // Before the participant: its discovery callback (a requester leaving) takes them.
    std::shared_mutex service_mutex_;
    Service* service_ = nullptr;
    dds::Participant participant_;
    dds::Writer<msg::Status> status_;
    dds::Writer<msg::SkeletonDescription> skeleton_;
    dds::Writer<msg::MotionFrame> frames_;
    dds::Writer<msg::SceneInfo> scene_info_;
    dds::Writer<msg::Heartbeat> heartbeat_;
    std::atomic<bool> listening_{false};
    std::uint64_t beat_ = 0;
    std::atomic<std::uint64_t> frames_published_{0};
    std::atomic<std::uint64_t> frames_dropped_{0};
};

} // namespace inhabit::server
