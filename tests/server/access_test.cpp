// Tenants, tokens and scopes (access.hpp), and what each tenant sees through Service::handle,
// without sockets. The HTTP side (refusal before the body) is in tests/integration.
#include <fstream>
#include <string>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "quell/service/access.hpp"
#include "quell/service/log.hpp"
#include "quell/service/service.hpp"

namespace quell::service {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

TEST(Access, Sha256MatchesThePublishedVectors) {
  // FIPS 180-2, appendix B.1 and B.2.
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Access, TokensFileErrorsNameTheEntry) {
  const auto problem = [](const std::string& text) -> std::string {
    try {
      tenants_from_json(json::parse(text));
    } catch (const std::invalid_argument& error) {
      return error.what();
    }
    return "accepted";
  };
  const std::string good = R"({"name": "cam", "token": "0123456789abcdef", "scopes": ["read"]})";
  EXPECT_EQ(problem("[]"), "tenants: expected {\"tenants\": [...]}");
  EXPECT_EQ(problem(R"({"tenants": []})"), "tenants: no tenant given");
  EXPECT_THAT(problem(R"({"tenants": [)" + good +
                      R"(, {"name": "b", "token": "fedcba9876543210", "scopes": ["write"]}]})"),
              HasSubstr("tenants[1].scopes[0]: unknown scope \"write\""));
  EXPECT_THAT(problem(R"({"tenants": [{"name": "a b", "token": "0123456789abcdef",
                                      "scopes": ["read"]}]})"),
              HasSubstr("tenants[0].name"));
  EXPECT_THAT(problem(R"({"tenants": [{"name": "a", "token": "short", "scopes": ["read"]}]})"),
              HasSubstr("tenants[0].token: expected a string of at least 16"));
  EXPECT_THAT(problem(R"({"tenants": [{"name": "a", "token_sha256": "ABC", "scopes": ["read"]}]})"),
              HasSubstr("tenants[0].token_sha256: expected 64 lower-case hex digits"));
  EXPECT_THAT(problem(R"({"tenants": [{"name": "a", "scopes": ["read"]}]})"),
              HasSubstr("tenants[0]: give exactly one of token and token_sha256"));
  EXPECT_THAT(problem(R"({"tenants": [{"name": "a", "token": "0123456789abcdef"}]})"),
              HasSubstr("tenants[0].scopes: expected a non-empty array"));
  EXPECT_THAT(problem(R"({"tenants": [)" + good + "," + good + "]}"),
              HasSubstr("tenants[1].name: 'cam' is given twice"));
  EXPECT_THAT(problem(R"({"tenants": [{"name": "a", "token": "0123456789abcdef", "scopes":
                                      ["read"], "scope": []}]})"),
              HasSubstr("tenants[0].scope: unknown member"));
  const auto tenants = tenants_from_json(json::parse(R"({"tenants": [)" + good + "]}"));
  ASSERT_EQ(tenants.size(), 1u);
  EXPECT_EQ(tenants[0].token_sha256, sha256_hex("0123456789abcdef"));
  EXPECT_TRUE(tenants[0].has(Scope::kRead));
  EXPECT_FALSE(tenants[0].has(Scope::kSubmit));
}

TEST(Access, ScopesOfRoutes) {
  EXPECT_EQ(required_scope("GET", "/api/v1/health"), std::nullopt);
  EXPECT_EQ(required_scope("GET", "/health"), std::nullopt);
  EXPECT_EQ(required_scope("GET", "/"), std::nullopt);
  EXPECT_EQ(required_scope("GET", "/js/app.js"), std::nullopt);
  EXPECT_EQ(required_scope("GET", "/metrics"), Scope::kRead);
  EXPECT_EQ(required_scope("GET", "/api/v1/metrics"), Scope::kRead);
  EXPECT_EQ(required_scope("HEAD", "/api/v1/jobs"), Scope::kRead);
  EXPECT_EQ(required_scope("GET", "/api/v1/jobs/x/result"), Scope::kRead);
  EXPECT_EQ(required_scope("POST", "/api/v1/jobs"), Scope::kSubmit);
  EXPECT_EQ(required_scope("DELETE", "/api/v1/jobs/x"), Scope::kSubmit);
  EXPECT_EQ(required_scope("GET", "/api/v2/anything"), Scope::kRead);
  EXPECT_EQ(required_scope("GET", "/bad%2"), Scope::kRead);  // malformed: not a file
}

