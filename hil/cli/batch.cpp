#include "hil/cli/batch.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <ostream>
#include <stdexcept>

#include "drivers/byte_io.hpp"
#include "hil/report/summary.hpp"
#include "hil/util/text.hpp"

namespace hil::cli {

namespace fs = std::filesystem;
using report::terminalSafe;
using util::fixedNumber;

// ---- sharding ---------------------------------------------------------------------------

ShardSpec parseShard(std::string_view text) {
  const auto bad = [&](const std::string& why) {
    throw std::invalid_argument("invalid shard '" + terminalSafe(text) + "': " + why);
  };
  const std::string expected =
      "expected K/N, two whole numbers with 1 <= K <= N (e.g. 2/4: the second of 4 shards)";
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) bad(expected);
  const auto number = [&](std::string_view s) {
    std::size_t v = 0;
    // from_chars takes no sign, no spaces and no base prefix for an unsigned type, so "+1",
    // " 1" and "0x1" are rejected here; the whole text must be digits.
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec == std::errc::result_out_of_range) bad("number too large");
    if (s.empty() || r.ec != std::errc{} || r.ptr != s.data() + s.size()) bad(expected);
    return v;
  };
  const std::size_t k = number(text.substr(0, slash));
  const std::size_t n = number(text.substr(slash + 1));
  if (n == 0) bad("N, the number of shards, must be at least 1");
  const std::string range = " (K must be 1.." + std::to_string(n) + ")";
  if (k == 0) bad("shards are numbered from 1" + range);
  if (k > n)
    bad("there " +
        std::string(n == 1 ? "is only 1 shard" : "are only " + std::to_string(n) + " shards") +
        range);
  return {k, n};
}

std::vector<fs::path> shard(std::vector<fs::path> files, std::size_t index, std::size_t count) {
  if (count == 0 || index == 0 || index > count) {
    throw std::invalid_argument("shard " + std::to_string(index) + "/" + std::to_string(count) +
                                ": expected 1 <= K <= N");
  }
  std::sort(files.begin(), files.end());
  std::vector<fs::path> mine;
  for (std::size_t i = index - 1; i < files.size(); i += count) mine.push_back(std::move(files[i]));
  return mine;
}

std::vector<fs::path> shard(std::vector<fs::path> files, ShardSpec spec) {
  return shard(std::move(files), spec.index, spec.count);
}

// ---- seed sweeps ------------------------------------------------------------------------

std::vector<std::uint64_t> parseSeedList(std::string_view text) {
  const auto bad = [&](std::string_view item, const std::string& why) {
    throw std::invalid_argument(
        "invalid seed list '" + terminalSafe(text) +
        "': " + (item.empty() ? std::string() : "'" + terminalSafe(item) + "': ") + why);
  };
  const std::string expected =
      "expected seeds N or ranges A-B (A <= B) separated by commas, e.g. 1-10 or 1-3,7";
  if (text.empty()) bad({}, "no seeds; " + expected);
  const auto number = [&](std::string_view item, std::string_view s) {
    std::uint64_t v = 0;
    // from_chars on an unsigned type takes no sign, spaces or base prefix: digits only.
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec == std::errc::result_out_of_range) bad(item, "a seed is at most 2^64 - 1");
    if (s.empty() || r.ec != std::errc{} || r.ptr != s.data() + s.size()) bad(item, expected);
    return v;
  };
  std::vector<std::uint64_t> seeds;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = text.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (item.empty()) bad({}, "an empty item; " + expected);
    const std::size_t dash = item.find('-');
    const std::uint64_t first = number(item, item.substr(0, dash));
    const std::uint64_t last =
        dash == std::string_view::npos ? first : number(item, item.substr(dash + 1));
    if (last < first) bad(item, "a range A-B needs A <= B");
    // Counted before anything is added, so 0-18446744073709551615 fails here, at once.
    if (last - first >= kMaxSeeds || seeds.size() + (last - first) + 1 > kMaxSeeds)
      bad(item, "more than " + std::to_string(kMaxSeeds) + " seeds");
    for (std::uint64_t s = first;; ++s) {
      seeds.push_back(s);
      if (s == last) break;
    }
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  std::sort(seeds.begin(), seeds.end());
  const auto twice = std::adjacent_find(seeds.begin(), seeds.end());
  if (twice != seeds.end()) bad({}, "seed " + std::to_string(*twice) + " is named twice");
  return seeds;
}

