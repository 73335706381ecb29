#include "run.hpp"

#include <exception>
#include <variant>

#include "arguments.hpp"
#include "compensate_command.hpp"
#include "exit_codes.hpp"
#include "identify_command.hpp"
#include "serve_launcher.hpp"

#ifndef QUELL_VERSION
#define QUELL_VERSION "unknown"
#endif

namespace quell::cli {
namespace {

// Dispatches a parsed request; one overload per alternative of Request.
struct Runner {
  std::istream& in;
  std::ostream& out;
  std::ostream& err;

  int operator()(const ShowHelp&) const {
    out << usage_text();
    return kExitSuccess;
  }
  int operator()(const ShowVersion&) const {
    out << "quell " << QUELL_VERSION << '\n';
    return kExitSuccess;
  }
  int operator()(const CompensateOptions& options) const {
    return run_compensate(options, in, out, err);
  }
  int operator()(const ServeCommand& command) const { return exec_serve(command.args, err); }
  int operator()(const UnavailableCommand& command) const {
    err << "error: '" << command.name << "' is not available in this build yet\n";
    return kExitFailure;
  }
};

}  // namespace

int run(std::span<const std::string> args, std::istream& in, std::ostream& out, std::ostream& err) {
  try {
    if (!args.empty() && args.front() == "identify")
      return run_identify(args.subspan(1), in, out, err);
    return std::visit(Runner{in, out, err}, parse_arguments(args));
  } catch (const UsageError& error) {
    err << "error: " << error.what() << '\n';
    return kExitInvalidInput;
  } catch (const std::exception& error) {
    err << "error: " << error.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace quell::cli
