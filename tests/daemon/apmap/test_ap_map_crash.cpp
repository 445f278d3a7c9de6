// kill -9 at random moments: a child process upserts AP map entries in a loop
// and reports every committed revision through a pipe; the parent kills it,
// reopens the store and checks that every entry reported committed is there,
// intact (all its fields as written at its revision). Several seeded rounds on
// the same file, so later rounds also kill the child while it opens (and
// recovers) the WAL of the one before.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <map>
#include <random>
#include <thread>

#include "tests/daemon/apmap/support.hpp"
#include "daemon/apmap/ap_map_store.hpp"

namespace seampos::daemon {
namespace {

constexpr std::uint32_t kAps = 40;

struct Report {
    std::uint32_t ap = 0;
    std::uint32_t pad = 0;
    std::uint64_t revision = 0;
};

[[noreturn]] void child_loop(const std::filesystem::path& file, int out_fd, std::uint32_t seed) {
    ApMapStore store(file);
    if (!store.is_open()) ::_exit(3);
    std::mt19937 rng(seed);
    for (std::uint64_t i = 0;; ++i) {
        // Batches of 1-3 entries, so both single and multi-row transactions are killed.
        const std::uint32_t n = 1 + rng() % 3;
        const std::uint32_t first = rng() % kAps;
        std::vector<ApMapEntry> batch;
        for (std::uint32_t k = 0; k < n; ++k) {
            batch.push_back(test::make_entry((first + k) % kAps, store.last_revision() + k + 1));
        }
        if (!store.upsert(batch)) ::_exit(4);
        for (const auto& e : batch) {
            const Report r{e.bssid[5], 0, e.revision};
            if (::write(out_fd, &r, sizeof r) != static_cast<ssize_t>(sizeof r)) ::_exit(5);
        }
    }
}

// Reads reports until `target` of them have arrived (0: none needed), waits
// `extra` more, then kills the child and drains the pipe. Counting commits
// rather than waiting a fixed time keeps the test meaningful on a slow disk
// (each commit is an fsync); `deadline` bounds a round that stalls.
std::vector<Report> run_and_kill(pid_t child, int in_fd, std::size_t target, std::chrono::microseconds extra,
                                 std::chrono::steady_clock::time_point deadline) {
    std::vector<Report> reports;
    std::string pending;
    const auto take = [&] {
        char buf[4096];
        const ssize_t got = ::read(in_fd, buf, sizeof buf);
        if (got > 0) pending.append(buf, static_cast<std::size_t>(got));
        return got;
    };
    while (pending.size() < target * sizeof(Report)) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) break;
        pollfd p{in_fd, POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(left.count())) > 0 && take() <= 0) break;
    }
    std::this_thread::sleep_for(extra);
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "child ended by itself, status " << status;
    while (take() > 0) {
    }
    // Pipe writes of 16 bytes are atomic (< PIPE_BUF): only whole reports arrive.
    EXPECT_EQ(pending.size() % sizeof(Report), 0u);
    for (std::size_t at = 0; at + sizeof(Report) <= pending.size(); at += sizeof(Report)) {
        Report r;
        std::memcpy(&r, pending.data() + at, sizeof r);
        reports.push_back(r);
    }
    return reports;
}

void check_store(const std::filesystem::path& file, const std::map<std::uint32_t, std::uint64_t>& committed,
                 std::uint64_t max_reported) {
    ApMapStore store(file);
    ASSERT_TRUE(store.is_open()) << store.last_error();
    EXPECT_FALSE(store.set_aside_path()) << "a killed writer must never leave a corrupt map";
    EXPECT_EQ(store.counters().bad_rows, 0u);
    EXPECT_GE(store.last_revision(), max_reported);
    for (const auto& [ap, revision] : committed) {
        const auto got = store.find(test::make_entry(ap, 0).bssid);
        ASSERT_TRUE(got) << "ap " << ap << " reported committed at revision " << revision << " is missing";
        EXPECT_GE(got->revision, revision) << "ap " << ap;
    }
    for (const auto& e : store.entries()) {  // intact: every field as written at its revision
        EXPECT_EQ(e, test::make_entry(e.bssid[5], e.revision)) << "torn entry " << hal::to_string(e.bssid);
    }
}

TEST(ApMapCrash, KillNineNeverLosesACommittedEntry) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    std::mt19937 rng(20240605);
    std::map<std::uint32_t, std::uint64_t> committed;  // ap -> newest revision reported
    std::uint64_t max_reported = 0;
    std::size_t total_reports = 0;
    constexpr int kRounds = 12;
    for (int round = 0; round < kRounds; ++round) {
        int fds[2];
        ASSERT_EQ(::pipe(fds), 0);
        // 0 reports: killed within 0-5 ms of the fork, often while opening/recovering.
        const std::size_t target = rng() % 40;
        const auto extra = std::chrono::microseconds(rng() % 5000);
        const std::uint32_t child_seed = static_cast<std::uint32_t>(rng());
        const pid_t pid = ::fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            ::close(fds[0]);
            child_loop(file, fds[1], child_seed);
        }
        ::close(fds[1]);
        const auto reports =
            run_and_kill(pid, fds[0], target, extra, std::chrono::steady_clock::now() + std::chrono::seconds(3));
        ::close(fds[0]);
        for (const auto& r : reports) {
            committed[r.ap] = std::max(committed[r.ap], r.revision);
            max_reported = std::max(max_reported, r.revision);
        }
        total_reports += reports.size();
        check_store(file, committed, max_reported);
        if (HasFatalFailure()) return;
    }
    // The test means something only if the children did commit between kills.
    EXPECT_GT(total_reports, 50u) << "children committed too little to test anything";
    RecordProperty("reports", static_cast<int>(total_reports));
    std::printf("ApMapCrash: %d rounds, %zu committed entries reported, last revision %llu\n", kRounds,
                total_reports, static_cast<unsigned long long>(max_reported));
}

}  // namespace
}  // namespace seampos::daemon
