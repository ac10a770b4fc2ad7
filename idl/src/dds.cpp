#include <inhabit/idl/dds.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/common/CacheChange.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include <cstdio>
#include <cstdlib>
#include <set>

namespace inhabit::dds {

namespace {

struct ChannelSpec {
    const char* topic;
    const char* type; // the IDL struct in module inhabit::msg
};

ChannelSpec spec(Channel c)
{
    switch (c) {
    case Channel::scene_load:
        return {"inhabit/scene_load", "SceneLoadRequest"};
    case Channel::scene_info:
        return {"inhabit/scene_info", "SceneInfo"};
    case Channel::synthesis:
        return {"inhabit/synthesis", "SynthesisRequest"};
    case Channel::status:
        return {"inhabit/status", "Status"};
    case Channel::skeleton:
        return {"inhabit/skeleton", "SkeletonDescription"};
    case Channel::frames:
        return {"inhabit/frames", "MotionFrame"};
    case Channel::cancel:
        return {"inhabit/cancel", "CancelRequest"};
    case Channel::replay:
        return {"inhabit/replay", "ReplayRequest"};
    case Channel::heartbeat:
        return {"inhabit/heartbeat", "Heartbeat"};
    }
    throw std::invalid_argument("unknown DDS channel");
}

// Keep-last depth of each topic's history (writer side; readers keep at least as much).
int depth(Channel c)
{
    switch (c) {
    case Channel::frames:
        return kFrameHistory;
    case Channel::heartbeat:
        return 1;
    case Channel::status:
    case Channel::scene_info:
        return 256;
    case Channel::skeleton:
        return 64;
    default:
        return 256;
    }
}

// Server → client answers a late reader still needs; frames are replayed on request instead.
bool transient_local(Channel c)
{
    return c == Channel::scene_info || c == Channel::status || c == Channel::skeleton ||
           c == Channel::heartbeat;
}

// What clients send the server: its readers take samples into fixed-size buffers of the type's cap,
// so a larger sample is refused by the transport before anything is allocated for it.
bool to_server(Channel c)
{
    return c == Channel::scene_load || c == Channel::synthesis || c == Channel::cancel ||
           c == Channel::replay;
}

template <class Qos> void common(Qos& q, Channel c)
{
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind =
        transient_local(c) ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = c == Channel::frames ? fdds::KEEP_ALL_HISTORY_QOS : fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth(c);
    q.resource_limits().max_instances = 1;
    q.resource_limits().max_samples_per_instance = depth(c);
    q.resource_limits().max_samples = depth(c);
    q.resource_limits().allocated_samples = std::min(depth(c), 64);
}

} // namespace

std::string topic_name(Channel c, const Naming& n)
{
    return (n.ros2 ? std::string("rt/") : std::string()) + spec(c).topic;
}

std::string type_name(Channel c, const Naming& n)
{
    return n.ros2 ? std::string("inhabit::msg::dds_::") + spec(c).type + "_"
                  : std::string("inhabit::msg::") + spec(c).type;
}

fdds::DataWriterQos writer_qos(Channel c)
{
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    common(q, c);
    // Repair losses within ~50 ms instead of the default 3 s heartbeat period.
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 50'000'000);
    q.reliable_writer_qos().times.nackResponseDelay = eprosima::fastrtps::Duration_t(0, 0);
    q.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 200'000'000);
    // Publish from the writing thread: the lowest latency, and writes keep their order.
    q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
    return q;
}

fdds::DataReaderQos reader_qos(Channel c)
{
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    common(q, c);
    q.reliable_reader_qos().times.heartbeatResponseDelay = eprosima::fastrtps::Duration_t(0, 0);
    if (to_server(c)) {
        q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_MEMORY_MODE;
    }
    return q;
}

namespace detail {

bool& last_refused()
{
    thread_local bool refused = false;
    return refused;
}

std::string check_encapsulation(const unsigned char* data, std::uint32_t length, std::uint32_t cap)
{
    if (data == nullptr || length < 4) {
        return "shorter than the 4-byte encapsulation header";
    }
    if (length > cap) {
        return "a sample of " + std::to_string(length) + " bytes; this type takes at most " +
               std::to_string(cap);
    }
    if (data[0] != 0 || data[1] > 1) {
        char kind[8];
        std::snprintf(kind, sizeof kind, "%02x%02x", static_cast<unsigned>(data[0]),
                      static_cast<unsigned>(data[1]));
        const bool xcdr2 = data[0] == 0 && data[1] >= 6 && data[1] <= 11;
        return std::string("encapsulation 0x") + kind +
               (xcdr2
                    ? " (XCDR2): Inhabit reads plain CDR (XCDR1); set the peer's data representation to XCDR1"
                    : " is not plain CDR");
    }
    return {};
}

} // namespace detail