std::vector<RunItem> sweepRuns(const std::vector<fs::path>& files,
                               const std::vector<std::uint64_t>& seeds) {
  std::vector<RunItem> runs;
  runs.reserve(files.size() * std::max<std::size_t>(1, seeds.size()));
  for (const fs::path& f : files) {
    if (seeds.empty()) runs.push_back({f, std::nullopt});
    for (std::uint64_t s : seeds) runs.push_back({f, s});
  }
  return runs;
}

std::vector<RunItem> shardRuns(std::vector<RunItem> runs, ShardSpec spec) {
  if (spec.count == 0 || spec.index == 0 || spec.index > spec.count) {
    throw std::invalid_argument("shard " + std::to_string(spec.index) + "/" +
                                std::to_string(spec.count) + ": expected 1 <= K <= N");
  }
  // std::optional orders none before every value; stable, so equal runs keep their order.
  std::stable_sort(runs.begin(), runs.end(), [](const RunItem& a, const RunItem& b) {
    if (a.file != b.file) return a.file < b.file;
    return a.seed < b.seed;
  });
  std::vector<RunItem> mine;
  for (std::size_t i = spec.index - 1; i < runs.size(); i += spec.count)
    mine.push_back(std::move(runs[i]));
  return mine;
}

// ---- signals ----------------------------------------------------------------------------

namespace {

// Written by the signal handler, read by the loops and by stopRequested(). Lock-free atomics
// are the only shared state a handler may touch besides volatile sig_atomic_t, and unlike the
// latter they are also safe to read from another thread (an engine's worker).
std::atomic<int> g_stop_signal{0};
std::atomic<int> g_signal_count{0};
std::atomic<int> g_wake_fd{-1};             // the parent's self-pipe; -1 in children
std::atomic<int> g_second_ends_process{0};  // in-process batches: 2nd signal = default action
static_assert(std::atomic<int>::is_always_lock_free);

void onStopSignal(int sig) {
  const int saved_errno = errno;
  int none = 0;
  g_stop_signal.compare_exchange_strong(none, sig);  // the first signal is the one reported
  const int count = g_signal_count.fetch_add(1) + 1;
  const int fd = g_wake_fd.load();
  if (fd >= 0) {
    const char byte = 1;
    if (::write(fd, &byte, 1) < 0) {
      // The pipe is full: the loop has not woken yet and will see the flag anyway.
    }
  }
  if (count >= 2 && g_second_ends_process.load() != 0) {
    // A run that does not poll stopRequested() cannot be stopped from here; the second
    // Ctrl-C does what the user asks for, as in most command-line tools.
    ::signal(sig, SIG_DFL);
    ::raise(sig);
  }
  errno = saved_errno;
}

// Wakes the parent's poll when a child exits, so a child that closed its pipe early (or whose
// grandchild keeps it open) is reaped at once rather than at the next timeout.
void onChildExit(int) {
  const int saved_errno = errno;
  const int fd = g_wake_fd.load();
  if (fd >= 0) {
    const char byte = 2;
    if (::write(fd, &byte, 1) < 0) {}
  }
  errno = saved_errno;
}

struct sigaction handlerFor(void (*fn)(int)) {
  struct sigaction sa {};
  sa.sa_handler = fn;
  sigemptyset(&sa.sa_mask);
  // Restart interrupted read()/write() in the engine; poll() and the sleep calls are never
  // restarted (they return EINTR), which is what the parent's loop wants.
  sa.sa_flags = SA_RESTART;
  return sa;
}

// Catches SIGINT and SIGTERM (and SIGCHLD for forked batches) for the lifetime of a batch and
// restores the previous dispositions afterwards, exceptions included. A signal that was
// ignored when the batch started (e.g. SIGINT of a job started with `&` by a script) stays
// ignored: the user chose that.
class SignalScope {
 public:
  SignalScope(bool in_process, int wake_fd, bool watch_children) : watch_children_(watch_children) {
    g_stop_signal.store(0);
    g_signal_count.store(0);
    g_second_ends_process.store(in_process ? 1 : 0);
    g_wake_fd.store(wake_fd);
    const struct sigaction stop = handlerFor(onStopSignal);
    for (std::size_t i = 0; i < 2; ++i) {
      ::sigaction(kStopSignals[i], nullptr, &old_[i]);
      ignored_[i] = old_[i].sa_handler == SIG_IGN && (old_[i].sa_flags & SA_SIGINFO) == 0;
      if (!ignored_[i]) ::sigaction(kStopSignals[i], &stop, nullptr);
    }
    if (watch_children_) {
      const struct sigaction child = handlerFor(onChildExit);
      ::sigaction(SIGCHLD, &child, &old_child_);
    }
  }
  ~SignalScope() {
    for (std::size_t i = 0; i < 2; ++i) {
      if (!ignored_[i]) ::sigaction(kStopSignals[i], &old_[i], nullptr);
    }
    if (watch_children_) ::sigaction(SIGCHLD, &old_child_, nullptr);
    g_wake_fd.store(-1);
    g_second_ends_process.store(0);
  }
  SignalScope(const SignalScope&) = delete;
  SignalScope& operator=(const SignalScope&) = delete;

