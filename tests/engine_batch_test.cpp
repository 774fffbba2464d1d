// hil/cli/batch: --shard K/N, the child -> parent result format, and runBatch in process
// and in child processes: input order, crashes, exceptions, SIGINT/SIGTERM.
#include <signal.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hil/cli/batch.hpp"

namespace fs = std::filesystem;
using hil::cli::BatchOptions;
using hil::cli::BatchResult;
using hil::engine::CriterionResult;
using hil::engine::Figure;
using hil::engine::ScenarioResult;

namespace {

std::vector<fs::path> paths(std::initializer_list<const char*> names) {
  std::vector<fs::path> v;
  for (const char* n : names) v.emplace_back(n);
  return v;
}

std::vector<std::string> strings(const std::vector<fs::path>& files) {
  std::vector<std::string> v;
  for (const auto& f : files) v.push_back(f.string());
  return v;
}

// Doubles compared by bit pattern: NaN == NaN, -0 != +0. That is what "exact" means here.
bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void expectSameFigures(const std::vector<Figure>& a, const std::vector<Figure>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_TRUE(same(a[i].value, b[i].value))
        << a[i].name << ": " << a[i].value << " vs " << b[i].value;
    EXPECT_EQ(a[i].unit, b[i].unit);
  }
}

void expectSameResult(const ScenarioResult& a, const ScenarioResult& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.file, b.file);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.completed, b.completed);
  EXPECT_EQ(a.negative_control, b.negative_control);
  EXPECT_EQ(a.error, b.error);
  EXPECT_TRUE(same(a.duration_s, b.duration_s));
  EXPECT_TRUE(same(a.simulated_s, b.simulated_s));
  EXPECT_TRUE(same(a.wall_s, b.wall_s));
  EXPECT_EQ(a.recording, b.recording);
  EXPECT_EQ(a.recording_error, b.recording_error);
  expectSameFigures(a.figures, b.figures);
  ASSERT_EQ(a.criteria.size(), b.criteria.size());
  for (std::size_t i = 0; i < a.criteria.size(); ++i) {
    const CriterionResult& x = a.criteria[i];
    const CriterionResult& y = b.criteria[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.type, y.type);
    EXPECT_EQ(x.description, y.description);
    EXPECT_EQ(x.passed, y.passed);
    EXPECT_EQ(x.expect_fail, y.expect_fail);
    EXPECT_EQ(x.expected, y.expected);
    EXPECT_EQ(x.actual, y.actual);
    ASSERT_EQ(x.t.has_value(), y.t.has_value());
    if (x.t) {
      EXPECT_TRUE(same(*x.t, *y.t));
    }
    expectSameFigures(x.figures, y.figures);
    EXPECT_EQ(x.line, y.line);
    EXPECT_EQ(x.column, y.column);
  }
}

void sleepFor(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

// Dies the way a crashing scenario would, without a core file and without a sanitizer's
// SIGSEGV handler turning the signal into an exit status.
[[noreturn]] void crash(int sig) {
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);
  ::signal(sig, SIG_DFL);
  if (sig == SIGABRT) std::abort();
  ::raise(sig);
  std::_Exit(99);  // not reached
}

bool dispositionIsDefault(int sig) {
  struct sigaction sa {};
  ::sigaction(sig, nullptr, &sa);
  return sa.sa_handler == SIG_DFL;
}

}  // namespace

// ---- shard ------------------------------------------------------------------------------

TEST(Shard, ParsesKOverN) {
  const auto s = hil::cli::parseShard("3/4");
  EXPECT_EQ(s.index, 3u);
  EXPECT_EQ(s.count, 4u);
  EXPECT_EQ(hil::cli::parseShard("1/1").index, 1u);
  EXPECT_EQ(hil::cli::parseShard("12/12").count, 12u);
  EXPECT_EQ(hil::cli::parseShard("007/10").index, 7u);
}

