// SQLite store of the AP map. Why each setting is what it is: docs/ap-map.md.
#include "daemon/apmap/ap_map_store.hpp"

#include <system_error>

#include <sqlite3.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>
#include <string_view>

#include <spdlog/spdlog.h>

namespace seampos::daemon {

namespace fs = std::filesystem;

namespace {

struct Column {
    const char* name;
    const char* type;  // STRICT types; "?" suffix = nullable
};

// Indices below are bind index − 1 and result column index alike.
enum Col : int {
    kBssid, kSsid, kRevision, kUpdated, kHdop, kRefs, kOutliers, kDevices,
    kEast, kNorth, kUp, kLat, kLon, kH, kCovEE, kCovEN, kCovEU, kCovNN, kCovNU, kCovUU,
    kClkRef, kClkOffset, kClkFrac, kClkDrift, kCovOO, kCovOD, kCovDD, kClkProp, kColumnCount
};

constexpr std::array<Column, kColumnCount> kColumns{{
    {"bssid", "TEXT PRIMARY KEY NOT NULL"}, {"ssid", "BLOB NOT NULL"},
    {"revision", "INTEGER NOT NULL"}, {"updated_utc_ns", "INTEGER NOT NULL"},
    {"hdop", "REAL NOT NULL"}, {"reference_count", "INTEGER NOT NULL"},
    {"outlier_count", "INTEGER NOT NULL"}, {"devices", "TEXT NOT NULL"},
    {"east_m", "REAL"}, {"north_m", "REAL"}, {"up_m", "REAL"},
    {"lat_deg", "REAL"}, {"lon_deg", "REAL"}, {"h_m", "REAL"},
    {"cov_ee_m2", "REAL"}, {"cov_en_m2", "REAL"}, {"cov_eu_m2", "REAL"},
    {"cov_nn_m2", "REAL"}, {"cov_nu_m2", "REAL"}, {"cov_uu_m2", "REAL"},
    {"clock_ref_utc_ns", "INTEGER"}, {"clock_offset_ns", "INTEGER"},
    {"clock_offset_frac_ns", "REAL"}, {"clock_drift_ppb", "REAL"},
    {"cov_oo_ns2", "REAL"}, {"cov_od_ns_ppb", "REAL"}, {"cov_dd_ppb2", "REAL"},
    {"clock_includes_propagation", "INTEGER"},
}};

std::string create_table_sql() {
    std::string sql = "CREATE TABLE ap (";
    for (std::size_t i = 0; i < kColumns.size(); ++i) {
        sql += (i ? ", " : "") + std::string(kColumns[i].name) + " " + kColumns[i].type;
    }
    return sql + ") STRICT";
}

std::string upsert_sql() {
    std::string names;
    std::string params;
    std::string updates;
    for (std::size_t i = 0; i < kColumns.size(); ++i) {
        const std::string n = kColumns[i].name;
        names += (i ? ", " : "") + n;
        params += (i ? ", ?" : "?") + std::to_string(i + 1);
        if (i > 0) updates += (i > 1 ? ", " : "") + n + " = excluded." + n;
    }
    return "INSERT INTO ap (" + names + ") VALUES (" + params + ") ON CONFLICT(bssid) DO UPDATE SET " +
           updates;
}

std::string select_sql() {
    std::string names;
    for (std::size_t i = 0; i < kColumns.size(); ++i) names += (i ? ", " : "") + std::string(kColumns[i].name);
    return "SELECT " + names + " FROM ap ORDER BY bssid";
}

struct StmtDeleter {
    void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Stmt = std::unique_ptr<sqlite3_stmt, StmtDeleter>;

Stmt prepare_stmt(sqlite3* db, const std::string& sql, int& rc) {
    sqlite3_stmt* s = nullptr;
    rc = sqlite3_prepare_v3(db, sql.c_str(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT, &s,
                            nullptr);
    return Stmt(s);
}

// The first column of a one-row pragma/query as text; rc receives the step result.
std::string query_text(sqlite3* db, const std::string& sql, int& rc) {
    Stmt s = prepare_stmt(db, sql, rc);
    if (rc != SQLITE_OK) return {};
    rc = sqlite3_step(s.get());
    if (rc != SQLITE_ROW) return {};
    rc = SQLITE_OK;
    const auto* t = sqlite3_column_text(s.get(), 0);
    return t ? reinterpret_cast<const char*>(t) : "";
}

bool is_corruption(int rc) {
    const int primary = rc & 0xff;
    return primary == SQLITE_NOTADB || primary == SQLITE_CORRUPT;
}

std::string utc_stamp(std::int64_t utc_ns) {
    std::int64_t sec = utc_ns / 1'000'000'000;
    if (utc_ns % 1'000'000'000 < 0) --sec;
    const time_t t = static_cast<time_t>(sec);
    tm p{};
    gmtime_r(&t, &p);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%04d%02d%02dT%02d%02d%02dZ", p.tm_year + 1900, p.tm_mon + 1,
                  p.tm_mday, p.tm_hour, p.tm_min, p.tm_sec);
    return buf;
}

std::int64_t system_utc_ns() {
    timespec ts{};
    ::clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// ---- one row <-> one entry ----

void bind_real_or_null(sqlite3_stmt* s, int col, const std::optional<double>& v) {
    if (v) sqlite3_bind_double(s, col + 1, *v);
    else sqlite3_bind_null(s, col + 1);
}

void bind_position(sqlite3_stmt* s, const std::optional<ApPosition>& p) {
    const auto v = [&](double ApPosition::*m) { return p ? std::optional<double>((*p).*m) : std::nullopt; };
    const auto c = [&](int r, int k) { return p ? std::optional<double>(p->cov_enu_m2[r][k]) : std::nullopt; };
    bind_real_or_null(s, kEast, v(&ApPosition::east_m));
    bind_real_or_null(s, kNorth, v(&ApPosition::north_m));
    bind_real_or_null(s, kUp, v(&ApPosition::up_m));
    bind_real_or_null(s, kLat, v(&ApPosition::lat_deg));
    bind_real_or_null(s, kLon, v(&ApPosition::lon_deg));
    bind_real_or_null(s, kH, v(&ApPosition::h_m));
    bind_real_or_null(s, kCovEE, c(0, 0));
    bind_real_or_null(s, kCovEN, c(0, 1));
    bind_real_or_null(s, kCovEU, c(0, 2));
    bind_real_or_null(s, kCovNN, c(1, 1));
    bind_real_or_null(s, kCovNU, c(1, 2));
    bind_real_or_null(s, kCovUU, c(2, 2));
}

void bind_clock(sqlite3_stmt* s, const std::optional<ApClock>& c) {
    if (!c) {
        for (int col = kClkRef; col <= kClkProp; ++col) sqlite3_bind_null(s, col + 1);
        return;
    }
    sqlite3_bind_int64(s, kClkRef + 1, c->ref_utc_ns);
    sqlite3_bind_int64(s, kClkOffset + 1, c->offset_ns);
    sqlite3_bind_double(s, kClkFrac + 1, c->offset_frac_ns);
    sqlite3_bind_double(s, kClkDrift + 1, c->drift_ppb);
    sqlite3_bind_double(s, kCovOO + 1, c->cov_ns_ppb[0][0]);
    sqlite3_bind_double(s, kCovOD + 1, c->cov_ns_ppb[0][1]);
    sqlite3_bind_double(s, kCovDD + 1, c->cov_ns_ppb[1][1]);
    sqlite3_bind_int(s, kClkProp + 1, c->includes_propagation ? 1 : 0);
}

void bind_entry(sqlite3_stmt* s, const ApMapEntry& e) {
    const std::string bssid = hal::to_string(e.bssid);
    const std::string devices = nlohmann::json(e.devices).dump();
    sqlite3_bind_text(s, kBssid + 1, bssid.c_str(), static_cast<int>(bssid.size()), SQLITE_TRANSIENT);
    // data() is never null, so an empty SSID binds an empty BLOB, not NULL.
    sqlite3_bind_blob(s, kSsid + 1, e.ssid.data(), static_cast<int>(e.ssid.size()), SQLITE_TRANSIENT);
    sqlite3_bind_int64(s, kRevision + 1, static_cast<sqlite3_int64>(e.revision));
    sqlite3_bind_int64(s, kUpdated + 1, e.updated_utc_ns);
    sqlite3_bind_double(s, kHdop + 1, e.hdop);
    sqlite3_bind_int64(s, kRefs + 1, e.reference_count);
    sqlite3_bind_int64(s, kOutliers + 1, e.outlier_count);
    sqlite3_bind_text(s, kDevices + 1, devices.c_str(), static_cast<int>(devices.size()), SQLITE_TRANSIENT);
    bind_position(s, e.position);
    bind_clock(s, e.clock);
}

bool all_of_type(sqlite3_stmt* s, int first, int last, int type) {
    for (int c = first; c <= last; ++c) {
        if (sqlite3_column_type(s, c) != type) return false;
    }
    return true;
}

// Nothing when the columns are all NULL; a row with some NULL is malformed (ok = false).
std::optional<ApPosition> read_position(sqlite3_stmt* s, bool& ok) {
    if (all_of_type(s, kEast, kCovUU, SQLITE_NULL)) return std::nullopt;
    if (!all_of_type(s, kEast, kCovUU, SQLITE_FLOAT)) {
        ok = false;
        return std::nullopt;
    }
    ApPosition p;
    p.east_m = sqlite3_column_double(s, kEast);
    p.north_m = sqlite3_column_double(s, kNorth);
    p.up_m = sqlite3_column_double(s, kUp);
    p.lat_deg = sqlite3_column_double(s, kLat);
    p.lon_deg = sqlite3_column_double(s, kLon);
    p.h_m = sqlite3_column_double(s, kH);
    const std::array<std::array<int, 3>, 3> idx{{{kCovEE, kCovEN, kCovEU},
                                                 {kCovEN, kCovNN, kCovNU},
                                                 {kCovEU, kCovNU, kCovUU}}};
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) p.cov_enu_m2[r][k] = sqlite3_column_double(s, idx[r][k]);
    }
    return p;
}

std::optional<ApClock> read_clock(sqlite3_stmt* s, bool& ok) {
    if (all_of_type(s, kClkRef, kClkProp, SQLITE_NULL)) return std::nullopt;
    const bool ints = all_of_type(s, kClkRef, kClkOffset, SQLITE_INTEGER) &&
                      sqlite3_column_type(s, kClkProp) == SQLITE_INTEGER;
    if (!ints || !all_of_type(s, kClkFrac, kCovDD, SQLITE_FLOAT)) {
        ok = false;
        return std::nullopt;
    }
    ApClock c;
    c.ref_utc_ns = sqlite3_column_int64(s, kClkRef);
    c.offset_ns = sqlite3_column_int64(s, kClkOffset);
    c.offset_frac_ns = sqlite3_column_double(s, kClkFrac);
    c.drift_ppb = sqlite3_column_double(s, kClkDrift);
    c.cov_ns_ppb[0][0] = sqlite3_column_double(s, kCovOO);
    c.cov_ns_ppb[0][1] = c.cov_ns_ppb[1][0] = sqlite3_column_double(s, kCovOD);
    c.cov_ns_ppb[1][1] = sqlite3_column_double(s, kCovDD);
    c.includes_propagation = sqlite3_column_int(s, kClkProp) != 0;
    return c;
}

std::optional<std::vector<std::string>> read_devices(sqlite3_stmt* s) {
    const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(s, kDevices));
    const auto j = nlohmann::json::parse(t ? t : "", nullptr, /*allow_exceptions=*/false);
    if (!j.is_array()) return std::nullopt;
    std::vector<std::string> out;
    for (const auto& d : j) {
        if (!d.is_string()) return std::nullopt;
        out.push_back(d.get<std::string>());
    }
    return out;
}

std::optional<ApMapEntry> read_row(sqlite3_stmt* s) {
    const auto* b = reinterpret_cast<const char*>(sqlite3_column_text(s, kBssid));
    const auto bssid = hal::MacAddress::parse(b ? b : "");
    auto devices = read_devices(s);
    if (!bssid || !devices || sqlite3_column_type(s, kRevision) != SQLITE_INTEGER) return std::nullopt;
    ApMapEntry e;
    e.bssid = *bssid;
    const auto* ssid = static_cast<const char*>(sqlite3_column_blob(s, kSsid));
    e.ssid.assign(ssid ? ssid : "", static_cast<std::size_t>(sqlite3_column_bytes(s, kSsid)));
    e.revision = static_cast<std::uint64_t>(sqlite3_column_int64(s, kRevision));
    e.updated_utc_ns = sqlite3_column_int64(s, kUpdated);
    e.hdop = sqlite3_column_double(s, kHdop);
    e.reference_count = static_cast<std::uint32_t>(sqlite3_column_int64(s, kRefs));
    e.outlier_count = static_cast<std::uint32_t>(sqlite3_column_int64(s, kOutliers));
    e.devices = std::move(*devices);
    bool ok = true;
    e.position = read_position(s, ok);
    e.clock = read_clock(s, ok);
    if (!ok) return std::nullopt;
    return e;
}

}  // namespace

// ---- opening ----

ApMapStore::ApMapStore(fs::path file, UtcNow utc_now) : file_(std::move(file)), utc_now_(std::move(utc_now)) {
    if (!utc_now_) utc_now_ = system_utc_ns;
    Check check = open_and_check();
    if (check == Check::Corrupt) {
        set_corrupt_file_aside();
        if (!set_aside_) return;  // could not move it: never overwrite it
        check = open_and_check();
    }
    if (check == Check::Newer || check == Check::Foreign) {
        close_db();
        state_ = ApMapOpenState::Refused;
        return;
    }
    if (check != Check::Good || !configure() || !create_schema() || !prepare()) {
        close_db();
        state_ = ApMapOpenState::Failed;
        return;
    }
    load_all();
    state_ = ApMapOpenState::Open;
    spdlog::info("AP map {}: {} entries, revision {}", file_.string(), entries_.size(), last_revision_);
}

ApMapStore::~ApMapStore() { close_db(); }

void ApMapStore::close_db() {
    if (upsert_stmt_ != nullptr) {
        sqlite3_finalize(upsert_stmt_);
        upsert_stmt_ = nullptr;
    }
    if (db_ != nullptr) {
        sqlite3_close_v2(db_);
        db_ = nullptr;
    }
}

void ApMapStore::fail(const std::string& what) {
    ++counters_.errors;
    last_error_ = file_.string() + ": " + what;
    spdlog::error("AP map {}", last_error_);
}

ApMapStore::Check ApMapStore::open_and_check() {
    // A configured path may name a folder not made yet (not the unit's
    // StateDirectory, which systemd makes): make it, as a database file's home.
    if (const auto dir = file_.parent_path(); !dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        if (ec) {
            fail("cannot create " + dir.string() + ": " + ec.message());
            return Check::Failed;
        }
    }
    const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
    int rc = sqlite3_open_v2(file_.c_str(), &db_, flags, nullptr);
    if (rc != SQLITE_OK) {
        fail(std::string("cannot open: ") + (db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc)));
        close_db();
        return Check::Failed;
    }
    sqlite3_extended_result_codes(db_, 1);
    sqlite3_busy_timeout(db_, 2000);  // another process (a second daemon, the sqlite3 CLI) may hold it
    // A non-SQLite file opens fine; the first read says SQLITE_NOTADB.
    const std::string version = query_text(db_, "PRAGMA user_version", rc);
    if (rc == SQLITE_OK) {
        const std::string integrity = query_text(db_, "PRAGMA integrity_check", rc);
        if (rc == SQLITE_OK && integrity != "ok") {
            fail("integrity check failed: " + integrity);
            return Check::Corrupt;
        }
    }
    if (is_corruption(rc)) {
        fail(std::string("not an SQLite database or damaged: ") + sqlite3_errstr(rc));
        return Check::Corrupt;
    }
    if (rc != SQLITE_OK) {
        fail(std::string("cannot read: ") + sqlite3_errmsg(db_));
        return Check::Failed;
    }
    const int v = std::atoi(version.c_str());
    if (v > kApMapSchemaVersion) {
        fail("schema version " + std::to_string(v) + " is newer than this seampos (" +
             std::to_string(kApMapSchemaVersion) + "); refusing to use or change it");
        return Check::Newer;
    }
    const std::string tables = query_text(db_, "SELECT count(*) FROM sqlite_schema", rc);
    if (v == 0 && rc == SQLITE_OK && tables != "0") {
        fail("an SQLite database that is not an AP map (user_version 0 with tables); leaving it alone");
        return Check::Foreign;
    }
    return Check::Good;
}