  /// In a freshly forked child: SIGCHLD back to what the caller had, so RunOne sees the
  /// process as it would outside a batch. SIGINT/SIGTERM keep onStopSignal, which in a child
  /// only sets the flag that stopRequested() reads.
  void restoreChildSignalInChild() const {
    if (watch_children_) ::sigaction(SIGCHLD, &old_child_, nullptr);
  }

  static constexpr int kStopSignals[2] = {SIGINT, SIGTERM};

 private:
  struct sigaction old_[2]{};
  bool ignored_[2]{false, false};
  struct sigaction old_child_ {};
  bool watch_children_;
};

}  // namespace

bool stopRequested() noexcept { return g_stop_signal.load(std::memory_order_relaxed) != 0; }
int stopSignal() noexcept { return g_stop_signal.load(std::memory_order_relaxed); }

std::string describeSignal(int signal_number) {
  // Our own table: strsignal() gives prose that depends on the C library and the locale, and
  // sigabbrev_np() is a GNU extension.
  struct Name {
    int number;
    const char* name;
  };
  static const Name kNames[] = {
      {SIGHUP, "SIGHUP"},       {SIGINT, "SIGINT"},   {SIGQUIT, "SIGQUIT"}, {SIGILL, "SIGILL"},
      {SIGTRAP, "SIGTRAP"},     {SIGABRT, "SIGABRT"}, {SIGBUS, "SIGBUS"},   {SIGFPE, "SIGFPE"},
      {SIGKILL, "SIGKILL"},     {SIGUSR1, "SIGUSR1"}, {SIGSEGV, "SIGSEGV"}, {SIGUSR2, "SIGUSR2"},
      {SIGPIPE, "SIGPIPE"},     {SIGALRM, "SIGALRM"}, {SIGTERM, "SIGTERM"}, {SIGCHLD, "SIGCHLD"},
      {SIGCONT, "SIGCONT"},     {SIGSTOP, "SIGSTOP"}, {SIGTSTP, "SIGTSTP"}, {SIGTTIN, "SIGTTIN"},
      {SIGTTOU, "SIGTTOU"},     {SIGURG, "SIGURG"},   {SIGXCPU, "SIGXCPU"}, {SIGXFSZ, "SIGXFSZ"},
      {SIGVTALRM, "SIGVTALRM"}, {SIGPROF, "SIGPROF"}, {SIGSYS, "SIGSYS"},
  };
  std::string s = "signal " + std::to_string(signal_number);
  for (const Name& n : kNames) {
    if (n.number == signal_number) return s + " (" + n.name + ")";
  }
  return s;
}

namespace {

std::string signalName(int sig) {
  if (sig == SIGINT) return "SIGINT";
  if (sig == SIGTERM) return "SIGTERM";
  return describeSignal(sig);
}

}  // namespace

