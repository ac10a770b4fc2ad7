#include <inhabit/client/client.hpp>
#include <inhabit/idl/dds.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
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
    enum class Kind {
        own,   // a request (or replay) this client sent: statuses addressed to it only
        any,   // someone's request: statuses of the request's owner (the first owner seen)
        cancel // the answer to a cancel: addressed to this client, or the owner's final status
    };
    struct Watcher {
        Kind kind = Kind::any;
        std::string request_id; // as published (empty: all); for a replay, its reply id
        std::string shown_id;   // what handlers see as request_id (the replayed request's id)
        Handlers handlers;
        std::shared_ptr<std::promise<msg::Status>> done; // resolved and dropped at the final status
        /// Statuses written before this (ns since the epoch, the writer's clock) are old news: the
        /// server keeps statuses for late readers.
        std::int64_t not_before_ns = 0;
        /// Open once a status of the request meant for this watcher arrived (own requests; others
        /// are open at once): before that, frames may belong to someone else's request of that id.
        bool open = false;
        std::optional<msg::SkeletonDescription> held_skeleton;
        bool skeleton_seen = false;
        std::vector<msg::MotionFrame> held; // until open and the skeleton has been handed on
        /// Frames and statuses travel on different topics, and the frames topic is back-pressured:
        /// the final status can be thousands of frames ahead. It waits until the frames it counts have
        /// been handed on, or until no frame came for 2 s.
        std::uint32_t frames_seen = 0;
        std::optional<msg::Status> final_status;
        std::chrono::steady_clock::time_point final_at{};
        std::chrono::steady_clock::time_point last_frame_at{};
        std::chrono::steady_clock::time_point last_status_at{};
        std::string server_id; // of the server that answered
        bool gave_up = false;  // told SERVER_LOST
        std::chrono::steady_clock::time_point created = std::chrono::steady_clock::now();
    };

    // A FAILED status the client gives itself (nothing from a server could answer).
    msg::Status local_failure(const std::string& request_id, msg::ErrorCode code, std::string message) const
    {
        msg::Status s;
        s.api_version(msg::CURRENT_API);
        s.request_id(request_id);
        s.client_id(id);
        s.state(msg::FAILED);
        s.error(code);
        s.message(std::move(message));
        s.owner(my_key);
        return s;
    }

    // A watcher holds at most this many frames back (a skeleton that never comes).
    static constexpr std::size_t kMaxHeld = 1 << 15;

    // Resolves a watcher whose final status is in and whose frames are all here (or late by 2 s).
    static bool settle(Watcher& w, bool force = false)
    {
        if (!w.final_status) {
            return false;
        }
        if (w.frames_seen < w.final_status->frames() && !force && !quiet_for(w, std::chrono::seconds(2))) {
            return false;
        }
        if (w.done) {
            w.done->set_value(*w.final_status);
            w.done.reset();
        }
        return true;
    }
    // Nothing came for `d`: neither the final status nor a frame.
    static bool quiet_for(const Watcher& w, std::chrono::seconds d)
    {
        return std::chrono::steady_clock::now() - std::max(w.final_at, w.last_frame_at) >= d;
    }
    void erase_settled(bool expire)
    {
        for (auto it = watchers.begin(); it != watchers.end();) {
            Watcher& w = it->second;
            const bool settled =
                w.done && w.final_status && settle(w, expire && quiet_for(w, std::chrono::seconds(2)));
            it = settled ? watchers.erase(it) : std::next(it);
        }
    }

    // Calls a handler with the message as the watcher shows it (a replay under the replayed id).
    template <class M>
    static void show(const Watcher& w, const std::function<void(const M&)>& handler, const M& m)
    {
        if (!handler) {
            return;
        }
        if (w.shown_id.empty()) {
            handler(m);
            return;
        }
        M shown = m;
        shown.request_id(w.shown_id);
        handler(shown);
    }
    void hand_on(Watcher& w, const msg::MotionFrame& f)
    {
        show(w, w.handlers.on_frame, f);
        ++w.frames_seen;
    }
    // Hands on what was held once the watcher is open and has its skeleton.
    void release(Watcher& w)
    {
        if (!w.open) {
            return;
        }
        if (w.held_skeleton) {
            show(w, w.handlers.on_skeleton, *w.held_skeleton);
            w.held_skeleton.reset();
            w.skeleton_seen = true;
        }
        if (w.skeleton_seen && !w.held.empty()) {
            std::sort(w.held.begin(), w.held.end(),
                      [](const auto& a, const auto& b) { return a.frame_index() < b.frame_index(); });
            for (const auto& f : w.held) {
                hand_on(w, f);
            }
            w.held.clear();
        }
    }
    void deliver_status(Watcher& w, const msg::Status& s)
    {
        w.last_status_at = std::chrono::steady_clock::now();
        if (!s.server_id().empty()) {
            w.server_id = s.server_id();
        }
        const bool final = terminal(s.state());
        show(w, w.handlers.on_status, s);
        if (!w.open && !final) {
            w.open = true;
            release(w);
        }
        if (final && !w.final_status && w.done) { // a plain watch goes on: it ends when dropped
            if (!w.open) { // refused before it ran: whatever was held was someone else's
                w.held.clear();
                w.held_skeleton.reset();
            }
            w.final_status = s;
            if (!w.shown_id.empty()) {
                w.final_status->request_id(w.shown_id);
            }
            w.final_at = std::chrono::steady_clock::now();
        }
    }

    // The owner of a request, as first seen; bounded (old requests are forgotten first).
    const std::string& owner_of(const std::string& request_id, const std::string& seen)
    {
        auto it = owners.find(request_id);
        if (it == owners.end()) {
            if (owners.size() > 4096) {
                owners.clear();
            }
            it = owners.emplace(request_id, seen).first;
        }
        return it->second;
    }

    explicit Impl(ClientOptions o)
        : options(std::move(o)), id(options.client_id.empty() ? default_client_id() : options.client_id),
          participant(make_participant(options, id)), my_key(participant->key()),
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
            const std::string& owner = owner_of(s.request_id(), s.owner());
            const bool mine = s.owner() == my_key;
            const bool owners = s.owner() == owner;
            if (mine || owners) {
                if (last.size() > 4096) {
                    last.clear(); // statuses of long-gone requests; the server keeps the recent ones too
                }
                last[s.request_id()] = s;
            }
            for (auto& [key, w] : watchers) {
                if ((!w.request_id.empty() && w.request_id != s.request_id()) || written < w.not_before_ns) {
                    continue;
                }
                const bool meant = w.kind == Kind::own   ? mine
                                   : w.kind == Kind::any ? owners
                                                         : (mine || owners);
                if (!meant || (w.done && w.final_status)) {
                    continue;
                }
                if (w.kind == Kind::cancel && !terminal(s.state())) {
                    continue;
                }
                deliver_status(w, s);
            }
            erase_settled(false);
        });
        skeleton = participant->reader<msg::SkeletonDescription>(
            [this](const msg::SkeletonDescription& s, const dds::fdds::SampleInfo&) {
                const std::lock_guard lock(mutex);
                for (auto& [key, w] : watchers) {
                    if (w.kind == Kind::cancel || (!w.request_id.empty() && w.request_id != s.request_id())) {
                        continue;
                    }
                    w.held_skeleton = s;
                    release(w);
                }
            });
        frames = participant->reader<msg::MotionFrame>(
            [this](const msg::MotionFrame& f, const dds::fdds::SampleInfo&) {
                const std::lock_guard lock(mutex);
                bool settled = false;
                for (auto& [key, w] : watchers) {
                    if (w.kind == Kind::cancel || (!w.request_id.empty() && w.request_id != f.request_id())) {
                        continue;
                    }
                    w.last_frame_at = std::chrono::steady_clock::now();
                    if (w.open && w.skeleton_seen) {
                        hand_on(w, f);
                    } else if (w.held.size() < kMaxHeld) {
                        w.held.push_back(f);
                    }
                    settled = settled || (w.final_status && w.frames_seen >= w.final_status->frames());
                }
                if (settled) {
                    erase_settled(false);
                }
            });
        heartbeat = participant->reader<msg::Heartbeat>(
            [this](const msg::Heartbeat& h, const dds::fdds::SampleInfo&) {
                const std::lock_guard lock(mutex);
                latest_heartbeat = h;
                beats[h.server_id()] = std::chrono::steady_clock::now();
            });
        watchdog = std::thread([this] { watch_servers(); });
    }

    ~Impl()
    {
        {
            const std::lock_guard lock(mutex);
            stopping = true;
        }
        wake.notify_all();
        if (watchdog.joinable()) {
            watchdog.join();
        }
    }

    // Fails the requests whose server stopped answering, and settles final statuses whose frames
    // never came; runs on its own thread because a dead server sends nothing that could trigger it.
    void watch_servers()
    {
        std::unique_lock lock(mutex);
        while (!stopping) {
            wake.wait_for(lock, std::chrono::milliseconds(200));
            if (stopping) {
                return;
            }
            const auto now = std::chrono::steady_clock::now();
            for (auto& [key, w] : watchers) {
                if (w.final_status || w.gave_up || (!w.done && w.server_id.empty())) {
                    continue;
                }
                std::string why;
                if (!w.server_id.empty()) {
                    // Alive: a heartbeat, or the request's own frames and statuses (a subscriber
                    // busy with a flood of frames can get its heartbeats late).
                    const auto beat = beats.find(w.server_id);
                    const auto last_beat = beat == beats.end() ? w.created : beat->second;
                    const auto alive = std::max({last_beat, w.created, w.last_frame_at, w.last_status_at});
                    if (now - alive > options.server_timeout) {
                        why = "the server '" + w.server_id + "' stopped answering (no heartbeat for " +
                              std::to_string(options.server_timeout.count() / 1000.0).substr(0, 4) +
                              " s); send the request again";
                    }
                } else if (now - w.created > options.ack_timeout) {
                    why = "no server acknowledged the request within " +
                          std::to_string(options.ack_timeout.count() / 1000.0).substr(0, 4) +
                          " s (is inhabitd running on this domain?)";
                }
                if (why.empty()) {
                    continue;
                }
                msg::Status s = local_failure(w.request_id, msg::SERVER_LOST, why);
                s.frames(w.frames_seen);
                s.server_id(w.server_id);
                w.gave_up = true;
                try { // a handler's exception must not end this thread (and the process with it)
                    deliver_status(w, s);
                } catch (const std::exception& e) {
                    dds::note_dropped(dds::Channel::status, my_key,
                                      std::string("handler failed: ") + e.what());
                }
                settle(w, true);
            }
            erase_settled(true); // final statuses whose frames never came
        }
    }

    static std::unique_ptr<dds::Participant> make_participant(const ClientOptions& o, const std::string& id)
    {
        try {
            return std::make_unique<dds::Participant>(o.domain, "inhabit client " + id, dds::Naming{o.ros2});
        } catch (const dds::DdsError& e) {
            throw ClientError(e.what());
        }
    }

    std::uint64_t add(Watcher w)
    {
        w.open = w.open || w.kind == Kind::any;
        const std::lock_guard lock(mutex);
        const std::uint64_t key = next_key++;
        watchers.emplace(key, std::move(w));
        return key;
    }

    ClientOptions options;
    std::string id;
    std::unique_ptr<dds::Participant> participant;
    std::string my_key;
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
    std::condition_variable_any wake;
    bool stopping = false;
    std::thread watchdog;
    std::map<std::uint64_t, Watcher> watchers;
    std::uint64_t next_key = 1;
    std::map<std::string, std::promise<msg::SceneInfo>> scene_waiters;
    std::map<std::string, msg::Status> last;
    std::map<std::string, std::string> owners;
    std::map<std::string, std::chrono::steady_clock::time_point> beats; // by server id
    std::optional<msg::Heartbeat> latest_heartbeat;
};