fs::path ApMapStore::corrupt_name(const fs::path& file, std::int64_t utc_ns) {
    return fs::path(file.string() + ".corrupt-" + utc_stamp(utc_ns));
}

void ApMapStore::set_corrupt_file_aside() {
    // No checkpoint on close: it would write the WAL into the very file we keep as evidence.
    if (db_ != nullptr) sqlite3_db_config(db_, SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, nullptr);
    close_db();
    fs::path target = corrupt_name(file_, utc_now_());
    std::error_code ec;
    for (int n = 1; fs::exists(target, ec) || fs::exists(target.string() + "-wal", ec); ++n) {
        target = corrupt_name(file_, utc_now_()).string() + "-" + std::to_string(n);
    }
    fs::rename(file_, target, ec);
    if (ec) {
        fail("corrupt, and cannot be renamed aside to " + target.string() + ": " + ec.message());
        return;
    }
    // The WAL and index belong to the corrupt file; left behind, a new database would replay them.
    for (const char* suffix : {"-wal", "-shm"}) {
        const fs::path side = file_.string() + suffix;
        if (fs::exists(side, ec)) fs::rename(side, target.string() + suffix, ec);
    }
    set_aside_ = target;
    ++counters_.set_aside;
    spdlog::error("AP map {}: corrupt file set aside as {}; starting an empty map", file_.string(),
                  target.string());
}