std::string progressLine(std::size_t done, std::size_t total, const ScenarioResult& r,
                         bool seed_in_name) {
  std::string name = terminalSafe(r.name.empty() ? r.file : r.name);
  if (seed_in_name) name += "[seed=" + std::to_string(r.seed) + "]";
  std::string line = "[" + std::to_string(done) + "/" + std::to_string(total) + "] " + name + " " +
                     (r.passed() ? "PASS" : "FAIL") + " " + fixedNumber(r.wall_s, 1) + " s";
  if (!r.completed) {
    line += " (broke off: " + terminalSafe(r.error.empty() ? "no reason given" : r.error) + ")";
  } else if (!r.passed() && r.negative_control) {
    line += " (" + terminalSafe(r.expectationMismatch()) + ")";
  } else if (!r.passed()) {
    std::size_t failed = 0;
    for (const auto& c : r.criteria) failed += c.passed ? 0 : 1;
    line += " (" + std::to_string(failed) + " of " + std::to_string(r.criteria.size()) +
            " criteria failed)";
  }
  return line;
}

// ---- serialization ----------------------------------------------------------------------

namespace {

constexpr std::string_view kMagic = "HILRES01";

// If this fires, ScenarioResult, CriterionResult or Figure gained (or lost) a field: add it
// to serializeResult/deserializeResult and to the round-trip test, then update the sizes.
// (Checked only for the ABI the sizes were taken on: libstdc++ on 64-bit Linux.)
#if defined(__GLIBCXX__) && defined(__x86_64__) && defined(__linux__)
static_assert(sizeof(Figure) == 72, "Figure changed: update the result serialization");
static_assert(sizeof(CriterionResult) == 216,
              "CriterionResult changed: update the result serialization");
static_assert(sizeof(ScenarioResult) == 248,
              "ScenarioResult changed: update the result serialization");
#endif

// Little-endian (drivers/byte_io.hpp); a text is its length (u64) and its bytes, a list its
// count (u64) and its elements.
class Writer : public drivers::ByteAppender {
 public:
  void boolean(bool b) { u8(b ? 1 : 0); }
  void str(std::string_view s) {
    u64(s.size());
    bytes(s);
  }
  void figures(const std::vector<Figure>& list) {
    u64(list.size());
    for (const Figure& f : list) {
      str(f.name);
      f64(f.value);
      str(f.unit);
    }
  }
};

// Every read is checked against the bytes left, and a short record fails naming the byte.
class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  std::uint8_t u8() { return need(1).u8(); }
  std::uint64_t u64() { return need(8).u64(); }
  std::int32_t i32() { return need(4).i32(); }
  double f64() { return need(8).f64(); }
  bool boolean() {
    const std::size_t at = in_.position();
    const std::uint8_t v = u8();
    if (v > 1) fail("a boolean is " + std::to_string(v), at);
    return v == 1;
  }
  std::string str() {
    const std::size_t at = in_.position();
    const std::uint64_t n = u64();
    if (n > in_.remaining())
      fail("a text of " + std::to_string(n) + " bytes is longer than the rest", at);
    return std::string(in_.chars(static_cast<std::size_t>(n)));
  }
  // A count is checked against the bytes left (each element takes at least `min_size`), so a
  // corrupt count cannot make us allocate gigabytes.
  std::size_t count(std::size_t min_size) {
    const std::size_t at = in_.position();
    const std::uint64_t n = u64();
    if (n > in_.remaining() / min_size)
      fail("a count of " + std::to_string(n) + " is more than the rest can hold", at);
    return static_cast<std::size_t>(n);
  }
  std::vector<Figure> figures() {
    std::vector<Figure> list(count(8 + 8 + 8));
    for (Figure& f : list) {
      f.name = str();
      f.value = f64();
      f.unit = str();
    }
    return list;
  }
  void end() const {
    if (in_.remaining() != 0)
      fail(std::to_string(in_.remaining()) + " bytes left over", in_.position());
  }
  [[noreturn]] static void fail(const std::string& what, std::size_t at) {
    throw std::runtime_error("malformed result record at byte " + std::to_string(at) + ": " + what);
  }

