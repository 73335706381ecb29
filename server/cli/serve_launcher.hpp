// `quell serve` runs the quell-serve program installed beside quell. The service links Beast,
// Fast DDS and OpenSSL; keeping them out of `quell` itself saves every `quell compensate` the
// ~20 ms it takes to load and initialize them.
#pragma once

#include <ostream>
#include <span>
#include <string>

namespace quell::cli {

/// Replaces this process with `quell-serve args...` (same pid, so signals sent to the caller's
/// child reach the service). Returns only on failure, with the exit code, after saying why.
int exec_serve(std::span<const std::string> args, std::ostream& err);

}  // namespace quell::cli
