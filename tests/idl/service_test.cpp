// The service types survive Fast CDR round trips with every nested field, and truncated samples
// fail to decode instead of reading past their end.
#include <inhabit/idl/Service.h>
#include <inhabit/idl/ServicePubSubTypes.h>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <gtest/gtest.h>

#include <vector>

namespace msg = inhabit::msg;

namespace {

template <class T> T round_trip(const T& in, std::size_t keep_bytes = 0)
{
    std::vector<char> bytes(T::getCdrSerializedSize(in));
    {
        eprosima::fastcdr::FastBuffer buffer(bytes.data(), bytes.size());
        eprosima::fastcdr::Cdr ser(buffer);
        in.serialize(ser);
    }
    eprosima::fastcdr::FastBuffer buffer(bytes.data(), keep_bytes > 0 ? keep_bytes : bytes.size());
    eprosima::fastcdr::Cdr de(buffer);
    T out;
    out.deserialize(de);
    return out;
}

msg::SynthesisRequest teaser_request()
{
    msg::SynthesisRequest r;
    r.api_version(msg::CURRENT_API);
    r.request_id("req-1");
    r.client_id("client-a");
    r.scene_id("living_room.json");
    msg::CharacterSpec c;
    c.character_id("alice");
    c.height(1.68);
    c.build(-0.2);
    c.start(msg::Vec2());
    c.start().x(3.0);
    c.start().y(0.4);
    c.heading(0.5);
    r.character(c);
    msg::Task walk;
    walk.kind(msg::WALK_TO);
    walk.object_id("chair_1");
    msg::Task sit;
    sit.kind(msg::SIT_ON);
    sit.object_id("chair_1");
    msg::Task wait;
    wait.kind(msg::WAIT);
    wait.seconds(2.0);
    r.tasks({walk, sit, wait});
    r.seed(42);
    r.budget().root_samples(32);
    r.include_markers(true);
    return r;
}

TEST(ServiceCdr, SynthesisRequestRoundTrips)
{
    const msg::SynthesisRequest in = teaser_request();
    const msg::SynthesisRequest out = round_trip(in);
    EXPECT_EQ(out, in);
    ASSERT_EQ(out.tasks().size(), 3u);
    EXPECT_EQ(out.tasks()[1].kind(), msg::SIT_ON);
    EXPECT_EQ(out.tasks()[2].seconds(), 2.0);
    EXPECT_EQ(out.character().character_id(), "alice");
    EXPECT_EQ(out.character().start().y(), 0.4);
}

TEST(ServiceCdr, MotionFrameAndSkeletonRoundTrip)
{
    msg::MotionFrame f;
    f.api_version(msg::CURRENT_API);
    f.request_id("req-1");
    f.character_id("alice");
    f.frame_index(17);
    f.time(17 / 40.0);
    f.root_position().z(0.93);
    std::vector<msg::Quat> q(22);
    for (std::size_t i = 0; i < q.size(); ++i) {
        q[i].w(1.0);
        q[i].z(0.01 * static_cast<double>(i));
    }
    f.joint_rotations(q);
    f.markers(std::vector<msg::Vec3>(67));
    f.left_foot_contact(true);
    f.last(true);
    EXPECT_EQ(round_trip(f), f);

    msg::SkeletonDescription s;
    s.joint_names({"pelvis", "left_hip"});
    s.parents({-1, 0});
    s.rest_offsets(std::vector<msg::Vec3>(2));
    s.fps(40.0);
    EXPECT_EQ(round_trip(s), s);
}

TEST(ServiceCdr, StatusAndSceneInfoRoundTrip)
{
    msg::Status st;
    st.request_id("req-9");
    st.state(msg::FAILED);
    st.error(msg::UNREACHABLE);
    st.message("no path from (1.00, 1.00) to (9.00, 9.00): the closest reachable point is (4.20, 3.10)");
    st.closest_reachable().x(4.2);
    EXPECT_EQ(round_trip(st), st);

    msg::SceneInfo info;
    info.ok(true);
    msg::ObjectInfo o;
    o.id("sofa");
    o.category("sofa");
    o.interactable(true);
    o.affordances({"sit", "lie"});
    info.objects({o});
    info.loose().triangles(120);
    EXPECT_EQ(round_trip(info), info);
}

TEST(ServiceCdr, TruncatedSamplesThrow)
{
    const msg::SynthesisRequest in = teaser_request();
    const std::size_t full = msg::SynthesisRequest::getCdrSerializedSize(in);
    for (const std::size_t keep : {std::size_t{3}, full / 2, full - 9}) {
        EXPECT_THROW(round_trip(in, keep), eprosima::fastcdr::exception::Exception)
            << keep << " of " << full << " bytes";
    }
}

TEST(ServicePubSub, TypesRegisterUnderTheirModuleNames)
{
    EXPECT_STREQ(msg::SynthesisRequestPubSubType().getName(), "inhabit::msg::SynthesisRequest");
    EXPECT_STREQ(msg::MotionFramePubSubType().getName(), "inhabit::msg::MotionFrame");
    EXPECT_GE(msg::CURRENT_API, 1);
    EXPECT_EQ(msg::MAX_TASKS, 64u);
}

} // namespace
