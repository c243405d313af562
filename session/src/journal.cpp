#include "dmu/session/journal.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <limits>
#include <ranges>

#include "dmu/common/json_text.hpp"
#include "dmu/session/trajectory_csv.hpp"

namespace dmu {

namespace {

// "DMUJ": tells a dmu journal from any other SQLite database (PRAGMA application_id).
constexpr std::int32_t kApplicationId = 0x444D554A;

// Doubles go in BLOBs of little-endian IEEE 754 values, or, one by one, in columns of type ANY:
// a REAL column stores an integral value as an integer and gives -0.0 back as 0.0. SQLite has
// no NaN (it stores NULL), so a NaN from the wire (a control's value) reads back as a quiet NaN.
// Names lists are JSON arrays of strings (readable with json_each in SQL).
constexpr const char* kSchema = R"sql(
CREATE TABLE session (
  session_id TEXT NOT NULL,
  scenario_name TEXT NOT NULL,
  scenario_source TEXT NOT NULL,
  scenario_base_dir TEXT NOT NULL,
  scenario_text TEXT NOT NULL,
  mode TEXT NOT NULL,
  tick_period ANY NOT NULL,
  hold_for_start INTEGER NOT NULL,
  delta_pos ANY NOT NULL,
  delta_or ANY NOT NULL,
  started_unix_ns INTEGER NOT NULL,
  ended_unix_ns INTEGER,
  result TEXT,
  exit_code INTEGER,
  end_tick INTEGER
) STRICT;
-- The layout of every configuration blob: value `position` is actor.dof.
CREATE TABLE actor_dof (
  position INTEGER PRIMARY KEY,
  actor_index INTEGER NOT NULL,
  actor TEXT NOT NULL,
  dof TEXT NOT NULL
) STRICT;
-- In id order: the summation order, and the indices of agent_setting.agent.
CREATE TABLE agent (
  position INTEGER PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  kind TEXT NOT NULL,
  actor TEXT NOT NULL
) STRICT;
-- A row per committed tick: the state as published. The agents' settings and the waypoints
-- are stored when they change; settings_tick and waypoints_tick name the rows in force.
CREATE TABLE tick (
  tick INTEGER PRIMARY KEY,
  q BLOB NOT NULL,
  delta_pos ANY NOT NULL,
  delta_or ANY NOT NULL,
  moves INTEGER NOT NULL,
  resets INTEGER NOT NULL,
  running INTEGER NOT NULL,
  contributors TEXT NOT NULL,
  settings_tick INTEGER NOT NULL,
  waypoints_tick INTEGER NOT NULL,
  best ANY,
  best_tick INTEGER NOT NULL,
  unchanged_since INTEGER NOT NULL,
  path_collision_ticks INTEGER NOT NULL,
  first_path_collision INTEGER,
  aspect_held_ticks INTEGER NOT NULL,
  waypoints_reached INTEGER NOT NULL,
  controls_applied INTEGER NOT NULL,
  controls_refused INTEGER NOT NULL,
  cone_radius ANY,
  help_requests INTEGER NOT NULL,
  committed_unix_ns INTEGER NOT NULL
) STRICT;
CREATE TABLE agent_setting (
  tick INTEGER NOT NULL,
  agent INTEGER NOT NULL,
  rate INTEGER NOT NULL,
  paused INTEGER NOT NULL,
  PRIMARY KEY (tick, agent)
) STRICT, WITHOUT ROWID;
CREATE TABLE waypoint (
  tick INTEGER NOT NULL,
  position INTEGER NOT NULL,
  actor TEXT NOT NULL,
  x ANY NOT NULL,
  y ANY NOT NULL,
  z ANY NOT NULL,
  tolerance ANY NOT NULL,
  label TEXT NOT NULL,
  armed INTEGER NOT NULL,
  roll ANY,
  pitch ANY,
  yaw ANY,
  orientation_tolerance ANY NOT NULL,
  PRIMARY KEY (tick, position)
) STRICT, WITHOUT ROWID;
CREATE TABLE contribution (
  id INTEGER PRIMARY KEY,
  tick INTEGER NOT NULL,
  agent TEXT NOT NULL,
  actor TEXT NOT NULL,
  origin TEXT NOT NULL,
  delta_dofs TEXT NOT NULL,
  delta_values BLOB NOT NULL,
  diagnostic_names TEXT NOT NULL,
  diagnostic_values BLOB NOT NULL,
  weight REAL NOT NULL
) STRICT;
CREATE INDEX contribution_by_tick ON contribution (tick);
CREATE TABLE contribution_waypoint (
  contribution INTEGER NOT NULL,
  position INTEGER NOT NULL,
  actor TEXT NOT NULL,
  x ANY NOT NULL,
  y ANY NOT NULL,
  z ANY NOT NULL,
  tolerance ANY NOT NULL,
  label TEXT NOT NULL,
  armed INTEGER NOT NULL,
  roll ANY,
  pitch ANY,
  yaw ANY,
  orientation_tolerance ANY NOT NULL,
  PRIMARY KEY (contribution, position)
) STRICT, WITHOUT ROWID;
CREATE TABLE control (
  id INTEGER PRIMARY KEY,
  tick INTEGER NOT NULL,
  issuer TEXT NOT NULL,
  command_id INTEGER NOT NULL,
  command TEXT NOT NULL,
  agent TEXT NOT NULL,
  rate INTEGER NOT NULL,
  delta_pos ANY,
  delta_or ANY,
  actor TEXT NOT NULL,
  target TEXT NOT NULL,
  dofs TEXT NOT NULL,
  "values" BLOB NOT NULL,
  tolerance ANY,
  "index" INTEGER NOT NULL,
  applied INTEGER NOT NULL,
  answer TEXT NOT NULL,
  orientation BLOB NOT NULL,
  orientation_tolerance ANY
) STRICT;
CREATE INDEX control_by_tick ON control (tick);
CREATE TABLE event (
  id INTEGER PRIMARY KEY,
  tick INTEGER NOT NULL,
  kind TEXT NOT NULL,
  agent TEXT NOT NULL,
  text TEXT NOT NULL,
  value ANY,
  issuer TEXT NOT NULL,
  command_id INTEGER NOT NULL
) STRICT;
CREATE INDEX event_by_tick ON event (tick);
)sql";

// ---- SQLite handles ------------------------------------------------------------------------

struct CloseDatabase {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct FinalizeStatement {
  void operator()(sqlite3_stmt* st) const { sqlite3_finalize(st); }
};
using Database = std::unique_ptr<sqlite3, CloseDatabase>;
using Statement = std::unique_ptr<sqlite3_stmt, FinalizeStatement>;

// Ticks, counters and ids are unsigned 64-bit; SQLite's integers are signed. Ticks must stay
// below 2^63 to keep their order (checked on write); ids only need to read back.
constexpr std::uint64_t kMaxTick =
    static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());

std::string quoted(const std::filesystem::path& file) {
  return "'" + file.string() + "'";
}

[[noreturn]] void fail(sqlite3* db, const std::filesystem::path& file, std::string_view doing) {
  throw JournalError("journal " + quoted(file) + ": " + std::string(doing) + ": " +
                     (db ? sqlite3_errmsg(db) : "out of memory"));
}

void exec(sqlite3* db, const std::filesystem::path& file, const char* sql) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string text = message ? message : sqlite3_errmsg(db);
    sqlite3_free(message);
    throw JournalError("journal " + quoted(file) + ": " + text);
  }
}

