#pragma once
// What the service tests share: the server as a child process, a client connected to it, a
// request's stream as a subscriber sees it, and requests to send.
#include <inhabit/client/client.hpp>
#include <inhabit/idl/ServicePubSubTypes.h>
#include <inhabit/idl/dds.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "process.hpp"

namespace inhabit::test {

namespace fs = std::filesystem;
namespace ic = inhabit::client;
namespace msg = inhabit::msg;
using namespace std::chrono_literals;

inline const fs::path bin = INHABIT_BIN_DIR;
inline const fs::path source = INHABIT_SOURCE_DIR;

inline fs::path temp_dir(const std::string& name)
{
    const fs::path d =
        fs::temp_directory_path() / ("inhabit-service-test-" + std::to_string(::getpid())) / name;
    fs::create_directories(d);
    return d;
}

// Collects one request's stream as a subscriber sees it.
struct Stream {
    std::mutex m;
    std::vector<msg::MotionFrame> frames;
    std::vector<msg::Status> statuses;
    int skeletons = 0;
    ic::Handlers handlers()
    {
        ic::Handlers h;
        h.on_frame = [this](const msg::MotionFrame& f) {
            const std::lock_guard lock(m);
            frames.push_back(f);
        };
        h.on_status = [this](const msg::Status& s) {
            const std::lock_guard lock(m);
            statuses.push_back(s);
        };
        h.on_skeleton = [this](const msg::SkeletonDescription& s) {
            const std::lock_guard lock(m);
            EXPECT_EQ(s.joint_names().size(), 22u);
            ++skeletons;
        };
        return h;
    }
    /// Every frame 0 … n−1 exactly once, in order, the last one flagged.
    void expect_complete(std::uint32_t n)
    {
        const std::lock_guard lock(m);
        ASSERT_EQ(frames.size(), n);
        for (std::uint32_t i = 0; i < n; ++i) {
            ASSERT_EQ(frames[i].frame_index(), i) << "frame out of order or missing";
            EXPECT_EQ(frames[i].last(), i + 1 == n);
            EXPECT_EQ(frames[i].joint_rotations().size(), 22u);
        }
        EXPECT_GE(skeletons, 1);
    }
    std::size_t size()
    {
        const std::lock_guard lock(m);
        return frames.size();
    }
    /// Waits (≤ 60 s) until `n` frames are in; the number that are.
    std::size_t wait_for(std::size_t n)
    {
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
        while (size() < n && std::chrono::steady_clock::now() < deadline) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        return size();
    }
};

inline msg::Task walk(double x, double y)
{
    msg::Task t;
    t.kind(msg::WALK_TO);
    t.point().x(x);
    t.point().y(y);
    return t;
}

inline msg::SynthesisRequest request(const std::vector<msg::Task>& tasks,
                                     const std::string& scene = "living_room.json")
{
    msg::SynthesisRequest r;
    r.scene_id(scene);
    r.character().character_id("test");
    r.character().height(1.75);
    r.character().start().x(3.0);
    r.character().start().y(0.4);
    r.tasks(tasks);
    r.seed(7);
    return r;
}

// Walks around the room several times with a large search: seconds of compute, so a test can act
// in the middle of it.
inline msg::SynthesisRequest long_request()
{
    msg::SynthesisRequest r = request({walk(5.5, 4.5), walk(0.6, 4.5), walk(3.0, 0.4), walk(5.5, 4.5),
                                       walk(0.6, 4.5), walk(3.0, 0.4), walk(5.5, 4.5), walk(0.6, 4.5)});
    r.budget().root_samples(64); // ~8 s of compute for ~2 min of motion
    r.budget().children(12);
    r.budget().keep(4);
    return r;
}

class Server {
public:
    explicit Server(const Domain& d, std::vector<std::string> extra = {},
                    const fs::path& root = source / "data" / "scenes",
                    const std::vector<std::string>& env = {})
    {
        std::vector<std::string> args{(bin / "inhabitd").string(), "--domain", d.str(), "--scene-root",
                                      root.string()};
        if (std::find(extra.begin(), extra.end(), "--models") == extra.end()) {
            args.insert(args.end(), {"--models", (source / "models").string()});
        }
        args.insert(args.end(), extra.begin(), extra.end());
        log_ = temp_dir("logs") / ("inhabitd-" + std::to_string(counter_++) + ".log");
        process = std::make_unique<Process>(args, log_, env);
    }
    std::unique_ptr<Process> process;

private:
    fs::path log_;
    static inline int counter_ = 0;
};

inline std::unique_ptr<ic::Client> connect(const Domain& d, bool ros2 = false, std::string id = "test-client")
{
    auto c = std::make_unique<ic::Client>(ic::ClientOptions{d.id(), ros2, std::move(id)});
    EXPECT_TRUE(c->wait_for_server(20s)) << "no server";
    return c;
}

inline msg::Status final_status(std::future<msg::Status>& f, std::chrono::seconds timeout = 120s)
{
    if (f.wait_for(timeout) != std::future_status::ready) {
        ADD_FAILURE() << "no final status within " << timeout.count() << " s";
        return {};
    }
    return f.get();
}

inline const fs::path peer_bin = INHABIT_TEST_PEER;

// A sample as a well-behaved writer would put it on the wire (encapsulation included).
template <class T> std::vector<unsigned char> wire(const T& sample)
{
    typename inhabit::dds::TypeOf<T>::PubSub type;
    auto* data = const_cast<T*>(&sample);
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(data)());
    EXPECT_TRUE(type.serialize(data, &payload));
    return {payload.data, payload.data + payload.length};
}

// The first byte where two serializations differ: where a field lies on the wire.
inline std::size_t first_difference(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b)
{
    std::size_t i = 0;
    while (i < a.size() && i < b.size() && a[i] == b[i]) {
        ++i;
    }
    return i;
}

// Runs the test peer: each sample becomes a file, sent as one sample on inhabit/TOPIC.
inline void send_raw(const Domain& d, const std::string& topic,
                     const std::vector<std::vector<unsigned char>>& samples)
{
    const fs::path dir = temp_dir("raw-" + topic);
    std::vector<std::string> args{peer_bin.string(), d.str(), "send", topic};
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const fs::path f = dir / (std::to_string(i) + ".bin");
        std::ofstream(f, std::ios::binary)
            .write(reinterpret_cast<const char*>(samples[i].data()),
                   static_cast<std::streamsize>(samples[i].size()));
        args.push_back(f.string());
    }
    Process peer(args, dir / "peer.log");
    ASSERT_EQ(peer.wait(60s), 0) << peer.output();
}

} // namespace inhabit::test
