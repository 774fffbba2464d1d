// Seed sweeps (`hil run --seeds`): the seed list's grammar and errors, the split of the
// file x seed pairs over shards, and the grouping of a sweep's results in the summary, the JUnit
// and the JSON documents (hil/report/sweep.hpp), against values worked out by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hil/cli/batch.hpp"
#include "hil/report/json_report.hpp"
#include "hil/report/junit.hpp"
#include "hil/report/summary.hpp"
#include "hil/report/sweep.hpp"

namespace fs = std::filesystem;
using hil::cli::parseSeedList;
using hil::cli::RunItem;
using hil::engine::CriterionResult;
using hil::engine::ScenarioResult;
using Seeds = std::vector<std::uint64_t>;

namespace {

// The message of the invalid_argument `text` throws, or "" when it parses.
std::string seedError(const std::string& text) {
  try {
    (void)parseSeedList(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SeedList, RangesListsAndMixes) {
  EXPECT_EQ(parseSeedList("7"), (Seeds{7}));
  EXPECT_EQ(parseSeedList("1-3"), (Seeds{1, 2, 3}));
  EXPECT_EQ(parseSeedList("1,3,5"), (Seeds{1, 3, 5}));
  EXPECT_EQ(parseSeedList("1-3,7"), (Seeds{1, 2, 3, 7}));
  EXPECT_EQ(parseSeedList("9,0-1"), (Seeds{0, 1, 9}));  // ascending, whatever the order given
  EXPECT_EQ(parseSeedList("4-4"), (Seeds{4}));
  EXPECT_EQ(parseSeedList("18446744073709551615"), (Seeds{18446744073709551615ULL}));  // 2^64-1
  EXPECT_EQ(parseSeedList("18446744073709551614-18446744073709551615"),
            (Seeds{18446744073709551614ULL, 18446744073709551615ULL}));  // no wrap at the top
  EXPECT_EQ(parseSeedList("1-100000").size(), 100000u);                  // kMaxSeeds exactly
}

TEST(SeedList, ErrorsNameTheItemAndTheReason) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no seeds"},
      {"1,,2", "an empty item"},
      {"1,", "an empty item"},
      {",1", "an empty item"},
      {"5-3", "'5-3': a range A-B needs A <= B"},
      {"1-3,2", "seed 2 is named twice"},
      {"3,3", "seed 3 is named twice"},
      {"a", "'a': expected seeds N or ranges A-B"},
      {"-1", "'-1': expected"},
      {"+1", "'+1': expected"},
      {" 1", "' 1': expected"},
      {"1-", "'1-': expected"},
      {"1-2-3", "'1-2-3': expected"},
      {"0x10", "'0x10': expected"},
      {"18446744073709551616", "a seed is at most 2^64 - 1"},
      {"1-100001", "more than 100000 seeds"},
      {"0-18446744073709551615", "more than 100000 seeds"},
      {"1-60000,100001-160000", "more than 100000 seeds"},
  };
  for (const auto& [text, why] : cases) {
    const std::string message = seedError(text);
    EXPECT_NE(message.find("invalid seed list '" + text + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(why), std::string::npos) << text << ": " << message;
  }
}

TEST(SweepRuns, FileMajorAndWithoutSeedsOneRunPerFile) {
  const std::vector<fs::path> files = {"b.yaml", "a.yaml"};
  const std::vector<RunItem> runs = hil::cli::sweepRuns(files, {2, 5});
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].file, "b.yaml");
  EXPECT_EQ(runs[0].seed, 2u);
  EXPECT_EQ(runs[1].seed, 5u);
  EXPECT_EQ(runs[3].file, "a.yaml");
  const std::vector<RunItem> own = hil::cli::sweepRuns(files, {});
  ASSERT_EQ(own.size(), 2u);
  EXPECT_FALSE(own[0].seed.has_value());
}

TEST(ShardRuns, EveryPairInExactlyOneShardCheckedByAnIndependentEnumeration) {
  std::vector<fs::path> files;
  for (const char* f : {"scenarios/safety/b.yaml", "scenarios/ci/z.yaml", "scenarios/ci/a.yaml",
                        "scenarios/ci-x/m.yaml", "other/q.yaml"}) {
    files.emplace_back(f);
  }
  const Seeds seeds = {1, 2, 3, 7};
  // The pairs, enumerated here without sweepRuns: every file with every seed.
  std::set<std::pair<std::string, std::uint64_t>> pairs;
  for (const fs::path& f : files) {
    for (std::uint64_t s : seeds) pairs.insert({f.string(), s});
  }
  ASSERT_EQ(pairs.size(), 20u);
  std::mt19937 rng(19);
  for (std::size_t n = 1; n <= 25; ++n) {
    std::multiset<std::pair<std::string, std::uint64_t>> seen;
    std::size_t smallest = pairs.size();
    std::size_t largest = 0;
    for (std::size_t k = 1; k <= n; ++k) {
      auto shuffled = files;
      std::shuffle(shuffled.begin(), shuffled.end(), rng);  // the split ignores the order given
      const std::vector<RunItem> mine =
          hil::cli::shardRuns(hil::cli::sweepRuns(shuffled, seeds), {k, n});
      for (const RunItem& r : mine) {
        ASSERT_TRUE(r.seed.has_value());
        seen.insert({r.file.string(), *r.seed});
      }
      smallest = std::min(smallest, mine.size());
      largest = std::max(largest, mine.size());
    }
    EXPECT_EQ(seen.size(), pairs.size()) << n << " shards";  // none twice ...
    const std::set<std::pair<std::string, std::uint64_t>> distinct(seen.begin(), seen.end());
    EXPECT_EQ(distinct, pairs) << n << " shards";  // ... and none left out
    EXPECT_LE(largest - smallest, 1u) << n << " shards";
  }
}

