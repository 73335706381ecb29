#include "serve_launcher.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

#include "exit_codes.hpp"

namespace quell::cli {

int exec_serve(std::span<const std::string> args, std::ostream& err) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (error) {
    err << "error: quell serve: cannot locate this program (/proc/self/exe): " << error.message()
        << '\n';
    return kExitFailure;
  }
  const std::string server = (self.parent_path() / "quell-serve").string();
  std::vector<char*> argv;
  argv.reserve(args.size() + 2);
  argv.push_back(const_cast<char*>(server.c_str()));
  for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  err.flush();
  ::execv(server.c_str(), argv.data());
  err << "error: quell serve: cannot run " << server << ": " << std::strerror(errno) << '\n';
  return kExitFailure;
}

}  // namespace quell::cli