bool ApMapStore::configure() {
    int rc = SQLITE_OK;
    const std::string mode = query_text(db_, "PRAGMA journal_mode=WAL", rc);
    if (rc != SQLITE_OK || mode != "wal") {
        fail("cannot switch to WAL (journal_mode " + mode + "): " + sqlite3_errmsg(db_));
        return false;
    }
    // FULL: a commit is on disk (WAL fsync) before upsert() returns; docs/ap-map.md.
    if (sqlite3_exec(db_, "PRAGMA synchronous=FULL", nullptr, nullptr, nullptr) != SQLITE_OK) {
        fail(std::string("cannot set synchronous=FULL: ") + sqlite3_errmsg(db_));
        return false;
    }
    return true;
}

bool ApMapStore::create_schema() {
    int rc = SQLITE_OK;
    if (std::atoi(query_text(db_, "PRAGMA user_version", rc).c_str()) == kApMapSchemaVersion) return true;
    // Version 0 (new, empty) → 1. Later versions add a step here, each in the same transaction.
    const std::string sql = "BEGIN IMMEDIATE; " + create_table_sql() + "; PRAGMA user_version = " +
                            std::to_string(kApMapSchemaVersion) + "; COMMIT;";
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
        fail(std::string("cannot create the schema: ") + sqlite3_errmsg(db_));
        sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
        return false;
    }
    return true;
}