TEST(Shard, ParseErrorsSayWhatIsWrong) {
  const auto message = [](const std::string& text) -> std::string {
    try {
      (void)hil::cli::parseShard(text);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(message("0/4"), "invalid shard '0/4': shards are numbered from 1 (K must be 1..4)");
  EXPECT_EQ(message("5/4"), "invalid shard '5/4': there are only 4 shards (K must be 1..4)");
  EXPECT_EQ(message("2/1"), "invalid shard '2/1': there is only 1 shard (K must be 1..1)");
  EXPECT_EQ(message("1/0"), "invalid shard '1/0': N, the number of shards, must be at least 1");
  EXPECT_EQ(message("0/0"), "invalid shard '0/0': N, the number of shards, must be at least 1");
  EXPECT_EQ(message("99999999999999999999999/4"),
            "invalid shard '99999999999999999999999/4': number too large");
  const std::string junk =
      "expected K/N, two whole numbers with 1 <= K <= N (e.g. 2/4: the second of 4 shards)";
  for (const char* text : {"", "/", "1/", "/4", "a/4", "1/4x", " 1/4", "1/4 ", "+1/4", "-1/4",
                           "1/2/3", "1.5/4", "14", "0x1/4", "1\\4"}) {
    EXPECT_EQ(message(text), "invalid shard '" + std::string(text) + "': " + junk) << text;
  }
  // Text from the command line is made safe before it is printed.
  EXPECT_EQ(message("\x1b[2J"), "invalid shard '\\x1b[2J': " + junk);
}

TEST(Shard, RoundRobinOverTheSortedList) {
  // Given in a scrambled order; sorted they are a0 .. a9, dealt out 0,1,2,0,1,2,...
  const auto files = paths({"a7", "a2", "a9", "a0", "a4", "a1", "a8", "a3", "a6", "a5"});
  EXPECT_EQ(strings(hil::cli::shard(files, 1, 3)),
            (std::vector<std::string>{"a0", "a3", "a6", "a9"}));
  EXPECT_EQ(strings(hil::cli::shard(files, 2, 3)), (std::vector<std::string>{"a1", "a4", "a7"}));
  EXPECT_EQ(strings(hil::cli::shard(files, 3, 3)), (std::vector<std::string>{"a2", "a5", "a8"}));
  EXPECT_EQ(strings(hil::cli::shard(files, 1, 1)).size(), 10u);
  // Paths order by component: "ci/b.yaml" ("ci" < "ci-x") before "ci-x/a.yaml", though the
  // plain strings would order the other way ('-' is 0x2D, '/' is 0x2F).
  EXPECT_EQ(strings(hil::cli::shard(paths({"ci-x/a.yaml", "ci/b.yaml"}), 1, 2)),
            (std::vector<std::string>{"ci/b.yaml"}));
  EXPECT_THROW((void)hil::cli::shard(files, 0, 3), std::invalid_argument);
  EXPECT_THROW((void)hil::cli::shard(files, 4, 3), std::invalid_argument);
  EXPECT_THROW((void)hil::cli::shard(files, 1, 0), std::invalid_argument);
}

TEST(Shard, EveryFileInExactlyOneShardWhateverTheInputOrder) {
  std::vector<fs::path> files;
  for (const char* dir : {"scenarios/ci", "scenarios/safety", "scenarios/bench", "other"}) {
    for (int i = 0; i < 9; ++i)
      files.emplace_back(std::string(dir) + "/s" + std::to_string(i) + ".yaml");
  }
  files.emplace_back("scenarios/ci/s3.yaml");  // named twice: both copies are run, once each
  std::mt19937 rng(1234);
  for (std::size_t n : {1u, 2u, 3u, 5u, 7u, 37u, 50u}) {
    std::vector<std::vector<std::string>> reference;
    for (std::size_t k = 1; k <= n; ++k) reference.push_back(strings(hil::cli::shard(files, k, n)));
    std::multiset<std::string> all;
    std::size_t smallest = files.size();
    std::size_t largest = 0;
    for (const auto& s : reference) {
      all.insert(s.begin(), s.end());
      smallest = std::min(smallest, s.size());
      largest = std::max(largest, s.size());
    }
    const auto expected = strings(files);
    EXPECT_EQ(all, std::multiset<std::string>(expected.begin(), expected.end())) << n << " shards";
    EXPECT_LE(largest - smallest, 1u) << n << " shards";
    for (int trial = 0; trial < 5; ++trial) {
      auto shuffled = files;
      std::shuffle(shuffled.begin(), shuffled.end(), rng);
      for (std::size_t k = 1; k <= n; ++k) {
        EXPECT_EQ(strings(hil::cli::shard(shuffled, k, n)), reference[k - 1]) << k << "/" << n;
      }
    }
  }
}

// ---- serialization ----------------------------------------------------------------------

namespace {

ScenarioResult richResult() {
  ScenarioResult r;
  r.name = "n\"a'm<e>\n\ttabs & \xC3\xA9\xE5\x8A\x9B";
  r.file = std::string("with\0nul.yaml", 13);
  r.seed = 18446744073709551615ull;
  r.completed = false;
  r.error = "line 1\nline 2\r\n\x01\xFF";
  r.duration_s = 20.0;
  r.simulated_s = std::nan("");
  r.wall_s = -0.0;
  r.recording = "";
  r.negative_control = true;
  r.recording_error = "the recording stopped at t = 1.234 s: write to 'x' failed: File too large";
  r.figures = {{"", HUGE_VAL, ""},
               {"neg inf", -HUGE_VAL, "m"},
               {"tiny", 5e-324, "s"},
               {"nan with payload", std::bit_cast<double>(0x7ff8000000000abcull), "?"}};
  CriterionResult with_t;
  with_t.id = "stops";
  with_t.type = "reflex";
  with_t.description = "";
  with_t.passed = true;
  with_t.expect_fail = true;
  with_t.expected = "\"quoted\"";
  with_t.actual = "";
  with_t.t = 0.1 + 0.2;
  with_t.figures = {{"x", 1.0, "N"}};
  with_t.line = -1;
  with_t.column = 2147483647;
  CriterionResult without_t;
  without_t.id = "";
  without_t.passed = false;
  without_t.t = std::nullopt;
  r.criteria = {with_t, without_t};
  return r;
}

}  // namespace

TEST(ResultWire, EmptyResultLayoutByHand) {
  // Payload: name, file (8 + 8: empty strings), seed (8), completed (1), error (8), three
  // doubles (24), criteria count (8), figures count (8), recording (8), negative_control (1),
  // recording_error (8) = 90 bytes.
  const std::string bytes = hil::cli::serializeResult(ScenarioResult{});
  ASSERT_EQ(bytes.size(), 8u + 8u + 90u);
  EXPECT_EQ(bytes.substr(0, 8), "HILRES01");
  EXPECT_EQ(bytes.substr(8, 8), std::string("\x5a\0\0\0\0\0\0\0", 8));  // 90, little-endian
  EXPECT_EQ(bytes.substr(16), std::string(90, '\0'));                   // every field zero or empty
  ScenarioResult seeded;
  seeded.seed = 0x0102030405060708ull;
  seeded.completed = true;
  EXPECT_EQ(hil::cli::serializeResult(seeded).substr(16 + 16, 9),
            "\x08\x07\x06\x05\x04\x03\x02\x01\x01");
}

TEST(ResultWire, ManySmallestCriteriaFitTheSizeBound) {
  // An empty criterion takes 59 bytes: id, type, description, expected, actual (5 x 8),
  // passed, has_t and expect_fail (3), an empty figure list (8), line and column (2 x 4). A record of
  // nothing but such criteria must pass the decoder's "count fits in the rest" check.
  ScenarioResult r;
  r.criteria.resize(1000);
  const std::string bytes = hil::cli::serializeResult(r);
  EXPECT_EQ(bytes.size(), 8u + 8u + 90u + 1000u * 59u);
  EXPECT_EQ(hil::cli::deserializeResult(bytes).criteria.size(), 1000u);
}

TEST(ResultWire, RoundTripIsExact) {
  const ScenarioResult r = richResult();
  expectSameResult(hil::cli::deserializeResult(hil::cli::serializeResult(r)), r);
  expectSameResult(hil::cli::deserializeResult(hil::cli::serializeResult(ScenarioResult{})),
                   ScenarioResult{});
}

TEST(ResultWire, EveryTruncationAndCorruptionIsRefused) {
  const std::string bytes = hil::cli::serializeResult(richResult());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_THROW((void)hil::cli::deserializeResult(bytes.substr(0, n)), std::runtime_error) << n;
  }
  EXPECT_THROW((void)hil::cli::deserializeResult(bytes + "x"), std::runtime_error);
  std::string magic = bytes;
  magic[0] = 'X';
  EXPECT_THROW((void)hil::cli::deserializeResult(magic), std::runtime_error);
  // completed is the byte after name, file and seed of an empty result (offset 16 + 24).
  std::string flag = hil::cli::serializeResult(ScenarioResult{});
  flag[16 + 24] = 2;
  try {
    (void)hil::cli::deserializeResult(flag);
    FAIL() << "a boolean of 2 was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "malformed result record at byte 24: a boolean is 2");
  }
  // A name length of 2^63 must not make the reader allocate: refused as longer than the rest.
  std::string huge = hil::cli::serializeResult(ScenarioResult{});
  huge[16 + 7] = '\x80';
  EXPECT_THROW((void)hil::cli::deserializeResult(huge), std::runtime_error);
}

// ---- runBatch -----------------------------------------------------------------------------

namespace {

// A deterministic result from the file name alone, so every way of running gives the same;
// the sleep makes later files finish first with several jobs.
ScenarioResult fakeRun(const fs::path& file) {
  const std::string stem = file.stem().string();
  const int n = std::stoi(stem.substr(1));
  sleepFor(0.02 * (6 - n));
  ScenarioResult r;
  r.name = stem;
  r.file = file.string();
  r.seed = static_cast<std::uint64_t>(n) * 1000003u;
  r.completed = true;
  r.duration_s = n;
  r.simulated_s = n;
  r.wall_s = 0.5 * n;
  r.figures = {{"rtf", n % 2 == 0 ? std::nan("") : 2.0, ""}};
  for (int i = 0; i <= n % 3; ++i) {
    CriterionResult c;
    c.id = "c" + std::to_string(i);
    c.type = "signal";
    c.passed = (n + i) % 4 != 0;
    c.expected = "<= " + std::to_string(i);
    c.actual = std::string(static_cast<std::size_t>(i), '\n') + "\"x\"";
    if (i % 2 == 0) c.t = 0.25 * i;
    c.line = i + 1;
    r.criteria.push_back(c);
  }
  return r;
}

}  // namespace

TEST(RunBatch, JobsOneAndThreeAndIsolatedGiveTheSameResultsInInputOrder) {
  const auto files =
      paths({"dir/s1.yaml", "dir/s2.yaml", "dir/s3.yaml", "dir/s4.yaml", "dir/s5.yaml"});
  BatchOptions one;
  const BatchResult a = hil::cli::runBatch(files, fakeRun, one);
  BatchOptions isolated;
  isolated.isolate = true;
  const BatchResult b = hil::cli::runBatch(files, fakeRun, isolated);
  std::ostringstream progress;
  BatchOptions three;
  three.jobs = 3;
  three.progress = &progress;
  const BatchResult c = hil::cli::runBatch(files, fakeRun, three);
  ASSERT_EQ(a.results.size(), files.size());
  ASSERT_EQ(b.results.size(), files.size());
  ASSERT_EQ(c.results.size(), files.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    SCOPED_TRACE(files[i].string());
    EXPECT_EQ(a.results[i].name, "s" + std::to_string(i + 1));  // input order
    expectSameResult(a.results[i], fakeRun(files[i]));
    expectSameResult(b.results[i], a.results[i]);
    expectSameResult(c.results[i], a.results[i]);
  }
  EXPECT_EQ(a.interrupted_by, 0);
  EXPECT_EQ(c.interrupted_by, 0);
  // One progress line per file, numbered in finishing order; s1 sleeps longest and (with
  // three jobs) cannot finish first.
  std::vector<std::string> lines;
  std::istringstream in(progress.str());
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u) << progress.str();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i].rfind("[" + std::to_string(i + 1) + "/5] s", 0), 0u) << lines[i];
  }
  EXPECT_EQ(lines[0].find("[1/5] s1 "), std::string::npos);
  // s4: n % 3 = 1 -> criteria c0 (passed: (4+0) % 4 != 0 is false) and c1 (passed); wall 2.0.
  bool found_s4 = false;
  for (const auto& l : lines)
    found_s4 = found_s4 || l.find("] s4 FAIL 2.0 s (1 of 2 criteria failed)") != std::string::npos;
  EXPECT_TRUE(found_s4) << progress.str();
}

