#include <inhabit/idl/dds.hpp>
#include <inhabit/server/service.hpp>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

namespace inhabit::server {

struct Service::Job {
    msg::SynthesisRequest request;
    std::string peer; // the owner: the participant key of the sender
    std::atomic<bool> stop{false};
    std::atomic<bool> shutting_down{false};
    std::atomic<bool> over_budget{false};
    bool running = false;      // under the service mutex
    std::string cancel_reason; // under the service mutex: why it was stopped
};

struct Service::Result {
    msg::SkeletonDescription skeleton;
    std::vector<msg::MotionFrame> frames;
    msg::Status status;
    std::size_t bytes = 0;
};

namespace {

msg::Status status_of(const msg::SynthesisRequest& r, msg::RequestState state, const std::string& owner)
{
    msg::Status s;
    s.api_version(msg::CURRENT_API);
    s.request_id(r.request_id());
    s.client_id(r.client_id());
    s.state(state);
    s.owner(owner);
    return s;
}

// What a kept frame costs in memory (the frame and what its sequences and strings hold).
std::size_t frame_bytes(const msg::MotionFrame& f)
{
    return sizeof(msg::MotionFrame) + f.joint_rotations().capacity() * sizeof(msg::Quat) +
           f.markers().capacity() * sizeof(msg::Vec3) + f.request_id().capacity() +
           f.character_id().capacity();
}

// Ids as they go into log lines: bounded and escaped.
std::string id(const std::string& s)
{
    return dds::printable(s, 64);
}

} // namespace

// Forwards a running request's output, records it for replay and turns progress into statuses
// (at most four a second, and at every new task).
class Service::Recorder : public FrameOutput {
public:
    Recorder(Service& service, Job& job) : service_(service), job_(job), request_(job.request)
    {
        result_ = std::make_shared<Result>();
    }
    void skeleton(const msg::SkeletonDescription& s) override
    {
        result_->skeleton = s;
        service_.out_.skeleton(s);
    }
    void frame(const msg::MotionFrame& f) override
    {
        if (f.frame_index() >= service_.options_.limits.max_frames) {
            job_.over_budget = true; // a walk that never arrives: end it instead of streaming forever
            job_.stop = true;
            return;
        }
        service_.out_.frame(f);
        if (recording_) {
            result_->bytes += frame_bytes(f);
            result_->frames.push_back(f);
            recording_ = result_->bytes <= service_.options_.keep_bytes;
        }
        frames_ = f.frame_index() + 1;
    }
    void progress(std::uint32_t task, double p, std::uint32_t /*frames*/) override
    {
        const auto now = std::chrono::steady_clock::now();
        if (task == last_task_ && now - last_ < std::chrono::milliseconds(250)) {
            return;
        }
        last_task_ = task;
        last_ = now;
        msg::Status s = status_of(request_, msg::RUNNING, job_.peer);
        s.progress(p);
        s.task_index(task);
        s.frames(frames_);
        service_.out_.status(s);
    }
    std::shared_ptr<Result> result() const { return recording_ ? result_ : nullptr; }
    std::uint32_t frames() const { return frames_; }

private:
    Service& service_;
    Job& job_;
    const msg::SynthesisRequest& request_;
    std::shared_ptr<Result> result_;
    bool recording_ = true;
    std::uint32_t frames_ = 0;
    std::uint32_t last_task_ = ~0U;
    std::chrono::steady_clock::time_point last_{};
};

Service::Service(SceneRegistry& scenes, const Synthesizer& synthesizer, ServiceOutput& output,
                 ServiceOptions options)
    : scenes_(scenes), synthesizer_(synthesizer), out_(output), options_(std::move(options))
{
    const int n = std::max(1, options_.workers);
    for (int i = 0; i < n; ++i) {
        workers_.emplace_back([this] { worker_loop(); });
    }
    aux_ = std::thread([this] { aux_loop(); });
}

Service::~Service()
{
    shutdown();
}

void Service::reject(const msg::SynthesisRequest& r, const Rejection& why, const std::string& to)
{
    spdlog::info("request '{}' from '{}' rejected ({}): {}", id(r.request_id()), id(r.client_id()),
                 dds::error_name(why.code), dds::printable(why.message, 300));
    {
        const std::lock_guard lock(mutex_);
        ++counts_.rejected;
    }
    msg::Status s = failed_status(r, why);
    s.owner(to);
    out_.status(s);
}

void Service::submit(const msg::SynthesisRequest& r, const std::string& peer)
{
    if (auto why = validate_request(r, options_.limits)) {
        reject(r, *why, peer);
        return;
    }
    for (std::size_t i = 0; i < r.tasks().size(); ++i) {
        if (auto why = synthesizer_.unavailable(r.tasks()[i].kind())) {
            reject(r, {msg::UNAVAILABLE, fmt::format("task {}: {}", i, *why), std::nullopt}, peer);
            return;
        }
    }
    auto job = std::make_shared<Job>();
    job->request = r;
    job->peer = peer;
    std::optional<Rejection> why;
    std::size_t position = 0;
    {
        const std::lock_guard lock(mutex_);
        if (!accepting_) {
            why = Rejection{msg::SHUTTING_DOWN,
                            "the server is shutting down; send the request to another server", std::nullopt};
        } else if (active_.count(r.request_id()) != 0) {
            why = Rejection{msg::BAD_REQUEST,
                            fmt::format("request id '{}' is already queued or running; give every request "
                                        "its own id",
                                        dds::printable(r.request_id())),
                            std::nullopt};
        } else if (queue_.size() >= options_.queue_capacity) {
            why = Rejection{msg::BUSY,
                            fmt::format("the queue is full ({} requests waiting, {} running); retry later",
                                        queue_.size(), counts_.running),
                            std::nullopt};
        } else {
            queue_.push_back(job);
            active_.emplace(r.request_id(), job);
            position = queue_.size();
            ++counts_.queued;
        }
    }
    if (why) {
        reject(r, *why, peer); // to the sender only: a request with that id, if any, is untouched
        return;
    }
    spdlog::info("request '{}' from '{}' queued ({} tasks in '{}', position {}{})", id(r.request_id()),
                 id(r.client_id()), r.tasks().size(), id(r.scene_id()), position,
                 r.detach() ? ", detached" : "");
    out_.status(status_of(r, msg::QUEUED, peer));
    work_cv_.notify_one();
}

void Service::worker_loop()
{
    for (;;) {
        std::shared_ptr<Job> job;
        {
            std::unique_lock lock(mutex_);
            work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
            if (queue_.empty()) {
                return; // stopping
            }
            job = queue_.front();
            queue_.pop_front();
            job->running = true;
            --counts_.queued;
            ++counts_.running;
        }
        run(*job);
        {
            const std::lock_guard lock(mutex_);
            active_.erase(job->request.request_id());
            --counts_.running;
        }
    }
}

void Service::run(Job& job)
{
    const msg::SynthesisRequest& r = job.request;
    auto status_of = [&](const msg::SynthesisRequest& req, msg::RequestState state) {
        return server::status_of(req, state, job.peer);
    };
    msg::Status final_status;
    std::shared_ptr<Result> result;
    try {
        const SceneLookup scene = scenes_.get(r.scene_id());
        std::optional<Rejection> why;
        if (!scene.ok()) {
            why = Rejection{scene.error, scene.message, std::nullopt};
        } else {
            why = validate_in_scene(r, *scene.scene, options_.limits);
        }
        if (why) {
            final_status = failed_status(r, *why);
            final_status.owner(job.peer);
        } else if (job.stop) {
            final_status = status_of(r, msg::CANCELLED);
        } else {
            out_.await_peer(job.peer, options_.await_peer);
            msg::Status running = status_of(r, msg::RUNNING);
            out_.status(running);
            Recorder rec(*this, job);
            const SynthesisOutcome o = synthesizer_.run(*scene.scene, r, rec, job.stop);
            final_status = status_of(r, o.state);
            final_status.error(o.error);
            final_status.message(o.message);
            final_status.frames(o.frames);
            final_status.task_index(r.tasks().empty() ? 0 : static_cast<std::uint32_t>(r.tasks().size() - 1));
            final_status.progress(o.state == msg::DONE ? 1.0 : 0.0);
            if (job.over_budget) {
                final_status.state(msg::FAILED);
                final_status.error(msg::BAD_REQUEST);
                final_status.message(fmt::format("the motion ran past {} frames ({:.0f} s), the most one "
                                                 "request may make; split the tasks into several requests",
                                                 options_.limits.max_frames,
                                                 options_.limits.max_frames / synthesizer_.fps()));
                final_status.frames(rec.frames());
            }
            spdlog::info("request '{}' {}: {} frames ({:.1f} s of motion) in {:.2f} s — {}",
                         id(r.request_id()), dds::state_name(final_status.state()), final_status.frames(),
                         o.motion_seconds, o.compute_seconds, final_status.message());
            if (o.state == msg::DONE) {
                result = rec.result();
            }
        }
    } catch (const std::exception& e) {
        final_status = status_of(r, msg::FAILED);
        final_status.error(msg::INTERNAL);
        final_status.message(fmt::format("internal error: {}", e.what()));
        spdlog::error("request '{}': {}", id(r.request_id()), e.what());
    }
    if (job.shutting_down && final_status.state() == msg::CANCELLED) {
        final_status.state(msg::FAILED);
        final_status.error(msg::SHUTTING_DOWN);
        final_status.message("the server shut down during the request; send it again to another server");
    } else if (final_status.state() == msg::CANCELLED) {
        const std::lock_guard lock(mutex_);
        if (!job.cancel_reason.empty()) {
            final_status.message(job.cancel_reason);
        } else if (final_status.message().empty()) {
            final_status.message("cancelled before it started");
        }
    }
    out_.status(final_status);
    {
        const std::lock_guard lock(mutex_);
        switch (final_status.state()) {
        case msg::DONE:
            ++counts_.done;
            break;
        case msg::CANCELLED:
            ++counts_.cancelled;
            break;
        default:
            ++counts_.failed;
        }
    }
    if (result) {
        result->status = final_status;
        keep_result(std::move(result));
    }
}

void Service::keep_result(std::shared_ptr<const Result> result)
{
    const std::lock_guard lock(mutex_);
    results_.erase(std::remove_if(results_.begin(), results_.end(),
                                  [&](const auto& old) {
                                      return old->status.request_id() == result->status.request_id();
                                  }),
                   results_.end());
    result_bytes_ = 0;
    for (const auto& old : results_) {
        result_bytes_ += old->bytes;
    }
    results_.push_back(std::move(result));
    result_bytes_ += results_.back()->bytes;
    while (results_.size() > 1 &&
           (results_.size() > options_.keep_results || result_bytes_ > options_.keep_bytes)) {
        result_bytes_ -= results_.front()->bytes;
        results_.pop_front();
    }
    counts_.kept_results = results_.size();
}

void Service::post_aux(std::function<void()> f)
{
    {
        const std::lock_guard lock(mutex_);
        aux_queue_.push_back(std::move(f));
    }
    aux_cv_.notify_one();
}

void Service::aux_loop()
{
    for (;;) {
        std::function<void()> f;
        {
            std::unique_lock lock(mutex_);
            aux_cv_.wait(lock, [&] { return stopping_ || !aux_queue_.empty(); });
            if (stopping_) { // scene loads and replays still waiting are moot now
                return;
            }
            f = std::move(aux_queue_.front());
            aux_queue_.pop_front();
        }
        try {
            f();
        } catch (const std::exception& e) {
            spdlog::error("background job: {}", e.what());
        }
    }
}

void Service::load_scene(const msg::SceneLoadRequest& r)
{
    auto fail = [this, r](std::string m) {
        msg::SceneInfo info;
        info.api_version(msg::CURRENT_API);
        info.request_id(r.request_id());
        info.scene_id(r.scene_id());
        info.ok(false);
        info.error(std::move(m));
        out_.scene_info(info);
    };
    if (const auto why = api_mismatch(r.api_version())) {
        fail(why->message);
        return;
    }
    {
        const std::lock_guard lock(mutex_);
        if (!accepting_) {
            fail("the server is shutting down");
            return;
        }
    }
    post_aux([this, r, fail] {
        const SceneLookup l = scenes_.get(r.scene_id());
        if (!l.ok()) {
            spdlog::info("scene '{}' for '{}': {}", id(r.scene_id()), id(r.client_id()),
                         dds::printable(l.message, 300));
            fail(l.message);
            return;
        }
        spdlog::info("scene '{}' for '{}': {} objects, {}", id(l.scene->id), id(r.client_id()),
                     l.scene->scene.objects.size(),
                     l.from_cache ? "in memory" : fmt::format("loaded in {:.2f} s", l.scene->load_seconds));
        out_.scene_info(scene_info(*l.scene, r.request_id(), l.from_cache));
    });
}

std::vector<std::string> Service::preload(const std::vector<std::string>& ids)
{
    std::vector<std::string> failures;
    for (const auto& id : ids) {
        const SceneLookup l = scenes_.get(id);
        if (l.ok()) {
            spdlog::info(
                "preloaded scene '{}': {} objects, {} SDFs in {:.2f} s (navmeshes {} the disk cache, {} "
                "SDFs from it)",
                l.scene->id, l.scene->scene.objects.size(), l.scene->sdfs.size(), l.scene->load_seconds,
                l.scene->navmeshes_from_disk ? "from" : "built, now in", l.scene->sdfs_from_disk);
        } else {
            failures.push_back(fmt::format("{}: {}", id, l.message));
        }
    }
    return failures;
}

bool Service::stop_locked(const std::shared_ptr<Job>& job, std::string reason)
{
    job->stop = true;
    job->cancel_reason = std::move(reason);
    if (job->running) {
        return false;
    }
    queue_.erase(std::remove(queue_.begin(), queue_.end(), job), queue_.end());
    active_.erase(job->request.request_id());
    --counts_.queued;
    ++counts_.cancelled;
    return true;
}

void Service::cancel(const msg::CancelRequest& c, const std::string& peer)
{
    msg::SynthesisRequest who;
    who.request_id(c.request_id());
    who.client_id(c.client_id());
    std::shared_ptr<Job> job;
    bool was_queued = false;
    std::optional<Rejection> refused;
    {
        const std::lock_guard lock(mutex_);
        if (const auto it = active_.find(c.request_id()); it != active_.end()) {
            const bool owner =
                it->second->peer == peer || (!it->second->request.cancel_key().empty() &&
                                             it->second->request.cancel_key() == c.cancel_key());
            if (owner) {
                job = it->second;
                was_queued =
                    stop_locked(job, fmt::format("cancelled by '{}'{}", dds::printable(c.client_id()),
                                                 job->running ? "" : " while queued"));
            } else {
                refused = Rejection{msg::NOT_OWNER,
                                    fmt::format("cancel: request '{}' belongs to another client; only the "
                                                "client that sent it (or one holding its cancel key) can "
                                                "cancel it",
                                                dds::printable(c.request_id())),
                                    std::nullopt};
            }
        } else {
            const auto kept = std::find_if(results_.begin(), results_.end(), [&](const auto& res) {
                return res->status.request_id() == c.request_id();
            });
            refused = Rejection{msg::BAD_REQUEST,
                                kept != results_.end()
                                    ? fmt::format("cancel: request '{}' has already finished ({})",
                                                  dds::printable(c.request_id()),
                                                  dds::state_name((*kept)->status.state()))
                                    : fmt::format("cancel: no queued or running request '{}'",
                                                  dds::printable(c.request_id())),
                                std::nullopt};
        }
    }
    if (refused) {
        reject(who, *refused, peer); // addressed to the asker: the request itself is untouched
        return;
    }
    spdlog::info("cancel of '{}' from '{}' ({})", id(c.request_id()), id(c.client_id()),
                 was_queued ? "queued" : "running");
    if (was_queued) {
        msg::Status s = status_of(job->request, msg::CANCELLED, job->peer);
        s.message(job->cancel_reason);
        out_.status(s);
    }
}

void Service::requester_left(const std::string& peer)
{
    std::vector<std::shared_ptr<Job>> removed;
    std::size_t stopped = 0;
    {
        const std::lock_guard lock(mutex_);
        std::vector<std::shared_ptr<Job>> owned;
        for (const auto& [rid, job] : active_) {
            if (job->peer == peer && !job->request.detach()) {
                owned.push_back(job);
            }
        }
        for (const auto& job : owned) {
            ++stopped;
            if (stop_locked(job,
                            "cancelled: the client that sent it left the DDS domain (send a request with "
                            "detach to keep it running without its client)")) {
                removed.push_back(job);
            }
        }
    }
    if (stopped > 0) {
        spdlog::info("peer {} left: cancelling its {} request(s)", id(peer), stopped);
    }
    for (const auto& job : removed) {
        msg::Status s = status_of(job->request, msg::CANCELLED, job->peer);
        s.message(job->cancel_reason);
        out_.status(s);
    }
}

void Service::replay(const msg::ReplayRequest& r, const std::string& peer)
{
    msg::SynthesisRequest who; // the replay's own stream: nothing goes out under the original id
    who.request_id(r.reply_id());
    who.client_id(r.client_id());
    if (const auto why = api_mismatch(r.api_version())) {
        reject(who, *why, peer);
        return;
    }
    if (r.reply_id().empty() || r.reply_id().size() > msg::MAX_ID_LENGTH || r.reply_id() == r.request_id()) {
        reject(who,
               {msg::BAD_REQUEST,
                "replay: give a reply_id of its own (1 … 256 characters, not the request's id) to "
                "publish the replay under",
                std::nullopt},
               peer);
        return;
    }
    std::shared_ptr<const Result> result;
    bool running = false;
    {
        const std::lock_guard lock(mutex_);
        for (const auto& res : results_) {
            if (res->status.request_id() == r.request_id()) {
                result = res;
            }
        }
        running = active_.count(r.request_id()) != 0;
    }
    if (result == nullptr) {
        reject(who,
               {msg::BAD_REQUEST,
                running ? fmt::format("replay: request '{}' is still being synthesized; its frames are "
                                      "streaming now (watch it instead)",
                                      dds::printable(r.request_id()))
                        : fmt::format("replay: no finished request '{}' is kept (this server keeps the "
                                      "last {} results)",
                                      dds::printable(r.request_id()), options_.keep_results),
                std::nullopt},
               peer);
        return;
    }
    post_aux([this, result, peer, reply = r.reply_id(), client = r.client_id()] {
        out_.await_peer(peer, options_.await_peer);
        spdlog::info("replaying '{}' ({} frames) for '{}' as '{}'", id(result->status.request_id()),
                     result->frames.size(), id(client), id(reply));
        msg::Status running = result->status; // the replay's own stream opens like a request's
        running.request_id(reply);
        running.owner(peer);
        running.state(msg::RUNNING);
        running.progress(0);
        running.message(fmt::format("replaying '{}'", dds::printable(result->status.request_id())));
        out_.status(running);
        msg::SkeletonDescription sk = result->skeleton;
        sk.request_id(reply);
        out_.skeleton(sk);
        for (const auto& f : result->frames) {
            msg::MotionFrame copy = f;
            copy.request_id(reply);
            out_.frame(copy);
        }
        msg::Status s = result->status;
        s.request_id(reply);
        s.owner(peer);
        s.message(fmt::format("replay of '{}': {} frames for '{}'",
                              dds::printable(result->status.request_id()), result->frames.size(),
                              dds::printable(client)));
        out_.status(s);
    });
}

void Service::shutdown()
{
    std::vector<std::shared_ptr<Job>> dropped;
    {
        const std::lock_guard lock(mutex_);
        if (stopping_) {
            return;
        }
        accepting_ = false;
        stopping_ = true;
        dropped.assign(queue_.begin(), queue_.end());
        queue_.clear();
        for (auto& [id, job] : active_) {
            job->shutting_down = true;
            job->stop = true;
        }
        for (const auto& job : dropped) {
            active_.erase(job->request.request_id());
        }
        counts_.queued = 0;
    }
    for (const auto& job : dropped) {
        reject(job->request,
               {msg::SHUTTING_DOWN,
                "the server shut down before the request started; send it again to another server",
                std::nullopt},
               job->peer);
    }
    work_cv_.notify_all();
    aux_cv_.notify_all();
    for (auto& w : workers_) {
        w.join();
    }
    if (aux_.joinable()) {
        aux_.join();
    }
}

ServiceCounts Service::counts() const
{
    const std::lock_guard lock(mutex_);
    return counts_;
}

msg::Heartbeat Service::heartbeat(const std::string& server_id, std::uint64_t beat, double uptime_s) const
{
    msg::Heartbeat hb;
    hb.api_version(msg::CURRENT_API);
    hb.server_id(server_id);
    hb.beat(beat);
    hb.uptime_s(uptime_s);
    const ServiceCounts c = counts();
    hb.requests_queued(static_cast<std::uint32_t>(c.queued));
    hb.requests_running(static_cast<std::uint32_t>(c.running));
    hb.scenes_available(scenes_.available());
    hb.scenes_in_memory(scenes_.loaded_ids());
    hb.scenes_loaded(static_cast<std::uint32_t>(hb.scenes_in_memory().size()));
    hb.workers(static_cast<std::uint32_t>(workers_.size()));
    hb.queue_capacity(static_cast<std::uint32_t>(options_.queue_capacity));
    return hb;
}

} // namespace inhabit::server
