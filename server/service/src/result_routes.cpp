// /api/v1/jobs/{id}/result and /plot/{series}: the stored C3 result, as JSON, CSV or plots.
#include <algorithm>

#include "quell/codec/enums.hpp"
#include "quell/error.hpp"
#include "quell/service/job_record.hpp"
#include "quell/service/plot.hpp"
#include "routes.hpp"

namespace quell::service::routes {

using nlohmann::json;

namespace {

// The result, or the reason there is none: 404 unknown job, 409 not finished / no result.
std::shared_ptr<const json> find_result(const Context& context, const std::string& id,
                                        HttpResponse& error) {
  const auto status = context.jobs.status(id);
  if (!status) {
    error = not_found("job", id);
    return nullptr;
  }
  auto result = context.jobs.result(id);
  if (!result) {
    const std::string name(codec::enum_to_string(*status));
    error = error_response(409, "no_result", "",
                           "job '" + id + "' has no result (status " + name + ")");
  }
  return result;
}

bool accepts_csv(const HttpRequest& request) {
  const auto accept = request.header("accept");
  return accept && accept->find("text/csv") != std::string_view::npos;
}

}  // namespace

HttpResponse get_result(const Context& context, const std::string& id, const HttpRequest& request,
                        const Target& target) {
  const auto series = target.query.find("series");
  const bool all_series = series != target.query.end() && series->second == "all";
  if (!accepts_csv(request)) {
    // Streamed from its file by the HTTP layer: a large result is not held per reader.
    if (auto file = context.jobs.result_file(id, all_series)) {
      HttpResponse response;
      response.file = std::move(*file);
      return response;
    }
  }
  HttpResponse error;
  const auto result = find_result(context, id, error);
  if (!result) return error;
  if (accepts_csv(request)) {
    HttpResponse response;
    response.content_type = "text/csv; charset=utf-8";
    response.body = result_to_csv(series_from_result(*result));
    response.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + id + ".csv\"");
    return response;
  }
  // Jobs stored by older builds: from the parsed result. Stored with every series; C3 itself
  // leaves desired and uncompensated output out.
  if (all_series) return json_response(200, *result);
  HttpResponse response;
  response.body = served_result_text(*result);
  return response;
}

HttpResponse get_plot(const Context& context, const std::string& id, const std::string& series,
                      const Target& target) {
  std::string name = series;
  const bool svg = name.ends_with(".svg");
  if (svg) name.resize(name.size() - 4);
  if (std::find(plot_series_names().begin(), plot_series_names().end(), name) ==
      plot_series_names().end()) {
    std::string names;
    for (const auto& known : plot_series_names())
      names += (names.empty() ? "" : ", ") + std::string(known);
    return error_response(404, "not_found", "series",
                          "unknown plot series '" + name + "' (known: " + names + ")");
  }
  HttpResponse error;
  const std::optional<std::size_t> points = plot_max_points(context, target, error);
  if (!points) return error;
  const std::size_t max_points = *points;
  const auto result = find_result(context, id, error);
  if (!result) return error;
  std::optional<PlotData> plot;
  try {
    plot = make_plot(series_from_result(*result), name, max_points);
  } catch (const std::invalid_argument& not_applicable) {
    return error_response(400, "not_applicable", "series", not_applicable.what());
  }
  if (!svg) {
    json body = plot_to_json(*plot);
    body["job_id"] = id;
    return json_response(200, body);
  }
  HttpResponse response;
  response.content_type = "image/svg+xml";
  response.body = plot_to_svg(*plot, "job " + id + ": " + name);
  return response;
}

}  // namespace quell::service::routes