 private:
  drivers::ByteReader& need(std::size_t n) {
    if (n > in_.remaining()) {
      fail("truncated (" + std::to_string(in_.size()) + " bytes, needed " +
               std::to_string(in_.position() + n) + ")",
           in_.position());
    }
    return in_;
  }
  drivers::ByteReader in_;
};

}  // namespace

std::string serializeResult(const ScenarioResult& r) {
  Writer w;
  w.str(r.name);
  w.str(r.file);
  w.u64(r.seed);
  w.boolean(r.completed);
  w.str(r.error);
  w.f64(r.duration_s);
  w.f64(r.simulated_s);
  w.f64(r.wall_s);
  w.u64(r.criteria.size());
  for (const CriterionResult& c : r.criteria) {
    w.str(c.id);
    w.str(c.type);
    w.str(c.description);
    w.boolean(c.passed);
    w.str(c.expected);
    w.str(c.actual);
    w.boolean(c.t.has_value());
    if (c.t) w.f64(*c.t);
    w.figures(c.figures);
    w.i32(c.line);
    w.i32(c.column);
    w.boolean(c.expect_fail);
  }
  w.figures(r.figures);
  w.str(r.recording);
  w.boolean(r.negative_control);
  w.str(r.recording_error);
  const std::string payload = w.take();
  Writer frame;
  std::string out(kMagic);
  frame.u64(payload.size());
  out += frame.take();
  out += payload;
  return out;
}

ScenarioResult deserializeResult(std::string_view bytes) {
  if (bytes.size() < kMagic.size() + 8 || bytes.substr(0, kMagic.size()) != kMagic) {
    if (bytes.size() < kMagic.size() || bytes.substr(0, kMagic.size()) != kMagic) {
      Reader::fail("does not start with " + std::string(kMagic), 0);
    }
    Reader::fail("truncated in the header (" + std::to_string(bytes.size()) + " bytes)",
                 kMagic.size());
  }
  Reader header(bytes.substr(kMagic.size(), 8));
  const std::uint64_t length = header.u64();
  const std::string_view payload = bytes.substr(kMagic.size() + 8);
  if (length != payload.size()) {
    Reader::fail("the header announces " + std::to_string(length) + " payload bytes, there are " +
                     std::to_string(payload.size()),
                 kMagic.size());
  }
  Reader in(payload);
  ScenarioResult r;
  r.name = in.str();
  r.file = in.str();
  r.seed = in.u64();
  r.completed = in.boolean();
  r.error = in.str();
  r.duration_s = in.f64();
  r.simulated_s = in.f64();
  r.wall_s = in.f64();
  // The smallest criterion: 5 empty strings (id, type, description, expected, actual), 3
  // bools (passed, has_t, expect_fail; no t), an empty figure list and 2 ints. A lower bound,
  // or valid records with many small criteria would be refused.
  r.criteria.resize(in.count(5 * 8 + 3 + 8 + 2 * 4));
  for (CriterionResult& c : r.criteria) {
    c.id = in.str();
    c.type = in.str();
    c.description = in.str();
    c.passed = in.boolean();
    c.expected = in.str();
    c.actual = in.str();
    if (in.boolean()) c.t = in.f64();
    c.figures = in.figures();
    c.line = in.i32();
    c.column = in.i32();
    c.expect_fail = in.boolean();
  }
  r.figures = in.figures();
  r.recording = in.str();
  r.negative_control = in.boolean();
  r.recording_error = in.str();
  in.end();
  return r;
}

// ---- running ----------------------------------------------------------------------------

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

ScenarioResult notCompleted(const RunItem& item, std::string why) {
  const fs::path& file = item.file;
  ScenarioResult r;
  // The scenario's name is in the file, which only RunOne reads; the stem is what this
  // repository's files are named after (scenarios/ci/free-space-tracking.yaml holds
  // `scenario: free-space-tracking`), so it is the best name available.
  r.name = file.stem().string();
  r.file = file.string();
  // The file's own seed is in the file too; 0 stands for it, as the JUnit property says.
  r.seed = item.seed.value_or(0);
  r.completed = false;
  r.error = std::move(why);
  return r;
}

