#include "hil/cli/two_stations.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "drivers/monotonic_clock.hpp"
#include "hil/cli/batch.hpp"
#include "hil/cli/station_command.hpp"
#include "hil/link/udp_key.hpp"

namespace hil::cli {

namespace fs = std::filesystem;
using engine::ScenarioResult;
using scenario::Station;

namespace {

/// Both stations build their benches before t = 0: this far ahead of the child's start [s].
constexpr double kStartLead = 2.5;
/// [s] the child gets after the operator's end to finish and write its result.
constexpr double kChildGrace = 10.0;

/// A temporary folder (mode 0700) removed when this goes.
struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "hil-link-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("cannot make a temp folder");
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

/// The child: its pid and its stderr, read as it comes.
struct Child {
  pid_t pid{-1};
  int err_fd{-1};
  std::string err;
  bool exited{false};
  int status{0};

  void readSome(int timeout_ms) {
    if (err_fd < 0) return;
    pollfd p{err_fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return;
    char buf[4096];
    const ssize_t n = ::read(err_fd, buf, sizeof buf);
    if (n > 0) {
      err.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0) {
      ::close(err_fd);
      err_fd = -1;
    }
  }
  bool reap(bool block) {
    if (exited) return true;
    const pid_t r = ::waitpid(pid, &status, block ? 0 : WNOHANG);
    if (r == pid) exited = true;
    return exited;
  }
  std::string tail() const {
    const std::size_t from = err.size() > 2000 ? err.size() - 2000 : 0;
    return err.substr(from);
  }
};

std::optional<int> listeningPort(const std::string& err) {
  const std::string key = "listening on 127.0.0.1:";
  const std::size_t at = err.find(key);
  if (at == std::string::npos) return std::nullopt;
  const std::size_t end = err.find('\n', at);
  if (end == std::string::npos) return std::nullopt;
  return std::atoi(err.substr(at + key.size(), end - at - key.size()).c_str());
}

ScenarioResult broken(const scenario::Scenario& sc, std::uint64_t seed, const std::string& why) {
  ScenarioResult r;
  r.name = sc.name;
  r.file = sc.file.string();
  r.seed = seed;
  r.duration_s = sc.duration;
  r.error = why;
  return r;
}

/// The operator's and the avatar's results as one (see the header).
ScenarioResult merge(const scenario::Scenario& sc, ScenarioResult op, const ScenarioResult& av) {
  std::map<std::string, const engine::CriterionResult*> av_by_id, op_by_id;
  for (const auto& c : av.criteria) av_by_id[c.id] = &c;
  for (const auto& c : op.criteria) op_by_id[c.id] = &c;
  std::vector<engine::CriterionResult> all;
  for (const scenario::Criterion& c : sc.criteria) {
    const auto o = op_by_id.find(c.id);
    const auto a = av_by_id.find(c.id);
    const bool both = o != op_by_id.end() && a != av_by_id.end();
    if (o != op_by_id.end()) {
      all.push_back(*o->second);
      if (both) all.back().id += " (operator)";
    }
    if (a != av_by_id.end()) {
      all.push_back(*a->second);
      if (both) all.back().id += " (avatar)";
    }
  }
  // What neither file names (devices-answer, ...): the operator's, then the avatar's.
  for (const auto& c : op.criteria) {
    if (std::none_of(sc.criteria.begin(), sc.criteria.end(),
                     [&c](const scenario::Criterion& s) { return s.id == c.id; })) {
      all.push_back(c);
    }
  }
  for (const auto& c : av.criteria) {
    if (std::none_of(sc.criteria.begin(), sc.criteria.end(),
                     [&c](const scenario::Criterion& s) { return s.id == c.id; })) {
      all.push_back(c);
      all.back().id = "avatar " + all.back().id;
    }
  }
  op.criteria = std::move(all);
  for (const engine::Figure& f : av.figures)
    op.figures.push_back({"avatar_" + f.name, f.value, f.unit});
  if (!av.recording.empty()) op.figures.push_back({"avatar recording: " + av.recording, 0.0, ""});
  if (!av.completed) {
    op.completed = false;
    op.error += (op.error.empty() ? "" : "; ") + std::string("avatar station: ") + av.error;
  }
  if (!av.recording_error.empty()) {
    op.recording_error += (op.recording_error.empty() ? "" : "; ") + av.recording_error;
  }
  return op;
}

}  // namespace

std::string selfExecutable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("hil") : p.string();
}

ScenarioResult runTwoStations(const scenario::Scenario& sc, const engine::RunOptions& options,
                              const std::string& hil_exe) {
  const std::uint64_t seed = options.seed.value_or(sc.seed);
  try {
    TempDir dir;
    const fs::path key_file = dir.path / "link.key";
    link::writeKeyFile(key_file.string());  // mode 0600
    const link::Key key = link::readKeyFile(key_file.string());
    const fs::path result_file = dir.path / "avatar.result";
    const std::int64_t start_at =
        drivers::monotonicNs() + static_cast<std::int64_t>(kStartLead * 1e9);

    std::vector<std::string> args = {hil_exe,      "station",
                                     "avatar",     sc.file.string(),
                                     "--listen",   "127.0.0.1:0",
                                     "--key",      key_file.string(),
                                     "--duration", std::to_string(sc.duration),
                                     "--seed",     std::to_string(seed),
                                     "--start-at", std::to_string(start_at),
                                     "--result",   result_file.string()};
    if (!options.record_dir.empty()) {
      args.push_back("--record");
      args.push_back(options.record_dir);
    }
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);

    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return broken(sc, seed, "cannot make a pipe");
    Child child;
    child.pid = ::fork();
    if (child.pid < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      return broken(sc, seed, "cannot fork the avatar station");
    }
    if (child.pid == 0) {
      ::dup2(fds[1], STDERR_FILENO);
      const int null = ::open("/dev/null", O_WRONLY);
      if (null >= 0) ::dup2(null, STDOUT_FILENO);
      // The child ends with its duration; SIGINT/SIGTERM reach it from this process below.
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    child.err_fd = fds[0];

    // Wait for its port (it binds just before its loops start, at start_at).
    std::optional<int> port;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!port && std::chrono::steady_clock::now() < give_up && !child.reap(false)) {
      child.readSome(50);
      port = listeningPort(child.err);
      if (stopRequested()) break;
    }
    if (!port) {
      ::kill(child.pid, SIGKILL);
      child.reap(true);
      while (child.err_fd >= 0) child.readSome(100);
      return broken(sc, seed,
                    "the avatar station process did not say where it listens: " + child.tail());
    }

    engine::RunOptions op = options;
    engine::RunOptions::StationRun station;
    station.role = Station::kOperator;
    station.bind = "127.0.0.1:0";
    station.peer = "127.0.0.1:" + std::to_string(*port);
    station.key = key;
    station.start_at = start_at;
    op.station = station;
    const scenario::Scenario op_sc = stationPart(sc, Station::kOperator);
    // The child's stderr is drained while the operator runs, so it never blocks on a full pipe.
    std::atomic<bool> running{true};
    std::thread drain([&child, &running] {
      while (running.load() && child.err_fd >= 0) child.readSome(100);
    });
    ScenarioResult result = engine::runScenario(op_sc, op);
    if (!result.completed) ::kill(child.pid, SIGTERM);  // broke off: the avatar stops too
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::milliseconds(static_cast<int>(kChildGrace * 1000));
    while (!child.reap(false) && std::chrono::steady_clock::now() < deadline) {
      ::usleep(20'000);
    }
    if (!child.exited) {
      ::kill(child.pid, SIGKILL);
      child.reap(true);
    }
    running.store(false);
    drain.join();
    while (child.err_fd >= 0) child.readSome(100);

    std::ifstream in(result_file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ScenarioResult av;
    try {
      av = deserializeResult(bytes);
    } catch (const std::exception&) {
      const std::string how =
          WIFSIGNALED(child.status)
              ? "killed by " + describeSignal(WTERMSIG(child.status))
              : "exited with status " + std::to_string(WEXITSTATUS(child.status));
      av = broken(sc, seed,
                  "the avatar station process " + how + " without a result: " + child.tail());
    }
    return merge(sc, std::move(result), av);
  } catch (const std::exception& e) {
    return broken(sc, seed, std::string("two-station run: ") + e.what());
  }
}

}  // namespace hil::cli
