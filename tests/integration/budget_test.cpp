// A memory budget per job (issue 18): estimated from the expanded job before it is queued and
// refused with 413 and the field that drives it. The probe's full look-ahead jobs (10,000 and
// 20,000 control points) took 1.7 and 6.3 GB, and two workers met the OOM killer.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

json with_samples(int samples) {
  json job = tiny_job();
  json& desired = job["axes"][0]["desired"];
  const double last = desired.back().get<double>();
  while (static_cast<int>(desired.size()) < samples) desired.push_back(last);
  return job;
}

TEST(JobBudget, RefusedBeforeQueueingWithTheFieldThatDrivesIt) {
  TempDir dir;
  ServerProcess server(dir.path() / "data", {"--max-job-bytes", "1048576"});  // 1 MiB
  ASSERT_TRUE(server.started());
  // The tiny job (201 samples, ~0.1 MB) fits.
  const auto fits = server.post("/api/v1/jobs", tiny_job().dump());
  EXPECT_EQ(fits.status, 202) << fits.body;
  // ~300 B per sample: 10,000 samples are ~3 MB.
  struct Case {
    std::string what;
    json job;
    std::string field;
  };
  std::vector<Case> cases;
  cases.push_back({"long desired", with_samples(10'000), "axes[0].desired"});
  json settled = tiny_job();
  settled["settle_s"] = 10.0;  // 10,000 samples of hold at 1 ms
  cases.push_back({"long hold", settled, "settle_s"});
  json dense = with_samples(300);
  // Dense H below the stage-form crossover (250): 3 x 8 x 249^2 B = 1.5 MB.
  dense["spline"] = {{"degree", 3}, {"control_points", 249}};
  cases.push_back({"many control points", dense, "spline.control_points"});
  for (const Case& c : cases) {
    const auto refused = server.post("/api/v1/jobs", c.job.dump());
    EXPECT_EQ(refused.status, 413) << c.what << ": " << refused.body;
    const json error = json::parse(refused.body)["error"];
    EXPECT_EQ(error["code"], "job_too_large") << c.what;
    EXPECT_EQ(error["field"], c.field) << c.what;
    EXPECT_THAT(error["message"].get<std::string>(), HasSubstr("at most 1 MB")) << c.what;
  }
  // Only the job that fits was stored.
  EXPECT_EQ(json::parse(server.get("/api/v1/jobs").body)["jobs"].size(), 1u);
}

}  // namespace
}  // namespace quell::testing
