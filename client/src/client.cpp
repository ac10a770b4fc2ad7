#include <inhabit/client/client.hpp>
#include <inhabit/idl/dds.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <unistd.h>

namespace inhabit::client {

namespace {

bool terminal(msg::RequestState s)
{
    return s == msg::DONE || s == msg::FAILED || s == msg::CANCELLED;
}

std::string default_client_id()
{
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    return std::string(host) + ":" + std::to_string(::getpid());
}

} // namespace

struct Client::Impl {
    struct Watcher {
        std::string request_id; // empty: all
        Handlers handlers;
        std::shared_ptr<std::promise<msg::Status>> done; // resolved and dropped at the final status
        /// Statuses written before this (ns since the epoch, the writer's clock) are old news: the
        /// server keeps statuses for late readers, and a replay must not end at the original one.
        std::int64_t not_before_ns = 0;
        /// Frames and statuses travel on different topics and can overtake each other: the final
        /// status waits (≤ 2 s) until the frames it counts have been handed on.
        std::uint32_t frames_seen = 0;
        std::optional<msg::Status> final_status;
        std::chrono::steady_clock::time_point final_at{};
    };

    // Resolves a watcher whose final status is in and whose frames are all here (or late by 2 s).
    static bool settle(Watcher& w, bool force = false)
    {
        if (!w.done || !w.final_status) {
            return false;
        }
        if (w.frames_seen < w.final_status->frames() && !force &&
            std::chrono::steady_clock::now() - w.final_at < std::chrono::seconds(2)) {
            return false;
        }
        w.done->set_value(*w.final_status);
        return true;
    }
    void erase_settled(bool expire)
    {
        for (auto it = watchers.begin(); it != watchers.end();) {
            it = (it->second.final_status &&
                  settle(it->second, expire && std::chrono::steady_clock::now() - it->second.final_at >=
                                                   std::chrono::seconds(2)))
                     ? watchers.erase(it)
                     : std::next(it);
        }
    }

    explicit Impl(ClientOptions o)
        : options(std::move(o)), id(options.client_id.empty() ? default_client_id() : options.client_id),
          participant(make_participant(options, id)),
          scene_load(participant->writer<msg::SceneLoadRequest>()),
          synthesis(participant->writer<msg::SynthesisRequest>()),
          cancel(participant->writer<msg::CancelRequest>()), replay(participant->writer<msg::ReplayRequest>())
    {
        scene_info = participant->reader<msg::SceneInfo>(
            [this](const msg::SceneInfo& s, const dds::fdds::SampleInfo&) {
                const std::lock_guard lock(mutex);
                if (const auto it = scene_waiters.find(s.request_id()); it != scene_waiters.end()) {
                    it->second.set_value(s);
                    scene_waiters.erase(it);
                }
            });
        status = participant->reader<msg::Status>([this](const msg::Status& s,
                                                         const dds::fdds::SampleInfo& info) {
            const std::int64_t written = info.source_timestamp.to_ns();
            const std::lock_guard lock(mutex);
            if (last.size() > 4096) {
                last.clear(); // statuses of long-gone requests; the server keeps the recent ones too
            }
            last[s.request_id()] = s;
            for (auto& [key, w] : watchers) {
                if ((!w.request_id.empty() && w.request_id != s.request_id()) || written < w.not_before_ns) {
                    continue;
                }
                if (w.handlers.on_status) {
                    w.handlers.on_status(s);
                }
                if (w.done && terminal(s.state()) && !w.final_status) {
                    w.final_status = s;
                    w.final_at = std::chrono::steady_clock::now();
                }
            }
            erase_settled(false);
        });
        skeleton = participant->reader<msg::SkeletonDescription>(
            [this](const msg::SkeletonDescription& s, const dds::fdds::SampleInfo&) {
                const std::lock_guard lock(mutex);
                for (auto& [key, w] : watchers) {
                    if ((w.request_id.empty() || w.request_id == s.request_id()) && w.handlers.on_skeleton) {
                        w.handlers.on_skeleton(s);
                    }
                }
            });
        frames = participant->reader<msg::MotionFrame>(
            [this](const msg::MotionFrame& f, const dds::fdds::SampleInfo&) {
                const std::lock_guard lock(mutex);
                bool settled = false;
                for (auto& [key, w] : watchers) {
                    if (w.request_id.empty() || w.request_id == f.request_id()) {
                        if (w.handlers.on_frame) {
                            w.handlers.on_frame(f);
                        }
                        ++w.frames_seen;
                        settled = settled || (w.final_status && w.frames_seen >= w.final_status->frames());
                    }
                }
                if (settled) {
                    erase_settled(false);
                }
            });
        heartbeat = participant->reader<msg::Heartbeat>(
            [this](const msg::Heartbeat& h, const dds::fdds::SampleInfo&) {
                const std::lock_guard lock(mutex);
                latest_heartbeat = h;
                erase_settled(true); // once a second: final statuses whose frames never came
            });
    }

    static std::unique_ptr<dds::Participant> make_participant(const ClientOptions& o, const std::string& id)
    {
        try {
            return std::make_unique<dds::Participant>(o.domain, "inhabit client " + id, dds::Naming{o.ros2});
        } catch (const dds::DdsError& e) {
            throw ClientError(e.what());
        }
    }

    std::uint64_t add(std::string request_id, Handlers handlers,
                      std::shared_ptr<std::promise<msg::Status>> done, std::int64_t not_before_ns)
    {
        Watcher w;
        w.request_id = std::move(request_id);
        w.handlers = std::move(handlers);
        w.done = std::move(done);
        w.not_before_ns = not_before_ns;
        const std::lock_guard lock(mutex);
        const std::uint64_t key = next_key++;
        watchers.emplace(key, std::move(w));
        return key;
    }

