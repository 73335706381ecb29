#include "quell/store/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>

namespace quell::store {
namespace {

[[noreturn]] void throw_errno(const std::string& what, const std::filesystem::path& path) {
  throw StorageError(errno, std::generic_category(), what + " " + path.string());
}

// Closes a descriptor on every path out of a function.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

// A rename is only durable once the directory entry itself reached the disk.
void fsync_directory(const std::filesystem::path& directory) {
  const FileDescriptor dir(::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (dir.get() < 0) throw_errno("cannot open directory", directory);
  if (::fsync(dir.get()) != 0) throw_errno("cannot fsync directory", directory);
}

std::filesystem::path temp_path_for(const std::filesystem::path& path) {
  // Unique per process and call, so concurrent writers of one path never share a temp file.
  static std::atomic<unsigned long> counter{0};
  return path.string() + ".tmp-" + std::to_string(::getpid()) + "-" +
         std::to_string(counter.fetch_add(1));
}

void write_all(int fd, std::string_view content, const std::filesystem::path& path) {
  while (!content.empty()) {
    const ssize_t written = ::write(fd, content.data(), content.size());
    if (written < 0) {
      if (errno == EINTR) continue;
      throw_errno("cannot write", path);
    }
    content.remove_prefix(static_cast<std::size_t>(written));
  }
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view content, bool sync) {
  const std::filesystem::path temp = temp_path_for(path);
  try {
    FileDescriptor file(::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (file.get() < 0) throw_errno("cannot create", temp);
    write_all(file.get(), content, temp);
    if (sync && ::fsync(file.get()) != 0) throw_errno("cannot fsync", temp);
    if (::close(file.release()) != 0) throw_errno("cannot close", temp);
    if (::rename(temp.c_str(), path.c_str()) != 0) throw_errno("cannot rename to", path);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw;
  }
  if (sync) fsync_directory(path.parent_path().empty() ? "." : path.parent_path());
}

std::optional<std::string> read_file(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    if (!std::filesystem::exists(path)) return std::nullopt;
    throw_errno("cannot open", path);
  }
  std::ostringstream content;
  content << file.rdbuf();
  if (file.bad()) throw_errno("cannot read", path);
  return std::move(content).str();
}

void remove_file_durably(const std::filesystem::path& path, bool sync) {
  std::error_code error;
  if (!std::filesystem::remove(path, error) && !error) return;  // nothing to remove
  if (error) throw StorageError(error, "cannot remove " + path.string());
  if (sync) fsync_directory(path.parent_path().empty() ? "." : path.parent_path());
}

void create_directory_durably(const std::filesystem::path& directory, bool sync) {
  if (std::filesystem::is_directory(directory)) return;
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error) throw StorageError(error, "cannot create " + directory.string());
  if (sync) fsync_directory(directory.parent_path().empty() ? "." : directory.parent_path());
}

void remove_directory_durably(const std::filesystem::path& directory, bool sync) {
  std::error_code error;
  if (std::filesystem::remove_all(directory, error) == 0 && !error) return;
  if (error) throw StorageError(error, "cannot remove " + directory.string());
  if (sync) fsync_directory(directory.parent_path().empty() ? "." : directory.parent_path());
}

}  // namespace quell::store
