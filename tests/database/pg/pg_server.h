#pragma once
// A real PostgreSQL server for the lab-store tests: Debian's postgresql binaries, a cluster in a
// fresh temporary directory, listening on 127.0.0.1 at an ephemeral port with its unix socket in
// that directory, stopped and removed at the end (also when a test fails: the destructor). The
// server refuses to run as root, so as root (CI) initdb and pg_ctl run as `nobody` (runuser), with
// the directory handed to that user.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <pqxx/pqxx>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <gtest/gtest.h>

namespace nf::db::testing {

class PgServer {
 public:
  /// The directory of initdb / pg_ctl, or "" (then `why` says what is missing).
  static std::string binDir(std::string* why) {
    std::error_code ec;
    std::string best;
    for (const auto& e : std::filesystem::directory_iterator("/usr/lib/postgresql", ec)) {
      const std::string bin = e.path().string() + "/bin";
      if (::access((bin + "/initdb").c_str(), X_OK) == 0 && ::access((bin + "/pg_ctl").c_str(), X_OK) == 0 &&
          ::access((bin + "/postgres").c_str(), X_OK) == 0 && bin > best) {
        best = bin;
      }
    }
    if (best.empty() && why) {
      *why =
          "PostgreSQL server binaries (initdb, pg_ctl, postgres) not found under /usr/lib/postgresql/*/bin: "
          "install Debian's postgresql (scripts/install-deps.sh)";
    }
    if (!best.empty() && ::geteuid() == 0 && ::access("/usr/sbin/runuser", X_OK) != 0 && why) {
      *why = "running as root, and runuser (util-linux) is missing to run the server as an unprivileged user";
      return "";
    }
    return best;
  }

  explicit PgServer(const std::string& bin) : bin_(bin) {
    // /tmp, not $TMPDIR: the unprivileged server user must be able to reach the directory, and
    // its socket path must stay short (108 bytes).
    std::string tmpl = "/tmp/nfpg-XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = tmpl;
    ::chmod(dir_.c_str(), 0755);  // the unprivileged server user must reach its data and socket
    as_ = ::geteuid() == 0 ? "/usr/sbin/runuser -u nobody -- " : "";
    if (::geteuid() == 0) sh("chown nobody '" + dir_ + "'");
    sh(as_ + bin_ + "/initdb -D '" + dir_ + "/data' -U nfadmin --auth=trust -E UTF8 --no-sync > '" + dir_ +
       "/initdb.log' 2>&1");
    port_ = freePort();
    start();
    pqxx::connection c(uri("postgres"));
    pqxx::nontransaction w(c);
    w.exec("CREATE DATABASE lab");
  }
  ~PgServer() {
    // Already stopped (a test killed it) is fine; a failure here must not throw from a destructor.
    if (std::system((as_ + bin_ + "/pg_ctl -D '" + dir_ + "/data' -m immediate -w stop > /dev/null 2>&1").c_str()) !=
        0) {
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  PgServer(const PgServer&) = delete;
  PgServer& operator=(const PgServer&) = delete;

  void start() {
    sh(as_ + bin_ + "/pg_ctl -D '" + dir_ + "/data' -l '" + dir_ +
       "/server.log' -w -o \"-c listen_addresses=127.0.0.1 -p " + std::to_string(port_) + " -k '" + dir_ +
       "' -c fsync=off -c max_connections=40\" start > /dev/null");
  }
  /// Kills the server as a crash or power cut would (no shutdown checkpoint).
  void stopImmediate() { sh(as_ + bin_ + "/pg_ctl -D '" + dir_ + "/data' -m immediate -w stop > /dev/null"); }

  /// A libpq URI of the server (no password: the cluster trusts local TCP connections).
  std::string uri(const std::string& dbname = "lab", const std::string& user = "nfadmin") const {
    return "postgresql://" + user + "@127.0.0.1:" + std::to_string(port_) + "/" + dbname;
  }
  int port() const { return port_; }

 private:
  static void sh(const std::string& cmd) {
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("failed: " + cmd);
  }
  // Port 0 makes the kernel pick a free port; the socket is closed and the server binds it.
  static int freePort() {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      ::close(s);
      throw std::runtime_error("cannot find a free port");
    }
    ::close(s);
    return ntohs(a.sin_port);
  }

  std::string bin_;
  std::string dir_;
  std::string as_;
  int port_ = 0;
};

/// A test suite on one server (started once per suite; every test skipped with the reason where
/// PostgreSQL is missing) and a database of its own per test, named prefix + a counter; the roles
/// are the cluster's, shared. Derive as `class X : public PgSuite<X>`, so each suite has its server.
template <class Suite>
class PgSuite : public ::testing::Test {
 protected:
  explicit PgSuite(std::string prefix) : prefix_(std::move(prefix)) {}
  static void SetUpTestSuite() {
    std::string why;
    const std::string bin = PgServer::binDir(&why);
    if (bin.empty()) {
      skip_reason_ = why;
      return;
    }
    server_ = new PgServer(bin);
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    if (!server_) GTEST_SKIP() << skip_reason_;
    static int n = 0;
    db_ = prefix_ + std::to_string(++n);
    pqxx::connection c(server_->uri("lab"));
    pqxx::nontransaction w(c);
    w.exec("CREATE DATABASE " + db_);
  }

  inline static PgServer* server_ = nullptr;
  inline static std::string skip_reason_;
  std::string db_;

 private:
  std::string prefix_;
};

}  // namespace nf::db::testing
