#include <inhabit/idl/dds.hpp>
#include <inhabit/server/service.hpp>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

namespace inhabit::server {

struct Service::Job {
    msg::SynthesisRequest request;
    std::string peer;
    std::atomic<bool> stop{false};
    std::atomic<bool> shutting_down{false};
    bool running = false; // under the service mutex
};

struct Service::Result {
    msg::SkeletonDescription skeleton;
    std::vector<msg::MotionFrame> frames;
    msg::Status status;
};

namespace {

msg::Status status_of(const msg::SynthesisRequest& r, msg::RequestState state)
{
    msg::Status s;
    s.api_version(msg::CURRENT_API);
    s.request_id(r.request_id());
    s.client_id(r.client_id());
    s.state(state);
    return s;
}

} // namespace

// Forwards a running request's output, records it for replay and turns progress into statuses
// (at most four a second, and at every new task).
class Service::Recorder : public FrameOutput {
public:
    Recorder(Service& service, const msg::SynthesisRequest& r) : service_(service), request_(r)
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
        service_.out_.frame(f);
        if (recording_) {
            result_->frames.push_back(f);
            recording_ = result_->frames.size() <= service_.options_.keep_frames;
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
        msg::Status s = status_of(request_, msg::RUNNING);
        s.progress(p);
        s.task_index(task);
        s.frames(frames_);
        service_.out_.status(s);
    }
    std::shared_ptr<Result> result() const { return recording_ ? result_ : nullptr; }
    std::uint32_t frames() const { return frames_; }

private:
    Service& service_;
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

void Service::reject(const msg::SynthesisRequest& r, const Rejection& why)
{
    spdlog::info("request '{}' from '{}' rejected ({}): {}", r.request_id(), r.client_id(),
                 dds::error_name(why.code), why.message);
    {
        const std::lock_guard lock(mutex_);
        ++counts_.rejected;
    }
    out_.status(failed_status(r, why));
}

void Service::submit(const msg::SynthesisRequest& r, const std::string& peer)
{
    if (auto why = validate_request(r, options_.limits)) {
        reject(r, *why);
        return;
    }
    for (std::size_t i = 0; i < r.tasks().size(); ++i) {
        if (auto why = synthesizer_.unavailable(r.tasks()[i].kind())) {
            reject(r, {msg::UNAVAILABLE, fmt::format("task {}: {}", i, *why), std::nullopt});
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
                                        r.request_id()),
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
        reject(r, *why);
        return;
    }
    spdlog::info("request '{}' from '{}' queued ({} tasks in '{}', position {})", r.request_id(),
                 r.client_id(), r.tasks().size(), r.scene_id(), position);
    out_.status(status_of(r, msg::QUEUED));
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
        } else if (job.stop) {
            final_status = status_of(r, msg::CANCELLED);
        } else {
            out_.await_peer(job.peer, options_.await_peer);
            msg::Status running = status_of(r, msg::RUNNING);
            out_.status(running);
            Recorder rec(*this, r);
            const SynthesisOutcome o = synthesizer_.run(*scene.scene, r, rec, job.stop);
            final_status = status_of(r, o.state);
            final_status.error(o.error);
            final_status.message(o.message);
            final_status.frames(o.frames);
            final_status.task_index(r.tasks().empty() ? 0 : static_cast<std::uint32_t>(r.tasks().size() - 1));
            final_status.progress(o.state == msg::DONE ? 1.0 : 0.0);
            spdlog::info("request '{}' {}: {} frames ({:.1f} s of motion) in {:.2f} s — {}", r.request_id(),
                         dds::state_name(o.state), o.frames, o.motion_seconds, o.compute_seconds, o.message);
            if (o.state == msg::DONE) {
                result = rec.result();
            }
        }
    } catch (const std::exception& e) {
        final_status = status_of(r, msg::FAILED);
        final_status.error(msg::INTERNAL);
        final_status.message(fmt::format("internal error: {}", e.what()));
        spdlog::error("request '{}': {}", r.request_id(), e.what());
    }
    if (job.shutting_down && final_status.state() == msg::CANCELLED) {
        final_status.state(msg::FAILED);
        final_status.error(msg::SHUTTING_DOWN);
        final_status.message("the server shut down during the request; send it again to another server");
    } else if (final_status.state() == msg::CANCELLED && final_status.message().empty()) {
        final_status.message("cancelled before it started");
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
    result_frames_ = 0;
    for (const auto& old : results_) {
        result_frames_ += old->frames.size();
    }
    results_.push_back(std::move(result));
    result_frames_ += results_.back()->frames.size();
    while (results_.size() > 1 &&
           (results_.size() > options_.keep_results || result_frames_ > options_.keep_frames)) {
        result_frames_ -= results_.front()->frames.size();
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
    if (r.api_version() != msg::CURRENT_API) {
        fail(fmt::format("api_version {}: this server speaks version {}; update the client", r.api_version(),
                         msg::CURRENT_API));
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
            spdlog::info("scene '{}' for '{}': {}", r.scene_id(), r.client_id(), l.message);
            fail(l.message);
            return;
        }
        spdlog::info("scene '{}' for '{}': {} objects, {}", l.scene->id, r.client_id(),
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

void Service::cancel(const msg::CancelRequest& c)
{
    msg::SynthesisRequest who;
    who.request_id(c.request_id());
    who.client_id(c.client_id());
    std::shared_ptr<Job> job;
    bool was_queued = false;
    bool finished = false;
    {
        const std::lock_guard lock(mutex_);
        if (const auto it = active_.find(c.request_id()); it != active_.end()) {
            job = it->second;
            job->stop = true;
            if (!job->running) {
                queue_.erase(std::remove(queue_.begin(), queue_.end(), job), queue_.end());
                active_.erase(it);
                --counts_.queued;
                ++counts_.cancelled;
                was_queued = true;
            }
        } else {
            finished = std::any_of(results_.begin(), results_.end(), [&](const auto& res) {
                return res->status.request_id() == c.request_id();
            });
        }
    }
    if (job == nullptr) {
        if (finished) {
            spdlog::info("cancel of '{}' from '{}': already finished", c.request_id(), c.client_id());
            return; // its final status stands
        }
        reject(who, {msg::BAD_REQUEST,
                     fmt::format("cancel: no queued or running request '{}'", c.request_id()), std::nullopt});
        return;
    }
    spdlog::info("cancel of '{}' from '{}' ({})", c.request_id(), c.client_id(),
                 was_queued ? "queued" : "running");
    if (was_queued) {
        msg::Status s = status_of(job->request, msg::CANCELLED);
        s.message(fmt::format("cancelled by '{}' while queued", c.client_id()));
        out_.status(s);
    }
}

void Service::replay(const msg::ReplayRequest& r, const std::string& peer)
{
    msg::SynthesisRequest who;
    who.request_id(r.request_id());
    who.client_id(r.client_id());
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
        reject(who, {msg::BAD_REQUEST,
                     running ? fmt::format("replay: request '{}' is still being synthesized; its frames are "
                                           "streaming now",
                                           r.request_id())
                             : fmt::format("replay: no finished request '{}' is kept (this server keeps the "
                                           "last {} results)",
                                           r.request_id(), options_.keep_results),
                     std::nullopt});
        return;
    }
    post_aux([this, result, peer, client = r.client_id()] {
        out_.await_peer(peer, options_.await_peer);
        spdlog::info("replaying '{}' ({} frames) for '{}'", result->status.request_id(),
                     result->frames.size(), client);
        out_.skeleton(result->skeleton);
        for (const auto& f : result->frames) {
            out_.frame(f);
        }
        msg::Status s = result->status;
        s.message(fmt::format("replayed {} frames for '{}'", result->frames.size(), client));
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
                std::nullopt});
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