namespace {

struct DropLog {
    std::mutex mutex;
    std::map<std::string, std::uint64_t> by_topic;          // every refusal
    std::set<std::pair<std::string, std::string>> reported; // (topic, peer)
    std::map<std::string, std::uint64_t> unreported;        // by topic, since the last summary
    std::chrono::steady_clock::time_point last_summary{};
    std::function<void(const std::string&)> report = [](const std::string& line) {
        std::fprintf(stderr, "%s\n", line.c_str());
    };
};

DropLog& drop_log()
{
    static DropLog log;
    return log;
}

} // namespace

void set_drop_reporter(std::function<void(const std::string& line)> report)
{
    DropLog& log = drop_log();
    const std::lock_guard lock(log.mutex);
    log.report = std::move(report);
}

void note_dropped(Channel c, const std::string& peer, const std::string& why)
{
    DropLog& log = drop_log();
    const std::string topic = spec(c).topic;
    std::vector<std::string> lines;
    std::function<void(const std::string&)> report;
    {
        const std::lock_guard lock(log.mutex);
        ++log.by_topic[topic];
        // One line per peer and topic; the set is bounded so that a flood of fake peers cannot grow it.
        if (log.reported.size() < 4096 && log.reported.emplace(topic, peer).second) {
            lines.push_back("dropped a sample on " + topic + " from peer " + peer + ": " +
                            printable(why, 200) +
                            " (further samples refused from this peer on this topic are only counted)");
        } else {
            ++log.unreported[topic];
        }
        const auto now = std::chrono::steady_clock::now();
        if (!log.unreported.empty() && now - log.last_summary >= std::chrono::seconds(10)) {
            for (const auto& [t, n] : log.unreported) {
                lines.push_back("dropped " + std::to_string(n) + " more unreadable samples on " + t + " (" +
                                std::to_string(log.by_topic[t]) + " in all)");
            }
            log.unreported.clear();
            log.last_summary = now;
        }
        report = log.report;
    }
    for (const auto& l : lines) {
        report(l);
    }
}

std::string printable(std::string_view s, std::size_t max)
{
    std::string out;
    const std::size_t n = std::min(s.size(), max);
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<unsigned char>(s[i]);
        if (c < 0x20 || c >= 0x7f || c == '\\') {
            char esc[8];
            std::snprintf(esc, sizeof esc, "\\x%02x", static_cast<unsigned>(c));
            out += esc;
        } else {
            out += static_cast<char>(c);
        }
    }
    if (s.size() > max) {
        out += "…(" + std::to_string(s.size()) + " bytes)";
    }
    return out;
}

namespace {

std::string prefix_hex(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix)
{
    std::string key;
    char hex[3];
    for (const auto b : prefix.value) {
        std::snprintf(hex, sizeof hex, "%02x", static_cast<unsigned>(b));
        key += hex;
    }
    return key;
}

} // namespace

std::string detail::sender_of(const eprosima::fastrtps::rtps::SerializedPayload_t* payload)
{
    // Fast DDS 2.9 deserializes `&change->serializedPayload` of a CacheChange_t from the reader's
    // pool, and the change knows its writer: step back from the member to the change. The offset
    // comes from a probe object (offsetof is not defined for CacheChange_t, which is not
    // standard-layout).
    using eprosima::fastrtps::rtps::CacheChange_t;
    static const std::ptrdiff_t offset = [] {
        const CacheChange_t probe;
        return reinterpret_cast<const char*>(&probe.serializedPayload) -
               reinterpret_cast<const char*>(&probe);
    }();
    const auto* change =
        reinterpret_cast<const CacheChange_t*>(reinterpret_cast<const char*>(payload) - offset);
    return prefix_hex(change->writerGUID.guidPrefix);
}

std::string participant_key(const fdds::InstanceHandle_t& endpoint)
{
    return prefix_hex(eprosima::fastrtps::rtps::iHandle2GUID(endpoint).guidPrefix);
}

std::string sender_key(const fdds::SampleInfo& info)
{
    return prefix_hex(info.sample_identity.writer_guid().guidPrefix);
}