Statement prepare(sqlite3* db, const std::filesystem::path& file, const char* sql) {
  sqlite3_stmt* st = nullptr;
  // PERSISTENT: these live as long as the journal and run thousands of times a second.
  if (sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &st, nullptr) != SQLITE_OK)
    fail(db, file, "preparing a statement");
  return Statement(st);
}

// Resets a statement when a use of it ends, however it ends.
class Use {
 public:
  explicit Use(const Statement& st) : st_(st.get()) {}
  ~Use() { sqlite3_reset(st_); }
  Use(const Use&) = delete;
  Use& operator=(const Use&) = delete;
  sqlite3_stmt* operator*() const { return st_; }

 private:
  sqlite3_stmt* st_;
};

// Binding: the text and blobs are used before the binding's owner changes (SQLITE_STATIC).
void bind(sqlite3_stmt* st, int i, std::int64_t v) {
  sqlite3_bind_int64(st, i, v);
}
void bind_u64(sqlite3_stmt* st, int i, std::uint64_t v) {
  sqlite3_bind_int64(st, i, static_cast<std::int64_t>(v));
}
void bind_text(sqlite3_stmt* st, int i, std::string_view v) {
  sqlite3_bind_text(st, i, v.data(), static_cast<int>(v.size()), SQLITE_STATIC);
}
void bind_blob(sqlite3_stmt* st, int i, const std::string& bytes) {
  // A zero-length blob, not NULL (sqlite3_bind_blob with a null pointer would bind NULL).
  sqlite3_bind_blob(st, i, bytes.empty() ? "" : bytes.data(), static_cast<int>(bytes.size()),
                    SQLITE_STATIC);
}
void bind_double(sqlite3_stmt* st, int i, double v) {
  if (std::isnan(v))
    sqlite3_bind_null(st, i);
  else
    sqlite3_bind_double(st, i, v);
}
void bind_optional(sqlite3_stmt* st, int i, const std::optional<double>& v) {
  if (v)
    sqlite3_bind_double(st, i, *v);
  else
    sqlite3_bind_null(st, i);
}
void bind_optional(sqlite3_stmt* st, int i, const std::optional<std::uint64_t>& v) {
  if (v)
    bind_u64(st, i, *v);
  else
    sqlite3_bind_null(st, i);
}

void step_done(sqlite3* db, const std::filesystem::path& file, sqlite3_stmt* st,
               std::string_view doing) {
  if (sqlite3_step(st) != SQLITE_DONE) fail(db, file, doing);
}
// True for a row, false at the end.
bool step_row(sqlite3* db, const std::filesystem::path& file, sqlite3_stmt* st,
              std::string_view doing) {
  const int rc = sqlite3_step(st);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail(db, file, doing);
}

std::uint64_t column_u64(sqlite3_stmt* st, int i) {
  return static_cast<std::uint64_t>(sqlite3_column_int64(st, i));
}
std::string column_text(sqlite3_stmt* st, int i) {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st, i));
  return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(st, i))) : std::string();
}
// NULL is a NaN (see bind_double).
double column_double(sqlite3_stmt* st, int i) {
  if (sqlite3_column_type(st, i) == SQLITE_NULL) return std::numeric_limits<double>::quiet_NaN();
  return sqlite3_column_double(st, i);
}
std::optional<double> column_optional_double(sqlite3_stmt* st, int i) {
  if (sqlite3_column_type(st, i) == SQLITE_NULL) return std::nullopt;
  return sqlite3_column_double(st, i);
}
std::optional<std::uint64_t> column_optional_u64(sqlite3_stmt* st, int i) {
  if (sqlite3_column_type(st, i) == SQLITE_NULL) return std::nullopt;
  return column_u64(st, i);
}

std::int64_t unix_ns(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}
std::chrono::system_clock::time_point from_unix_ns(std::int64_t ns) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::nanoseconds(ns)));
}

// ---- Encodings -----------------------------------------------------------------------------

void append_double(std::string& out, double v) {
  auto bits = std::bit_cast<std::uint64_t>(v);
  char bytes[8];
  for (auto& b : bytes) {  // little-endian whatever the host
    b = static_cast<char>(bits & 0xff);
    bits >>= 8;
  }
  out.append(bytes, 8);
}

double read_double(const unsigned char* p) {
  std::uint64_t bits = 0;
  for (int k = 7; k >= 0; --k) bits = (bits << 8) | p[k];
  return std::bit_cast<double>(bits);
}

class Corrupt : public JournalError {
 public:
  Corrupt(const std::filesystem::path& file, const std::string& what)
      : JournalError("journal " + quoted(file) + " is damaged: " + what) {}
};

std::vector<double> column_doubles(sqlite3_stmt* st, int i, const std::filesystem::path& file) {
  const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(st, i));
  const auto n = static_cast<std::size_t>(sqlite3_column_bytes(st, i));
  if (n % 8 != 0) throw Corrupt(file, "a blob of doubles of " + std::to_string(n) + " bytes");
  std::vector<double> out(n / 8);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = read_double(p + 8 * k);
  return out;
}

// The lists of names a row holds (the agents that contributed, a command's DOFs, the names of
// a contribution's deltas and diagnostics): a JSON array of strings, ["a","b"].
template <typename Names>
std::string names_text(const Names& names) {
  common::Json list = common::Json::array();
  for (const auto& name : names) list.push_back(name);
  return common::json_line(list);
}

std::vector<std::string> parse_json_strings(std::string_view s, const std::filesystem::path& file) {
  const Corrupt bad(file, "a list of names that is not a JSON array of strings");
  common::Json list;
  try {
    list = common::Json::parse(s);
  } catch (const common::Json::exception&) {
    throw bad;
  }
  if (!list.is_array()) throw bad;
  std::vector<std::string> out;
  out.reserve(list.size());
  for (const auto& name : list) {
    if (!name.is_string()) throw bad;
    out.push_back(name.get<std::string>());
  }
  return out;
}

template <typename Enum>
Enum enum_named(std::string_view name, Enum last, const std::filesystem::path& file,
                std::string_view what) {
  for (int k = 0; k <= static_cast<int>(last); ++k)
    if (to_string(static_cast<Enum>(k)) == name) return static_cast<Enum>(k);
  throw Corrupt(file, "unknown " + std::string(what) + " '" + std::string(name) + "'");
}

// ---- Opening and checking a journal --------------------------------------------------------

void set_busy_timeout(sqlite3* db) {
  // In WAL mode readers and the writer do not block each other; this covers the short locks of
  // a checkpoint or of a reader recovering the WAL index after a crash.
  sqlite3_busy_timeout(db, 2000);
}

int pragma_int(sqlite3* db, const std::filesystem::path& file, const char* sql) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &raw, nullptr) != SQLITE_OK) {
    if ((sqlite3_errcode(db) & 0xff) == SQLITE_NOTADB)
      throw JournalError(quoted(file) + " is not a dmu journal: it is not an SQLite database");
    fail(db, file, "reading its header");
  }
  const Statement st(raw);
  const int rc = sqlite3_step(raw);
  if ((rc & 0xff) == SQLITE_NOTADB)
    throw JournalError(quoted(file) + " is not a dmu journal: it is not an SQLite database");
  if (rc != SQLITE_ROW) fail(db, file, "reading its header");
  return sqlite3_column_int(raw, 0);
}