bool ApMapStore::prepare() {
    int rc = SQLITE_OK;
    Stmt s = prepare_stmt(db_, upsert_sql(), rc);
    if (rc != SQLITE_OK) {
        fail(std::string("cannot prepare the upsert: ") + sqlite3_errmsg(db_));
        return false;
    }
    upsert_stmt_ = s.release();
    return true;
}

void ApMapStore::load_all() {
    int rc = SQLITE_OK;
    Stmt s = prepare_stmt(db_, select_sql(), rc);
    if (rc != SQLITE_OK) {
        fail(std::string("cannot prepare the load: ") + sqlite3_errmsg(db_));
        return;
    }
    while ((rc = sqlite3_step(s.get())) == SQLITE_ROW) {
        auto e = read_row(s.get());
        if (!e) {
            ++counters_.bad_rows;
            continue;
        }
        last_revision_ = std::max(last_revision_, e->revision);
        entries_.push_back(std::move(*e));
        ++counters_.loaded;
    }
    if (rc != SQLITE_DONE) fail(std::string("load stopped: ") + sqlite3_errmsg(db_));
    if (counters_.bad_rows > 0) {
        spdlog::warn("AP map {}: {} unreadable rows skipped", file_.string(), counters_.bad_rows);
    }
}

// ---- writing ----

