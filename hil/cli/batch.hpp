// Running many scenario files: `--seeds` (each file once per seed), `--shard K/N` (which runs
// this CI job does), `--jobs N` (parallel child processes) and SIGINT/SIGTERM handling that
// still returns every result, so the caller can write the JUnit file after an interruption.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hil/engine/result.hpp"

namespace hil::cli {

using engine::CriterionResult;
using engine::Figure;
using engine::ScenarioResult;

// ---- sharding ---------------------------------------------------------------------------

/// Shard K of N, K counted from 1.
struct ShardSpec {
  std::size_t index{1};
  std::size_t count{1};
};

/// Parses "K/N": two decimal numbers without signs or spaces, 1 <= K <= N. Throws
/// std::invalid_argument with a message that names the text and says what is wrong
/// ("0/4: shards are numbered from 1", "5/4: there are only 4 shards", "a/4: expected K/N").
[[nodiscard]] ShardSpec parseShard(std::string_view text);

/// The files of shard `index` of `count` (1 <= index <= count, else std::invalid_argument).
///
/// Rule: sort the paths (std::filesystem::path ordering: component by component, each
/// compared byte by byte, so no locale or file system is involved), then deal them out
/// round-robin: the i-th path of the sorted list (from 0) belongs to shard (i mod N) + 1. The
/// result is in sorted order. So every file is in exactly one shard, shard sizes differ by at
/// most one, and the split depends only on the set of paths as given: not on their order, the
/// machine, or the files' contents. Give the same relative paths on every CI job (e.g.
/// `hil run scenarios --shard 2/4`). Adding a file can move others to another shard; that is
/// the price of balanced shards.
[[nodiscard]] std::vector<std::filesystem::path> shard(std::vector<std::filesystem::path> files,
                                                       std::size_t index, std::size_t count);
[[nodiscard]] std::vector<std::filesystem::path> shard(std::vector<std::filesystem::path> files,
                                                       ShardSpec spec);

// ---- seed sweeps ------------------------------------------------------------------------

/// The most seeds one `--seeds` may name: a sweep is files x seeds runs, so a typo such as
/// 1-100000000 is refused rather than started.
inline constexpr std::size_t kMaxSeeds = 100000;

/// Parses `--seeds`: a comma-separated list of items, each a seed N or an inclusive range A-B
/// (A <= B), in decimal digits without signs or spaces (e.g. "1-10", "1,3,5", "1-3,7"). Returns
/// the seeds in ascending order. Throws std::invalid_argument with a message that names the
/// text and the item and says what is wrong: an empty list or item ("1,,2"), a reversed range
/// ("5-3"), a seed named twice ("1-3,2": two runs of one seed give one result twice and the
/// same file names), a number that does not fit 64 bits, more than kMaxSeeds seeds.
[[nodiscard]] std::vector<std::uint64_t> parseSeedList(std::string_view text);

/// One run of a batch: a scenario file and the seed that replaces the file's own (none: the
/// file's own seed).
struct RunItem {
  std::filesystem::path file;
  std::optional<std::uint64_t> seed;
};

/// Every file once per seed, file-major (the files in the order given, each with every seed in
/// the order given); `seeds` empty: each file once with its own seed (seed = none).
[[nodiscard]] std::vector<RunItem> sweepRuns(const std::vector<std::filesystem::path>& files,
                                             const std::vector<std::uint64_t>& seeds);

/// The runs of shard `spec.index` of `spec.count`. Rule: sort the runs by file (as shard()
/// sorts files) and then by seed (none first, then ascending), and deal them out round-robin:
/// the i-th run of that order (from 0) belongs to shard (i mod N) + 1; the result is in that
/// order. Without seeds (or with one) this is exactly shard() of the files. With S seeds the
/// i-th run is file i / S with the (i mod S)-th seed, so every (file, seed) pair is in exactly
/// one shard and shard sizes differ by at most one. Throws std::invalid_argument for a bad
/// spec (as shard()).
[[nodiscard]] std::vector<RunItem> shardRuns(std::vector<RunItem> runs, ShardSpec spec);

// ---- running ----------------------------------------------------------------------------

/// Runs one scenario file. Called in the calling process (jobs 1) or in a child process.
/// It should poll stopRequested() and break off (completed = false) when it turns true.
/// An exception it throws becomes a not-completed result with the exception's message.
using RunOne = std::function<ScenarioResult(const std::filesystem::path&)>;
/// Runs one run of a batch (a file with its seed); the same rules as RunOne.
using RunItemFn = std::function<ScenarioResult(const RunItem&)>;

struct BatchOptions {
  /// Files run at the same time. 1: one after the other in this process (a crash takes the
  /// process down, a debugger sees everything); more: each file in its own child process.
  unsigned jobs{1};
  /// Fork a child per file even with jobs == 1, so a crash costs only that file's result.
  bool isolate{false};
  /// One line per finished file (`[3/15] name PASS 2.1 s`), or none when null. The caller
  /// chooses, e.g. &std::cerr when isatty(STDERR_FILENO).
  std::ostream* progress{nullptr};
  /// Progress lines name each run `name[seed=N]` (a seed sweep; see report/sweep.hpp).
  bool seed_in_names{false};
  /// [s] After SIGINT/SIGTERM is forwarded, children still running after this long are
  /// killed (SIGKILL). A second SIGINT/SIGTERM kills them at once.
  double grace_s{5.0};
};

struct BatchResult {
  /// One per run, in the order of the runs (files), whatever order they finished in.
  std::vector<ScenarioResult> results;
  /// SIGINT or SIGTERM when one arrived during the batch (files not started then are
  /// reported as not completed, "not run: interrupted by SIGINT"); 0 otherwise.
  int interrupted_by{0};
};

/// Runs `run_one` for every file (see BatchOptions). While it runs, SIGINT and SIGTERM are
/// caught: no new file is started, the signal is forwarded to the running children (in-process:
/// stopRequested() turns true), what they return is collected, and runBatch returns normally;
/// the previous signal dispositions are restored before it returns. In-process, a second
/// signal ends the process the default way. A child that dies without sending a result (a
/// signal, a crash, exit) gives a not-completed result named after the file's stem, with the
/// reason ("killed by signal 11 (SIGSEGV)", "exited with status 3 without a result").
/// Throws std::invalid_argument when jobs is 0. A run that never produced a result carries
/// its run's seed (0 for a file's own seed, which only RunOne reads).
[[nodiscard]] BatchResult runBatch(const std::vector<RunItem>& runs, const RunItemFn& run_one,
                                   const BatchOptions& options);
/// The same for files, each run once with its own seed.
[[nodiscard]] BatchResult runBatch(const std::vector<std::filesystem::path>& files,
                                   const RunOne& run_one, const BatchOptions& options);
/// The same with only jobs and the progress stream chosen.
[[nodiscard]] BatchResult runBatch(const std::vector<std::filesystem::path>& files, unsigned jobs,
                                   const RunOne& run_one, std::ostream* progress = nullptr);

/// True once SIGINT or SIGTERM arrived during runBatch (in the process that runs RunOne: the
/// calling process with jobs 1, the child otherwise). Async-signal-safe; cheap enough to poll
/// every simulation cycle (one relaxed atomic load).
[[nodiscard]] bool stopRequested() noexcept;
/// The signal behind stopRequested(), or 0.
[[nodiscard]] int stopSignal() noexcept;

/// "signal 11 (SIGSEGV)"; "signal 77" for numbers without a known name.
[[nodiscard]] std::string describeSignal(int signal_number);

/// "[3/15] name PASS 2.1 s", with " (1 of 3 criteria failed)" or " (broke off: why)" after a
/// failure; text from the result is made terminal-safe. `seed_in_name`: "name[seed=N]".
[[nodiscard]] std::string progressLine(std::size_t done, std::size_t total,
                                       const ScenarioResult& result, bool seed_in_name = false);

// ---- the child -> parent wire format ------------------------------------------------------

/// Binary, exact (doubles as their IEEE bit patterns: NaN, -0 and infinities survive; strings
/// as byte counts + bytes: any byte, NUL included). Layout: the 8 bytes "HILRES01", the
/// payload's length (u64), the payload. Integers little-endian. Payload, in order: name,
/// file, seed (u64), completed (u8 0/1), error, duration_s, simulated_s, wall_s (f64),
/// criteria (u64 count, each: id, type, description, passed (u8), expected, actual, has_t
/// (u8) and t (f64, present only when has_t is 1), figures, line, column (i32)), figures
/// (u64 count, each: name, value (f64), unit), recording. Strings: u64 length + bytes.
/// A field added to ScenarioResult or CriterionResult must be added here and in
/// deserializeResult (a static_assert on their sizes in batch.cpp is there to remind you).
[[nodiscard]] std::string serializeResult(const ScenarioResult& result);

/// The inverse. Throws std::runtime_error on anything but one complete, well-formed record
/// (wrong magic, truncated, a length beyond the data, a bool other than 0/1, bytes left over).
[[nodiscard]] ScenarioResult deserializeResult(std::string_view bytes);

}  // namespace hil::cli
