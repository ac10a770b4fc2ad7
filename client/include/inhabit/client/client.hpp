#pragma once
// inhabit::Client: the thin client of an Inhabit server. Depends on the DDS types only (no
// geometry, no motion): load a scene, submit a synthesis request and follow its status, skeleton
// and frames as they stream, cancel, replay a finished request. Thread-safe; callbacks run on
// Fast DDS threads, one sample at a time, in order per topic.
#include <inhabit/idl/Heartbeat.h>
#include <inhabit/idl/Service.h>

#include <chrono>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace inhabit::client {

struct ClientOptions {
    int domain = 0;
    bool ros2 = false;     ///< the server runs with --ros2
    std::string client_id; ///< empty: host name + pid
    /// A request fails with SERVER_LOST when the server running it sent no heartbeat for this long
    /// (it beats once a second), or when no server acknowledged it within `ack_timeout`.
    std::chrono::milliseconds server_timeout{6000};
    std::chrono::milliseconds ack_timeout{15000};
};

/// What a request's stream delivers. Every member is optional. The skeleton always comes before
/// the first frame (frames that overtake it on the wire are held back), and frames come in order.
struct Handlers {
    std::function<void(const msg::Status&)> on_status;
    std::function<void(const msg::SkeletonDescription&)> on_skeleton;
    std::function<void(const msg::MotionFrame&)> on_frame;
};

class ClientError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Ends a watch when destroyed.
class Watch {
public:
    Watch() = default;
    explicit Watch(std::function<void()> stop) : stop_(std::move(stop)) {}
    Watch(Watch&&) noexcept = default;
    Watch& operator=(Watch&& o) noexcept
    {
        reset();
        stop_ = std::move(o.stop_);
        return *this;
    }
    ~Watch() { reset(); }
    void reset()
    {
        if (stop_) {
            stop_();
            stop_ = nullptr;
        }
    }

private:
    std::function<void()> stop_;
};

class Client {
public:
    /// Joins the DDS domain. Throws ClientError when Fast DDS cannot start.
    explicit Client(ClientOptions options = {});
    ~Client();
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;

    /// Waits until a server's heartbeat arrived and the request and stream topics are matched with
    /// it in both directions. False when no server answered within `timeout`.
    bool wait_for_server(std::chrono::milliseconds timeout);
    /// The latest heartbeat of any server.
    std::optional<msg::Heartbeat> heartbeat() const;

    /// Asks the server for a scene (loading it if needed); the future holds its SceneInfo, `ok`
    /// false with the error when it cannot be loaded.
    std::future<msg::SceneInfo> load_scene(const std::string& scene_id);

    /// Sends the request (api_version and client_id filled in; a request id made up if empty) and
    /// follows it: `h` gets its statuses, skeleton and frames; the future resolves with the final
    /// status (done, failed, cancelled). Only answers meant for this client count: a refusal of
    /// someone else's request with the same id, or that request's frames, never reach `h`. The
    /// request belongs to this client (only it can cancel it) and is cancelled when the client goes
    /// away, unless `request.detach()` is set. When the server stops answering, the future resolves
    /// FAILED / SERVER_LOST after ClientOptions::server_timeout.
    std::future<msg::Status> synthesize(msg::SynthesisRequest request, Handlers h = {});
    /// Follows a request sent by anyone (empty id: every request) until the watch is dropped.
    /// Statuses come from the request's owner only (not refusals addressed to other clients).
    Watch watch(const std::string& request_id, Handlers h);
    /// The last status seen of a request from its owner, or addressed to this client (statuses are
    /// kept by the server for late readers).
    std::optional<msg::Status> last_status(const std::string& request_id) const;
    /// Asks the server to cancel a request of this client's (or one sent with `cancel_key`). The
    /// future resolves with the request's CANCELLED status, or the answer addressed to this client
    /// (NOT_OWNER, already finished, unknown), or SERVER_LOST.
    std::future<msg::Status> cancel(const std::string& request_id, const std::string& cancel_key = {});
    /// Asks the server to publish a finished request again; the future resolves with its status.
    /// The replay travels under an id of its own, so it cannot disturb anyone following the
    /// request; `h` sees it under the request's id.
    std::future<msg::Status> replay(const std::string& request_id, Handlers h = {});

    const std::string& client_id() const;
    /// This client's participant key: Status.owner of the requests it sends.
    const std::string& key() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// A request id unique across clients and runs (client id, time, counter).
std::string new_request_id(const std::string& client_id);
/// Lower-case names for printing: "done", "unreachable", "walk_to".
std::string to_string(msg::RequestState s);
std::string to_string(msg::ErrorCode e);
std::string to_string(msg::TaskKind k);

} // namespace inhabit::client
