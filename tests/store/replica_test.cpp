// Three `quell serve --store postgresql://` replicas on one real PostgreSQL cluster, sharing its
// job queue (server/README.md, "Replicas"): every job done exactly once although a replica is
// SIGKILLed mid-run, results bit for bit a single file-store process's, cancel and reads through
// any replica, and a database that goes away loses nothing. "Exactly once" is read from the
// database itself: jobs.finishes counts the results written under a lease, jobs.claims the runs.
#include <libpq-fe.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <memory>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"
#include "store_backends.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

constexpr int kReplicas = 3;
// Jobs of the first test and the (samples, control points) of its job (inf_norm_job): the
// sanitizer build (debug-asan, unoptimised) solves tens of times slower.
#ifdef NDEBUG
constexpr int kJobs = 300;
constexpr int kSamples = 1500;
constexpr int kControlPoints = 150;
#else
constexpr int kJobs = 60;
constexpr int kSamples = 400;
constexpr int kControlPoints = 40;
#endif
constexpr const char* kLeaseSeconds = "3";  // renewed every second

// The first column of the first row of `sql`'s answer ("" when there is none).
std::string scalar(const std::string& uri, const std::string& sql) {
  const std::unique_ptr<PGconn, decltype(&PQfinish)> conn(PQconnectdb(uri.c_str()), PQfinish);
  if (PQstatus(conn.get()) != CONNECTION_OK) {
    throw std::runtime_error(std::string("cannot connect: ") + PQerrorMessage(conn.get()));
  }
  const std::unique_ptr<PGresult, decltype(&PQclear)> result(PQexec(conn.get(), sql.c_str()),
                                                             PQclear);
  if (PQresultStatus(result.get()) != PGRES_TUPLES_OK) {
    throw std::runtime_error(sql + ": " + PQerrorMessage(conn.get()));
  }
  return PQntuples(result.get()) > 0 ? PQgetvalue(result.get(), 0, 0) : "";
}

long count(const std::string& uri, const std::string& sql) {
  return std::stol(scalar(uri, sql));
}

// A result without what differs between two runs of one job: its id (also the id of the
// series it starts) and the solve's duration.
std::string comparable(const std::string& result) {
  json parsed = json::parse(result);
  parsed.erase("job_id");
  parsed.erase("series_id");
  parsed["solver"].erase("solve_ms");
  return parsed.dump();
}

// Waits up to `timeout` for `done`; returns whether it came.
template <typename Condition>
bool eventually(Condition done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return done();
}

// The tiny job with the max-error (inf-norm) objective over `samples` samples and a spline of
// `control_points`: its solve takes ~0.16 s at (1500, 150) and ~4 s at (4000, 400) here.
json inf_norm_job(int samples, int control_points) {
  json job = tiny_job();
  json desired = json::array();
  for (int i = 0; i < samples; ++i) {
    desired.push_back(0.01 * (1 - std::cos(2 * M_PI * i / samples)));
  }
  job["axes"][0]["desired"] = desired;
  job["spline"]["control_points"] = control_points;
  job["objective"] = {{"norm", "inf"}};
  return job;
}

json long_job() {
  return inf_norm_job(4000, 400);
}

// "r0", "r1", ...: the replicas' --replica-id.
std::string replica_name(std::size_t r) {
  std::string name = std::to_string(r);
  name.insert(name.begin(), 'r');
  return name;
}

class ReplicaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = backend_.why_unavailable(); !why.empty()) GTEST_SKIP() << why;
    for (int r = 0; r < kReplicas; ++r) {
      replicas_.push_back(std::make_unique<ServerProcess>(
          dir_.path() / replica_name(r),
          std::vector<std::string>{"--store", backend_.uri(), "--replica-id", replica_name(r),
                                   "--lease-s", kLeaseSeconds, "--queue-capacity", "1000",
                                   "--no-fsync"}));
      ASSERT_TRUE(replicas_.back()->started()) << replicas_.back()->banner();
    }
  }
  long sql_count(const std::string& sql) const { return count(backend_.uri(), sql); }
  ServerProcess& replica(std::size_t i) { return *replicas_[i % replicas_.size()]; }

  PostgresBackend backend_;
  TempDir dir_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
};