class Tenants : public ::testing::Test {
 protected:
  void SetUp() override {
    set_logging_enabled(false);
    // One folder per test and process: ctest -j runs this fixture's tests at the same time.
    dir_ = fs::path(::testing::TempDir()) /
           ("quell_access_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  ServiceConfig config(bool with_tenants) const {
    ServiceConfig c;
    c.data_dir = dir_;
    c.workers = 0;  // jobs stay queued: enough for ownership
    if (with_tenants) {
      c.tenants = tenants_from_json(json::parse(R"({"tenants": [
        {"name": "cam", "token": "cam-token-0123456789", "scopes": ["read", "submit"]},
        {"name": "mill", "token": "mill-token-0123456789", "scopes": ["read", "submit"]},
        {"name": "viewer", "token": "viewer-token-0123456789", "scopes": ["read"]},
        {"name": "ops", "token": "ops-token-0123456789", "scopes": ["admin"]}]})"));
    }
    return c;
  }

  static HttpResponse call(Service& service, std::string method, std::string target,
                           const std::string& tenant, std::string body = {}) {
    HttpRequest request{.method = std::move(method), .target = std::move(target)};
    if (!tenant.empty()) {
      request.headers.emplace_back("authorization", "Bearer " + tenant + "-token-0123456789");
    }
    request.headers.emplace_back("content-type", "application/json");
    request.body = std::move(body);
    return service.handle(request);
  }

  static std::string tiny_job() {
    std::ifstream file(fs::path(QUELL_SERVER_TEST_DATA_DIR) / "tiny_valid_job.json");
    return std::string(std::istreambuf_iterator<char>(file), {});
  }
  static std::string plant() { return json::parse(tiny_job())["axes"][0]["plant"].dump(); }

  static std::vector<std::string> ids(const HttpResponse& list, const char* key) {
    std::vector<std::string> out;
    EXPECT_EQ(list.status, 200) << list.body;
    const json parsed = json::parse(list.body);
    for (const json& item : parsed[key]) out.push_back(item["id"]);
    return out;
  }

  fs::path dir_;
};

