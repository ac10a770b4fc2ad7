// The readers' type support (SafeType) and the log helper, on known inputs: what a well-behaved
// writer sends is read back exactly; what it would never send is refused with a reason, never
// thrown.
#include <inhabit/idl/dds.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace msg = inhabit::msg;
namespace idds = inhabit::dds;
using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

template <class T> Payload serialized(const T& sample)
{
    idds::SafeType<T> type;
    auto* data = const_cast<T*>(&sample);
    Payload p(type.getSerializedSizeProvider(data)());
    EXPECT_TRUE(type.serialize(data, &p));
    return p;
}

template <class T> std::string read(Payload& p, T& out)
{
    idds::SafeType<T> type;
    return type.read(&p, &out);
}

msg::SynthesisRequest a_request()
{
    msg::SynthesisRequest r;
    r.api_version(msg::CURRENT_API);
    r.request_id("r1");
    r.scene_id("living_room.json");
    msg::Task t;
    t.kind(msg::SIT_ON);
    t.object_id("chair");
    r.tasks({t});
    r.detach(true);
    r.cancel_key("k");
    return r;
}

TEST(SafeType, ReadsWhatAWriterSends)
{
    Payload p = serialized(a_request());
    msg::SynthesisRequest back;
    EXPECT_EQ(read(p, back), "");
    EXPECT_EQ(back, a_request());
}

TEST(SafeType, RefusesOtherEncapsulationsWithAReason)
{
    for (const auto& [b0, b1, says] : std::vector<std::tuple<int, int, std::string>>{
             {0, 7, "XCDR2"}, {0, 6, "XCDR2"}, {0, 3, "not plain CDR"}, {1, 1, "not plain CDR"}}) {
        Payload p = serialized(a_request());
        p.data[0] = static_cast<unsigned char>(b0);
        p.data[1] = static_cast<unsigned char>(b1);
        msg::SynthesisRequest back;
        const std::string why = read(p, back);
        EXPECT_NE(why.find(says), std::string::npos) << b0 << " " << b1 << ": " << why;
    }
}

TEST(SafeType, RefusesBadBooleansTruncationAndOversizeWithoutThrowing)
{
    Payload whole = serialized(a_request());
    // Every byte that holds a 1 set to 7 in turn: where it is a boolean (detach) the sample is
    // refused as such, and nothing throws anywhere.
    int refused_bool = 0;
    for (std::uint32_t i = 4; i < whole.length; ++i) {
        Payload p = serialized(a_request());
        if (p.data[i] != 1) {
            continue;
        }
        p.data[i] = 7;
        msg::SynthesisRequest back;
        std::string why;
        EXPECT_NO_THROW(why = read(p, back));
        refused_bool += why.find("bool") != std::string::npos;
    }
    EXPECT_GE(refused_bool, 1);
    for (std::uint32_t cut = 0; cut < whole.length; ++cut) {
        Payload p = serialized(a_request());
        p.length = cut;
        msg::SynthesisRequest back;
        EXPECT_NE(read(p, back), "") << "a sample cut at " << cut << " of " << whole.length << " was read";
    }
    Payload big(idds::SafeType<msg::SynthesisRequest>::cap() + 8);
    std::memcpy(big.data, whole.data, whole.length);
    big.length = idds::SafeType<msg::SynthesisRequest>::cap() + 8;
    msg::SynthesisRequest back;
    EXPECT_NE(read(big, back).find("at most"), std::string::npos);
}

TEST(SafeType, CapsFollowTheIdlBoundsWithRoomForLongStrings)
{
    // 64 tasks with 256-character object ids fit; the floor keeps small types usable.
    EXPECT_GE(idds::SafeType<msg::SynthesisRequest>::cap(), 64u * (256 + 64));
    EXPECT_GE(idds::SafeType<msg::CancelRequest>::cap(), 8u << 10);
    EXPECT_GE(idds::SafeType<msg::SceneInfo>::cap(), msg::MAX_OBJECTS * 256);
    EXPECT_LT(idds::SafeType<msg::MotionFrame>::cap(), 64u << 10);
}

TEST(Printable, EscapesAndBoundsIdsForLogs)
{
    EXPECT_EQ(idds::printable("chair-1"), "chair-1");
    EXPECT_EQ(idds::printable("a\nb\\c"), "a\\x0ab\\x5cc");
    EXPECT_EQ(idds::printable(std::string(1000, 'x'), 10), std::string(10, 'x') + "…(1000 bytes)");
    EXPECT_EQ(idds::printable("\xff"), "\\xff");
}

} // namespace