TEST_F(ReplicaTest, EveryJobRunsExactlyOnceThoughAReplicaIsKilledMidRun) {
  // Small enough for 300 in well under a minute, long enough that all are queued before most
  // have run (the seed job runs faster than it is posted).
  const std::string job = inf_norm_job(kSamples, kControlPoints).dump();
  // The reference: the same job in one process with its file store.
  std::string reference;
  {
    ServerProcess single(dir_.path() / "single");
    ASSERT_TRUE(single.started());
    const auto posted = single.post("/api/v1/jobs", job);
    ASSERT_EQ(posted.status, 202) << posted.body;
    const std::string id = json::parse(posted.body)["id"];
    ASSERT_EQ(single.wait_for_job(id)["status"], "succeeded");
    reference = single.get("/api/v1/jobs/" + id + "/result").body;
  }
  std::vector<std::string> ids;
  for (int i = 0; i < kJobs; ++i) {  // round robin
    const auto posted = replica(i).post("/api/v1/jobs", job);
    ASSERT_EQ(posted.status, 202) << posted.body;
    ids.push_back(json::parse(posted.body)["id"]);
  }
  // r1 dies while it holds a job's lease: that job must run again elsewhere, once.
  const std::string running_on_r1 =
      "SELECT id FROM jobs WHERE state = 'running' AND lease_owner = 'r1'";
  ASSERT_TRUE(eventually(
      [&] {
        return sql_count("SELECT count(*) FROM jobs WHERE finishes > 0") >= 30 &&
               !scalar(backend_.uri(), running_on_r1).empty();
      },
      60s))
      << scalar(backend_.uri(),
                "SELECT string_agg(state || ' ' || coalesce(lease_owner, '-') || ' ' || n, ', ') "
                "FROM (SELECT state, lease_owner, count(*)::text AS n FROM jobs "
                "GROUP BY state, lease_owner) s");
  EXPECT_EQ(replicas_[1]->stop(SIGKILL), 128 + SIGKILL);
  const std::string orphan = scalar(backend_.uri(), running_on_r1);
  ASSERT_FALSE(orphan.empty()) << "r1 was killed between two jobs";
  ASSERT_TRUE(eventually(
      [&] { return sql_count("SELECT count(*) FROM jobs WHERE state = 'succeeded'") == kJobs; },
      110s))
      << sql_count("SELECT count(*) FROM jobs WHERE state = 'succeeded'") << " of " << kJobs;
  // Exactly one result per job, and the orphan ran twice (once on the dead replica).
  EXPECT_EQ(sql_count("SELECT count(*) FROM jobs WHERE finishes <> 1"), 0);
  EXPECT_EQ(sql_count("SELECT count(*) FROM results WHERE kind = 'full'"), kJobs);
  EXPECT_EQ(sql_count("SELECT claims FROM jobs WHERE id = '" + orphan + "'"), 2);
  EXPECT_THAT(replicas_[0]->log() + replicas_[2]->log(), HasSubstr("leases_expired"));
  // Every result, read through the survivors, is the single process's bit for bit.
  const std::string expected = comparable(reference);
  int equal = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto got = replica(i % 2 == 0 ? 0 : 2).get("/api/v1/jobs/" + ids[i] + "/result");
    ASSERT_EQ(got.status, 200) << ids[i];
    const std::string mine = comparable(got.body);
    equal += mine == expected;
    if (mine != expected && equal + 1 == static_cast<int>(i + 1)) {  // the first one that differs
      const auto at = std::mismatch(mine.begin(), mine.end(), expected.begin(), expected.end());
      ADD_FAILURE() << ids[i] << " differs at: " << std::string(at.first, mine.end()).substr(0, 200)
                    << " / expected " << std::string(at.second, expected.end()).substr(0, 200);
    }
  }
  EXPECT_EQ(equal, kJobs);
}

TEST_F(ReplicaTest, CancelThroughAReplicaThatDoesNotRunTheJob) {
  const auto posted = replica(0).post("/api/v1/jobs", long_job().dump());
  ASSERT_EQ(posted.status, 202) << posted.body;
  const std::string id = json::parse(posted.body)["id"];
  const std::string owner_sql =
      "SELECT lease_owner FROM jobs WHERE state = 'running' AND id = '" + id + "'";
  ASSERT_TRUE(eventually([&] { return !scalar(backend_.uri(), owner_sql).empty(); }, 20s));
  const std::string runner = scalar(backend_.uri(), owner_sql);
  const std::size_t runs = static_cast<std::size_t>(runner.back() - '0');
  ServerProcess& other = replica(runs + 1);
  const auto cancelling = other.del("/api/v1/jobs/" + id);
  EXPECT_EQ(cancelling.status, 202) << cancelling.body;
  EXPECT_EQ(json::parse(cancelling.body)["cancel_requested"], true);
  // The runner reads the request at its next renewal and stops the solve.
  const json view = replica(runs + 2).wait_for_job(id, 30s);
  EXPECT_EQ(view["status"], "cancelled") << view.dump();
  EXPECT_EQ(scalar(backend_.uri(), "SELECT state FROM jobs WHERE id = '" + id + "'"), "cancelled");
  EXPECT_EQ(sql_count("SELECT finishes FROM jobs WHERE id = '" + id + "'"), 1);
  // A queued job is cancelled at once by whichever replica is asked.
  const auto queued = replica(0).post("/api/v1/jobs", long_job().dump());
  const auto second = replica(1).post("/api/v1/jobs", long_job().dump());
  const auto third = replica(2).post("/api/v1/jobs", long_job().dump());
  const auto fourth = replica(0).post("/api/v1/jobs", long_job().dump());
  ASSERT_EQ(fourth.status, 202);
  const std::string last = json::parse(fourth.body)["id"];  // behind three running ones
  const auto cancelled = replica(1).del("/api/v1/jobs/" + last);
  if (cancelled.status == 200) {
    EXPECT_EQ(json::parse(cancelled.body)["status"], "cancelled");
  }
  EXPECT_EQ(replica(2).wait_for_job(last, 30s)["status"], "cancelled");
  for (const auto* response : {&queued, &second, &third}) {
    replica(1).del("/api/v1/jobs/" + json::parse(response->body)["id"].get<std::string>());
  }
}

