// The SQLite AP map store: round trip, revisions, WAL, corrupt files set aside,
// newer schemas refused, errors counted rather than thrown.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>
#include <limits>
#include <sstream>

#include "tests/daemon/apmap/support.hpp"
#include "daemon/apmap/ap_map_store.hpp"

namespace seampos::daemon {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t kFixedUtcNs = 1'700'000'000'123'456'789;  // 2023-11-14T22:13:20Z

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void write_bytes(const fs::path& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << bytes;
}

// Runs SQL on the file through a plain SQLite connection (as another tool would).
std::string sql_text(const fs::path& file, const std::string& sql) {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
    std::string out;
    char* err = nullptr;
    const auto cb = [](void* o, int n, char** v, char**) {
        if (n > 0 && v[0]) *static_cast<std::string*>(o) = v[0];
        return 0;
    };
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), cb, &out, &err), SQLITE_OK) << (err ? err : "");
    sqlite3_free(err);
    sqlite3_close(db);
    return out;
}

ApMapStore::UtcNow fixed_clock() {
    return [] { return kFixedUtcNs; };
}

TEST(ApMapStore, RoundTripsEveryField) {
    test::ApMapTempDir dir;
    std::vector<ApMapEntry> batch{test::make_entry(5, 0), test::make_entry(1, 0), test::make_entry(2, 0)};
    batch[1].ssid = std::string("\0bin\xff", 5);  // NUL and non-UTF-8 bytes survive as a BLOB
    batch[2].ssid.clear();
    batch[2].position.reset();
    batch[0].clock->offset_ns = std::numeric_limits<std::int64_t>::min();
    batch[0].updated_utc_ns = std::numeric_limits<std::int64_t>::max();
    {
        ApMapStore store(dir / "aps.sqlite");
        ASSERT_TRUE(store.is_open()) << store.last_error();
        EXPECT_TRUE(store.entries().empty());
        ASSERT_EQ(store.upsert(batch), 3u);
        EXPECT_EQ(batch[0].revision, 1u);
        EXPECT_EQ(batch[2].revision, 3u);
        EXPECT_EQ(store.counters().commits, 1u);
    }
    ApMapStore again(dir / "aps.sqlite");
    ASSERT_TRUE(again.is_open()) << again.last_error();
    ASSERT_EQ(again.entries().size(), 3u);
    EXPECT_EQ(again.counters().loaded, 3u);
    EXPECT_EQ(again.last_revision(), 3u);
    for (const auto& e : batch) {
        const auto got = again.find(e.bssid);
        ASSERT_TRUE(got) << hal::to_string(e.bssid);
        EXPECT_EQ(*got, e) << hal::to_string(e.bssid);
    }
    EXPECT_TRUE(std::is_sorted(again.entries().begin(), again.entries().end(),
                               [](const auto& a, const auto& b) { return a.bssid < b.bssid; }));
}

TEST(ApMapStore, UpsertReplacesByBssidAndRevisionsKeepRising) {
    test::ApMapTempDir dir;
    {
        ApMapStore store(dir / "aps.sqlite");
        auto a = test::make_entry(1, 0);
        ASSERT_EQ(store.upsert(a), 1u);
        auto b = test::make_entry(1, 0);
        b.ssid = "renamed";
        ASSERT_EQ(store.upsert(b), 2u);
        ASSERT_EQ(store.entries().size(), 1u);
        EXPECT_EQ(store.entries()[0].ssid, "renamed");
    }
    ApMapStore store(dir / "aps.sqlite");
    ASSERT_EQ(store.entries().size(), 1u);
    EXPECT_EQ(store.entries()[0].ssid, "renamed");
    EXPECT_EQ(store.entries()[0].revision, 2u);
    auto c = test::make_entry(9, 0);
    EXPECT_EQ(store.upsert(c), 3u);  // continues after the stored maximum
}

TEST(ApMapStore, WalModeAndSchemaVersionOnDisk) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    ApMapStore store(file);
    ASSERT_TRUE(store.is_open());
    EXPECT_EQ(sql_text(file, "PRAGMA journal_mode"), "wal");
    EXPECT_EQ(sql_text(file, "PRAGMA user_version"), std::to_string(kApMapSchemaVersion));
    auto e = test::make_entry(4, 0);
    ASSERT_TRUE(store.upsert(e));
    EXPECT_TRUE(fs::exists(file.string() + "-wal"));  // committed into the WAL, not yet checkpointed
    EXPECT_EQ(sql_text(file, "SELECT count(*) FROM ap"), "1");
}

TEST(ApMapStore, NonSqliteFileIsSetAsideNotOverwritten) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    const std::string garbage(5000, 'x');
    write_bytes(file, garbage);
    ApMapStore store(file, fixed_clock());
    ASSERT_TRUE(store.is_open()) << store.last_error();
    const fs::path aside = dir / "aps.sqlite.corrupt-20231114T221320Z";
    ASSERT_TRUE(store.set_aside_path());
    EXPECT_EQ(*store.set_aside_path(), aside);
    EXPECT_EQ(slurp(aside), garbage);
    EXPECT_NE(store.last_error().find("not an SQLite database"), std::string::npos) << store.last_error();
    EXPECT_EQ(store.counters().set_aside, 1u);
    EXPECT_TRUE(store.entries().empty());
    auto e = test::make_entry(1, 0);
    EXPECT_TRUE(store.upsert(e));  // the new map works
}

