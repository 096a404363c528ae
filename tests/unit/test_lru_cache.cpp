// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// LruCache (lru_cache.h), the shape of the core's Cache and the nodes' ResultCache: one maker
// per key however many threads ask, errors shared and not kept, least recently used evicted
// first under the byte limit, tags dropped together. Counted with the makers' own counters.
#include <idmatte/lru_cache.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <thread>

using namespace idmatte;

namespace {

using Values = LruCache<std::shared_ptr<const int>>;

Values::Made value(int v, size_t bytes) { return { std::make_shared<const int>(v), bytes }; }

// Spin until `done` holds, for at most 20 s (a broken cache fails the test, never hangs it).
template<class F> bool eventually(F done)
{
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!done()) {
        if (std::chrono::steady_clock::now() > end)
            return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return true;
}

}  // namespace

TEST(LruCache, TwoThreadsAskingForOneMissingKeyMakeItOnce)
{
    Values cache(1000);
    std::atomic<int> makes{ 0 };
    std::atomic<bool> second_is_waiting{ false };
    // The maker holds its key until the second thread is seen waiting for it, so the two
    // requests overlap on every run.
    auto make = [&] {
        ++makes;
        second_is_waiting = eventually([&] { return cache.stats().waits == 1; });
        return value(42, 10);
    };
    std::shared_ptr<const int> first, second;
    std::thread a([&] { first = cache.get("k", make); });
    ASSERT_TRUE(eventually([&] { return makes.load() == 1; }));
    std::thread b([&] { second = cache.get("k", make); });
    a.join();
    b.join();
    EXPECT_TRUE(second_is_waiting);
    EXPECT_EQ(makes.load(), 1);
    ASSERT_TRUE(first && second);
    EXPECT_EQ(first, second);  // the same value, shared
    const Values::Stats s = cache.stats();
    EXPECT_EQ(s.made, 1u);
    EXPECT_EQ(s.misses, 1u);
    EXPECT_EQ(s.hits, 1u);
    EXPECT_EQ(s.waits, 1u);
}

TEST(LruCache, AWaiterSharesTheMakersErrorWhichIsNotKept)
{
    Values cache(1000);
    std::atomic<int> makes{ 0 };
    auto failing = [&]() -> Values::Made {
        ++makes;
        eventually([&] { return cache.stats().waits == 1; });
        throw std::runtime_error("cannot make k");
    };
    std::string first_error, second_error;
    std::thread a([&] {
        try {
            cache.get("k", failing);
        } catch (const std::exception& e) {
            first_error = e.what();
        }
    });
    ASSERT_TRUE(eventually([&] { return makes.load() == 1; }));
    std::thread b([&] {
        try {
            cache.get("k", failing);
        } catch (const std::exception& e) {
            second_error = e.what();
        }
    });
    a.join();
    b.join();
    EXPECT_EQ(makes.load(), 1);
    EXPECT_EQ(first_error, "cannot make k");
    EXPECT_EQ(second_error, "cannot make k");
    // Not kept: the next request makes it again.
    EXPECT_EQ(*cache.get("k", [] { return value(7, 1); }), 7);
    EXPECT_EQ(cache.stats().entries, 1u);
}

TEST(LruCache, EvictsLeastRecentlyUsedUnderTheLimit)
{
    Values cache(30);
    int makes = 0;
    auto make = [&](int v) {
        return [&makes, v] {
            ++makes;
            return value(v, 10);
        };
    };
    cache.get("a", make(1));
    cache.get("b", make(2));
    cache.get("c", make(3));
    EXPECT_EQ(cache.bytes(), 30u);
    cache.get("a", make(1));  // a is now more recent than b
    cache.get("d", make(4));  // ...so b goes
    EXPECT_EQ(makes, 4);
    EXPECT_EQ(cache.stats().evictions, 1u);
    EXPECT_EQ(cache.bytes(), 30u);
    EXPECT_TRUE(cache.find("a"));
    EXPECT_FALSE(cache.find("b"));
    EXPECT_EQ(*cache.get("b", make(2)), 2);  // made again
    EXPECT_EQ(makes, 5);
    // Larger than the whole limit: returned, not kept, nothing evicted for it.
    const auto before = cache.stats();
    EXPECT_EQ(*cache.get("huge", [] { return value(9, 31); }), 9);
    EXPECT_FALSE(cache.find("huge"));
    EXPECT_EQ(cache.stats().evictions, before.evictions);
    cache.set_max_bytes(10);  // lowering the limit evicts at once
    EXPECT_LE(cache.bytes(), 10u);
}

TEST(LruCache, TagsAreDroppedTogether)
{
    Values cache(1000);
    cache.get("x1", [] { return value(1, 1); }, "file x");
    cache.get("x2", [] { return value(2, 1); }, "file x");
    cache.get("y1", [] { return value(3, 1); }, "file y");
    cache.erase_tag("file x");
    EXPECT_FALSE(cache.find("x1"));
    EXPECT_FALSE(cache.find("x2"));
    EXPECT_TRUE(cache.find("y1"));
    cache.erase("y1");
    EXPECT_FALSE(cache.find("y1"));
    EXPECT_EQ(cache.bytes(), 0u);
}

TEST(LruCache, AValueClearedWhileBeingMadeIsReturnedButNotKept)
{
    Values cache(1000);
    auto v = cache.get("k", [&] {
        cache.clear();
        cache.erase("k");
        return value(5, 1);
    });
    EXPECT_EQ(*v, 5);
    EXPECT_FALSE(cache.find("k"));
    EXPECT_EQ(cache.bytes(), 0u);
}
