// GET /api/v1/jobs/{id}/result.gcode: a toolpath job's compensated command as G-code.
#include "quell/codec/enums.hpp"
#include "quell/codec/toolpath_codec.hpp"
#include "quell/error.hpp"
#include "routes.hpp"

namespace quell::service::routes {

namespace {

/// Default chord tolerance of result.gcode, mm (1 um).
constexpr double kDefaultChordToleranceMm = 0.001;

}  // namespace

HttpResponse get_result_gcode(const Context& context, const std::string& id, const Target& target) {
  const auto status = context.jobs.status(id);
  if (!status) return not_found("job", id);
  double tolerance = kDefaultChordToleranceMm;
  try {
    tolerance = query_number(target, "chord_tolerance_mm", kDefaultChordToleranceMm);
  } catch (const InvalidInput& error) {
    return invalid("invalid_query", error);
  }
  const auto result = context.jobs.result(id);
  if (!result || *status != codec::JobStatus::kSucceeded) {
    return error_response(409, "no_result", "",
                          "job '" + id + "' has no command (status " +
                              std::string(codec::enum_to_string(*status)) + ")");
  }
  if (!result->contains("toolpath")) {
    return error_response(409, "not_a_toolpath_job", "",
                          "job '" + id + "' has no toolpath: only toolpath jobs have G-code");
  }
  HttpResponse response;
  try {
    response.body = codec::result_to_gcode(*result, id, tolerance);
  } catch (const InvalidInput& error) {
    return invalid("invalid_query", error);
  }
  response.content_type = "text/x-gcode; charset=utf-8";
  response.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + id + ".gcode\"");
  return response;
}

}  // namespace quell::service::routes