ScenarioResult runGuarded(const RunItemFn& run_one, const RunItem& file) {
  const Clock::time_point start = Clock::now();
  std::string why;
  try {
    return run_one(file);
  } catch (const std::exception& e) {
    why = std::string("exception: ") + e.what();
  } catch (...) {
    why = "exception of unknown type";
  }
  ScenarioResult r = notCompleted(file, why);
  r.wall_s = secondsSince(start);
  return r;
}

class Reporter {
 public:
  Reporter(BatchResult& out, std::ostream* progress, bool seed_in_names)
      : out_(out),
        have_(out.results.size(), false),
        progress_(progress),
        seed_in_names_(seed_in_names) {}
  void finish(std::size_t index, ScenarioResult r) {
    out_.results[index] = std::move(r);
    have_[index] = true;
    ++done_;
    if (progress_ != nullptr) {
      *progress_ << progressLine(done_, out_.results.size(), out_.results[index], seed_in_names_)
                 << '\n'
                 << std::flush;
    }
  }
  /// Files never started (a stop arrived first), in input order.
  void fillNotRun(const std::vector<RunItem>& files, int sig) {
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (!have_[i])
        out_.results[i] = notCompleted(files[i], "not run: interrupted by " + signalName(sig));
    }
  }

 private:
  BatchResult& out_;
  std::vector<bool> have_;
  std::ostream* progress_;
  bool seed_in_names_;
  std::size_t done_{0};
};

BatchResult runInProcess(const std::vector<RunItem>& files, const RunItemFn& run_one,
                         const BatchOptions& options) {
  BatchResult out;
  out.results.resize(files.size());
  Reporter reporter(out, options.progress, options.seed_in_names);
  SignalScope signals(/*in_process=*/true, /*wake_fd=*/-1, /*watch_children=*/false);
  for (std::size_t i = 0; i < files.size() && !stopRequested(); ++i) {
    reporter.finish(i, runGuarded(run_one, files[i]));
  }
  out.interrupted_by = stopSignal();
  reporter.fillNotRun(files, out.interrupted_by);
  return out;
}

bool setFlags(int fd, bool nonblocking) {
  const int fdflags = ::fcntl(fd, F_GETFD);
  if (fdflags < 0 || ::fcntl(fd, F_SETFD, fdflags | FD_CLOEXEC) < 0) return false;
  if (!nonblocking) return true;
  const int flags = ::fcntl(fd, F_GETFL);
  return flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) >= 0;
}