// Opens an existing journal and checks it is one this build can read.
Database open_journal(const std::filesystem::path& file, bool writable) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw JournalError("no journal at " + quoted(file) + " (no such file)");
  if (std::filesystem::is_directory(file, ec))
    throw JournalError(quoted(file) + " is a directory, not a journal");
  sqlite3* raw = nullptr;
  const int flags = (writable ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY) |
                    SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_EXRESCODE;
  const int rc = sqlite3_open_v2(file.c_str(), &raw, flags, nullptr);
  Database db(raw);
  if (rc != SQLITE_OK) fail(raw, file, writable ? "opening it for writing" : "opening it");
  set_busy_timeout(raw);
  const int app = pragma_int(raw, file, "PRAGMA application_id");
  if (app != kApplicationId) {
    const int tables =
        pragma_int(raw, file, "SELECT count(*) FROM sqlite_schema WHERE type = 'table'");
    throw JournalError(quoted(file) + " is not a dmu journal: " +
                       (tables == 0 ? std::string("an empty SQLite database")
                                    : "an SQLite database of another application (" +
                                          std::to_string(tables) + " tables)"));
  }
  const int version = pragma_int(raw, file, "PRAGMA user_version");
  if (version > kJournalSchemaVersion)
    throw JournalError("journal " + quoted(file) + " has schema version " +
                       std::to_string(version) + "; this build reads version " +
                       std::to_string(kJournalSchemaVersion) +
                       ": use the dmu-agents that wrote it, or a newer one");
  if (version < kJournalSchemaVersion)
    throw JournalError("journal " + quoted(file) + " has schema version " +
                       std::to_string(version) + ", older than this build's (" +
                       std::to_string(kJournalSchemaVersion) +
                       "); read it with the dmu-agents that wrote it");
  return db;
}

JournalSession read_session(sqlite3* db, const std::filesystem::path& file) {
  JournalSession s;
  {
    const Statement st = prepare(db, file,
                                 "SELECT session_id, scenario_name, scenario_source, "
                                 "scenario_base_dir, scenario_text, mode, tick_period, "
                                 "hold_for_start, delta_pos, delta_or, started_unix_ns "
                                 "FROM session");
    if (!step_row(db, file, st.get(), "reading the session")) throw Corrupt(file, "no session row");
    sqlite3_stmt* r = st.get();
    s.session_id = column_text(r, 0);
    s.scenario_name = column_text(r, 1);
    s.scenario_source = column_text(r, 2);
    s.scenario_base_dir = column_text(r, 3);
    s.scenario_text = column_text(r, 4);
    s.mode = enum_named(column_text(r, 5), Mode::Realtime, file, "mode");
    s.tick_period = sqlite3_column_double(r, 6);
    s.hold_for_start = sqlite3_column_int(r, 7) != 0;
    s.delta_pos = sqlite3_column_double(r, 8);
    s.delta_or = sqlite3_column_double(r, 9);
    s.started = from_unix_ns(sqlite3_column_int64(r, 10));
  }
  {
    const Statement st =
        prepare(db, file, "SELECT actor_index, actor, dof FROM actor_dof ORDER BY position");
    while (step_row(db, file, st.get(), "reading the actors")) {
      const auto a = static_cast<std::size_t>(sqlite3_column_int64(st.get(), 0));
      if (a == s.actors.size()) s.actors.push_back(JournalActor{column_text(st.get(), 1), {}});
      if (a + 1 != s.actors.size()) throw Corrupt(file, "actors out of order");
      s.actors.back().dofs.push_back(column_text(st.get(), 2));
    }
  }
  {
    const Statement st = prepare(db, file, "SELECT id, kind, actor FROM agent ORDER BY position");
    while (step_row(db, file, st.get(), "reading the agents"))
      s.agents.push_back(JournalAgent{column_text(st.get(), 0), column_text(st.get(), 1),
                                      column_text(st.get(), 2)});
  }
  return s;
}

std::optional<JournalEnd> read_end(sqlite3* db, const std::filesystem::path& file) {
  const Statement st =
      prepare(db, file, "SELECT result, exit_code, end_tick, ended_unix_ns FROM session");
  if (!step_row(db, file, st.get(), "reading the session")) throw Corrupt(file, "no session row");
  if (sqlite3_column_type(st.get(), 3) == SQLITE_NULL) return std::nullopt;
  JournalEnd end;
  end.result = column_text(st.get(), 0);
  end.exit_code = sqlite3_column_int(st.get(), 1);
  end.last_tick = column_optional_u64(st.get(), 2);
  end.ended = from_unix_ns(sqlite3_column_int64(st.get(), 3));
  return end;
}

std::optional<std::uint64_t> read_last_tick(sqlite3* db, const std::filesystem::path& file) {
  const Statement st = prepare(db, file, "SELECT max(tick) FROM tick");
  step_row(db, file, st.get(), "reading the last tick");
  return column_optional_u64(st.get(), 0);
}

// A waypoint's columns: actor, x, y, z, tolerance, label, armed, roll, pitch, yaw (all NULL:
// no orientation), orientation_tolerance.
Waypoint waypoint_row(sqlite3_stmt* st, const std::filesystem::path& file) {
  Waypoint w;
  w.actor = column_text(st, 0);
  w.x = sqlite3_column_double(st, 1);
  w.y = sqlite3_column_double(st, 2);
  w.z = sqlite3_column_double(st, 3);
  w.tolerance = sqlite3_column_double(st, 4);
  w.label = column_text(st, 5);
  w.armed = sqlite3_column_int(st, 6) != 0;
  const auto roll = column_optional_double(st, 7), pitch = column_optional_double(st, 8),
             yaw = column_optional_double(st, 9);
  if (roll && pitch && yaw)
    w.orientation = std::array<double, 3>{*roll, *pitch, *yaw};
  else if (roll || pitch || yaw)
    throw Corrupt(file, "a waypoint with part of an orientation");
  w.orientation_tolerance = sqlite3_column_double(st, 10);
  return w;
}

// The statements that read the rows a tick refers to, shared by the reader and a resume.
struct ListReaders {
  Statement settings;
  Statement waypoints;

  ListReaders(sqlite3* db, const std::filesystem::path& file)
      : settings(prepare(db, file,
                         "SELECT agent, rate, paused FROM agent_setting WHERE tick = ?1 "
                         "ORDER BY agent")),
        waypoints(
            prepare(db, file,
                    "SELECT actor, x, y, z, tolerance, label, armed, roll, pitch, yaw, "
                    "orientation_tolerance FROM waypoint WHERE tick = ?1 ORDER BY position")) {}

  std::vector<AgentSetting> read_settings(sqlite3* db, const std::filesystem::path& file,
                                          const JournalSession& session, std::uint64_t tick) {
    std::vector<AgentSetting> out;
    const Use use(settings);
    bind_u64(*use, 1, tick);
    while (step_row(db, file, *use, "reading the agents' settings")) {
      const auto agent = static_cast<std::size_t>(sqlite3_column_int64(*use, 0));
      if (agent != out.size() || agent >= session.agents.size())
        throw Corrupt(file, "the agents' settings of tick " + std::to_string(tick));
      out.push_back(AgentSetting{session.agents[agent].id,
                                 static_cast<std::uint32_t>(sqlite3_column_int64(*use, 1)),
                                 sqlite3_column_int(*use, 2) != 0});
    }
    if (out.size() != session.agents.size())
      throw Corrupt(file, "the agents' settings of tick " + std::to_string(tick));
    return out;
  }