TEST_F(Tenants, EachSeesAndCancelsOnlyItsOwn) {
  Service service(config(true));
  service.start();
  EXPECT_EQ(call(service, "GET", "/api/v1/jobs", "").status, 401);
  EXPECT_EQ(call(service, "GET", "/metrics", "").status, 401);
  EXPECT_EQ(call(service, "GET", "/api/v1/health", "").status, 200);
  EXPECT_EQ(json::parse(call(service, "GET", "/api/v1/whoami", "cam").body),
            json({{"access", "tokens"}, {"tenant", "cam"}, {"admin", false}}));
  const HttpResponse forbidden = call(service, "POST", "/api/v1/plants", "viewer", plant());
  EXPECT_EQ(forbidden.status, 403);
  EXPECT_THAT(forbidden.body, HasSubstr("tenant 'viewer' lacks the submit scope"));

  const HttpResponse job = call(service, "POST", "/api/v1/jobs", "cam", tiny_job());
  ASSERT_EQ(job.status, 202) << job.body;
  const std::string job_id = json::parse(job.body)["id"];
  EXPECT_EQ(json::parse(job.body)["owner"], "cam");
  const HttpResponse posted = call(service, "POST", "/api/v1/plants", "cam", plant());
  ASSERT_EQ(posted.status, 201) << posted.body;
  const std::string plant_id = json::parse(posted.body)["id"];

  using ::testing::ElementsAre;
  using ::testing::IsEmpty;
  EXPECT_THAT(ids(call(service, "GET", "/api/v1/jobs", "cam"), "jobs"), ElementsAre(job_id));
  EXPECT_THAT(ids(call(service, "GET", "/api/v1/jobs", "mill"), "jobs"), IsEmpty());
  EXPECT_THAT(ids(call(service, "GET", "/api/v1/jobs", "ops"), "jobs"), ElementsAre(job_id));
  EXPECT_THAT(ids(call(service, "GET", "/api/v1/plants", "mill"), "plants"), IsEmpty());
  EXPECT_THAT(ids(call(service, "GET", "/api/v1/plants", "viewer"), "plants"), IsEmpty());
  EXPECT_THAT(ids(call(service, "GET", "/api/v1/plants", "ops"), "plants"), ElementsAre(plant_id));
  EXPECT_EQ(call(service, "GET", "/api/v1/jobs/" + job_id, "mill").status, 404);
  EXPECT_EQ(call(service, "GET", "/api/v1/jobs/" + job_id + "/result", "mill").status, 404);
  EXPECT_EQ(call(service, "GET", "/api/v1/plants/" + plant_id, "mill").status, 404);
  EXPECT_EQ(call(service, "DELETE", "/api/v1/plants/" + plant_id, "mill").status, 404);
  EXPECT_EQ(call(service, "DELETE", "/api/v1/jobs/" + job_id, "mill").status, 404);
  EXPECT_EQ(call(service, "GET", "/api/v1/jobs/" + job_id, "cam").status, 200);
  // Another tenant's plant cannot be used by id either.
  json by_id = json::parse(tiny_job());
  by_id["axes"][0].erase("plant");
  by_id["axes"][0]["plant_id"] = plant_id;
  EXPECT_EQ(call(service, "POST", "/api/v1/jobs", "mill", by_id.dump()).status, 400);
  EXPECT_EQ(call(service, "POST", "/api/v1/jobs", "cam", by_id.dump()).status, 202);
  // Cancelled by its owner (200: it was queued, cancelled now), and admin may cancel anyone's.
  EXPECT_EQ(call(service, "DELETE", "/api/v1/jobs/" + job_id, "cam").status, 200);
  EXPECT_EQ(call(service, "DELETE", "/api/v1/plants/" + plant_id, "ops").status, 204);
}

TEST_F(Tenants, OwnersSurviveARestartAndOlderJobsAreAdminsOnly) {
  std::string old_job;
  {
    Service open(config(false));  // before tenants: no owner stored
    open.start();
    const HttpResponse job = call(open, "POST", "/api/v1/jobs", "", tiny_job());
    ASSERT_EQ(job.status, 202) << job.body;
    old_job = json::parse(job.body)["id"];
  }
  std::string cam_job;
  {
    Service service(config(true));
    service.start();
    EXPECT_EQ(call(service, "GET", "/api/v1/jobs/" + old_job, "cam").status, 404);
    const HttpResponse job = call(service, "POST", "/api/v1/jobs", "cam", tiny_job());
    ASSERT_EQ(job.status, 202) << job.body;
    cam_job = json::parse(job.body)["id"];
  }
  Service again(config(true));
  again.start();
  using ::testing::ElementsAre;
  using ::testing::UnorderedElementsAre;
  EXPECT_THAT(ids(call(again, "GET", "/api/v1/jobs", "cam"), "jobs"), ElementsAre(cam_job));
  EXPECT_EQ(call(again, "GET", "/api/v1/jobs/" + old_job, "cam").status, 404);
  EXPECT_EQ(call(again, "GET", "/api/v1/jobs/" + cam_job, "mill").status, 404);
  EXPECT_THAT(ids(call(again, "GET", "/api/v1/jobs", "ops"), "jobs"),
              UnorderedElementsAre(cam_job, old_job));
}

}  // namespace
}  // namespace quell::service