TEST(RunBatch, ResultsLargerThanAPipeBufferArriveWhole) {
  const auto big = [](const fs::path& file) {
    ScenarioResult r;
    r.name = file.stem().string();
    r.completed = true;
    r.error = std::string(3'000'000, 'e');  // far beyond the 64 KiB a pipe holds
    r.criteria.resize(20'000);
    for (std::size_t i = 0; i < r.criteria.size(); ++i) r.criteria[i].id = std::to_string(i);
    return r;
  };
  const BatchResult b = hil::cli::runBatch(paths({"a.yaml", "b.yaml"}), 2, big);
  ASSERT_EQ(b.results.size(), 2u);
  for (const auto& r : b.results) {
    EXPECT_EQ(r.error.size(), 3'000'000u);
    ASSERT_EQ(r.criteria.size(), 20'000u);
    EXPECT_EQ(r.criteria[19'999].id, "19999");
  }
}

TEST(RunBatch, ChildrenThatDieOrThrowGiveNotCompletedResultsWithTheReason) {
  const auto files = paths({"x/ok-1.yaml", "x/abort.yaml", "x/segv.yaml", "x/exit3.yaml",
                            "x/throw.yaml", "x/ok-2.yaml"});
  const auto run = [](const fs::path& file) -> ScenarioResult {
    const std::string stem = file.stem().string();
    if (stem == "abort") crash(SIGABRT);
    if (stem == "segv") crash(SIGSEGV);
    if (stem == "exit3") ::_exit(3);
    if (stem == "throw") throw std::runtime_error("world file vanished");
    ScenarioResult r;
    r.name = "scenario " + stem;
    r.file = file.string();
    r.completed = true;
    return r;
  };
  const BatchResult b = hil::cli::runBatch(files, 3, run);
  ASSERT_EQ(b.results.size(), 6u);
  EXPECT_EQ(b.results[0].name, "scenario ok-1");
  EXPECT_TRUE(b.results[0].passed());
  EXPECT_EQ(b.results[5].name, "scenario ok-2");
  EXPECT_TRUE(b.results[5].passed());
  const auto expectBroken = [&](std::size_t i, const std::string& name, const std::string& error) {
    const ScenarioResult& r = b.results[i];
    EXPECT_FALSE(r.completed) << name;
    EXPECT_FALSE(r.passed()) << name;
    EXPECT_EQ(r.name, name);  // the file's stem: the child never said
    EXPECT_EQ(r.file, files[i].string());
    EXPECT_EQ(r.error, error);
    EXPECT_GE(r.wall_s, 0.0);
  };
  expectBroken(1, "abort", "killed by signal 6 (SIGABRT)");
  expectBroken(2, "segv", "killed by signal 11 (SIGSEGV)");
  expectBroken(3, "exit3", "exited with status 3 without a result");
  expectBroken(4, "throw", "exception: world file vanished");
  EXPECT_EQ(b.interrupted_by, 0);
  EXPECT_TRUE(dispositionIsDefault(SIGCHLD));  // restored

  // In process, an exception is caught the same way (a crash would end this test).
  const BatchResult in = hil::cli::runBatch(paths({"x/throw.yaml", "x/ok.yaml"}), 1, run);
  EXPECT_EQ(in.results[0].error, "exception: world file vanished");
  EXPECT_EQ(in.results[0].name, "throw");
  EXPECT_TRUE(in.results[1].passed());
}

TEST(RunBatch, ProgressLineFormat) {
  ScenarioResult r;
  r.name = "push-reflex";
  r.completed = true;
  r.wall_s = 2.06;
  EXPECT_EQ(hil::cli::progressLine(3, 15, r), "[3/15] push-reflex PASS 2.1 s");
  r.criteria.resize(3);
  r.criteria[0].passed = true;
  EXPECT_EQ(hil::cli::progressLine(4, 15, r),
            "[4/15] push-reflex FAIL 2.1 s (2 of 3 criteria failed)");
  r.completed = false;
  r.error = "killed by signal 11 (SIGSEGV)";
  r.name = "bad\x1b";
  EXPECT_EQ(hil::cli::progressLine(5, 15, r),
            "[5/15] bad\\x1b FAIL 2.1 s (broke off: killed by signal 11 (SIGSEGV))");
  EXPECT_EQ(hil::cli::describeSignal(SIGTERM), "signal 15 (SIGTERM)");
  EXPECT_EQ(hil::cli::describeSignal(77), "signal 77");
}

TEST(RunBatch, RefusesZeroJobsAndAcceptsNoFiles) {
  EXPECT_THROW((void)hil::cli::runBatch(paths({"a"}), 0, fakeRun), std::invalid_argument);
  EXPECT_TRUE(hil::cli::runBatch({}, 1, fakeRun).results.empty());
  EXPECT_TRUE(hil::cli::runBatch({}, 4, fakeRun).results.empty());
}

// ---- signals ------------------------------------------------------------------------------

namespace {

// The roles a file plays in the interruption tests, by its stem.
ScenarioResult signalRole(const fs::path& file, double deadline_s) {
  const std::string stem = file.stem().string();
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  ScenarioResult r;
  r.name = stem;
  r.file = file.string();
  if (stem == "interrupter" || stem == "interrupter-twice-term") {
    // Tell the parent to stop, as a user's Ctrl-C (or CI's SIGTERM) would.
    const int sig = stem == "interrupter" ? SIGINT : SIGTERM;
    ::kill(::getppid(), sig);
    if (stem == "interrupter-twice-term") {
      sleepFor(0.1);
      ::kill(::getppid(), sig);
    }
  }
  if (stem == "stubborn") {
    // Ignores the request (an engine that never polls stopRequested()).
    while (elapsed() < deadline_s) sleepFor(0.01);
    r.completed = true;
    return r;
  }
  // Cooperative: break off when asked, as the engine is meant to.
  while (!hil::cli::stopRequested() && elapsed() < deadline_s) sleepFor(0.005);
  r.completed = !hil::cli::stopRequested();
  r.error = r.completed ? "" : "stopped by signal " + std::to_string(hil::cli::stopSignal());
  return r;
}

}  // namespace

TEST(RunBatch, SigintIsForwardedAndEveryResultStillReturned) {
  // Three run at once: "coop" and "stubborn" are running when "interrupter" (the third)
  // signals the parent; "later" must not be started.
  const auto files = paths({"coop.yaml", "stubborn.yaml", "interrupter.yaml", "later.yaml"});
  BatchOptions options;
  options.jobs = 3;
  options.grace_s = 0.5;
  const auto start = std::chrono::steady_clock::now();
  const BatchResult b = hil::cli::runBatch(
      files, [](const fs::path& f) { return signalRole(f, 20.0); }, options);
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(b.results.size(), 4u);
  EXPECT_EQ(b.interrupted_by, SIGINT);
  EXPECT_EQ(b.results[0].name, "coop");
  EXPECT_EQ(b.results[0].error, "stopped by signal " + std::to_string(SIGINT));
  EXPECT_EQ(b.results[1].name, "stubborn");
  EXPECT_FALSE(b.results[1].completed);
  EXPECT_EQ(b.results[1].error,
            "interrupted by SIGINT: killed (SIGKILL), not stopped 0.5 s after the signal or at a "
            "second one");
  EXPECT_EQ(b.results[2].error, "stopped by signal " + std::to_string(SIGINT));
  EXPECT_EQ(b.results[3].name, "later");
  EXPECT_EQ(b.results[3].file, "later.yaml");
  EXPECT_EQ(b.results[3].error, "not run: interrupted by SIGINT");
  EXPECT_LT(took, 10.0);  // the stubborn child was killed after the grace period, not waited for
  EXPECT_TRUE(dispositionIsDefault(SIGINT));  // this process is as it was before
  EXPECT_TRUE(dispositionIsDefault(SIGTERM));
}

TEST(RunBatch, SecondSigtermKillsAtOnce) {
  const auto files = paths({"stubborn.yaml", "interrupter-twice-term.yaml"});
  BatchOptions options;
  options.jobs = 2;
  options.grace_s = 60.0;  // so only the second signal can explain a quick end
  const auto start = std::chrono::steady_clock::now();
  const BatchResult b = hil::cli::runBatch(
      files, [](const fs::path& f) { return signalRole(f, 30.0); }, options);
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(b.interrupted_by, SIGTERM);
  EXPECT_EQ(b.results[0].error,
            "interrupted by SIGTERM: killed (SIGKILL), not stopped 60.0 s after the signal or at a "
            "second one");
  EXPECT_LT(took, 10.0);
  EXPECT_TRUE(dispositionIsDefault(SIGTERM));
}

TEST(RunBatch, InProcessStopsBetweenFilesAndReportsTheRest) {
  // In process, RunOne itself sees the flag; the files after it are not run.
  const auto files = paths({"s1.yaml", "self.yaml", "s2.yaml"});
  const auto run = [](const fs::path& file) {
    if (file.stem() == "self") {
      ::raise(SIGINT);  // handled: sets the flag, does not end the process
      ScenarioResult r;
      r.name = "self";
      r.completed = false;
      r.error = hil::cli::stopRequested() ? "saw the stop" : "no stop seen";
      return r;
    }
    return fakeRun(file);
  };
  const BatchResult b = hil::cli::runBatch(files, 1, run);
  EXPECT_EQ(b.interrupted_by, SIGINT);
  expectSameResult(b.results[0], fakeRun(files[0]));
  EXPECT_EQ(b.results[1].error, "saw the stop");
  EXPECT_EQ(b.results[2].error, "not run: interrupted by SIGINT");
  EXPECT_EQ(b.results[2].name, "s2");
  EXPECT_TRUE(dispositionIsDefault(SIGINT));
  // A new batch starts with the flag cleared.
  const BatchResult again = hil::cli::runBatch(paths({"s3.yaml"}), 1, fakeRun);
  EXPECT_EQ(again.interrupted_by, 0);
  EXPECT_TRUE(again.results[0].completed);
}

TEST(RunBatch, AnIgnoredSigintStaysIgnored) {
  // A batch started in the background by a script (SIGINT ignored) must not start catching it.
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  struct sigaction old {};
  ::sigaction(SIGINT, &ignore, &old);
  const auto run = [](const fs::path& file) {
    ::raise(SIGINT);
    ScenarioResult r;
    r.name = file.stem().string();
    r.completed = !hil::cli::stopRequested();
    return r;
  };
  const BatchResult b = hil::cli::runBatch(paths({"a.yaml", "b.yaml"}), 1, run);
  struct sigaction now {};
  ::sigaction(SIGINT, &old, &now);
  EXPECT_EQ(now.sa_handler, SIG_IGN);
  EXPECT_EQ(b.interrupted_by, 0);
  EXPECT_TRUE(b.results[0].completed);
  EXPECT_TRUE(b.results[1].completed);
}