  std::vector<Waypoint> read_waypoints(sqlite3* db, const std::filesystem::path& file,
                                       std::uint64_t tick) {
    std::vector<Waypoint> out;
    const Use use(waypoints);
    bind_u64(*use, 1, tick);
    while (step_row(db, file, *use, "reading the waypoints"))
      out.push_back(waypoint_row(*use, file));
    return out;
  }
};

void configure_writer(sqlite3* db, const std::filesystem::path& file) {
  // WAL: readers go on reading while the blackboard writes, and a commit is one append.
  // synchronous=NORMAL: a commit is written to the WAL but not fsynced; it survives the death
  // of the process (the case the journal is for: SIGKILL), and a power loss loses at most the
  // last commits, never the database's consistency. FULL would fsync every tick.
  {
    const Statement st = prepare(db, file, "PRAGMA journal_mode = WAL");
    if (!step_row(db, file, st.get(), "switching to WAL") || column_text(st.get(), 0) != "wal")
      throw JournalError("journal " + quoted(file) +
                         ": SQLite refused WAL mode (a file system without shared memory?)");
  }
  exec(db, file, "PRAGMA synchronous = NORMAL");
}

void append_waypoint_rows(sqlite3* db, const std::filesystem::path& file, sqlite3_stmt* st,
                          std::int64_t key, const std::vector<Waypoint>& waypoints) {
  for (std::size_t k = 0; k < waypoints.size(); ++k) {
    const Waypoint& w = waypoints[k];
    sqlite3_reset(st);
    bind(st, 1, key);
    bind(st, 2, static_cast<std::int64_t>(k));
    bind_text(st, 3, w.actor);
    sqlite3_bind_double(st, 4, w.x);
    sqlite3_bind_double(st, 5, w.y);
    sqlite3_bind_double(st, 6, w.z);
    sqlite3_bind_double(st, 7, w.tolerance);
    bind_text(st, 8, w.label);
    bind(st, 9, w.armed ? 1 : 0);
    for (int k = 0; k < 3; ++k)
      bind_optional(st, 10 + k,
                    w.orientation
                        ? std::optional<double>((*w.orientation)[static_cast<std::size_t>(k)])
                        : std::nullopt);
    sqlite3_bind_double(st, 13, w.orientation_tolerance);
    step_done(db, file, st, "writing a waypoint");
  }
  sqlite3_reset(st);
}

}  // namespace

JournalSession journal_session(const Scenario& scenario, const std::string& session_id) {
  JournalSession s;
  s.session_id = session_id;
  s.scenario_name = scenario.name;
  s.scenario_source = scenario.source;
  s.mode = scenario.mode;
  s.tick_period = scenario.timing.tick_period;
  s.delta_pos = scenario.delta_pos;
  s.delta_or = scenario.delta_or;
  s.started = std::chrono::system_clock::now();
  for (const auto& actor : scenario.model.actors) {
    JournalActor a{actor.name, {}};
    for (const auto& dof : actor.dofs) a.dofs.push_back(dof.name);
    s.actors.push_back(std::move(a));
  }
  for (const auto& agent : scenario.agents)
    s.agents.push_back(JournalAgent{agent.id, agent.kind, agent.actor});
  std::sort(s.agents.begin(), s.agents.end(),
            [](const JournalAgent& a, const JournalAgent& b) { return a.id < b.id; });
  return s;
}

// ---- The writer ----------------------------------------------------------------------------

struct Journal::Impl {
  std::filesystem::path file;
  JournalSession session;
  Database db;
  Statement begin, commit, rollback;
  Statement insert_tick, delete_settings, insert_setting, delete_waypoints, insert_waypoint;
  Statement insert_contribution, insert_contribution_waypoint, insert_control, insert_event;
  Statement end;
  bool in_transaction = false;
  bool ended = false;
  std::optional<std::uint64_t> last_tick;
  std::size_t dof_total = 0;
  // What the rows of the last committed tick say.
  std::vector<AgentSetting> settings;
  std::uint64_t settings_tick = 0;
  std::vector<Waypoint> waypoints;
  std::uint64_t waypoints_tick = 0;
  // Scratch, reused every tick.
  std::string blob, blob2, json, json2;

  ~Impl() {
    if (in_transaction && rollback) sqlite3_step(rollback.get());
    // The statements go before the database.
    begin.reset(), commit.reset(), rollback.reset(), insert_tick.reset();
    delete_settings.reset(), insert_setting.reset(), delete_waypoints.reset();
    insert_waypoint.reset(), insert_contribution.reset(), insert_contribution_waypoint.reset();
    insert_control.reset(), insert_event.reset(), end.reset();
    db.reset();
  }

