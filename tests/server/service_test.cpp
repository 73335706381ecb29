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

// A two-axis C3 result: every axis series of length `samples`, optionally one coupled group.
nlohmann::json two_axis_result(std::size_t samples, bool coupled) {
  const std::vector<double> flat(samples, 1.0);
  nlohmann::json result = {{"sample_time_s", 0.01}, {"axes", nlohmann::json::array()}};
  for (const char* name : {"x", "y"})
    result["axes"].push_back({{"name", name},
                              {"desired", flat},
                              {"command", flat},
                              {"predicted_output", flat},
                              {"uncompensated_output", flat}});
  if (!coupled) return result;
  std::vector<double> y_from_x(samples, 0.0);
  std::vector<double> x_from_y(samples, 0.0);
  y_from_x[samples / 3] = 4.0;  // a peak that decimation must keep
  x_from_y[samples / 2] = -2.0;
  result["coupled"] = {{{"axes", {"x", "y"}},
                        {"cross_coupling",
                         {{{"output", "x"}, {"input", "y"}, {"series", x_from_y}},
                          {{"output", "y"}, {"input", "x"}, {"series", y_from_x}}}}}};
  return result;
}

TEST(Plot, CouplingHasOneLinePerTermAndKeepsItsPeaks) {
  const auto plot = make_plot(series_from_result(two_axis_result(1000, true)), "coupling", 20);
  ASSERT_TRUE(plot.has_value());
  ASSERT_EQ(plot->lines.size(), 2u);
  EXPECT_EQ(plot->lines[0].name, "x from y");
  EXPECT_EQ(plot->lines[1].output, "y");
  EXPECT_EQ(plot->lines[1].input, "x");
  EXPECT_EQ(plot->x.size(), 20u);
  EXPECT_EQ(plot->source_points, 1000u);
  const auto& x_from_y = plot->lines[0].values;
  const auto& y_from_x = plot->lines[1].values;
  EXPECT_EQ(*std::min_element(x_from_y.begin(), x_from_y.end()), -2.0);
  EXPECT_EQ(*std::max_element(y_from_x.begin(), y_from_x.end()), 4.0);
  const nlohmann::json body = plot_to_json(*plot);
  EXPECT_EQ(body["axes"][1]["output"], "y");
  EXPECT_EQ(body["axes"][1]["input"], "x");
  EXPECT_FALSE(body["axes"][1].contains("uncompensated"));
  // Other series name no output/input.
  const auto error = make_plot(series_from_result(two_axis_result(10, true)), "error", 100);
  EXPECT_FALSE(plot_to_json(*error)["axes"][0].contains("output"));
}

TEST(Plot, CouplingOfAJobWithoutCoupledGroupsDoesNotApply) {
  const ResultSeries plain = series_from_result(two_axis_result(10, false));
  EXPECT_THAT([&] { make_plot(plain, "coupling", 100); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("C2 coupled")));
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
