// The IDL type survives Fast CDR serialization and a real Fast DDS publish/subscribe.
#include <inhabit/idl/Heartbeat.h>
#include <inhabit/idl/HeartbeatPubSubTypes.h>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>
#include <unistd.h>
#include <vector>

namespace fdds = eprosima::fastdds::dds;

namespace {

inhabit::msg::Heartbeat sample_heartbeat()
{
    inhabit::msg::Heartbeat hb;
    hb.api_version(inhabit::msg::CURRENT_API);
    hb.server_id("test-host:4242");
    hb.beat(123456789012ULL);
    hb.uptime_s(3.25);
    hb.scenes_loaded(4);
    hb.requests_queued(7);
    hb.requests_running(2);
    return hb;
}

TEST(HeartbeatCdr, RoundTripsEveryField)
{
    const inhabit::msg::Heartbeat in = sample_heartbeat();
    std::vector<char> bytes(inhabit::msg::Heartbeat::getCdrSerializedSize(in));
    eprosima::fastcdr::FastBuffer buffer(bytes.data(), bytes.size());
    {
        eprosima::fastcdr::Cdr ser(buffer);
        in.serialize(ser);
        EXPECT_LE(ser.getSerializedDataLength(), bytes.size());
    }
    inhabit::msg::Heartbeat out;
    eprosima::fastcdr::Cdr de(buffer);
    out.deserialize(de);
    EXPECT_EQ(out, in);
    EXPECT_EQ(out.server_id(), "test-host:4242");
    EXPECT_EQ(out.beat(), 123456789012ULL);
}

TEST(HeartbeatCdr, TruncatedBufferThrowsInsteadOfReadingPastTheEnd)
{
    const inhabit::msg::Heartbeat in = sample_heartbeat();
    std::vector<char> bytes(inhabit::msg::Heartbeat::getCdrSerializedSize(in));
    eprosima::fastcdr::FastBuffer full(bytes.data(), bytes.size());
    eprosima::fastcdr::Cdr ser(full);
    in.serialize(ser);

    eprosima::fastcdr::FastBuffer truncated(bytes.data(), 10);
    eprosima::fastcdr::Cdr de(truncated);
    inhabit::msg::Heartbeat out;
    EXPECT_THROW(out.deserialize(de), eprosima::fastcdr::exception::Exception);
}

TEST(HeartbeatCdr, PubSubTypeSerializesThroughPayload)
{
    inhabit::msg::HeartbeatPubSubType type;
    inhabit::msg::Heartbeat in = sample_heartbeat();
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&in)());
    ASSERT_TRUE(type.serialize(&in, &payload));
    inhabit::msg::Heartbeat out;
    ASSERT_TRUE(type.deserialize(&payload, &out));
    EXPECT_EQ(out, in);
}

// Deletes a participant and everything it created when the test ends, whatever happens.
struct ParticipantDeleter {
    void operator()(fdds::DomainParticipant* p) const
    {
        if (p != nullptr) {
            p->delete_contained_entities();
            fdds::DomainParticipantFactory::get_instance()->delete_participant(p);
        }
    }
};
using Participant = std::unique_ptr<fdds::DomainParticipant, ParticipantDeleter>;

Participant make_participant(fdds::DomainId_t domain)
{
    fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
    qos.name("inhabit-test");
    // Loopback UDP only: tests must never depend on the host's network.
    qos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    qos.transport().user_transports.push_back(udp);
    return Participant(fdds::DomainParticipantFactory::get_instance()->create_participant(domain, qos));
}

TEST(HeartbeatDds, PublishSubscribeBetweenTwoParticipants)
{
    // A domain per test process so parallel ctest runs do not hear each other.
    const auto domain = static_cast<fdds::DomainId_t>(getpid() % 200);
    Participant pub_part = make_participant(domain);
    Participant sub_part = make_participant(domain);
    ASSERT_TRUE(pub_part && sub_part);

    fdds::TypeSupport type_pub(new inhabit::msg::HeartbeatPubSubType());
    fdds::TypeSupport type_sub(new inhabit::msg::HeartbeatPubSubType());
    ASSERT_EQ(type_pub.register_type(pub_part.get()), ReturnCode_t::RETCODE_OK);
    ASSERT_EQ(type_sub.register_type(sub_part.get()), ReturnCode_t::RETCODE_OK);

    fdds::Topic* pub_topic =
        pub_part->create_topic("inhabit/test/heartbeat", type_pub.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::Topic* sub_topic =
        sub_part->create_topic("inhabit/test/heartbeat", type_sub.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    ASSERT_NE(pub_topic, nullptr);
    ASSERT_NE(sub_topic, nullptr);

    fdds::DataWriterQos wqos = fdds::DATAWRITER_QOS_DEFAULT;
    wqos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    wqos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    wqos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    fdds::DataReaderQos rqos = fdds::DATAREADER_QOS_DEFAULT;
    rqos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    rqos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    rqos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;

    fdds::DataWriter* writer =
        pub_part->create_publisher(fdds::PUBLISHER_QOS_DEFAULT)->create_datawriter(pub_topic, wqos);
    fdds::DataReader* reader =
        sub_part->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT)->create_datareader(sub_topic, rqos);
    ASSERT_NE(writer, nullptr);
    ASSERT_NE(reader, nullptr);

    constexpr int kSamples = 20;
    for (int i = 0; i < kSamples; ++i) {
        inhabit::msg::Heartbeat hb = sample_heartbeat();
        hb.beat(static_cast<uint64_t>(i));
        ASSERT_TRUE(writer->write(&hb));
    }

    std::vector<uint64_t> received;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (received.size() < kSamples && std::chrono::steady_clock::now() < deadline) {
        inhabit::msg::Heartbeat hb;
        fdds::SampleInfo info;
        if (reader->take_next_sample(&hb, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data) {
                EXPECT_EQ(hb.server_id(), "test-host:4242");
                received.push_back(hb.beat());
            }
        } else {
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
    }
    ASSERT_EQ(received.size(), static_cast<size_t>(kSamples)) << "reliable samples were lost";
    for (int i = 0; i < kSamples; ++i) {
        EXPECT_EQ(received[static_cast<size_t>(i)], static_cast<uint64_t>(i)) << "out of order";
    }
}

} // namespace