    ClientOptions options;
    std::string id;
    std::unique_ptr<dds::Participant> participant;
    dds::Writer<msg::SceneLoadRequest> scene_load;
    dds::Writer<msg::SynthesisRequest> synthesis;
    dds::Writer<msg::CancelRequest> cancel;
    dds::Writer<msg::ReplayRequest> replay;
    dds::Reader<msg::SceneInfo> scene_info;
    dds::Reader<msg::Status> status;
    dds::Reader<msg::SkeletonDescription> skeleton;
    dds::Reader<msg::MotionFrame> frames;
    dds::Reader<msg::Heartbeat> heartbeat;

    // Recursive: a handler may watch, cancel or submit from inside a callback.
    mutable std::recursive_mutex mutex;
    std::map<std::uint64_t, Watcher> watchers;
    std::uint64_t next_key = 1;
    std::map<std::string, std::promise<msg::SceneInfo>> scene_waiters;
    std::map<std::string, msg::Status> last;
    std::optional<msg::Heartbeat> latest_heartbeat;
};

Client::Client(ClientOptions options) : impl_(std::make_unique<Impl>(std::move(options)))
{
}

Client::~Client()
{
    // Delete the DDS entities first: no callback may run into a half-destroyed Impl.
    impl_->participant.reset();
}

const std::string& Client::client_id() const
{
    return impl_->id;
}

bool Client::wait_for_server(std::chrono::milliseconds timeout)
{
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
        const bool up =
            heartbeat().has_value() && impl_->synthesis.matched() > 0 && impl_->scene_load.matched() > 0 &&
            impl_->cancel.matched() > 0 && impl_->replay.matched() > 0 && impl_->status.matched() > 0 &&
            impl_->frames.matched() > 0 && impl_->skeleton.matched() > 0 && impl_->scene_info.matched() > 0;
        if (up) {
            return true;
        }
        if (std::chrono::steady_clock::now() >= deadline) {
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
}

std::optional<msg::Heartbeat> Client::heartbeat() const
{
    const std::lock_guard lock(impl_->mutex);
    return impl_->latest_heartbeat;
}

std::future<msg::SceneInfo> Client::load_scene(const std::string& scene_id)
{
    msg::SceneLoadRequest r;
    r.api_version(msg::CURRENT_API);
    r.request_id(new_request_id(impl_->id));
    r.client_id(impl_->id);
    r.scene_id(scene_id);
    std::future<msg::SceneInfo> f;
    {
        const std::lock_guard lock(impl_->mutex);
        f = impl_->scene_waiters[r.request_id()].get_future();
    }
    if (!impl_->scene_load.write(r)) {
        throw ClientError("the scene load request could not be sent");
    }
    return f;
}

std::future<msg::Status> Client::synthesize(msg::SynthesisRequest request, Handlers h)
{
    request.api_version(msg::CURRENT_API);
    request.client_id(impl_->id);
    if (request.request_id().empty()) {
        request.request_id(new_request_id(impl_->id));
    }
    auto done = std::make_shared<std::promise<msg::Status>>();
    std::future<msg::Status> f = done->get_future();
    impl_->add(request.request_id(), std::move(h), done, 0); // before sending: nothing is missed
    if (!impl_->synthesis.write(request)) {
        throw ClientError("the synthesis request could not be sent");
    }
    return f;
}

Watch Client::watch(const std::string& request_id, Handlers h)
{
    const std::uint64_t key = impl_->add(request_id, std::move(h), nullptr, 0);
    Impl* impl = impl_.get();
    return Watch([impl, key] {
        const std::lock_guard lock(impl->mutex);
        impl->watchers.erase(key);
    });
}

std::optional<msg::Status> Client::last_status(const std::string& request_id) const
{
    const std::lock_guard lock(impl_->mutex);
    if (const auto it = impl_->last.find(request_id); it != impl_->last.end()) {
        return it->second;
    }
    return std::nullopt;
}

void Client::cancel(const std::string& request_id)
{
    msg::CancelRequest c;
    c.api_version(msg::CURRENT_API);
    c.request_id(request_id);
    c.client_id(impl_->id);
    if (!impl_->cancel.write(c)) {
        throw ClientError("the cancel request could not be sent");
    }
}

std::future<msg::Status> Client::replay(const std::string& request_id, Handlers h)
{
    auto done = std::make_shared<std::promise<msg::Status>>();
    std::future<msg::Status> f = done->get_future();
    const auto now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
    impl_->add(request_id, std::move(h), done, now - 1'000'000); // 1 ms of slack for clock reading
    msg::ReplayRequest r;
    r.api_version(msg::CURRENT_API);
    r.request_id(request_id);
    r.client_id(impl_->id);
    if (!impl_->replay.write(r)) {
        throw ClientError("the replay request could not be sent");
    }
    return f;
}

std::string new_request_id(const std::string& client_id)
{
    static std::atomic<std::uint64_t> counter{0};
    const auto now = std::chrono::duration_cast<std::chrono::microseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
    char buf[64];
    std::snprintf(buf, sizeof buf, "-%llx-%llu", static_cast<unsigned long long>(now),
                  static_cast<unsigned long long>(counter++));
    return client_id.substr(0, 128) + buf;
}

std::string to_string(msg::RequestState s)
{
    return std::string(dds::state_name(s));
}
std::string to_string(msg::ErrorCode e)
{
    return std::string(dds::error_name(e));
}
std::string to_string(msg::TaskKind k)
{
    return std::string(dds::task_name(k));
}

} // namespace inhabit::client