  void prepare_all() {
    sqlite3* d = db.get();
    begin = prepare(d, file, "BEGIN IMMEDIATE");
    commit = prepare(d, file, "COMMIT");
    rollback = prepare(d, file, "ROLLBACK");
    insert_tick = prepare(d, file,
                          "INSERT OR REPLACE INTO tick VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, "
                          "?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, "
                          "?22)");
    delete_settings = prepare(d, file, "DELETE FROM agent_setting WHERE tick = ?1");
    insert_setting = prepare(d, file, "INSERT INTO agent_setting VALUES (?1, ?2, ?3, ?4)");
    delete_waypoints = prepare(d, file, "DELETE FROM waypoint WHERE tick = ?1");
    insert_waypoint =
        prepare(d, file,
                "INSERT INTO waypoint VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, "
                "?13)");
    insert_contribution = prepare(d, file,
                                  "INSERT INTO contribution (tick, agent, actor, origin, "
                                  "delta_dofs, delta_values, diagnostic_names, "
                                  "diagnostic_values, weight) VALUES (?1, ?2, ?3, ?4, ?5, ?6, "
                                  "?7, ?8, ?9)");
    insert_contribution_waypoint = prepare(
        d, file,
        "INSERT INTO contribution_waypoint VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, "
        "?12, ?13)");
    insert_control = prepare(d, file,
                             "INSERT INTO control (tick, issuer, command_id, command, agent, "
                             "rate, delta_pos, delta_or, actor, target, dofs, \"values\", "
                             "tolerance, \"index\", applied, answer, orientation, "
                             "orientation_tolerance) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, "
                             "?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18)");
    insert_event = prepare(d, file,
                           "INSERT INTO event (tick, kind, agent, text, value, issuer, "
                           "command_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
    end = prepare(d, file,
                  "UPDATE session SET ended_unix_ns = ?1, result = ?2, exit_code = ?3, "
                  "end_tick = ?4");
    for (const auto& actor : session.actors) dof_total += actor.dofs.size();
  }

  void ensure_transaction() {
    if (in_transaction) return;
    const Use use(begin);
    if (const int rc = sqlite3_step(*use); rc != SQLITE_DONE) {
      if ((rc & 0xff) == SQLITE_BUSY)
        throw JournalError("journal " + quoted(file) +
                           " is being written by another process (is its blackboard still "
                           "running?)");
      fail(db.get(), file, "starting a transaction");
    }
    in_transaction = true;
  }

  // A failed write leaves nothing of the transaction: what was recorded since the last commit
  // is gone with it.
  template <typename F>
  void write(F&& f) {
    if (ended)
      throw std::logic_error("journal " + quoted(file) + ": the session has ended; nothing more");
    ensure_transaction();
    try {
      f();
    } catch (...) {
      sqlite3_reset(rollback.get());
      sqlite3_step(rollback.get());
      sqlite3_reset(rollback.get());
      in_transaction = false;
      throw;
    }
  }

  // Commits and, unless the session has ended, opens the next tick's transaction at once: the
  // writer holds SQLite's write lock from commit to commit, so a second writer (a blackboard
  // resuming a journal whose blackboard still runs) is refused instead of interleaving ticks.
  // Readers are not blocked by it (WAL); the lock dies with the process.
  void commit_now(bool reopen = true) {
    {
      const Use use(commit);
      step_done(db.get(), file, *use, "committing");
      in_transaction = false;
    }
    if (!reopen) return;
    try {
      ensure_transaction();
    } catch (const JournalError&) {
      // Committed all the same; the next record says what is wrong.
    }
  }

  void names_json(std::string& out, const std::vector<std::pair<std::string, double>>& named,
                  std::string& values) {
    values.clear();
    for (const auto& entry : named) append_double(values, entry.second);
    out = names_text(named | std::views::keys);
  }
};

Journal::Journal(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Journal::Journal(Journal&&) noexcept = default;
Journal& Journal::operator=(Journal&&) noexcept = default;
Journal::~Journal() = default;

const std::filesystem::path& Journal::file() const {
  return impl_->file;
}
const JournalSession& Journal::session() const {
  return impl_->session;
}
std::optional<std::uint64_t> Journal::last_committed_tick() const {
  return impl_->last_tick;
}

Journal Journal::create(const std::filesystem::path& file, const JournalSession& session) {
  std::error_code ec;
  if (std::filesystem::exists(file, ec))
    throw JournalError("journal " + quoted(file) +
                       " exists already; a journal is never overwritten (remove it, or resume "
                       "its session)");
  // Checked before the file exists: a refused session leaves nothing behind.
  for (std::size_t i = 1; i < session.agents.size(); ++i)
    if (!(session.agents[i - 1].id < session.agents[i].id))
      throw std::invalid_argument(
          "journal: the session's agents must be sorted by id, without duplicates ('" +
          session.agents[i].id + "')");
  if (const auto dir = file.parent_path(); !dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw JournalError("journal " + quoted(file) + ": there is no folder " + quoted(dir) +
                       " to create it in");
  auto impl = std::make_unique<Impl>();
  impl->file = file;
  impl->session = session;
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(
      file.c_str(), &raw,
      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_EXRESCODE,
      nullptr);
  impl->db.reset(raw);
  if (rc != SQLITE_OK) fail(raw, file, "creating it");
  sqlite3* db = raw;
  set_busy_timeout(db);
  configure_writer(db, file);

  // The schema, the session and the identification in one transaction: a journal is complete
  // or, for a reader, not one.
  exec(db, file, "BEGIN IMMEDIATE");
  exec(db, file, kSchema);
  {
    const Statement st =
        prepare(db, file,
                "INSERT INTO session VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
                "?11, NULL, NULL, NULL, NULL)");
    sqlite3_stmt* s = st.get();
    bind_text(s, 1, session.session_id);
    bind_text(s, 2, session.scenario_name);
    bind_text(s, 3, session.scenario_source);
    bind_text(s, 4, session.scenario_base_dir);
    bind_text(s, 5, session.scenario_text);
    bind_text(s, 6, to_string(session.mode));
    sqlite3_bind_double(s, 7, session.tick_period);
    bind(s, 8, session.hold_for_start ? 1 : 0);
    sqlite3_bind_double(s, 9, session.delta_pos);
    sqlite3_bind_double(s, 10, session.delta_or);
    bind(s, 11, unix_ns(session.started));
    step_done(db, file, s, "writing the session");
  }
  {
    const Statement st = prepare(db, file, "INSERT INTO actor_dof VALUES (?1, ?2, ?3, ?4)");
    std::int64_t position = 0;
    for (std::size_t a = 0; a < session.actors.size(); ++a)
      for (const auto& dof : session.actors[a].dofs) {
        sqlite3_reset(st.get());
        bind(st.get(), 1, position++);
        bind(st.get(), 2, static_cast<std::int64_t>(a));
        bind_text(st.get(), 3, session.actors[a].name);
        bind_text(st.get(), 4, dof);
        step_done(db, file, st.get(), "writing the actors");
      }
  }
  {
    const Statement st = prepare(db, file, "INSERT INTO agent VALUES (?1, ?2, ?3, ?4)");
    for (std::size_t i = 0; i < session.agents.size(); ++i) {
      sqlite3_reset(st.get());
      bind(st.get(), 1, static_cast<std::int64_t>(i));
      bind_text(st.get(), 2, session.agents[i].id);
      bind_text(st.get(), 3, session.agents[i].kind);
      bind_text(st.get(), 4, session.agents[i].actor);
      step_done(db, file, st.get(), "writing the agents");
    }
  }
  exec(db, file,
       ("PRAGMA application_id = " + std::to_string(kApplicationId) +
        "; PRAGMA user_version = " + std::to_string(kJournalSchemaVersion) + "; COMMIT")
           .c_str());
  impl->prepare_all();
  impl->ensure_transaction();
  return Journal(std::move(impl));
}

Journal Journal::resume(const std::filesystem::path& file, std::string_view session_id) {
  auto impl = std::make_unique<Impl>();
  impl->file = file;
  impl->db = open_journal(file, true);
  sqlite3* db = impl->db.get();
  impl->session = read_session(db, file);
  if (impl->session.session_id != session_id)
    throw JournalError("journal " + quoted(file) + " is of session " + impl->session.session_id +
                       " (scenario " + impl->session.scenario_name + "), not of session " +
                       std::string(session_id) + ": resume with --session-id " +
                       impl->session.session_id + ", or give this session's journal");
  if (const auto end = read_end(db, file))
    throw JournalError("journal " + quoted(file) + ": session " + impl->session.session_id +
                       " has ended (" + end->result + "); there is nothing to resume");
  configure_writer(db, file);
  impl->prepare_all();
  // Take the write lock now, without waiting: a writer holds it from commit to commit, so
  // BUSY means another process writes this journal.
  sqlite3_busy_timeout(db, 0);
  impl->ensure_transaction();
  set_busy_timeout(db);
  impl->last_tick = read_last_tick(db, file);
  if (impl->last_tick) {
    const Statement st =
        prepare(db, file, "SELECT settings_tick, waypoints_tick FROM tick WHERE tick = ?1");
    bind_u64(st.get(), 1, *impl->last_tick);
    step_row(db, file, st.get(), "reading the last tick");
    impl->settings_tick = column_u64(st.get(), 0);
    impl->waypoints_tick = column_u64(st.get(), 1);
    ListReaders lists(db, file);
    impl->settings = lists.read_settings(db, file, impl->session, impl->settings_tick);
    impl->waypoints = lists.read_waypoints(db, file, impl->waypoints_tick);
  }
  return Journal(std::move(impl));
}

void Journal::record_contribution(const Contribution& c) {
  Impl& j = *impl_;
  if (c.session_id != j.session.session_id)
    throw std::invalid_argument("journal: a contribution of session '" + c.session_id +
                                "', not of '" + j.session.session_id + "'");
  if (c.tick > kMaxTick) throw std::invalid_argument("journal: a tick beyond 2^63 - 1");
  if (!std::isfinite(c.weight))
    throw std::invalid_argument("journal: a contribution's weight must be finite");
  j.write([&] {
    sqlite3* db = j.db.get();
    {
      const Use use(j.insert_contribution);
      sqlite3_stmt* s = *use;
      bind_u64(s, 1, c.tick);
      bind_text(s, 2, c.agent_id);
      bind_text(s, 3, c.actor);
      bind_text(s, 4, c.origin);
      j.names_json(j.json, c.deltas, j.blob);
      bind_text(s, 5, j.json);
      bind_blob(s, 6, j.blob);
      j.names_json(j.json2, c.diagnostics, j.blob2);
      bind_text(s, 7, j.json2);
      bind_blob(s, 8, j.blob2);
      sqlite3_bind_double(s, 9, c.weight);
      step_done(db, j.file, s, "writing a contribution");
    }
    if (!c.waypoints.empty())
      append_waypoint_rows(db, j.file, j.insert_contribution_waypoint.get(),
                           sqlite3_last_insert_rowid(db), c.waypoints);
  });
}

void Journal::record_control(const ControlData& c, std::uint64_t tick, bool applied,
                             std::string_view answer) {
  Impl& j = *impl_;
  if (tick > kMaxTick) throw std::invalid_argument("journal: a tick beyond 2^63 - 1");
  j.write([&] {
    const Use use(j.insert_control);
    sqlite3_stmt* s = *use;
    bind_u64(s, 1, tick);
    bind_text(s, 2, c.issuer);
    bind_u64(s, 3, c.command_id);
    bind_text(s, 4, to_string(c.command));
    bind_text(s, 5, c.agent_id);
    bind(s, 6, c.rate);
    bind_double(s, 7, c.delta_pos);
    bind_double(s, 8, c.delta_or);
    bind_text(s, 9, c.actor);
    bind_text(s, 10, c.target);
    j.json = names_text(c.dofs);
    bind_text(s, 11, j.json);
    j.blob.clear();
    for (double v : c.values) append_double(j.blob, v);
    bind_blob(s, 12, j.blob);
    bind_double(s, 13, c.tolerance);
    bind(s, 14, c.index);
    bind(s, 15, applied ? 1 : 0);
    bind_text(s, 16, answer);
    j.blob2.clear();
    if (c.orientation)
      for (double v : *c.orientation) append_double(j.blob2, v);
    bind_blob(s, 17, j.blob2);
    bind_double(s, 18, c.orientation_tolerance);
    step_done(j.db.get(), j.file, s, "writing a control");
  });
}

void Journal::record_event(const EventData& e) {
  Impl& j = *impl_;
  if (e.session_id != j.session.session_id)
    throw std::invalid_argument("journal: an event of session '" + e.session_id + "', not of '" +
                                j.session.session_id + "'");
  if (e.tick > kMaxTick) throw std::invalid_argument("journal: a tick beyond 2^63 - 1");
  j.write([&] {
    const Use use(j.insert_event);
    sqlite3_stmt* s = *use;
    bind_u64(s, 1, e.tick);
    bind_text(s, 2, to_string(e.kind));
    bind_text(s, 3, e.agent_id);
    bind_text(s, 4, e.text);
    bind_double(s, 5, e.value);
    bind_text(s, 6, e.issuer);
    bind_u64(s, 7, e.command_id);
    step_done(j.db.get(), j.file, s, "writing an event");
  });
}

void Journal::commit_tick(const StateData& state, const std::vector<AgentSpec>& agents,
                          const std::vector<std::size_t>& contributors,
                          const SessionLoopState& loop) {
  Impl& j = *impl_;
  const JournalSession& session = j.session;
  // Checked before anything is written: a state that does not fit would make a journal that
  // cannot be read back or resumed.
  if (state.session_id != session.session_id)
    throw std::invalid_argument("journal: a state of session '" + state.session_id + "', not of '" +
                                session.session_id + "'");
  if (state.q.size() != session.actors.size())
    throw std::invalid_argument("journal: a configuration of " + std::to_string(state.q.size()) +
                                " actors; the session has " +
                                std::to_string(session.actors.size()));
  for (std::size_t a = 0; a < state.q.size(); ++a)
    if (state.q[a].size() != session.actors[a].dofs.size())
      throw std::invalid_argument("journal: actor '" + session.actors[a].name + "' has " +
                                  std::to_string(session.actors[a].dofs.size()) +
                                  " DOFs, the configuration " + std::to_string(state.q[a].size()));
  if (agents.size() != session.agents.size())
    throw std::invalid_argument("journal: " + std::to_string(agents.size()) +
                                " agents; the session has " +
                                std::to_string(session.agents.size()));
  for (std::size_t i = 0; i < agents.size(); ++i)
    if (agents[i].id != session.agents[i].id)
      throw std::invalid_argument("journal: agent " + std::to_string(i) + " is '" + agents[i].id +
                                  "'; the session's is '" + session.agents[i].id +
                                  "' (agents go in id order)");
  for (const auto i : contributors)
    if (i >= agents.size())
      throw std::invalid_argument("journal: contributor " + std::to_string(i) +
                                  " is not an agent of the session");
  if (state.tick > kMaxTick) throw std::invalid_argument("journal: a tick beyond 2^63 - 1");
  if (j.last_tick && state.tick != *j.last_tick && state.tick != *j.last_tick + 1)
    throw std::logic_error("journal: tick " + std::to_string(state.tick) + " after tick " +
                           std::to_string(*j.last_tick) +
                           " (ticks are committed one after the other)");
  const bool replacing = j.last_tick && state.tick == *j.last_tick;

  bool settings_changed = !j.last_tick;
  for (std::size_t i = 0; !settings_changed && i < agents.size(); ++i)
    settings_changed =
        agents[i].rate != j.settings[i].rate || agents[i].paused != j.settings[i].paused;
  const bool waypoints_changed = !j.last_tick || state.waypoints != j.waypoints;
  const std::uint64_t settings_tick = settings_changed ? state.tick : j.settings_tick;
  const std::uint64_t waypoints_tick = waypoints_changed ? state.tick : j.waypoints_tick;

  j.write([&] {
    sqlite3* db = j.db.get();
    if (settings_changed) {
      if (replacing && j.settings_tick == state.tick) {
        const Use use(j.delete_settings);
        bind_u64(*use, 1, state.tick);
        step_done(db, j.file, *use, "replacing the agents' settings");
      }
      for (std::size_t i = 0; i < agents.size(); ++i) {
        const Use use(j.insert_setting);
        bind_u64(*use, 1, state.tick);
        bind(*use, 2, static_cast<std::int64_t>(i));
        bind(*use, 3, agents[i].rate);
        bind(*use, 4, agents[i].paused ? 1 : 0);
        step_done(db, j.file, *use, "writing the agents' settings");
      }
    }
    if (waypoints_changed) {
      if (replacing && j.waypoints_tick == state.tick) {
        const Use use(j.delete_waypoints);
        bind_u64(*use, 1, state.tick);
        step_done(db, j.file, *use, "replacing the waypoints");
      }
      append_waypoint_rows(db, j.file, j.insert_waypoint.get(),
                           static_cast<std::int64_t>(state.tick), state.waypoints);
    }
    const Use use(j.insert_tick);
    sqlite3_stmt* s = *use;
    bind_u64(s, 1, state.tick);
    j.blob.clear();
    for (const auto& actor : state.q)
      for (double v : actor) append_double(j.blob, v);
    bind_blob(s, 2, j.blob);
    sqlite3_bind_double(s, 3, state.delta_pos);
    sqlite3_bind_double(s, 4, state.delta_or);
    bind_u64(s, 5, state.moves);
    bind_u64(s, 6, state.resets);
    bind(s, 7, state.running ? 1 : 0);
    j.json = names_text(contributors | std::views::transform([&](std::size_t k) -> const auto& {
                          return j.session.agents[k].id;
                        }));
    bind_text(s, 8, j.json);
    bind_u64(s, 9, settings_tick);
    bind_u64(s, 10, waypoints_tick);
    bind_optional(s, 11, loop.best);
    bind_u64(s, 12, loop.best_tick);
    bind_u64(s, 13, loop.unchanged_since);
    bind_u64(s, 14, loop.path_collision_ticks);
    bind_optional(s, 15, loop.first_path_collision);
    bind_u64(s, 16, loop.aspect_held_ticks);
    bind_u64(s, 17, loop.waypoints_reached);
    bind_u64(s, 18, loop.controls_applied);
    bind_u64(s, 19, loop.controls_refused);
    bind_optional(s, 20, loop.cone_radius);
    bind_u64(s, 21, loop.help_requests);
    bind(s, 22, unix_ns(std::chrono::system_clock::now()));
    step_done(db, j.file, s, "writing tick " + std::to_string(state.tick));
    j.commit_now();
  });

  // Only now, with the tick durable, does the writer's picture of the file move on.
  j.last_tick = state.tick;
  if (settings_changed) {
    j.settings.resize(agents.size());
    for (std::size_t i = 0; i < agents.size(); ++i)
      j.settings[i] = AgentSetting{agents[i].id, agents[i].rate, agents[i].paused};
    j.settings_tick = settings_tick;
  }
  if (waypoints_changed) {
    j.waypoints = state.waypoints;
    j.waypoints_tick = waypoints_tick;
  }
}

void Journal::end_session(std::string_view result, int exit_code) {
  Impl& j = *impl_;
  j.write([&] {
    const Use use(j.end);
    bind(*use, 1, unix_ns(std::chrono::system_clock::now()));
    bind_text(*use, 2, result);
    bind(*use, 3, exit_code);
    bind_optional(*use, 4, j.last_tick);
    step_done(j.db.get(), j.file, *use, "ending the session");
    j.commit_now(false);
  });
  j.ended = true;
}

// ---- The reader ----------------------------------------------------------------------------

struct JournalReader::Impl {
  std::filesystem::path file;
  Database db;
  JournalSession session;
  std::vector<std::size_t> dof_counts;
  Statement begin, commit;
  Statement tick_row, contributions, contribution_waypoints, controls, events, trajectory;
  std::unique_ptr<ListReaders> lists;

  ~Impl() {
    lists.reset();
    begin.reset(), commit.reset(), tick_row.reset(), contributions.reset();
    contribution_waypoints.reset(), controls.reset(), events.reset(), trajectory.reset();
    db.reset();
  }

  // Several queries that must see one committed state (the writer may commit between them).
  class Snapshot {
   public:
    explicit Snapshot(Impl& r) : r_(r) {
      const Use use(r_.begin);
      step_done(r_.db.get(), r_.file, *use, "starting a read");
    }
    ~Snapshot() {
      const Use use(r_.commit);
      sqlite3_step(*use);
    }
    Snapshot(const Snapshot&) = delete;
    Snapshot& operator=(const Snapshot&) = delete;

   private:
    Impl& r_;
  };

  Configuration configuration(sqlite3_stmt* st, int column) const {
    const std::vector<double> flat = column_doubles(st, column, file);
    std::size_t total = 0;
    for (auto n : dof_counts) total += n;
    if (flat.size() != total)
      throw Corrupt(file, "a configuration of " + std::to_string(flat.size()) + " values, not " +
                              std::to_string(total));
    Configuration q(dof_counts.size());
    std::size_t k = 0;
    for (std::size_t a = 0; a < q.size(); ++a) {
      q[a].assign(flat.begin() + static_cast<std::ptrdiff_t>(k),
                  flat.begin() + static_cast<std::ptrdiff_t>(k + dof_counts[a]));
      k += dof_counts[a];
    }
    return q;
  }

  std::vector<std::pair<std::string, double>> named(sqlite3_stmt* st, int names, int values) const {
    const auto n = parse_json_strings(column_text(st, names), file);
    const auto v = column_doubles(st, values, file);
    if (n.size() != v.size()) throw Corrupt(file, "names and values of different counts");
    std::vector<std::pair<std::string, double>> out;
    out.reserve(n.size());
    for (std::size_t k = 0; k < n.size(); ++k) out.emplace_back(n[k], v[k]);
    return out;
  }
};

namespace {
// The ticks from..to (inclusive) as a range query's ?1 and ?2.
void bind_range(sqlite3_stmt* st, std::uint64_t from, std::uint64_t to) {
  bind(st, 1, static_cast<std::int64_t>(std::min(from, kMaxTick)));
  bind(st, 2, static_cast<std::int64_t>(std::min(to, kMaxTick)));
}
}  // namespace

JournalReader::JournalReader(const std::filesystem::path& file,
                             std::optional<std::string_view> expected_session)
    : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.file = file;
  r.db = open_journal(file, false);
  sqlite3* db = r.db.get();
  r.session = read_session(db, file);
  if (expected_session && r.session.session_id != *expected_session)
    throw JournalError("journal " + quoted(file) + " is of session " + r.session.session_id +
                       " (scenario " + r.session.scenario_name + "), not of session " +
                       std::string(*expected_session));
  for (const auto& a : r.session.actors) r.dof_counts.push_back(a.dofs.size());
  r.begin = prepare(db, file, "BEGIN");
  r.commit = prepare(db, file, "COMMIT");
  r.tick_row = prepare(db, file,
                       "SELECT q, delta_pos, delta_or, moves, resets, running, contributors, "
                       "settings_tick, waypoints_tick, best, best_tick, unchanged_since, "
                       "path_collision_ticks, first_path_collision, aspect_held_ticks, "
                       "waypoints_reached, controls_applied, controls_refused, cone_radius, "
                       "help_requests, committed_unix_ns FROM tick WHERE tick = ?1");
  r.contributions = prepare(db, file,
                            "SELECT id, tick, agent, actor, origin, delta_dofs, delta_values, "
                            "diagnostic_names, diagnostic_values, weight FROM contribution "
                            "WHERE tick BETWEEN ?1 AND ?2 ORDER BY tick, id");
  r.contribution_waypoints = prepare(db, file,
                                     "SELECT actor, x, y, z, tolerance, label, armed, roll, "
                                     "pitch, yaw, orientation_tolerance FROM "
                                     "contribution_waypoint WHERE contribution = ?1 "
                                     "ORDER BY position");
  r.controls = prepare(db, file,
                       "SELECT tick, issuer, command_id, command, agent, rate, delta_pos, "
                       "delta_or, actor, target, dofs, \"values\", tolerance, \"index\", "
                       "applied, answer, orientation, orientation_tolerance FROM control "
                       "WHERE tick BETWEEN ?1 AND ?2 ORDER BY tick, id");
  r.events = prepare(db, file,
                     "SELECT tick, kind, agent, text, value, issuer, command_id FROM event "
                     "WHERE tick BETWEEN ?1 AND ?2 ORDER BY tick, id");
  r.trajectory = prepare(db, file, "SELECT tick, q, contributors FROM tick ORDER BY tick");
  r.lists = std::make_unique<ListReaders>(db, file);
}

JournalReader::JournalReader(JournalReader&&) noexcept = default;
JournalReader& JournalReader::operator=(JournalReader&&) noexcept = default;
JournalReader::~JournalReader() = default;

const JournalSession& JournalReader::session() const {
  return impl_->session;
}

std::optional<JournalEnd> JournalReader::end() const {
  return read_end(impl_->db.get(), impl_->file);
}

std::optional<std::uint64_t> JournalReader::first_tick() const {
  const Statement st = prepare(impl_->db.get(), impl_->file, "SELECT min(tick) FROM tick");
  step_row(impl_->db.get(), impl_->file, st.get(), "reading the first tick");
  return column_optional_u64(st.get(), 0);
}

std::optional<std::uint64_t> JournalReader::last_tick() const {
  return read_last_tick(impl_->db.get(), impl_->file);
}

std::uint64_t JournalReader::tick_count() const {
  const Statement st = prepare(impl_->db.get(), impl_->file, "SELECT count(*) FROM tick");
  step_row(impl_->db.get(), impl_->file, st.get(), "counting the ticks");
  return column_u64(st.get(), 0);
}

std::optional<JournalTick> JournalReader::state_at(std::uint64_t tick) const {
  Impl& r = *impl_;
  sqlite3* db = r.db.get();
  if (tick > kMaxTick) return std::nullopt;
  const Impl::Snapshot snapshot(r);
  JournalTick t;
  std::uint64_t settings_tick = 0, waypoints_tick = 0;
  {
    const Use use(r.tick_row);
    sqlite3_stmt* s = *use;
    bind_u64(s, 1, tick);
    if (!step_row(db, r.file, s, "reading tick " + std::to_string(tick))) return std::nullopt;
    t.tick = tick;
    t.q = r.configuration(s, 0);
    t.delta_pos = sqlite3_column_double(s, 1);
    t.delta_or = sqlite3_column_double(s, 2);
    t.moves = column_u64(s, 3);
    t.resets = column_u64(s, 4);
    t.running = sqlite3_column_int(s, 5) != 0;
    t.contributors = parse_json_strings(column_text(s, 6), r.file);
    settings_tick = column_u64(s, 7);
    waypoints_tick = column_u64(s, 8);
    t.loop.best = column_optional_double(s, 9);
    t.loop.best_tick = column_u64(s, 10);
    t.loop.unchanged_since = column_u64(s, 11);
    t.loop.path_collision_ticks = column_u64(s, 12);
    t.loop.first_path_collision = column_optional_u64(s, 13);
    t.loop.aspect_held_ticks = column_u64(s, 14);
    t.loop.waypoints_reached = column_u64(s, 15);
    t.loop.controls_applied = column_u64(s, 16);
    t.loop.controls_refused = column_u64(s, 17);
    t.loop.cone_radius = column_optional_double(s, 18);
    t.loop.help_requests = column_u64(s, 19);
    t.committed = from_unix_ns(sqlite3_column_int64(s, 20));
  }
  t.agents = r.lists->read_settings(db, r.file, r.session, settings_tick);
  t.waypoints = r.lists->read_waypoints(db, r.file, waypoints_tick);
  return t;
}

std::vector<Contribution> JournalReader::contributions(std::uint64_t from, std::uint64_t to) const {
  Impl& r = *impl_;
  sqlite3* db = r.db.get();
  const Impl::Snapshot snapshot(r);
  std::vector<Contribution> out;
  std::vector<std::int64_t> ids;
  {
    const Use use(r.contributions);
    bind_range(*use, from, to);
    while (step_row(db, r.file, *use, "reading contributions")) {
      sqlite3_stmt* s = *use;
      Contribution c;
      ids.push_back(sqlite3_column_int64(s, 0));
      c.session_id = r.session.session_id;
      c.tick = column_u64(s, 1);
      c.agent_id = column_text(s, 2);
      c.actor = column_text(s, 3);
      c.origin = column_text(s, 4);
      c.deltas = r.named(s, 5, 6);
      c.diagnostics = r.named(s, 7, 8);
      c.weight = sqlite3_column_double(s, 9);
      out.push_back(std::move(c));
    }
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    const Use use(r.contribution_waypoints);
    bind(*use, 1, ids[k]);
    while (step_row(db, r.file, *use, "reading a contribution's waypoints"))
      out[k].waypoints.push_back(waypoint_row(*use, r.file));
  }
  return out;
}

std::vector<JournalControl> JournalReader::controls(std::uint64_t from, std::uint64_t to) const {
  Impl& r = *impl_;
  std::vector<JournalControl> out;
  const Use use(r.controls);
  bind_range(*use, from, to);
  while (step_row(r.db.get(), r.file, *use, "reading controls")) {
    sqlite3_stmt* s = *use;
    JournalControl jc;
    ControlData& c = jc.control;
    jc.tick = column_u64(s, 0);
    c.issuer = column_text(s, 1);
    c.command_id = column_u64(s, 2);
    c.command = enum_named(column_text(s, 3), ControlCommand::Invalid, r.file, "control command");
    c.agent_id = column_text(s, 4);
    c.rate = static_cast<std::uint32_t>(sqlite3_column_int64(s, 5));
    c.delta_pos = column_double(s, 6);
    c.delta_or = column_double(s, 7);
    c.actor = column_text(s, 8);
    c.target = column_text(s, 9);
    c.dofs = parse_json_strings(column_text(s, 10), r.file);
    c.values = column_doubles(s, 11, r.file);
    c.tolerance = column_double(s, 12);
    c.index = static_cast<std::int32_t>(sqlite3_column_int64(s, 13));
    jc.applied = sqlite3_column_int(s, 14) != 0;
    jc.answer = column_text(s, 15);
    const auto orientation = column_doubles(s, 16, r.file);
    if (orientation.size() == 3)
      c.orientation = std::array<double, 3>{orientation[0], orientation[1], orientation[2]};
    else if (!orientation.empty())
      throw Corrupt(r.file,
                    "a control's orientation of " + std::to_string(orientation.size()) + " values");
    c.orientation_tolerance = column_double(s, 17);
    out.push_back(std::move(jc));
  }
  return out;
}

std::vector<EventData> JournalReader::events(std::uint64_t from, std::uint64_t to) const {
  Impl& r = *impl_;
  std::vector<EventData> out;
  const Use use(r.events);
  bind_range(*use, from, to);
  while (step_row(r.db.get(), r.file, *use, "reading events")) {
    sqlite3_stmt* s = *use;
    EventData e;
    e.session_id = r.session.session_id;
    e.tick = column_u64(s, 0);
    e.kind = enum_named(column_text(s, 1), EventKind::GuideAnswered, r.file, "event kind");
    e.agent_id = column_text(s, 2);
    e.text = column_text(s, 3);
    e.value = column_double(s, 4);
    e.issuer = column_text(s, 5);
    e.command_id = column_u64(s, 6);
    out.push_back(std::move(e));
  }
  return out;
}

void JournalReader::export_trajectory(std::ostream& out) const {
  Impl& r = *impl_;
  std::vector<std::string> columns;
  for (const auto& actor : r.session.actors)
    for (const auto& dof : actor.dofs) columns.push_back(actor.name + '.' + dof);
  out << trajectory_header(columns);
  std::string row;
  const Use use(r.trajectory);
  while (step_row(r.db.get(), r.file, *use, "reading the trajectory")) {
    sqlite3_stmt* s = *use;
    row.clear();
    const auto ids = parse_json_strings(column_text(s, 2), r.file);
    append_trajectory_row(row, column_u64(s, 0), r.configuration(s, 1),
                          std::vector<std::string_view>(ids.begin(), ids.end()));
    out << row;
  }
}

}  // namespace dmu
