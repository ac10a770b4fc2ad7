#include <inhabit/idl/dds.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>

#include <cstdio>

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

template <class Qos> void common(Qos& q, Channel c)
{
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind =
        transient_local(c) ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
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
    return q;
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

std::string participant_key(const fdds::InstanceHandle_t& endpoint)
{
    return prefix_hex(eprosima::fastrtps::rtps::iHandle2GUID(endpoint).guidPrefix);
}

std::string sender_key(const fdds::SampleInfo& info)
{
    return prefix_hex(info.sample_identity.writer_guid().guidPrefix);
}

Participant::Participant(int domain, const std::string& name, Naming naming) : naming_(naming)
{
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles(); // FASTRTPS_DEFAULT_PROFILES_FILE, when set
    fdds::DomainParticipantQos q;
    factory->get_default_participant_qos(q);
    q.name(name);
    // Peers that die are dropped after 4 s, so their unacknowledged samples stop holding history.
    q.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(4, 0);
    q.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(1, 0);
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), q);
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