std::optional<ApMapEntry> ApMapStore::find(const hal::MacAddress& bssid) const {
    const auto it = std::lower_bound(entries_.begin(), entries_.end(), bssid,
                                     [](const ApMapEntry& e, const hal::MacAddress& b) { return e.bssid < b; });
    if (it == entries_.end() || it->bssid != bssid) return std::nullopt;
    return *it;
}

bool ApMapStore::write_one(const ApMapEntry& e) {
    sqlite3_reset(upsert_stmt_);
    sqlite3_clear_bindings(upsert_stmt_);
    bind_entry(upsert_stmt_, e);
    const int rc = sqlite3_step(upsert_stmt_);
    sqlite3_reset(upsert_stmt_);
    if (rc == SQLITE_DONE) return true;
    fail("upsert of " + hal::to_string(e.bssid) + " failed: " + sqlite3_errstr(rc));
    return false;
}

void ApMapStore::merge_into_memory(std::span<const ApMapEntry> batch) {
    for (const auto& e : batch) {
        const auto it = std::lower_bound(entries_.begin(), entries_.end(), e.bssid,
                                         [](const ApMapEntry& a, const hal::MacAddress& b) { return a.bssid < b; });
        if (it != entries_.end() && it->bssid == e.bssid) *it = e;
        else entries_.insert(it, e);
    }
}

