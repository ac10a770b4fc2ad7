#pragma once
// A blocking parallel loop over [0, n) in contiguous chunks; the first exception is rethrown.
#include <algorithm>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace inhabit::geometry::detail {

inline int resolve_threads(int requested)
{
    if (requested > 0) {
        return requested;
    }
    return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

/// Calls body(begin, end) on disjoint chunks covering [0, n), on up to `threads` threads.
template <class Body>
void parallel_for(std::size_t n, int threads, Body&& body)
{
    const std::size_t workers = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, threads)), std::max<std::size_t>(1, n / 64));
    if (workers <= 1) {
        body(std::size_t{0}, n);
        return;
    }
    // More chunks than threads so uneven work (dense and empty parts of a grid) balances.
    const std::size_t chunks = workers * 8;
    const std::size_t step = (n + chunks - 1) / chunks;
    std::mutex mutex;
    std::size_t next = 0;
    std::exception_ptr error;
    auto worker = [&] {
        for (;;) {
            std::size_t begin = 0;
            {
                const std::lock_guard lock(mutex);
                if (next >= n || error) {
                    return;
                }
                begin = next;
                next += step;
            }
            try {
                body(begin, std::min(n, begin + step));
            } catch (...) {
                const std::lock_guard lock(mutex);
                if (!error) {
                    error = std::current_exception();
                }
            }
        }
    };
    {
        std::vector<std::jthread> pool;
        pool.reserve(workers - 1);
        for (std::size_t t = 1; t < workers; ++t) {
            pool.emplace_back(worker);
        }
        worker();
    }
    if (error) {
        std::rethrow_exception(error);
    }
}

} // namespace inhabit::geometry::detail