TEST_F(ReplicaTest, AnyReplicaServesAJobSubmittedOnAnother) {
  for (std::size_t r = 0; r < replicas_.size(); ++r) {
    const json health = json::parse(replica(r).get("/api/v1/health").body);
    EXPECT_EQ(health["replica"], replica_name(r));
    EXPECT_EQ(health["store"]["backend"], "postgresql");
    EXPECT_EQ(health["store"]["reachable"], true);
  }
  const auto posted = replica(0).post("/api/v1/jobs", tiny_job().dump());
  ASSERT_EQ(posted.status, 202) << posted.body;
  const std::string id = json::parse(posted.body)["id"];
  EXPECT_EQ(replica(1).wait_for_job(id)["status"], "succeeded");
  const auto on_a = replica(0).get("/api/v1/jobs/" + id + "/result");
  const auto on_b = replica(1).get("/api/v1/jobs/" + id + "/result");
  ASSERT_EQ(on_b.status, 200) << on_b.body;
  EXPECT_EQ(on_b.body, on_a.body);
  EXPECT_EQ(replica(2).get("/api/v1/jobs/" + id + "/plot/error?max_points=100").status, 200);
  const json listed = json::parse(replica(2).get("/api/v1/jobs").body);
  ASSERT_EQ(listed["jobs"].size(), 1u);
  EXPECT_EQ(listed["jobs"][0]["id"], id);
  EXPECT_EQ(listed["jobs"][0]["status"], "succeeded");
  // Deleted through one replica: gone for the others.
  EXPECT_EQ(replica(2).del("/api/v1/jobs/" + id).status, 204);
  EXPECT_EQ(replica(1).get("/api/v1/jobs/" + id).status, 404);
  EXPECT_EQ(json::parse(replica(0).get("/api/v1/jobs").body)["jobs"].size(), 0u);
}

TEST_F(ReplicaTest, DatabaseDownIs503AndNothingIsLostOnceItReturns) {
  constexpr int kSubmitted = 30;
  const std::string job = read_text(kSharedTestData / "seed_butterfly_job_small.json");
  for (int i = 0; i < kSubmitted; ++i) ASSERT_EQ(replica(i).post("/api/v1/jobs", job).status, 202);
  shared_cluster().stop();
  for (std::size_t r = 0; r < replicas_.size(); ++r) {
    const auto refused = replica(r).post("/api/v1/jobs", job);
    EXPECT_EQ(refused.status, 503) << refused.body;
    EXPECT_TRUE(refused.header("retry-after").has_value());
    EXPECT_TRUE(eventually(
        [&] {
          return json::parse(replica(r).get("/api/v1/health").body)["store"]["reachable"] == false;
        },
        10s));
  }
  std::this_thread::sleep_for(4s);  // past the leases of the jobs that were running
  shared_cluster().start();
  ASSERT_TRUE(eventually(
      [&] {
        return sql_count("SELECT count(*) FROM jobs WHERE state = 'succeeded'") == kSubmitted;
      },
      60s));
  EXPECT_EQ(sql_count("SELECT count(*) FROM jobs WHERE finishes <> 1"), 0);
  EXPECT_EQ(sql_count("SELECT count(*) FROM results WHERE kind = 'full'"), kSubmitted);
  EXPECT_TRUE(eventually(
      [&] {
        return json::parse(replica(0).get("/api/v1/health").body)["store"]["reachable"] == true;
      },
      10s));
}

}  // namespace
}  // namespace quell::testing