namespace {

// Why no server would take the request as it is (empty: it fits).
std::string too_large(const msg::SynthesisRequest& r)
{
    for (const auto& [what, text] : {std::pair{"request_id", &r.request_id()},
                                     {"client_id", &r.client_id()},
                                     {"scene_id", &r.scene_id()},
                                     {"character_id", &r.character().character_id()}}) {
        if (text->size() > msg::MAX_ID_LENGTH) {
            return std::string(what) + " of " + std::to_string(text->size()) + " characters (at most " +
                   std::to_string(msg::MAX_ID_LENGTH) + ")";
        }
    }
    if (r.tasks().size() > msg::MAX_TASKS) {
        return std::to_string(r.tasks().size()) + " tasks; at most " + std::to_string(msg::MAX_TASKS) +
               " per request";
    }
    const std::size_t bytes = msg::SynthesisRequest::getCdrSerializedSize(r) + 4;
    if (bytes > dds::SafeType<msg::SynthesisRequest>::cap()) {
        return "the request takes " + std::to_string(bytes) + " bytes; a server takes at most " +
               std::to_string(dds::SafeType<msg::SynthesisRequest>::cap());
    }
    return {};
}

std::int64_t now_ns()
{
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

} // namespace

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

const std::string& Client::key() const
{
    return impl_->my_key;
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
    Impl::Watcher w;
    w.kind = Impl::Kind::own;
    w.request_id = request.request_id();
    w.handlers = std::move(h);
    w.done = std::make_shared<std::promise<msg::Status>>();
    std::future<msg::Status> f = w.done->get_future();
    // What no server would take is refused here, with the reason (a sample over the type's cap would
    // be dropped by every server's transport, unanswered).
    if (const std::string why = too_large(request); !why.empty()) {
        w.done->set_value(impl_->local_failure(request.request_id(), msg::BAD_REQUEST, why));
        return f;
    }
    {
        // Two requests of one client with one id could not be told apart: refuse the second here.
        const std::lock_guard lock(impl_->mutex);
        for (const auto& [key, other] : impl_->watchers) {
            if (other.kind == Impl::Kind::own && other.request_id == request.request_id() && other.done) {
                w.done->set_value(impl_->local_failure(
                    request.request_id(), msg::BAD_REQUEST,
                    "request id '" + dds::printable(request.request_id()) +
                        "' is already in flight from this client; give every request its own id"));
                return f;
            }
        }
    }
    impl_->add(std::move(w)); // before sending: nothing is missed
    if (!impl_->synthesis.write(request)) {
        throw ClientError("the synthesis request could not be sent");
    }
    return f;
}

Watch Client::watch(const std::string& request_id, Handlers h)
{
    Impl::Watcher w;
    w.kind = Impl::Kind::any;
    w.request_id = request_id;
    w.handlers = std::move(h);
    const std::uint64_t key = impl_->add(std::move(w));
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

std::future<msg::Status> Client::cancel(const std::string& request_id, const std::string& cancel_key)
{
    Impl::Watcher w;
    w.kind = Impl::Kind::cancel;
    w.request_id = request_id;
    w.open = true;
    w.done = std::make_shared<std::promise<msg::Status>>();
    w.not_before_ns = now_ns() - 1'000'000; // 1 ms of slack for clock reading
    std::future<msg::Status> f = w.done->get_future();
    impl_->add(std::move(w));
    msg::CancelRequest c;
    c.api_version(msg::CURRENT_API);
    c.request_id(request_id);
    c.client_id(impl_->id);
    c.cancel_key(cancel_key);
    if (!impl_->cancel.write(c)) {
        throw ClientError("the cancel request could not be sent");
    }
    return f;
}

std::future<msg::Status> Client::replay(const std::string& request_id, Handlers h)
{
    msg::ReplayRequest r;
    r.api_version(msg::CURRENT_API);
    r.request_id(request_id);
    r.client_id(impl_->id);
    r.reply_id(new_request_id(impl_->id) + "-replay");
    Impl::Watcher w;
    w.kind = Impl::Kind::own;
    w.request_id = r.reply_id();
    w.shown_id = request_id;
    w.open = true; // the reply id is this client's alone
    w.handlers = std::move(h);
    w.done = std::make_shared<std::promise<msg::Status>>();
    std::future<msg::Status> f = w.done->get_future();
    impl_->add(std::move(w));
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
