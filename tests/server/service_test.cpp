// The service's pure parts without sockets: target parsing, decimation, static-file refusal,
// routing of errors through Service::handle.
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "quell/service/log.hpp"
#include "quell/service/plot.hpp"
#include "quell/service/service.hpp"
#include "quell/service/static_files.hpp"
#include "quell/service/target.hpp"

namespace quell::service {
namespace {

namespace fs = std::filesystem;

TEST(Target, DecodesSegmentsAndQuery) {
  const Target t = parse_target("/api/v1/jobs/a%20b/plot/x?max_points=10&q=a+b&flag");
  ASSERT_TRUE(t.valid);
  EXPECT_THAT(t.segments, ::testing::ElementsAre("api", "v1", "jobs", "a b", "plot", "x"));
  EXPECT_EQ(t.query.at("max_points"), "10");
  EXPECT_EQ(t.query.at("q"), "a b");
  EXPECT_EQ(t.query.at("flag"), "");
  EXPECT_FALSE(parse_target("/bad%2").valid);
  EXPECT_FALSE(parse_target("/nul%00").valid);
  EXPECT_FALSE(parse_target("http://host/x").valid);
  EXPECT_EQ(parse_target("/").segments, std::vector<std::string>{""});
}

TEST(Decimation, KeepsEveryBucketsExtremesInOrder) {
  PlotData plot;
  for (int i = 0; i < 1000; ++i) plot.x.push_back(i);
  PlotLine line{.name = "x"};
  for (int i = 0; i < 1000; ++i) line.values.push_back(i == 777 ? 50.0 : (i == 123 ? -9.0 : 0.0));
  plot.lines.push_back(line);
  decimate_min_max(plot, 10);
  ASSERT_EQ(plot.x.size(), 10u);
  ASSERT_EQ(plot.lines[0].values.size(), 10u);
  const auto& v = plot.lines[0].values;
  EXPECT_EQ(*std::max_element(v.begin(), v.end()), 50.0);
  EXPECT_EQ(*std::min_element(v.begin(), v.end()), -9.0);
  EXPECT_EQ(plot.x.front(), 0);
  EXPECT_EQ(plot.x.back(), 999);
  EXPECT_TRUE(plot.decimated);
}

TEST(StaticFiles, RefusesDotSegmentsAndUnknownRootShowsPlaceholder) {
  const fs::path root = fs::path(::testing::TempDir()) / "quell_static_test";
  fs::create_directories(root);
  std::ofstream(root / "index.html") << "hi";
  const StaticFiles files(root);
  EXPECT_EQ(files.serve({""}).body, "hi");
  EXPECT_EQ(files.serve({"..", "etc", "passwd"}).status, 404);
  EXPECT_EQ(files.serve({".", "index.html"}).status, 404);
  EXPECT_EQ(files.serve({"a\\..\\index.html"}).status, 404);
  EXPECT_EQ(files.serve({"", "etc", "passwd"}).status, 404);
  const StaticFiles none(root / "missing");
  EXPECT_THAT(none.serve({""}).body, ::testing::HasSubstr("not built"));
  EXPECT_EQ(StaticFiles::content_type_for("a.js"), "text/javascript; charset=utf-8");
  fs::remove_all(root);
}

TEST(ServiceRouting, ErrorsWithoutSockets) {
  set_logging_enabled(false);
  ServiceConfig config;
  config.data_dir = fs::path(::testing::TempDir()) / "quell_service_test";
  config.workers = 0;
  config.tenants = {admin_tenant("t")};
  Service service(config);
  service.start();
  auto handle = [&](std::string method, std::string target, HttpRequest::Headers headers = {}) {
    HttpRequest request{.method = std::move(method), .target = std::move(target)};
    request.headers = std::move(headers);
    request.body = "{}";
    return service.handle(request);
  };
  EXPECT_EQ(handle("GET", "/api/v1/health").status, 200);
  const HttpRequest::Headers auth{{"authorization", "Bearer t"}};
  EXPECT_EQ(handle("PATCH", "/api/v1/jobs").status, 401);  // reads need the token too
  EXPECT_EQ(handle("PATCH", "/api/v1/jobs", auth).status, 405);
  EXPECT_EQ(handle("POST", "/api/v1/jobs").status, 401);
  EXPECT_EQ(handle("POST", "/api/v1/jobs", {{"authorization", "Bearer t"}}).status, 415);
  EXPECT_EQ(handle("POST", "/api/v1/jobs",
                   {{"authorization", "Bearer t"}, {"content-type", "application/json"}})
                .status,
            400);
  EXPECT_EQ(handle("GET", "/api/v1/jobs/abc/plot/nope", auth).status, 404);
  EXPECT_EQ(handle("GET", "/api/v1/jobs/abc", auth).route, "/api/v1/jobs/{id}");
  EXPECT_EQ(handle("GET", "/api/v1/jobs/abc").route, "unauthorized");
  fs::remove_all(config.data_dir);
}

}  // namespace
}  // namespace quell::service
