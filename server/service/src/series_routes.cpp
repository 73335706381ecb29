// /api/v1/series: the jobs of one learning loop. Every job belongs to a series: a job without
// learn_from starts one (series id = its job id, iteration 0), a learn_from job joins its
// source's with the next iteration. The list shows only series that are loops already (two
// jobs or more) or about to become one (a measured job); GET /series/{id} answers for any.
#include <algorithm>
#include <limits>
#include <map>

#include "routes.hpp"

namespace quell::service::routes {
namespace {

using nlohmann::json;

std::string series_of(const json& view) {
  return view.value("series_id", view.value("id", std::string()));
}

// One job of a series as GET /series/{id} shows it.
json series_job(const Context& context, const json& view) {
  const std::string id = view.value("id", std::string());
  const auto measurement = context.measurements.newest(id);
  json job = {{"job_id", id},
              {"iteration", view.value("iteration", 0)},
              {"status", view.value("status", std::string())},
              {"created_at", view.value("created_at", std::string())}};
  if (view.contains("learn_from")) job["learn_from"] = view["learn_from"];
  if (measurement) job["measurement"] = measurement->value("id", std::string());
  json axes = json::array();
  const json& view_axes = view.contains("axes") ? view["axes"] : json::array();
  for (std::size_t a = 0; a < view_axes.size(); ++a) {
    const json& axis = view_axes[a];
    json out = {{"name", axis.value("name", std::string())}};
    if (axis.contains("plant")) out["plant"] = axis["plant"];
    if (axis.contains("rms_error")) out["predicted_rms_error"] = axis["rms_error"];
    if (measurement && a < measurement->at("axes").size()) {
      const json& measured = measurement->at("axes")[a];
      if (measured.contains("measured")) {
        out["measured_rms_error"] = measured["measured"]["rms_error"];
      }
    }
    if (axis.contains("learning")) out["learning"] = axis["learning"];
    axes.push_back(std::move(out));
  }
  job["axes"] = std::move(axes);
  return job;
}

std::map<std::string, std::vector<json>> all_series(const Context& context) {
  std::map<std::string, std::vector<json>> series;
  for (json& view : context.jobs.list(std::numeric_limits<std::size_t>::max(), context.caller)) {
    series[series_of(view)].push_back(std::move(view));
  }
  for (auto& [id, views] : series) {
    std::stable_sort(views.begin(), views.end(), [](const json& a, const json& b) {
      const auto key = [](const json& v) {
        return std::pair{v.value("iteration", 0), v.value("created_at", std::string())};
      };
      return key(a) < key(b);
    });
  }
  return series;
}

}  // namespace

HttpResponse list_series(const Context& context) {
  json list = json::array();
  for (const auto& [id, views] : all_series(context)) {
    const bool measured = std::any_of(views.begin(), views.end(), [&](const json& view) {
      return context.measurements.newest(view.value("id", std::string())).has_value();
    });
    if (views.size() < 2 && !measured) continue;
    const json& newest = views.back();
    list.push_back({{"id", id},
                    {"jobs", views.size()},
                    {"newest",
                     {{"job_id", newest.value("id", std::string())},
                      {"iteration", newest.value("iteration", 0)},
                      {"status", newest.value("status", std::string())},
                      {"created_at", newest.value("created_at", std::string())}}}});
  }
  // Newest activity first, as GET /jobs lists jobs.
  std::stable_sort(list.begin(), list.end(), [](const json& a, const json& b) {
    return a["newest"]["created_at"].get<std::string>() >
           b["newest"]["created_at"].get<std::string>();
  });
  return json_response(200, {{"series", std::move(list)}});
}

HttpResponse get_series(const Context& context, const std::string& id) {
  const auto series = all_series(context);
  const auto found = series.find(id);
  if (found == series.end()) return not_found("series", id);
  json jobs = json::array();
  for (const json& view : found->second) jobs.push_back(series_job(context, view));
  return json_response(200, {{"id", id}, {"jobs", std::move(jobs)}});
}

}  // namespace quell::service::routes
