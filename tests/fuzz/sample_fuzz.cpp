// Fuzz target for one DDS topic type's reader (INHABIT_FUZZ_TYPE, e.g. SynthesisRequest): the
// input is a sample as it arrives on the wire (encapsulation header first). SafeType must refuse
// what it cannot read and never throw; what it reads must serialize and read back to the same bytes.
// Anything else (an exception, a crash, a sanitizer report, a round trip that differs) is a bug.
//
// With -DINHABIT_FUZZ=ON (clang, the fuzz preset) each type is a libFuzzer binary:
//   build/fuzz/bin/inhabit-fuzz-synthesisrequest -max_len=65536 -max_total_time=600
// Without it, main() replays a deterministic corpus: well-formed samples in both byte orders, every
// truncation, bytes overwritten at every position, other encapsulations (XCDR2, parameter lists, a
// non-zero first byte) and random bytes, so every ctest run drives the same code.
#include <inhabit/idl/dds.hpp>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace msg = inhabit::msg;
using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;
using Type = msg::INHABIT_FUZZ_TYPE;

namespace {

std::vector<std::uint8_t> serialize(const Type& sample, eprosima::fastcdr::Cdr::Endianness order)
{
    std::vector<char> buf(Type::getCdrSerializedSize(sample) + 8);
    eprosima::fastcdr::FastBuffer fb(buf.data(), buf.size());
    eprosima::fastcdr::Cdr cdr(fb, order, eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.serialize_encapsulation();
    sample.serialize(cdr);
    return {buf.begin(), buf.begin() + static_cast<long>(cdr.getSerializedDataLength())};
}

// Reads the bytes as the reader would; nothing may escape.
bool read(const std::uint8_t* data, std::size_t size, Type& out)
{
    Payload payload(static_cast<std::uint32_t>(size));
    if (size > 0) {
        std::memcpy(payload.data, data, size);
    }
    payload.length = static_cast<std::uint32_t>(size);
    inhabit::dds::SafeType<Type> type;
    return type.read(&payload, &out).empty();
}

void one_input(const std::uint8_t* data, std::size_t size)
{
    Type sample;
    if (!read(data, size, sample)) {
        return;
    }
    std::vector<std::uint8_t> once;
    try {
        once = serialize(sample, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN);
    } catch (const eprosima::fastcdr::exception::Exception&) {
        return; // a sequence over its IDL bound: readable, but no writer of ours would send it
    }
    Type again;
    if (!read(once.data(), once.size(), again) ||
        serialize(again, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN) != once) {
        std::fprintf(stderr, "a sample that was read does not survive a round trip\n");
        std::abort();
    }
}

// Well-formed samples with every field set, so mutations reach deep into the type (a template, so
// that only the branch of the type at hand is compiled).
template <class T> T example(int variant)
{
    T t;
    t.api_version(msg::CURRENT_API);
    if constexpr (requires { t.request_id(std::string()); }) {
        t.request_id("request-" + std::to_string(variant));
    }
    if constexpr (requires { t.client_id(std::string()); }) {
        t.client_id("client");
    }
    if constexpr (std::is_same_v<T, msg::SynthesisRequest>) {
        t.scene_id("living_room.json");
        t.character().height(1.75);
        for (int i = 0; i <= variant % 4; ++i) {
            msg::Task task;
            task.kind(static_cast<msg::TaskKind>(i % 5));
            task.object_id(i % 2 ? "chair" : "");
            task.point().x(1.5 * i);
            task.seconds(2);
            t.tasks().push_back(task);
        }
        t.include_markers(variant % 2 == 0);
        t.detach(variant % 3 == 0);
        t.cancel_key("key");
    } else if constexpr (std::is_same_v<T, msg::MotionFrame>) {
        t.joint_rotations(std::vector<msg::Quat>(22));
        t.markers(std::vector<msg::Vec3>(variant % 2 ? 67 : 0));
        t.left_foot_contact(true);
        t.last(variant % 2 == 1);
    } else if constexpr (std::is_same_v<T, msg::SkeletonDescription>) {
        t.joint_names(std::vector<std::string>(22, "joint"));
        t.parents(std::vector<std::int32_t>(22, 0));
        t.rest_offsets(std::vector<msg::Vec3>(22));
        t.marker_names(std::vector<std::string>(variant % 2 ? 67 : 0, "m"));
    } else if constexpr (std::is_same_v<T, msg::SceneInfo>) {
        t.ok(true);
        for (int i = 0; i <= variant % 3; ++i) {
            msg::ObjectInfo o;
            o.id("object");
            o.interactable(true);
            o.affordances({"sit", "lie"});
            t.objects().push_back(o);
        }
    } else if constexpr (std::is_same_v<T, msg::Status>) {
        t.state(msg::RUNNING);
        t.message("running");
        t.owner("0102030405060708090a0b0c");
    } else if constexpr (std::is_same_v<T, msg::Heartbeat>) {
        t.server_id("server");
        t.scenes_available({"a.json", "b.json"});
    } else if constexpr (std::is_same_v<T, msg::ReplayRequest>) {
        t.reply_id("reply");
    } else if constexpr (std::is_same_v<T, msg::CancelRequest>) {
        t.cancel_key("key");
    } else if constexpr (std::is_same_v<T, msg::SceneLoadRequest>) {
        t.scene_id("living_room.json");
    }
    return t;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    one_input(data, size);
    return 0;
}

#ifndef INHABIT_LIBFUZZER
// inhabit-fuzz-TYPE [N]: replay the corpus with N random inputs; --seeds DIR: write the well-formed
// samples into DIR as a starting corpus for the libFuzzer build.
int main(int argc, char** argv)
{
    if (argc == 3 && std::string(argv[1]) == "--seeds") {
        int n = 0;
        for (int variant = 0; variant < 4; ++variant) {
            for (const auto order :
                 {eprosima::fastcdr::Cdr::BIG_ENDIANNESS, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS}) {
                const auto bytes = serialize(example<Type>(variant), order);
                std::ofstream(std::string(argv[2]) + "/seed-" + std::to_string(n++), std::ios::binary)
                    .write(reinterpret_cast<const char*>(bytes.data()),
                           static_cast<std::streamsize>(bytes.size()));
            }
        }
        std::printf("wrote %d seeds to %s\n", n, argv[2]);
        return 0;
    }
    const int random_inputs = argc > 1 ? std::atoi(argv[1]) : 2000;
    std::mt19937_64 rng(2026);
    long done = 0;
    auto run = [&](const std::vector<std::uint8_t>& in) {
        one_input(in.data(), in.size());
        ++done;
    };
    for (int variant = 0; variant < 4; ++variant) {
        for (const auto order :
             {eprosima::fastcdr::Cdr::BIG_ENDIANNESS, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS}) {
            const std::vector<std::uint8_t> whole = serialize(example<Type>(variant), order);
            run(whole);
            for (std::size_t cut = 0; cut < whole.size(); cut += 1 + whole.size() / 512) {
                run({whole.begin(), whole.begin() + static_cast<long>(cut)});
            }
            for (std::size_t at = 0; at < whole.size(); at += 1 + whole.size() / 1024) {
                for (const std::uint8_t v : {std::uint8_t{0x00}, std::uint8_t{0xff}, std::uint8_t{0x07},
                                             static_cast<std::uint8_t>(rng())}) {
                    std::vector<std::uint8_t> m = whole;
                    m[at] = v;
                    run(m);
                }
            }
            for (const auto& header : std::vector<std::vector<std::uint8_t>>{
                     {0, 6}, {0, 7}, {0, 9}, {0, 11}, {0, 2}, {0, 3}, {1, 0}, {0xff, 0xff}}) {
                std::vector<std::uint8_t> m = whole;
                m[0] = header[0];
                m[1] = header[1];
                run(m);
            }
        }
    }
    for (int n = 0; n < random_inputs; ++n) {
        std::vector<std::uint8_t> in(rng() % 2048);
        for (auto& b : in) {
            b = static_cast<std::uint8_t>(rng());
        }
        if (in.size() >= 2 && n % 2 == 0) { // a valid header half the time, to get past it
            in[0] = 0;
            in[1] = static_cast<std::uint8_t>(n % 4 == 0);
        }
        run(in);
    }
    std::printf("replayed %ld fuzz inputs without a crash\n", done);
    return 0;
}
#endif
