#include "compression.hpp"

#include <zlib.h>

#include "quell/store/atomic_file.hpp"
#include "quell/store/store.hpp"

namespace quell::store {

Packed pack(std::string_view text) {
  if (text.size() < kCompressFromBytes) return {std::string(text), false};
  uLongf size = compressBound(static_cast<uLong>(text.size()));
  std::string out(size, '\0');
  const int status = compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                               reinterpret_cast<const Bytef*>(text.data()),
                               static_cast<uLong>(text.size()), Z_BEST_SPEED);
  if (status != Z_OK) {
    throw StorageError(std::make_error_code(std::errc::not_enough_memory), "zlib compress failed");
  }
  out.resize(size);
  return {std::move(out), true};
}

std::string unpack(std::string_view stored, bool compressed, std::size_t original_size) {
  if (!compressed) {
    if (stored.size() != original_size) throw DamagedFile("a stored body has the wrong size");
    return std::string(stored);
  }
  std::string out(original_size, '\0');
  uLongf size = static_cast<uLongf>(original_size);
  const int status =
      uncompress(reinterpret_cast<Bytef*>(out.data()), &size,
                 reinterpret_cast<const Bytef*>(stored.data()), static_cast<uLong>(stored.size()));
  if (status != Z_OK || size != original_size) {
    throw DamagedFile("a stored compressed body does not inflate to its recorded size");
  }
  return out;
}

}  // namespace quell::store