bool writeAll(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

void flushStdio() {
  // Buffered output the parent has not written yet would be written twice, once by each
  // process, if it were still in the buffers at fork().
  std::cout.flush();
  std::cerr.flush();
  std::clog.flush();
  std::fflush(nullptr);
}

struct Child {
  pid_t pid{-1};
  int fd{-1};  ///< read end of the result pipe; -1 after end of file
  std::size_t index{0};
  std::string data;
  Clock::time_point start;
  bool killed{false};  ///< we sent SIGKILL
};

[[noreturn]] void childMain(int fd, const RunItem& file, const RunItemFn& run_one,
                            const sigset_t& mask) {
  int code = 0;
  try {
    pthread_sigmask(SIG_SETMASK, &mask, nullptr);
    if (!writeAll(fd, serializeResult(runGuarded(run_one, file)))) code = 3;
  } catch (...) {
    code = 4;  // serializing failed (out of memory): the parent reports "exited with status 4"
  }
  flushStdio();
  // _exit, not exit: the parent's atexit handlers and static destructors (gtest, open files,
  // the recorder) must not run a second time in the child.
  ::_exit(code);
}

// Reads what is there without blocking; closes the pipe at end of file.
void drain(Child& c) {
  char buf[65536];
  while (c.fd >= 0) {
    const ssize_t n = ::read(c.fd, buf, sizeof buf);
    if (n > 0) {
      c.data.append(buf, static_cast<std::size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return;
    } else {  // 0: the child (and everything that inherited the pipe) closed it; or an error
      ::close(c.fd);
      c.fd = -1;
    }
  }
}

ScenarioResult collect(const Child& c, const RunItem& file, bool have_status, int status, int stop,
                       const BatchOptions& options) {
  std::string malformed;
  if (!c.data.empty()) {
    try {
      return deserializeResult(c.data);  // complete: whatever happened after does not matter
    } catch (const std::exception& e) {
      malformed = e.what();
    }
  }
  std::string why;
  if (c.killed) {
    why = "interrupted by " + signalName(stop) + ": killed (SIGKILL), not stopped " +
          fixedNumber(options.grace_s, 1) + " s after the signal or at a second one";
  } else if (!have_status) {
    why = "the child process ended without a result (exit status unavailable)";
  } else if (WIFSIGNALED(status)) {
    why = "killed by " + describeSignal(WTERMSIG(status));
  } else if (WIFEXITED(status)) {
    why = "exited with status " + std::to_string(WEXITSTATUS(status)) + " without a result";
  } else {
    why = "ended without a result (wait status " + std::to_string(status) + ")";
  }
  if (!malformed.empty()) why += "; what it sent was not a result: " + malformed;
  ScenarioResult r = notCompleted(file, why);
  r.wall_s = secondsSince(c.start);
  return r;
}

BatchResult runForked(const std::vector<RunItem>& files, const RunItemFn& run_one,
                      const BatchOptions& options) {
  BatchResult out;
  out.results.resize(files.size());
  Reporter reporter(out, options.progress, options.seed_in_names);

  int wake[2];
  if (::pipe(wake) != 0) {
    throw std::runtime_error(std::string("hil run: cannot create a pipe: ") + std::strerror(errno));
  }
  struct WakeCloser {
    int* fds;
    ~WakeCloser() {
      ::close(fds[0]);
      ::close(fds[1]);
    }
  } wake_closer{wake};
  // Non-blocking on both ends: the handler must never block on a full pipe, and draining
  // must stop when it is empty.
  if (!setFlags(wake[0], true) || !setFlags(wake[1], true)) {
    throw std::runtime_error(std::string("hil run: cannot set up a pipe: ") + std::strerror(errno));
  }
  SignalScope signals(/*in_process=*/false, wake[1], /*watch_children=*/true);

  std::vector<Child> running;
  std::size_t next = 0;
  bool forwarded = false;
  bool killed_all = false;
  Clock::time_point deadline{};
  const unsigned jobs = options.jobs;

  // Starts files[next] in a child; returns "" or why it could not.
  const auto launch = [&]() -> std::string {
    int p[2];
    if (::pipe(p) != 0) return std::strerror(errno);
    if (!setFlags(p[0], true) || !setFlags(p[1], false)) {
      const int err = errno;
      ::close(p[0]);
      ::close(p[1]);
      return std::strerror(err);
    }
    flushStdio();
    if (options.progress != nullptr) options.progress->flush();
    // Blocked across fork() so that no handler runs in the child before it has dropped the
    // parent's self-pipe and reset the flags.
    sigset_t block;
    sigset_t old;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGCHLD);
    pthread_sigmask(SIG_BLOCK, &block, &old);
    const pid_t pid = ::fork();
    if (pid == 0) {
      g_wake_fd.store(-1);
      g_stop_signal.store(0);
      g_signal_count.store(0);
      g_second_ends_process.store(0);
      signals.restoreChildSignalInChild();
      // Other children's pipes: a copy held here would keep their parent from seeing end
      // of file when they die.
      ::close(p[0]);
      ::close(wake[0]);
      ::close(wake[1]);
      for (const Child& other : running) {
        if (other.fd >= 0) ::close(other.fd);
      }
      childMain(p[1], files[next], run_one, old);
    }
    const int err = errno;
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
    ::close(p[1]);
    if (pid < 0) {
      ::close(p[0]);
      return std::strerror(err);
    }
    Child c;
    c.pid = pid;
    c.fd = p[0];
    c.index = next;
    c.start = Clock::now();
    running.push_back(std::move(c));
    return {};
  };

  for (;;) {
    const int stop = g_stop_signal.load();
    if (stop != 0 && !forwarded) {
      forwarded = true;
      deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(std::max(0.0, options.grace_s)));
      for (const Child& c : running) ::kill(c.pid, stop);
    }
    if (forwarded && !killed_all && (g_signal_count.load() >= 2 || Clock::now() >= deadline)) {
      killed_all = true;
      for (Child& c : running) {
        ::kill(c.pid, SIGKILL);
        c.killed = true;
      }
    }
    while (stop == 0 && running.size() < jobs && next < files.size()) {
      const std::string error = launch();
      if (error.empty()) {
        ++next;
      } else if (running.empty()) {
        reporter.finish(next, notCompleted(files[next], "could not start a process: " + error));
        ++next;
      } else {
        break;  // e.g. EAGAIN: too many processes; try again when one of ours has ended
      }
    }
    if (running.empty()) break;

    std::vector<pollfd> fds;
    fds.push_back({wake[0], POLLIN, 0});
    for (const Child& c : running) fds.push_back({c.fd, POLLIN, 0});  // fd -1: ignored by poll
    // A 1 s tick as a safety net (a lost wake-up cannot stall the loop for longer); until the
    // grace deadline when children have been asked to stop.
    int timeout_ms = 1000;
    if (forwarded && !killed_all) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      timeout_ms = static_cast<int>(std::clamp<long long>(left + 1, 0, 1000));
    }
    if (::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
      // Cannot wait any more (ENOMEM): end the children rather than leave them behind.
      const std::string why = std::string("poll failed: ") + std::strerror(errno);
      for (Child& c : running) {
        ::kill(c.pid, SIGKILL);
        c.killed = true;
      }
      for (Child& c : running) {
        int status = 0;
        while (::waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {}
        if (c.fd >= 0) ::close(c.fd);
        reporter.finish(c.index, notCompleted(files[c.index], why));
      }
      running.clear();
      break;
    }
    {
      char buf[256];
      while (::read(wake[0], buf, sizeof buf) > 0) {}
    }
    for (std::size_t i = running.size(); i-- > 0;) {
      Child& c = running[i];
      drain(c);
      int status = 0;
      const pid_t w = ::waitpid(c.pid, &status, WNOHANG);
      if (w == 0 || (w < 0 && errno == EINTR)) continue;  // still running (or ask again)
      const bool have_status = w == c.pid;
      // It has exited: whatever it wrote is in the pipe now. A grandchild that inherited the
      // write end may keep it open, so read what is there rather than wait for end of file.
      drain(c);
      if (c.fd >= 0) {
        ::close(c.fd);
        c.fd = -1;
      }
      reporter.finish(c.index, collect(c, files[c.index], have_status, status, stop, options));
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
    }
  }
  out.interrupted_by = g_stop_signal.load();
  reporter.fillNotRun(files, out.interrupted_by);
  return out;
}

}  // namespace

BatchResult runBatch(const std::vector<RunItem>& runs, const RunItemFn& run_one,
                     const BatchOptions& options) {
  if (options.jobs == 0) throw std::invalid_argument("hil run: --jobs must be at least 1");
  if (!run_one) throw std::invalid_argument("runBatch: no function to run the files with");
  if (options.jobs == 1 && !options.isolate) return runInProcess(runs, run_one, options);
  return runForked(runs, run_one, options);
}

BatchResult runBatch(const std::vector<fs::path>& files, const RunOne& run_one,
                     const BatchOptions& options) {
  if (!run_one) throw std::invalid_argument("runBatch: no function to run the files with");
  std::vector<RunItem> runs;
  runs.reserve(files.size());
  for (const fs::path& f : files) runs.push_back({f, std::nullopt});
  return runBatch(
      runs, [&run_one](const RunItem& item) { return run_one(item.file); }, options);
}

BatchResult runBatch(const std::vector<fs::path>& files, unsigned jobs, const RunOne& run_one,
                     std::ostream* progress) {
  BatchOptions options;
  options.jobs = jobs;
  options.progress = progress;
  return runBatch(files, run_one, options);
}

}  // namespace hil::cli
