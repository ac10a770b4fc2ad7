// inhabit-test-peer: a DDS participant that behaves the way Inhabit's own code never would, for the
// service tests (run as its own process, like any other peer on the domain).
//   inhabit-test-peer DOMAIN send TOPIC FILE...      publish each file's bytes, as they are, as one
//                                                   sample on inhabit/TOPIC under the topic's type name
//   inhabit-test-peer DOMAIN frames-first ID N       a server that publishes request ID's N frames,
//                                                   then (300 ms later) its skeleton, then DONE
// Waits (≤ 20 s) for a matching reader before writing and for acknowledgements after; prints
// "sent N" and exits 0, or exits 1 with the reason.
#include <inhabit/idl/dds.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

namespace fdds = eprosima::fastdds::dds;
namespace msg = inhabit::msg;
namespace idds = inhabit::dds;
using namespace std::chrono_literals;

namespace {

// Raw bytes under another type's name: what a broken or hostile peer could send.
class RawBytes : public fdds::TopicDataType {
public:
    explicit RawBytes(const std::string& name)
    {
        setName(name.c_str());
        m_typeSize = 64 << 20;
        m_isGetKeyDefined = false;
    }
    bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override
    {
        const auto* v = static_cast<std::vector<unsigned char>*>(data);
        if (payload->max_size < v->size()) {
            payload->reserve(static_cast<std::uint32_t>(v->size()));
        }
        std::memcpy(payload->data, v->data(), v->size());
        payload->length = static_cast<std::uint32_t>(v->size());
        return true;
    }
    bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
    std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override
    {
        return [data] {
            return static_cast<std::uint32_t>(static_cast<std::vector<unsigned char>*>(data)->size());
        };
    }
    void* createData() override { return new std::vector<unsigned char>(); }
    void deleteData(void* data) override { delete static_cast<std::vector<unsigned char>*>(data); }
    bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

idds::Channel channel(const std::string& topic)
{
    using C = idds::Channel;
    for (const C c : {C::scene_load, C::scene_info, C::synthesis, C::status, C::skeleton, C::frames,
                      C::cancel, C::replay, C::heartbeat}) {
        if (idds::topic_name(c) == "inhabit/" + topic) {
            return c;
        }
    }
    throw std::invalid_argument("unknown topic " + topic);
}

int send(int domain, const std::string& topic, const std::vector<std::string>& files)
{
    const idds::Channel c = channel(topic);
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles();
    fdds::DomainParticipant* p =
        factory->create_participant(static_cast<fdds::DomainId_t>(domain), fdds::PARTICIPANT_QOS_DEFAULT);
    if (p == nullptr) {
        std::fprintf(stderr, "no participant\n");
        return 1;
    }
    fdds::TypeSupport raw(new RawBytes(idds::type_name(c)));
    raw.register_type(p);
    fdds::Topic* t = p->create_topic(idds::topic_name(c), raw.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::Publisher* pub = p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    fdds::DataWriterQos q = idds::writer_qos(c);
    q.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE; // large samples are sent in fragments
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    q.resource_limits().max_samples = 256;
    q.resource_limits().max_samples_per_instance = 256;
    fdds::DataWriter* w = pub->create_datawriter(t, q);
    if (w == nullptr) {
        std::fprintf(stderr, "no writer on %s\n", topic.c_str());
        return 1;
    }
    fdds::PublicationMatchedStatus ms;
    for (int i = 0; i < 2000 && (w->get_publication_matched_status(ms), ms.current_count == 0); ++i) {
        std::this_thread::sleep_for(10ms);
    }
    if (ms.current_count == 0) {
        std::fprintf(stderr, "no reader on %s\n", topic.c_str());
        return 1;
    }
    std::this_thread::sleep_for(300ms); // every matching reader, not only the first
    int sent = 0;
    for (const auto& f : files) {
        std::ifstream in(f, std::ios::binary);
        std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
        sent += w->write(&bytes) ? 1 : 0;
    }
    w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
    std::this_thread::sleep_for(300ms);
    std::printf("sent %d\n", sent);
    std::fflush(stdout);
    p->delete_contained_entities();
    factory->delete_participant(p);
    return sent == static_cast<int>(files.size()) ? 0 : 1;
}

int frames_first(int domain, const std::string& id, int n)
{
    idds::Participant p(domain, "frames-first peer");
    auto frames = p.writer<msg::MotionFrame>();
    auto skeleton = p.writer<msg::SkeletonDescription>();
    auto status = p.writer<msg::Status>();
    for (int i = 0; i < 2000 && (frames.matched() == 0 || skeleton.matched() == 0 || status.matched() == 0);
         ++i) {
        std::this_thread::sleep_for(10ms);
    }
    if (frames.matched() == 0) {
        std::fprintf(stderr, "no frames reader\n");
        return 1;
    }
    std::this_thread::sleep_for(300ms);
    msg::Status s;
    s.api_version(msg::CURRENT_API);
    s.request_id(id);
    s.state(msg::RUNNING);
    s.owner(p.key());
    s.server_id("frames-first");
    status.write(s);
    for (int i = 0; i < n; ++i) {
        msg::MotionFrame f;
        f.api_version(msg::CURRENT_API);
        f.request_id(id);
        f.frame_index(static_cast<std::uint32_t>(i));
        f.time(i / 40.0);
        f.root_position().x(0.01 * i);
        f.joint_rotations(std::vector<msg::Quat>(22, [] {
            msg::Quat q;
            q.w(1);
            return q;
        }()));
        f.last(i + 1 == n);
        frames.write(f);
    }
    frames.flush(5000ms);
    std::this_thread::sleep_for(300ms);
    msg::SkeletonDescription sk;
    sk.api_version(msg::CURRENT_API);
    sk.request_id(id);
    sk.fps(40);
    sk.joint_names(std::vector<std::string>(22, "joint"));
    sk.parents(std::vector<std::int32_t>(22, -1));
    sk.rest_offsets(std::vector<msg::Vec3>(22));
    skeleton.write(sk);
    skeleton.flush(5000ms);
    s.state(msg::DONE);
    s.frames(static_cast<std::uint32_t>(n));
    s.progress(1);
    status.write(s);
    status.flush(5000ms);
    std::printf("sent %d\n", n);
    std::fflush(stdout);
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    try {
        const std::vector<std::string> args(argv, argv + argc);
        if (args.size() >= 5 && args[2] == "send") {
            return send(std::stoi(args[1]), args[3], {args.begin() + 4, args.end()});
        }
        if (args.size() == 5 && args[2] == "frames-first") {
            return frames_first(std::stoi(args[1]), args[3], std::stoi(args[4]));
        }
        std::fprintf(stderr, "usage: %s DOMAIN send TOPIC FILE... | DOMAIN frames-first ID N\n", argv[0]);
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
}
