#pragma once
// How Inhabit's types travel over DDS, shared by the server and every client so both sides agree:
// the topic of each type, its name on the wire (plain or ROS 2-mangled), the QoS of each topic,
// and small RAII wrappers over Fast DDS's participant, writers and readers.
//
// Topics (prefix "rt/" with ROS 2 naming, so `ros2 topic echo /inhabit/frames` can listen):
//   inhabit/scene_load  SceneLoadRequest   client → server
//   inhabit/scene_info  SceneInfo          server → client   reliable, transient-local
//   inhabit/synthesis   SynthesisRequest   client → server
//   inhabit/status      Status             server → client   reliable, transient-local
//   inhabit/skeleton    SkeletonDescription server → client  reliable, transient-local
//   inhabit/frames      MotionFrame        server → client   reliable, volatile, deep history
//   inhabit/cancel      CancelRequest      client → server
//   inhabit/replay      ReplayRequest      client → server
//   inhabit/heartbeat   Heartbeat          server → client   once a second, transient-local
#include <inhabit/idl/Heartbeat.h>
#include <inhabit/idl/HeartbeatPubSubTypes.h>
#include <inhabit/idl/Service.h>
#include <inhabit/idl/ServicePubSubTypes.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>

namespace inhabit::dds {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

enum class Channel { scene_load, scene_info, synthesis, status, skeleton, frames, cancel, replay, heartbeat };

/// Frames a writer keeps unacknowledged (and a reader holds untaken): 200 s of one character at
/// 40 fps. Frames are KEEP_ALL: a writer whose readers are this far behind waits for them (the
/// server's frame() retries), instead of overwriting frames a slow subscriber has not read yet.
inline constexpr int kFrameHistory = 8192;

struct Naming {
    bool ros2 = false; ///< "rt/" topic prefix and pkg::msg::dds_::Type_ type names
};

std::string topic_name(Channel c, const Naming& n = {});
std::string type_name(Channel c, const Naming& n = {});
fdds::DataWriterQos writer_qos(Channel c);
fdds::DataReaderQos reader_qos(Channel c);

/// Thrown when Fast DDS refuses to create an entity (bad profile, no transport, ...).
class DdsError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The participant key of an endpoint (the GUID prefix as hex), to tell which peer sent a sample.
std::string participant_key(const fdds::InstanceHandle_t& endpoint);
/// The participant key of a sample's sender.
std::string sender_key(const fdds::SampleInfo& info);

/// `min_cap`: the fewest bytes a sample of the type may take however small its IDL bound (which
/// counts every string at 255 characters): room for honest long strings on the small types.
template <class T> struct TypeOf;
#define INHABIT_DDS_TYPE(T, C, MIN_CAP)                                                                      \
    template <> struct TypeOf<msg::T> {                                                                      \
        using PubSub = msg::T##PubSubType;                                                                   \
        static constexpr Channel channel = Channel::C;                                                       \
        static constexpr std::uint32_t min_cap = MIN_CAP;                                                    \
    }
INHABIT_DDS_TYPE(SceneLoadRequest, scene_load, 8 << 10);
INHABIT_DDS_TYPE(SceneInfo, scene_info, 64 << 10);
INHABIT_DDS_TYPE(SynthesisRequest, synthesis, 64 << 10);
INHABIT_DDS_TYPE(Status, status, 16 << 10);
INHABIT_DDS_TYPE(SkeletonDescription, skeleton, 64 << 10);
INHABIT_DDS_TYPE(MotionFrame, frames, 16 << 10);
INHABIT_DDS_TYPE(CancelRequest, cancel, 8 << 10);
INHABIT_DDS_TYPE(ReplayRequest, replay, 8 << 10);
INHABIT_DDS_TYPE(Heartbeat, heartbeat, 64 << 10);
#undef INHABIT_DDS_TYPE

void note_dropped(Channel c, const std::string& peer, const std::string& why);

namespace detail {
/// Whether the last SafeType::deserialize on this thread refused its sample. Fast DDS 2.9 skips a
/// refused sample itself; older releases hand it to take() as valid, so readers check this too.
bool& last_refused();
/// Checks the 4-byte encapsulation header: plain CDR (XCDR1), either byte order. Empty: fine.
std::string check_encapsulation(const unsigned char* data, std::uint32_t length, std::uint32_t cap);
/// The participant key of the writer of the sample whose payload Fast DDS is deserializing (it
/// passes the payload member of the reader's cache change). Only for payloads from Fast DDS.
std::string sender_of(const eprosima::fastrtps::rtps::SerializedPayload_t* payload);
} // namespace detail

/// A topic type whose reading cannot fail loudly: a sample larger than the type's cap, with an
/// encapsulation other than plain CDR (an XCDR2 peer), or that Fast CDR cannot read (truncated, a
/// boolean byte other than 0/1, lengths past the end) is refused, counted and reported with its
/// sender (note_dropped); no exception leaves it.
template <class T> class SafeType : public TypeOf<T>::PubSub {
public:
    using Base = typename TypeOf<T>::PubSub;
    SafeType() { this->m_typeSize = cap(); }
    /// The largest serialized sample (encapsulation included) a reader accepts.
    static std::uint32_t cap()
    {
        const auto bound = static_cast<std::uint32_t>(T::getMaxCdrSerializedSize()) + 4;
        return std::max(bound, TypeOf<T>::min_cap);
    }
    /// Fast DDS's entry point (payloads from a reader's history).
    bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override
    {
        const std::string why = read(payload, data);
        detail::last_refused() = !why.empty();
        if (why.empty()) {
            return true;
        }
        note_dropped(TypeOf<T>::channel, detail::sender_of(payload), why);
        return false;
    }
    /// Reads a payload into `data` (a T); why it was refused, or empty.
    std::string read(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data)
    {
        std::string error = detail::check_encapsulation(payload->data, payload->length, cap());
        if (!error.empty()) {
            return error;
        }
        try {
            if (Base::deserialize(payload, data)) {
                return {};
            }
            error = "truncated: a length or field runs past the end of the sample";
        } catch (const std::exception& e) { // Fast CDR's BadParamException, bad_alloc, ...
            error = e.what();
        }
        return error.empty() ? "unreadable sample" : error;
    }
};

/// Where refusals are reported (default: one line on stderr). The first refusal from each peer on
/// each topic is reported, later ones are counted and summed up at most every 10 s. Thread-safe.
void set_drop_reporter(std::function<void(const std::string& line)> report);

/// An id or a name from the wire, fit for a log line: at most `max` characters, control and
/// non-ASCII bytes escaped (\xNN), so a hostile id cannot flood the log or forge lines.
std::string printable(std::string_view s, std::size_t max = 80);

/// Tracks a writer's matched readers (discovery is asynchronous: wait before relying on it).
class MatchCounter : public fdds::DataWriterListener {
public:
    void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override
    {
        const std::lock_guard lock(mutex_);
        const std::string key = participant_key(s.last_subscription_handle);
        if (s.current_count_change > 0) {
            ++readers_[key];
        } else if (s.current_count_change < 0 && --readers_[key] <= 0) {
            readers_.erase(key);
        }
        matched_ = s.current_count;
    }
    int matched() const { return matched_; }
    /// Participant keys of the matched readers.
    std::vector<std::string> participants() const
    {
        const std::lock_guard lock(mutex_);
        std::vector<std::string> keys;
        for (const auto& [k, n] : readers_) {
            keys.push_back(k);
        }
        return keys;
    }

private:
    std::atomic<int> matched_{0};
    mutable std::mutex mutex_;
    std::map<std::string, int> readers_;
};

class Participant;

template <class T> class Writer {
public:
    /// False when the sample could not be queued (the writer's resources are exhausted).
    bool write(const T& sample) const { return writer_->write(const_cast<T*>(&sample)); }
    int matched() const { return listener_->matched(); }
    /// Participant keys of the matched readers.
    std::vector<std::string> matched_participants() const { return listener_->participants(); }
    /// Blocks until every reliable reader acknowledged what was written, or the timeout.
    bool flush(std::chrono::milliseconds timeout) const
    {
        const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
        const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout - s);
        return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
                   static_cast<int32_t>(s.count()), static_cast<uint32_t>(ns.count()))) ==
               ReturnCode::RETCODE_OK;
    }