namespace {

class PeerListener : public fdds::DomainParticipantListener {
public:
    explicit PeerListener(std::function<void(const std::string&)> f) : f_(std::move(f)) {}
    void on_participant_discovery(fdds::DomainParticipant*,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override
    {
        using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
        if (info.status == S::REMOVED_PARTICIPANT || info.status == S::DROPPED_PARTICIPANT) {
            try {
                f_(prefix_hex(info.info.m_guid.guidPrefix));
            } catch (const std::exception&) { // never out of a Fast DDS thread
            }
        }
    }

private:
    std::function<void(const std::string&)> f_;
};

} // namespace

Participant::Participant(int domain, const std::string& name, Naming naming,
                         std::function<void(const std::string& peer)> on_peer_left)
    : naming_(naming)
{
    if (on_peer_left) {
        peer_listener_ = std::make_unique<PeerListener>(std::move(on_peer_left));
    }
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles(); // FASTRTPS_DEFAULT_PROFILES_FILE, when set
    fdds::DomainParticipantQos q;
    factory->get_default_participant_qos(q);
    q.name(name);
    // Without a profile file: UDP only. Fast DDS 2.9's shared-memory transport can be left broken by
    // a peer killed mid-stream (its zombie port is later reused), so that new participants on the
    // host cannot reach the server until it restarts (fixed upstream after 2.9). Loopback UDP is
    // fast enough for the frame rates here; docker/fastdds-shm.xml still opts in to shared memory.
    if (const char* profiles = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
        profiles == nullptr || *profiles == 0) {
        auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
        udp->sendBufferSize = 1 << 20;
        udp->receiveBufferSize = 4 << 20;
        q.transport().use_builtin_transports = false;
        q.transport().user_transports.push_back(udp);
    }
    // Peers that die are dropped after 4 s, so their unacknowledged samples stop holding history.
    q.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(4, 0);
    q.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(1, 0);
    // Only discovery goes to the participant's listener; data stays with each reader's own.
    participant_ =
        factory->create_participant(static_cast<fdds::DomainId_t>(domain), q, peer_listener_.get(),
                                    peer_listener_ ? fdds::StatusMask::none() : fdds::StatusMask::all());
    if (participant_ == nullptr) {
        throw DdsError("Fast DDS could not create a participant on domain " + std::to_string(domain) +
                       " (check FASTRTPS_DEFAULT_PROFILES_FILE and the domain id, 0-232)");
    }
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
        close();
        throw DdsError("Fast DDS could not create a publisher or subscriber");
    }
}

Participant::~Participant()
{
    close();
}

void Participant::close()
{
    if (participant_ != nullptr) {
        participant_->delete_contained_entities();
        fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
        participant_ = nullptr;
    }
}

std::string Participant::key() const
{
    return participant_key(participant_->get_instance_handle());
}

fdds::Topic* Participant::topic(Channel c, fdds::TypeSupport& type)
{
    const std::string tn = type_name(c, naming_);
    if (participant_->find_type(tn).empty() &&
        participant_->register_type(type, tn) != ReturnCode::RETCODE_OK) {
        throw DdsError("Fast DDS could not register type " + tn);
    }
    const std::string name = topic_name(c, naming_);
    if (auto* existing = dynamic_cast<fdds::Topic*>(participant_->lookup_topicdescription(name))) {
        return existing;
    }
    fdds::Topic* t = participant_->create_topic(name, tn, fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) {
        throw DdsError("Fast DDS could not create topic " + name);
    }
    return t;
}

fdds::DataWriter* Participant::create_writer(Channel c, fdds::TypeSupport type, fdds::DataWriterListener* l)
{
    fdds::DataWriter* w = publisher_->create_datawriter(topic(c, type), writer_qos(c), l);
    if (w == nullptr) {
        throw DdsError("Fast DDS could not create a writer on " + topic_name(c, naming_));
    }
    return w;
}

fdds::DataReader* Participant::create_reader(Channel c, fdds::TypeSupport type, fdds::DataReaderListener* l)
{
    fdds::DataReader* r = subscriber_->create_datareader(topic(c, type), reader_qos(c), l);
    if (r == nullptr) {
        throw DdsError("Fast DDS could not create a reader on " + topic_name(c, naming_));
    }
    return r;
}

void Participant::keep(std::shared_ptr<void> listener)
{
    listeners_.push_back(std::move(listener));
}

std::string_view state_name(msg::RequestState s)
{
    switch (s) {
    case msg::QUEUED:
        return "queued";
    case msg::RUNNING:
        return "running";
    case msg::DONE:
        return "done";
    case msg::FAILED:
        return "failed";
    case msg::CANCELLED:
        return "cancelled";
    }
    return "unknown";
}

std::string_view error_name(msg::ErrorCode e)
{
    switch (e) {
    case msg::NONE:
        return "none";
    case msg::BAD_REQUEST:
        return "bad_request";
    case msg::UNKNOWN_SCENE:
        return "unknown_scene";
    case msg::SCENE_OUTSIDE_ROOT:
        return "scene_outside_root";
    case msg::UNKNOWN_OBJECT:
        return "unknown_object";
    case msg::NOT_AFFORDED:
        return "not_afforded";
    case msg::UNREACHABLE:
        return "unreachable";
    case msg::UNAVAILABLE:
        return "unavailable";
    case msg::BUSY:
        return "busy";
    case msg::INTERNAL:
        return "internal";
    case msg::SHUTTING_DOWN:
        return "shutting_down";
    case msg::SERVER_LOST:
        return "server_lost";
    case msg::NOT_OWNER:
        return "not_owner";
    }
    return "unknown";
}

std::string_view task_name(msg::TaskKind k)
{
    switch (k) {
    case msg::WALK_TO:
        return "walk_to";
    case msg::SIT_ON:
        return "sit_on";
    case msg::LIE_ON:
        return "lie_on";
    case msg::STAND_UP:
        return "stand_up";
    case msg::WAIT:
        return "wait";
    }
    return "unknown";
}

} // namespace inhabit::dds
