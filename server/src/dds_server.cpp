#include <inhabit/server/dds_server.hpp>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <thread>
#include <unistd.h>

namespace inhabit::server {

namespace {

constexpr std::size_t kMaxMessage = 4000; // characters of a status message (the type takes 16 KiB)

std::string default_server_id()
{
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    return fmt::format("{}:{}", host, ::getpid());
}

} // namespace

DdsServer::DdsServer(DdsServerOptions options)
    : options_(std::move(options)),
      server_id_(options_.server_id.empty() ? default_server_id() : options_.server_id),
      started_(std::chrono::steady_clock::now()),
      participant_(options_.domain, "inhabitd " + server_id_, options_.naming,
                   [this](const std::string& peer) {
                       const std::shared_lock lock(service_mutex_);
                       if (service_ != nullptr) {
                           service_->requester_left(peer);
                       }
                   }),
      status_(participant_.writer<msg::Status>()), skeleton_(participant_.writer<msg::SkeletonDescription>()),
      frames_(participant_.writer<msg::MotionFrame>()), scene_info_(participant_.writer<msg::SceneInfo>()),
      heartbeat_(participant_.writer<msg::Heartbeat>())
{
}

DdsServer::~DdsServer()
{
    stop_listening();
}

void DdsServer::listen(Service& service)
{
    {
        const std::unique_lock lock(service_mutex_);
        service_ = &service;
    }
    if (listening_.exchange(true)) {
        return; // the readers exist already
    }
    // Each callback runs on a Fast DDS thread: it only checks and queues (the service's threads do
    // the work), so a slow request never holds up the transport.
    participant_.reader<msg::SynthesisRequest>(
        [this](const msg::SynthesisRequest& r, const dds::fdds::SampleInfo& info) {
            const std::string peer = dds::sender_key(info);
            const std::shared_lock lock(service_mutex_);
            if (service_ != nullptr) {
                service_->submit(r, peer);
            } else {
                msg::Status s = failed_status(r, {msg::SHUTTING_DOWN,
                                                  "the server is shutting down; send the request to another "
                                                  "server",
                                                  std::nullopt});
                s.owner(peer);
                status(s);
            }
        });
    participant_.reader<msg::SceneLoadRequest>(
        [this](const msg::SceneLoadRequest& r, const dds::fdds::SampleInfo&) {
            const std::shared_lock lock(service_mutex_);
            if (service_ != nullptr) {
                service_->load_scene(r);
            }
        });
    participant_.reader<msg::CancelRequest>(
        [this](const msg::CancelRequest& r, const dds::fdds::SampleInfo& info) {
            const std::shared_lock lock(service_mutex_);
            if (service_ != nullptr) {
                service_->cancel(r, dds::sender_key(info));
            }
        });
    participant_.reader<msg::ReplayRequest>(
        [this](const msg::ReplayRequest& r, const dds::fdds::SampleInfo& info) {
            const std::string peer = dds::sender_key(info);
            const std::shared_lock lock(service_mutex_);
            if (service_ != nullptr) {
                service_->replay(r, peer);
            }
        });
}

void DdsServer::stop_listening()
{
    const std::unique_lock lock(service_mutex_);
    service_ = nullptr;
}

void DdsServer::publish_heartbeat(const Service& service)
{
    heartbeat_.write(service.heartbeat(server_id_, beat_++, uptime()));
}

double DdsServer::uptime() const
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
}

void DdsServer::flush(std::chrono::milliseconds timeout)
{
    // Frames first: the final statuses were written after them.
    const bool ok = frames_.flush(timeout) && skeleton_.flush(timeout) && status_.flush(timeout) &&
                    scene_info_.flush(timeout);
    if (!ok) {
        spdlog::warn("some subscribers did not acknowledge everything within {} ms", timeout.count());
    }
}

void DdsServer::status(const msg::Status& s)
{
    msg::Status stamped = s;
    stamped.server_id(server_id_);
    if (stamped.message().size() > kMaxMessage) { // statuses must fit a reader's cap
        stamped.message(stamped.message().substr(0, kMaxMessage) + "…");
    }
    if (!status_.write(stamped)) {
        spdlog::warn("status of '{}' could not be published", dds::printable(s.request_id()));
    }
}

void DdsServer::skeleton(const msg::SkeletonDescription& s)
{
    skeleton_.write(s);
}

void DdsServer::frame(const msg::MotionFrame& f)
{
    // The frames topic is KEEP_ALL: a write fails (after 200 ms) while some reader is 8,192 frames
    // behind. Waiting here slows the synthesis to what subscribers take, instead of losing frames; a
    // dead subscriber stops counting when its lease ends (4 s), so the wait is bounded.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!frames_.write(f)) {
        // Back off: the writer's lock is also what discovery needs to drop the dead reader that
        // holds us up, and to match new ones; retrying at once would starve it.
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (std::chrono::steady_clock::now() > give_up) {
            if (frames_dropped_++ % 1000 == 0) {
                spdlog::warn("frame {} of '{}' could not be published: a subscriber has not acknowledged "
                             "frames for 20 s",
                             f.frame_index(), dds::printable(f.request_id()));
            }
            return;
        }
    }
    ++frames_published_;
}

void DdsServer::scene_info(const msg::SceneInfo& s)
{
    scene_info_.write(s);
}

void DdsServer::await_peer(const std::string& peer, std::chrono::milliseconds timeout)
{
    if (peer.empty()) {
        return;
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        const auto keys = frames_.matched_participants();
        if (std::find(keys.begin(), keys.end(), peer) != keys.end()) {
            return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::string seen;
    for (const auto& k : frames_.matched_participants()) {
        seen += " " + k;
    }
    spdlog::debug("peer {} has no frames reader matched after {} ms (matched:{})", peer, timeout.count(),
                  seen);
    // A client that only submits (and watches elsewhere, or not at all) never matches: go on.
}

} // namespace inhabit::server
