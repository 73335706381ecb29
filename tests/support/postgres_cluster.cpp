#include "postgres_cluster.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <libpq-fe.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "run_program.hpp"
#include "spawn_child.hpp"

namespace quell::testing {
namespace {

namespace fs = std::filesystem;

// The directory holding initdb: on PATH, else Debian's /usr/lib/postgresql/<newest>/bin.
std::string find_bin() {
  if (const char* path = std::getenv("PATH")) {
    std::stringstream dirs(path);
    for (std::string dir; std::getline(dirs, dir, ':');) {
      if (!dir.empty() && access((dir + "/initdb").c_str(), X_OK) == 0 &&
          access((dir + "/postgres").c_str(), X_OK) == 0) {
        return dir;
      }
    }
  }
  std::vector<fs::path> found;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator("/usr/lib/postgresql", error)) {
    if (access((entry.path() / "bin" / "initdb").c_str(), X_OK) == 0) {
      found.push_back(entry.path() / "bin");
    }
  }
  std::sort(found.begin(), found.end(), [](const fs::path& a, const fs::path& b) {
    return std::stoi(a.parent_path().filename()) < std::stoi(b.parent_path().filename());
  });
  return found.empty() ? "" : found.back().string();
}

// A port nobody listens on now (the kernel's pick for port 0); a race with another process
// taking it before the postmaster binds is retried by the caller.
std::uint16_t free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  std::uint16_t port = 0;
  if (fd >= 0 && bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  if (fd >= 0) close(fd);
  return port;
}

std::string read_all(const fs::path& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

}  // namespace

PostgresCluster::PostgresCluster(PostgresOptions options) : options_(options) {
  bin_ = find_bin();
  if (bin_.empty()) {
    why_unavailable_ =
        "PostgreSQL is not installed (no initdb on PATH or in /usr/lib/postgresql/*/bin): "
        "apt-get install postgresql (scripts/packages.txt)";
    return;
  }
  as_postgres_user_ = geteuid() == 0;
  const passwd* postgres = as_postgres_user_ ? getpwnam("postgres") : nullptr;
  if (as_postgres_user_ && !postgres) {
    why_unavailable_ = "running as root without a 'postgres' user to run PostgreSQL as";
    return;
  }
  // As root in /tmp: the postgres user must be able to reach the directory (TMPDIR may be
  // under /root).
  const fs::path temp = as_postgres_user_ ? fs::path("/tmp") : fs::temp_directory_path();
  std::string pattern = (temp / "quell-pg-XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw std::runtime_error("cannot create a temp directory");
  dir_ = pattern;
  if (postgres && chown(dir_.c_str(), postgres->pw_uid, postgres->pw_gid) != 0) {
    throw std::runtime_error("cannot give " + dir_.string() + " to the postgres user");
  }
  std::vector<std::string> initdb{
      bin_ + "/initdb", "-D",       (dir_ / "data").string(), "-A", "trust", "-U", "postgres", "-E",
      "UTF8",           "--no-sync"};
  if (as_postgres_user_)
    initdb.insert(initdb.begin(), {"/usr/sbin/runuser", "-u", "postgres", "--"});
  const std::string program = initdb.front();
  const ProgramRun run =
      run_program(program, std::vector<std::string>(initdb.begin() + 1, initdb.end()));
  if (run.exit_code != 0) {
    throw std::runtime_error("initdb failed (" + std::to_string(run.exit_code) + "): " + run.err);
  }
  start();
}

PostgresCluster::~PostgresCluster() {
  if (pid_ > 0) stop();
  if (!dir_.empty()) {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
}

std::string PostgresCluster::uri(const std::string& database) const {
  return "postgresql://postgres@127.0.0.1:" + std::to_string(port_) + "/" + database;
}

void PostgresCluster::start() {
  for (int attempt = 0; attempt < 5 && pid_ < 0; ++attempt) {
    if (port_ == 0 || attempt > 0) port_ = free_port();
    std::vector<std::string> argv{
        bin_ + "/postgres", "-D", (dir_ / "data").string(),    "-p", std::to_string(port_), "-k",
        dir_.string(),      "-c", "listen_addresses=127.0.0.1"};
    if (!options_.durable) argv.insert(argv.end(), {"-c", "fsync=off"});
    if (as_postgres_user_) argv.insert(argv.begin(), {"/usr/sbin/runuser", "-u", "postgres", "--"});
    const fs::path log = dir_ / "postgres.log";
    const pid_t pid =
        spawn_child(argv, {"/dev/null", O_RDONLY}, {log.string(), O_WRONLY | O_CREAT | O_APPEND},
                    {log.string(), O_WRONLY | O_CREAT | O_APPEND});
    const std::string conninfo = uri();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline) {
      if (PQping(conninfo.c_str()) == PQPING_OK) {
        pid_ = pid;
        return;
      }
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) break;  // exited: the port was taken?
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (waitpid(pid, nullptr, WNOHANG) == 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
  if (pid_ < 0) {
    throw std::runtime_error("PostgreSQL did not start: " + read_all(dir_ / "postgres.log"));
  }
}

void PostgresCluster::stop() {
  if (pid_ < 0) return;
  // pg_ctl's fast mode (SIGINT to the postmaster) disconnects clients; runuser forwards
  // only SIGTERM (smart mode), so tell the postmaster itself.
  std::vector<std::string> argv{"-D", (dir_ / "data").string(), "-m", "fast", "-w", "stop"};
  std::string program = bin_ + "/pg_ctl";
  if (as_postgres_user_) {
    argv.insert(argv.begin(), {"-u", "postgres", "--", program});
    program = "/usr/sbin/runuser";
  }
  run_program(program, argv, "/dev/null", std::chrono::seconds(60));
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

std::string PostgresCluster::create_database(const std::string& name) {
  exec("CREATE DATABASE " + name);
  return uri(name);
}

void PostgresCluster::exec(const std::string& sql, const std::string& database) const {
  PGconn* conn = PQconnectdb(uri(database).c_str());
  std::string error;
  if (PQstatus(conn) != CONNECTION_OK) {
    error = PQerrorMessage(conn);
  } else {
    PGresult* result = PQexec(conn, sql.c_str());
    const ExecStatusType status = PQresultStatus(result);
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) error = PQerrorMessage(conn);
    PQclear(result);
  }
  PQfinish(conn);
  if (!error.empty()) throw std::runtime_error(sql + ": " + error);
}

}  // namespace quell::testing