private:
    friend class Participant;
    fdds::DataWriter* writer_ = nullptr; // owned by the participant
    std::shared_ptr<MatchCounter> listener_;
};

template <class T> class ReaderListener : public fdds::DataReaderListener {
public:
    using Callback = std::function<void(const T&, const fdds::SampleInfo&)>;
    explicit ReaderListener(Callback cb) : cb_(std::move(cb)) {}
    void on_data_available(fdds::DataReader* reader) override
    {
        fdds::SampleInfo info;
        for (;;) {
            T sample; // fresh each time: a refused sample may have been half read into it
            detail::last_refused() = false;
            if (reader->take_next_sample(&sample, &info) != ReturnCode::RETCODE_OK) {
                return;
            }
            if (detail::last_refused()) { // reported by SafeType already
                continue;
            }
            if (!info.valid_data) {
                continue;
            }
            try { // an exception must not leave a Fast DDS thread: it would end the process
                cb_(sample, info);
            } catch (const std::exception& e) {
                note_dropped(TypeOf<T>::channel, sender_key(info),
                             std::string("handler failed: ") + e.what());
            }
        }
    }
    void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override
    {
        matched_ = s.current_count;
    }
    int matched() const { return matched_; }

private:
    Callback cb_;
    std::atomic<int> matched_{0};
};

