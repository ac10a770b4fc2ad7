#pragma once
// A fast 64-bit hash for cache keys and file checksums (not a cryptographic one).
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace inhabit::geometry {

// FNV-1a-style mixing over 64-bit words in four independent lanes (so the multiplies overlap),
// then the tail bytes and a splitmix64 avalanche: a checksum and a cache key, not a defence against
// tampering. It runs at memory speed on a 30 MB grid.
class Hash64 {
public:
    void bytes(const void* data, std::size_t n)
    {
        constexpr std::uint64_t prime = 0x100000001b3ULL;
        const auto* p = static_cast<const unsigned char*>(data);
        std::size_t i = 0;
        for (; i + 32 <= n; i += 32) {
            std::uint64_t w[4];
            std::memcpy(w, p + i, 32);
            for (int l = 0; l < 4; ++l) {
                lane_[l] = (lane_[l] ^ w[l]) * prime;
                lane_[l] ^= lane_[l] >> 29;
            }
        }
        for (; i < n; ++i) {
            lane_[0] = (lane_[0] ^ p[i]) * prime;
        }
        length_ += n;
    }
    template <class T>
    void value(const T& v)
    {
        bytes(&v, sizeof(T));
    }
    std::uint64_t digest() const
    {
        std::uint64_t h = length_;
        for (const std::uint64_t l : lane_) {
            h = (h ^ l) * 0x9e3779b97f4a7c15ULL;
            h ^= h >> 32;
        }
        h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
        h = (h ^ (h >> 27)) * 0x94d049bb133111ebULL;
        return h ^ (h >> 31);
    }

private:
    std::uint64_t lane_[4] = {0xcbf29ce484222325ULL, 0x84222325cbf29ce4ULL, 0x9ce484222325cbf2ULL,
                              0x2325cbf29ce48422ULL};
    std::uint64_t length_ = 0;
};

} // namespace inhabit::geometry