TEST(ShardRuns, ByHandAndOneSeedSplitsAsTheFilesDo) {
  // Sorted pairs: (a,1) (a,2) (b,1) (b,2) (c,1) (c,2); shard 2 of 4 takes indexes 1 and 5.
  const std::vector<RunItem> mine =
      hil::cli::shardRuns(hil::cli::sweepRuns({"c", "a", "b"}, {2, 1}), {2, 4});
  ASSERT_EQ(mine.size(), 2u);
  EXPECT_EQ(mine[0].file, "a");
  EXPECT_EQ(mine[0].seed, 2u);
  EXPECT_EQ(mine[1].file, "c");
  EXPECT_EQ(mine[1].seed, 2u);
  // With one seed (or none) the split is today's split of the files.
  const std::vector<fs::path> files = {"s/e", "s/b", "s/d", "s/a", "s/c", "t/a", "s/f"};
  for (std::size_t n = 1; n <= 4; ++n) {
    for (std::size_t k = 1; k <= n; ++k) {
      std::vector<fs::path> expected = hil::cli::shard(files, k, n);
      for (const Seeds& seeds : {Seeds{}, Seeds{9}}) {
        std::vector<fs::path> got;
        for (const RunItem& r : hil::cli::shardRuns(hil::cli::sweepRuns(files, seeds), {k, n}))
          got.push_back(r.file);
        EXPECT_EQ(got, expected) << k << "/" << n;
      }
    }
  }
  EXPECT_THROW((void)hil::cli::shardRuns({}, {0, 2}), std::invalid_argument);
  EXPECT_THROW((void)hil::cli::shardRuns({}, {3, 2}), std::invalid_argument);
}

// ---- grouping ---------------------------------------------------------------------------

