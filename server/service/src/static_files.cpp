#include "quell/service/static_files.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

namespace quell::service {
namespace {

namespace fs = std::filesystem;

constexpr const char* kNoDashboardPage =
    "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>Quell</title></head>\n"
    "<body><h1>Quell</h1><p>The dashboard is not built: no web root was found. The REST API "
    "is available under <a href=\"/api/v1/health\">/api/v1</a>.</p></body></html>\n";

HttpResponse not_found() {
  return error_response(404, "not_found", "", "no such file");
}

bool is_safe_segment(const std::string& segment) {
  if (segment == "." || segment == "..") return false;
  return std::none_of(segment.begin(), segment.end(),
                      [](char c) { return c == '/' || c == '\\' || c == '\0'; });
}

/// Only the built dashboard is served, not whatever else sits in its folder (web/ in a source
/// tree also holds package.json, .npmrc, node_modules/ and its README): index.html and
/// screenshot.png at the top, and page assets under css/, js/ and vendor/.
bool is_dashboard_file(const std::vector<std::string>& parts) {
  static const std::vector<std::string> top_files{"index.html", "screenshot.png"};
  static const std::vector<std::string> asset_folders{"css", "js", "vendor"};
  static const std::vector<std::string> asset_types{".js",  ".css",   ".svg", ".png",
                                                    ".ico", ".woff2", ".map"};
  for (const std::string& part : parts)
    if (part.empty() || part.front() == '.') return false;
  if (parts.size() == 1)
    return std::find(top_files.begin(), top_files.end(), parts[0]) != top_files.end();
  const std::string extension = fs::path(parts.back()).extension().string();
  return std::find(asset_folders.begin(), asset_folders.end(), parts[0]) != asset_folders.end() &&
         std::find(asset_types.begin(), asset_types.end(), extension) != asset_types.end();
}

bool is_within(const fs::path& root, const fs::path& file) {
  auto r = root.begin();
  auto f = file.begin();
  for (; r != root.end(); ++r, ++f) {
    if (f == file.end() || *r != *f) return false;
  }
  return true;
}

}  // namespace

StaticFiles::StaticFiles(fs::path root) {
  std::error_code error;
  const fs::path canonical = fs::canonical(root, error);
  root_ = error ? std::move(root) : canonical;
}

std::string StaticFiles::content_type_for(const fs::path& file) {
  static const std::map<std::string, std::string> types{{".html", "text/html; charset=utf-8"},
                                                        {".htm", "text/html; charset=utf-8"},
                                                        {".js", "text/javascript; charset=utf-8"},
                                                        {".mjs", "text/javascript; charset=utf-8"},
                                                        {".css", "text/css; charset=utf-8"},
                                                        {".svg", "image/svg+xml"},
                                                        {".png", "image/png"},
                                                        {".json", "application/json"},
                                                        {".map", "application/json"},
                                                        {".ico", "image/x-icon"},
                                                        {".txt", "text/plain; charset=utf-8"},
                                                        {".woff2", "font/woff2"}};
  const auto found = types.find(file.extension().string());
  return found == types.end() ? "application/octet-stream" : found->second;
}

HttpResponse StaticFiles::serve(const std::vector<std::string>& segments) const {
  std::error_code error;
  const bool have_root = fs::is_directory(root_, error);
  std::vector<std::string> parts = segments;
  if (parts.empty() || parts.back().empty()) {
    if (!parts.empty()) parts.pop_back();
    parts.emplace_back("index.html");  // a directory request
  }
  if (!have_root) {
    if (parts.size() == 1 && parts.front() == "index.html") {
      HttpResponse page;
      page.content_type = "text/html; charset=utf-8";
      page.body = kNoDashboardPage;
      return page;
    }
    return not_found();
  }
  if (!is_dashboard_file(parts)) return not_found();
  fs::path file = root_;
  for (const std::string& part : parts) {
    if (part.empty() || !is_safe_segment(part)) return not_found();
    file /= part;
  }
  // Symlinks inside the root must not lead out of it either.
  const fs::path resolved = fs::weakly_canonical(file, error);
  if (error || !is_within(root_, resolved)) return not_found();
  if (fs::is_directory(resolved, error)) return not_found();
  if (!fs::is_regular_file(resolved, error)) return not_found();
  std::ifstream in(resolved, std::ios::binary);
  if (!in) return not_found();
  std::ostringstream content;
  content << in.rdbuf();
  HttpResponse response;
  response.content_type = content_type_for(resolved);
  response.body = std::move(content).str();
  response.headers.emplace_back("X-Content-Type-Options", "nosniff");
  response.headers.emplace_back("Cache-Control", "no-cache");
  return response;
}

}  // namespace quell::service