TEST(ApMapStore, DamagedPagesFailTheIntegrityCheckAndAreSetAside) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    {
        ApMapStore store(file);
        std::vector<ApMapEntry> batch;
        for (std::uint32_t i = 0; i < 200; ++i) batch.push_back(test::make_entry(i, 0));
        ASSERT_TRUE(store.upsert(batch));
    }  // the last connection closing checkpoints the WAL into the file
    ASSERT_FALSE(fs::exists(file.string() + "-wal"));
    std::string bytes = slurp(file);
    ASSERT_GT(bytes.size(), 4u * 4096u);
    std::fill(bytes.begin() + 2 * 4096 + 100, bytes.begin() + 3 * 4096, '\xa5');  // inside page 3
    write_bytes(file, bytes);
    ApMapStore store(file, fixed_clock());
    ASSERT_TRUE(store.is_open()) << store.last_error();
    ASSERT_TRUE(store.set_aside_path());
    EXPECT_EQ(slurp(*store.set_aside_path()), bytes);
    EXPECT_TRUE(store.entries().empty());
    EXPECT_FALSE(store.last_error().empty());
}

TEST(ApMapStore, SecondCorruptFileInTheSameSecondGetsItsOwnName) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    write_bytes(file, std::string(100, 'a'));
    { ApMapStore first(file, fixed_clock()); }
    fs::remove(file.string() + "-wal");
    fs::remove(file.string() + "-shm");
    write_bytes(file, std::string(100, 'b'));
    ApMapStore second(file, fixed_clock());
    ASSERT_TRUE(second.set_aside_path());
    EXPECT_EQ(second.set_aside_path()->filename(), "aps.sqlite.corrupt-20231114T221320Z-1");
    EXPECT_EQ(slurp(dir / "aps.sqlite.corrupt-20231114T221320Z"), std::string(100, 'a'));
    EXPECT_EQ(slurp(*second.set_aside_path()), std::string(100, 'b'));
}

TEST(ApMapStore, NewerSchemaIsRefusedAndLeftUntouched) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    {
        ApMapStore store(file);
        auto e = test::make_entry(1, 0);
        ASSERT_TRUE(store.upsert(e));
    }
    sql_text(file, "PRAGMA user_version = " + std::to_string(kApMapSchemaVersion + 1));
    const std::string before = slurp(file);
    ApMapStore store(file, fixed_clock());
    EXPECT_EQ(store.state(), ApMapOpenState::Refused);
    EXPECT_NE(store.last_error().find("newer"), std::string::npos) << store.last_error();
    EXPECT_FALSE(store.set_aside_path());
    auto e = test::make_entry(2, 0);
    EXPECT_FALSE(store.upsert(e));
    EXPECT_EQ(slurp(file), before);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);
}

TEST(ApMapStore, ForeignDatabaseIsRefused) {
    test::ApMapTempDir dir;
    const auto file = dir / "other.sqlite";
    sql_text(file, "CREATE TABLE notes (t TEXT); INSERT INTO notes VALUES ('keep me')");
    ApMapStore store(file);
    EXPECT_EQ(store.state(), ApMapOpenState::Refused);
    EXPECT_EQ(sql_text(file, "SELECT t FROM notes"), "keep me");
}

TEST(ApMapStore, UnopenableFileFailsWithoutThrowing) {
    test::ApMapTempDir dir;
    // A missing folder is made; one that cannot be (a plain file in the way) fails.
    std::ofstream(dir / "not-a-folder") << "x";
    ApMapStore store(dir / "not-a-folder" / "aps.sqlite");
    EXPECT_EQ(store.state(), ApMapOpenState::Failed);
    EXPECT_NE(store.last_error().find("cannot"), std::string::npos) << store.last_error();
    auto e = test::make_entry(1, 0);
    EXPECT_FALSE(store.upsert(e));
    EXPECT_GE(store.counters().errors, 2u);
}

TEST(ApMapStore, InvalidEntryRejectsTheWholeBatch) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    {
        ApMapStore store(file);
        std::vector<ApMapEntry> batch{test::make_entry(1, 0), test::make_entry(2, 0)};
        batch[1].position->east_m = std::numeric_limits<double>::quiet_NaN();
        EXPECT_FALSE(store.upsert(batch));
        EXPECT_EQ(store.counters().rejected, 1u);
        EXPECT_EQ(batch[0].revision, 0u);
        EXPECT_TRUE(store.entries().empty());
    }
    EXPECT_EQ(sql_text(file, "SELECT count(*) FROM ap"), "0");
}

TEST(ApMapStore, UnreadableRowIsSkippedAndCounted) {
    test::ApMapTempDir dir;
    const auto file = dir / "aps.sqlite";
    {
        ApMapStore store(file);
        auto e = test::make_entry(1, 0);
        ASSERT_TRUE(store.upsert(e));
    }
    sql_text(file, "INSERT INTO ap (bssid, ssid, revision, updated_utc_ns, hdop, reference_count, "
                   "outlier_count, devices) VALUES ('not-a-mac', x'', 7, 0, 0.0, 0, 0, '[]')");
    ApMapStore store(file);
    ASSERT_TRUE(store.is_open());
    EXPECT_EQ(store.entries().size(), 1u);
    EXPECT_EQ(store.counters().bad_rows, 1u);
}

}  // namespace
}  // namespace seampos::daemon