template <class T> class Reader {
public:
    int matched() const { return listener_->matched(); }

private:
    friend class Participant;
    fdds::DataReader* reader_ = nullptr; // owned by the participant
    std::shared_ptr<ReaderListener<T>> listener_;
};

/// A domain participant with one publisher and one subscriber; deletes everything it made.
class Participant {
public:
    /// Uses the default participant profile when FASTRTPS_DEFAULT_PROFILES_FILE names one
    /// (docker/fastdds-shm.xml, docker/fastdds-udp.xml); without it, UDPv4 only. Throws DdsError.
    /// `on_peer_left` (optional) runs on a Fast DDS thread with the participant key of every peer
    /// that leaves the domain or whose lease expires (killed: after ~4 s).
    Participant(int domain, const std::string& name, Naming naming = {},
                std::function<void(const std::string& peer)> on_peer_left = {});
    ~Participant();
    Participant(const Participant&) = delete;
    Participant& operator=(const Participant&) = delete;

    template <class T> Writer<T> writer()
    {
        Writer<T> w;
        w.listener_ = std::make_shared<MatchCounter>();
        constexpr Channel c = TypeOf<T>::channel;
        w.writer_ = create_writer(c, fdds::TypeSupport(new SafeType<T>()), w.listener_.get());
        keep(w.listener_);
        return w;
    }
    /// `cb` runs on a Fast DDS thread, one sample at a time per reader; keep it short.
    template <class T> Reader<T> reader(typename ReaderListener<T>::Callback cb)
    {
        Reader<T> r;
        r.listener_ = std::make_shared<ReaderListener<T>>(std::move(cb));
        constexpr Channel c = TypeOf<T>::channel;
        r.reader_ = create_reader(c, fdds::TypeSupport(new SafeType<T>()), r.listener_.get());
        keep(r.listener_);
        return r;
    }
    const Naming& naming() const { return naming_; }
    std::string key() const;

private:
    fdds::DataWriter* create_writer(Channel c, fdds::TypeSupport type, fdds::DataWriterListener* l);
    fdds::DataReader* create_reader(Channel c, fdds::TypeSupport type, fdds::DataReaderListener* l);
    fdds::Topic* topic(Channel c, fdds::TypeSupport& type);
    void keep(std::shared_ptr<void> listener);
    void close();

    Naming naming_;
    std::unique_ptr<fdds::DomainParticipantListener> peer_listener_; // outlives participant_
    fdds::DomainParticipant* participant_ = nullptr;
    fdds::Publisher* publisher_ = nullptr;
    fdds::Subscriber* subscriber_ = nullptr;
    std::vector<std::shared_ptr<void>> listeners_; // outlive the entities that call them
};

/// Lower-case names of the enums, as the CLI and the logs print them.
std::string_view state_name(msg::RequestState s);
std::string_view error_name(msg::ErrorCode e);
std::string_view task_name(msg::TaskKind k);

} // namespace inhabit::dds