namespace {

// A run of scenario `name` with `seed`: `criteria` criteria of which the first `failed` fail.
ScenarioResult run(const std::string& name, std::uint64_t seed, int criteria, int failed,
                   bool completed = true) {
  ScenarioResult r;
  r.name = name;
  r.file = "scenarios/" + name + ".yaml";
  r.seed = seed;
  r.completed = completed;
  r.duration_s = 2.0;
  r.simulated_s = completed ? 2.0 : 1.0;
  r.wall_s = 0.5;
  for (int i = 0; i < criteria; ++i) {
    CriterionResult c;
    c.id = "c" + std::to_string(i + 1);
    c.type = "signal";
    c.passed = i >= failed;
    c.expected = "x <= 1";
    c.actual = c.passed ? "0.5" : "2";
    r.criteria.push_back(c);
  }
  return r;
}

// A sweep over seeds 1-5 of two scenarios, in the order a --jobs 2 run might return them:
//   grip:  seed 1 passes, 2 fails 1 of 3, 3 fails 2 of 3, 4 fails 2 of 3, 5 passes
//          -> worst seed 3 (most failed criteria; 3 and 4 tie, the lower seed wins)
//   stop:  seed 4 broke off with nothing failed yet, seed 2 fails 1 of 1
//          -> worst seed 4 (broken off beats failed criteria)
//   still: every seed passes -> no worst seed
std::vector<ScenarioResult> sweepResults() {
  return {run("grip", 4, 3, 2), run("grip", 1, 3, 0),        run("grip", 3, 3, 2),
          run("grip", 2, 3, 1), run("grip", 5, 3, 0),        run("stop", 1, 1, 0),
          run("stop", 2, 1, 1), run("stop", 4, 1, 0, false), run("stop", 3, 1, 0),
          run("stop", 5, 1, 0), run("still", 2, 2, 0),       run("still", 1, 2, 0)};
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(SweepGrouping, WorstSeedIsBrokenOffThenMostFailedThenLowestSeed) {
  const std::vector<ScenarioResult> results = sweepResults();
  const auto groups = hil::report::groupBySweep(results);
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0].name, "grip");
  EXPECT_EQ(groups[0].runs, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(groups[0].passed, 2u);
  ASSERT_TRUE(groups[0].worst.has_value());
  EXPECT_EQ(results[*groups[0].worst].seed, 3u);
  EXPECT_EQ(groups[1].name, "stop");
  EXPECT_EQ(groups[1].passed, 3u);
  ASSERT_TRUE(groups[1].worst.has_value());
  EXPECT_EQ(results[*groups[1].worst].seed, 4u);
  EXPECT_EQ(groups[2].name, "still");
  EXPECT_EQ(groups[2].passed, 2u);
  EXPECT_FALSE(groups[2].worst.has_value());
}

TEST(SweepGrouping, SummaryHasOneRowPerScenarioAndNamesTheWorstSeed) {
  const std::string table = hil::report::summaryTable(sweepResults(), {true});
  EXPECT_EQ(table,
            "scenario  runs  passed  failed  criteria failed  worst seed  result\n"
            "grip         5       2       3                5           3  FAIL\n"
            "    failed on seeds 4, 3, 2; the worst, seed 3:\n"
            "      FAIL c1 (signal): expected x <= 1, actual 2\n"
            "      FAIL c2 (signal): expected x <= 1, actual 2\n"
            "stop         5       3       2                1           4  FAIL\n"
            "    failed on seeds 2, 4; the worst, seed 4:\n"
            "      broke off at t = 1.000 s of 2.000 s: no reason given\n"
            "still        2       2       0                0           -  PASS\n"
            "12 runs (3 scenarios, 5 seeds): 7 passed, 5 failed; 18/24 criteria passed; "
            "23.000 s simulated in 6.000 s\n");
  // Without a sweep: today's table, one row per run.
  EXPECT_EQ(hil::report::summaryTable(sweepResults(), {false}),
            hil::report::summaryTable(sweepResults()));
}

TEST(SweepGrouping, JunitNamesEverySuiteAndCaseWithItsSeed) {
  const std::string xml = hil::report::junitXml(sweepResults(), {true});
  EXPECT_EQ(count(xml, "<testsuite "), 12u);
  EXPECT_EQ(count(xml, "<testsuite name=\"grip[seed=3]\""), 1u);
  EXPECT_EQ(count(xml, "classname=\"grip[seed=3]\""), 4u);             // 3 criteria + completed
  EXPECT_EQ(count(xml, "<property name=\"seed\" value=\"3\"/>"), 2u);  // grip and stop
  EXPECT_EQ(count(xml, "classname=\"grip\""), 0u);
  // failures = failed criteria (2+0+2+1+0 + 1) and errors = broken-off runs (1), by hand.
  EXPECT_NE(xml.find("<testsuites name=\"hil\" tests=\"36\" failures=\"6\" errors=\"1\""),
            std::string::npos)
      << xml.substr(0, 200);
  // A single seed, or no sweep, keeps the names without the seed.
  const std::string plain = hil::report::junitXml(sweepResults());
  EXPECT_EQ(count(plain, "<testsuite name=\"grip\""), 5u);
  EXPECT_EQ(count(plain, "[seed="), 0u);
}

TEST(SweepGrouping, JsonHasASweepSectionOnlyForASweep) {
  const std::string json = hil::report::jsonReport(sweepResults(), {true});
  EXPECT_NE(json.find("\"sweep\": {\n    \"seeds\": [1, 2, 3, 4, 5],\n"), std::string::npos);
  const std::string grip =
      "        \"name\": \"grip\",\n"
      "        \"file\": \"scenarios/grip.yaml\",\n"
      "        \"runs\": 5,\n"
      "        \"passed\": 2,\n"
      "        \"failed\": 3,\n"
      "        \"seeds\": [4, 1, 3, 2, 5],\n"
      "        \"failed_seeds\": [4, 3, 2],\n"
      "        \"worst_seed\": 3,\n"
      "        \"worst_completed\": true,\n"
      "        \"worst_failed_criteria\": 2\n";
  EXPECT_NE(json.find(grip), std::string::npos) << json.substr(0, 1500);
  EXPECT_NE(json.find("\"worst_seed\": 4,\n        \"worst_completed\": false,\n"),
            std::string::npos);
  EXPECT_NE(json.find("\"worst_seed\": null,"), std::string::npos);
  // Every run still has its own entry, named without the seed.
  EXPECT_EQ(count(json, "\"name\": \"grip\""), 6u);  // 5 runs + the group
  EXPECT_EQ(hil::report::jsonReport(sweepResults()).find("\"sweep\""), std::string::npos);
}

TEST(SweepGrouping, FileNames) {
  ScenarioResult r = run("grip", 12, 1, 0);
  EXPECT_EQ(hil::report::runName(r, {true}), "grip[seed=12]");
  EXPECT_EQ(hil::report::runName(r, {false}), "grip");
  EXPECT_EQ(hil::report::runFileSuffix(12, {true}), "-seed12");
  EXPECT_EQ(hil::report::runFileSuffix(12, {false}), "");
}