std::optional<std::uint64_t> ApMapStore::upsert(std::span<ApMapEntry> batch) {
    if (!is_open()) {
        ++counters_.errors;
        return std::nullopt;
    }
    for (const auto& e : batch) {
        if (const auto why = validate_entry(e)) {
            ++counters_.rejected;
            fail("entry " + hal::to_string(e.bssid) + " refused: " + *why);
            return std::nullopt;
        }
    }
    if (sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) != SQLITE_OK) {
        fail(std::string("cannot begin a transaction: ") + sqlite3_errmsg(db_));
        return std::nullopt;
    }
    std::vector<std::uint64_t> before;
    before.reserve(batch.size());
    std::uint64_t revision = last_revision_;
    bool ok = true;
    for (auto& e : batch) {
        before.push_back(e.revision);
        e.revision = ++revision;
        if (!(ok = write_one(e))) break;
    }
    if (ok && sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) {
        fail(std::string("commit failed: ") + sqlite3_errmsg(db_));
        ok = false;
    }
    if (!ok) {
        sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
        for (std::size_t i = 0; i < before.size(); ++i) batch[i].revision = before[i];  // nothing committed
        return std::nullopt;
    }
    last_revision_ = revision;
    ++counters_.commits;
    counters_.upserted += batch.size();
    merge_into_memory(batch);
    return revision;
}

std::optional<std::uint64_t> ApMapStore::upsert(ApMapEntry& entry) {
    return upsert(std::span<ApMapEntry>(&entry, 1));
}

}  // namespace seampos::daemon
