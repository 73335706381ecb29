// Crash-safe file writes: a reader sees either the old content or the new one, never a torn file.
#pragma once

#include <cerrno>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

namespace quell::store {

/// A write to the store failed (disk full, read-only, removed; a database unreachable). what()
/// names the path, for the log; reason() does not, for clients.
class StorageError : public std::system_error {
 public:
  using std::system_error::system_error;
  std::string reason() const {
    return unreachable() ? "the store is unreachable" : code().message();
  }
  bool disk_full() const {
    return code() == std::errc::no_space_on_device || code().value() == EDQUOT;
  }
  /// The storage could not be reached at all (a database down or refusing connections):
  /// nothing was stored, and the same request may succeed later.
  bool unreachable() const { return code() == std::errc::not_connected; }
};

/// Writes `content` to `path` via `path.tmp-<unique>`: write, fsync, rename, fsync the directory.
/// Throws StorageError (with the path in the message) on any failure; the temp file is
/// removed then, and `path` is unchanged. With `sync` false the two fsyncs are skipped: still
/// atomic and safe against a process crash, but a power loss may lose the last writes.
void write_file_atomically(const std::filesystem::path& path, std::string_view content,
                           bool sync = true);

/// The whole file, or nullopt when it does not exist. Throws std::system_error on read errors.
std::optional<std::string> read_file(const std::filesystem::path& path);

/// Removes `path` (no error when absent) and fsyncs its directory so the removal is durable.
void remove_file_durably(const std::filesystem::path& path, bool sync = true);

/// Creates `directory` (and missing parents) and fsyncs the parent, so that files written
/// into it later are not lost with a directory entry that never reached the disk.
void create_directory_durably(const std::filesystem::path& directory, bool sync = true);

/// Removes `directory` and everything in it (no error when absent), durably.
void remove_directory_durably(const std::filesystem::path& directory, bool sync = true);

}  // namespace quell::store
