// The report's pieces against values worked out by hand: the decimated series (bucket
// reductions, merging when full), file names and escaping, the page and index contents, and the
// observer on a shortened real scenario. tests/cli/report.sh opens the pages in Chromium.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <unistd.h>

#include "hil/engine/engine.hpp"
#include "hil/report/report_observer.hpp"
#include "hil/report/report_page.hpp"
#include "hil/report/series.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::report {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string readFile(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(ReportSeries, BucketsKeepLastOrLargestMagnitude) {
  // Buckets of 0.25 s (binary-exact times): [0, 0.25), [0.25, 0.5), ...
  SeriesStore s(0.25, 100);
  s.addColumn("pos", SeriesStore::Reduce::kLast);
  s.addColumn("force", SeriesStore::Reduce::kMaxAbs);
  const double samples[][3] = {{0.0, 1.0, 2.0},    {0.125, 2.0, -5.0}, {0.25, 3.0, 4.0},
                               {0.375, kNaN, 1.0}, {0.5, 5.0, kNaN},   {0.625, 6.0, kNaN}};
  for (const auto& row : samples) s.add(row[0], std::vector<double>{row[1], row[2]});
  s.flush();
  // Bucket 1: last pos 2.0 at t 0.125; force: |-5| > |2| -> -5 (sign kept).
  // Bucket 2: pos 3.0 then NaN -> 3.0 (NaN skipped), stamped 0.375; force max(|4|, |1|) = 4.
  // Bucket 3: pos 6.0; force all NaN -> NaN (a gap).
  ASSERT_EQ(s.size(), 3U);
  EXPECT_EQ(s.times(), (std::vector<double>{0.125, 0.375, 0.625}));
  EXPECT_EQ(s.values(0), (std::vector<double>{2.0, 3.0, 6.0}));
  EXPECT_EQ(s.values(1)[0], -5.0);
  EXPECT_EQ(s.values(1)[1], 4.0);
  EXPECT_TRUE(std::isnan(s.values(1)[2]));
}

TEST(ReportSeries, FullStoreMergesPairsAndDoublesTheInterval) {
  SeriesStore s(0.25, 4);
  s.addColumn("pos", SeriesStore::Reduce::kLast);
  s.addColumn("force", SeriesStore::Reduce::kMaxAbs);
  // One sample per bucket at 0, 0.25, ..., 1.0: values pos = k, force = (-1)^k k.
  for (int k = 0; k <= 4; ++k) {
    s.add(0.25 * k, std::vector<double>{static_cast<double>(k), (k % 2 ? -1.0 : 1.0) * k});
  }
  s.flush();
  // Four points (k 0..3) fill the store; the fifth merges them into (0,1), (2,3): times 0.25,
  // 0.75; pos 1, 3; force -1 (|-1| > |0|), -3 (|-3| > |2|); then k = 4 is added: 3 points.
  EXPECT_EQ(s.interval(), 0.5);
  EXPECT_EQ(s.times(), (std::vector<double>{0.25, 0.75, 1.0}));
  EXPECT_EQ(s.values(0), (std::vector<double>{1.0, 3.0, 4.0}));
  EXPECT_EQ(s.values(1), (std::vector<double>{-1.0, -3.0, 4.0}));
}

TEST(ReportPage, FileStemsAndEscaping) {
  EXPECT_EQ(reportFileStem("table-contact_feedback.v2"), "table-contact_feedback.v2");
  EXPECT_EQ(reportFileStem("a b/c"), "a_b_c");
  EXPECT_EQ(reportFileStem("\xc3\xbc"), "__");  // one code point, two bytes
  EXPECT_EQ(reportFileStem(""), "scenario");
  EXPECT_EQ(reportFileStem(".."), "scenario..");
  EXPECT_EQ(reportFileStem("index"), "index_");
  EXPECT_EQ(htmlEscape("<a href='x'>&\"</a>"), "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;");
  EXPECT_EQ(htmlEscape("caf\xc3\xa9"), "caf\xc3\xa9");
  EXPECT_EQ(htmlEscape("bad\xff\x01"), "bad\\xff\\x01");
  // Tab and newline are kept, DEL and a truncated sequence escaped byte by byte.
  EXPECT_EQ(htmlEscape("a\tb\nc\x7f\xE5\x8A\x9B\xE5\x8A"), "a\tb\nc\\x7f\xE5\x8A\x9B\\xe5\\x8a");
}

engine::ScenarioResult sampleResult(const std::string& name, bool pass) {
  engine::ScenarioResult r;
  r.name = name;
  r.file = "scenarios/ci/" + name + ".yaml";
  r.completed = true;
  r.duration_s = r.simulated_s = 2.0;
  engine::CriterionResult c;
  c.id = "felt";
  c.type = "feedback";
  c.passed = pass;
  c.expected = "force >= 2.00 N";
  c.actual = "1.50 N";
  if (!pass) c.t = 1.25;
  r.criteria.push_back(c);
  return r;
}

TEST(ReportPage, PageCarriesCriteriaDataAndUplot) {
  SeriesStore s(0.25, 10);
  s.addColumn("</script><b>", SeriesStore::Reduce::kLast);
  s.add(0.0, std::vector<double>{0.5});
  s.add(0.25, std::vector<double>{kNaN});
  s.flush();
  PageData p;
  p.result = sampleResult("push <1>", false);
  p.series = &s;
  p.charts.push_back({"c1", "A chart", "x [m]", {0}, std::array<double, 2>{0.0, 1.0}, true, ""});
  p.markers.push_back({1.25, "felt failed", true});
  p.markers.push_back({1.5, "q\"b\\ \x01 & <> \xC3\xA9 \xFF", false});
  const std::string h = scenarioPageHtml(p);
  EXPECT_NE(h.find("<h1>push &lt;1&gt; <span class=\"verdict fail\">FAIL</span></h1>"),
            std::string::npos);
  EXPECT_NE(h.find("<td>force &gt;= 2.00 N</td><td>1.50 N</td>"), std::string::npos);
  EXPECT_NE(h.find("data-zoom-t=\"1.25\""), std::string::npos);
  // The data block: the label's "<" and ">" escaped in JSON, so the block cannot end early;
  // NaN as null; the shared time axis.
  EXPECT_NE(h.find("\"labels\":[\"\\u003c/script\\u003e\\u003cb\\u003e\"]"), std::string::npos);
  EXPECT_NE(h.find("\"t\":[0,0.25],"), std::string::npos);
  EXPECT_NE(h.find("\"values\":[[0.5,null]]"), std::string::npos);
  EXPECT_NE(h.find("\"range\":[0,1]"), std::string::npos);
  EXPECT_NE(h.find("{\"t\":1.25,\"label\":\"felt failed\",\"failure\":true}"), std::string::npos);
  // A JSON string in the data block: quote and backslash escaped, controls and & < > as \u00XX,
  // UTF-8 kept, a byte that is not UTF-8 as U+FFFD.
  EXPECT_NE(h.find("\"label\":\"q\\\"b\\\\ \\u0001 \\u0026 \\u003c\\u003e \xC3\xA9 \\ufffd\""),
            std::string::npos);
  // uPlot inline (its banner names the version we vendored), no external resource.
  EXPECT_NE(h.find("uPlot (v1.6.32)"), std::string::npos);
  EXPECT_EQ(h.find("src=\"http"), std::string::npos);
  EXPECT_EQ(h.find("href=\"http"), std::string::npos);
  EXPECT_EQ(count(h, "<script type=\"application/json\" id=\"report-data\">"), 1U);
}

TEST(ReportPage, NegativeControlShowsEachVerdictAndTheExpectation) {
  PageData p;
  p.result = sampleResult("limit-off", false);
  p.result.negative_control = true;
  p.result.criteria[0].expect_fail = true;
  const std::string h = scenarioPageHtml(p);
  // The control passes (felt failed, as expected); the row still says FAIL.
  EXPECT_NE(h.find("<h1>limit-off <span class=\"verdict pass\">PASS</span></h1>"),
            std::string::npos);
  EXPECT_NE(h.find("<span class=\"verdict fail\">FAIL</span><br><span class=\"meta\">expected "
                   "to fail</span>"),
            std::string::npos);
  EXPECT_NE(h.find("A negative control: it passes only when exactly the criteria marked"),
            std::string::npos);
  p.result.criteria[0].passed = true;  // now it did not fail: the control fails, saying why
  const std::string bad = scenarioPageHtml(p);
  EXPECT_NE(bad.find("<h1>limit-off <span class=\"verdict fail\">FAIL</span></h1>"),
            std::string::npos);
  EXPECT_NE(bad.find("passed, expected to fail: felt"), std::string::npos);
}

TEST(ReportPage, IndexLinksThePagesThatExist) {
  const fs::path dir = tempDir("hil_report_index");
  std::ofstream(dir / "alpha.html") << "page";
  const std::vector<engine::ScenarioResult> results{sampleResult("alpha", true),
                                                    sampleResult("beta", false)};
  writeReportIndex(dir, results);
  const std::string h = readFile(dir / "index.html");
  EXPECT_NE(h.find("1 of 2 scenarios passed"), std::string::npos);
  EXPECT_NE(h.find("<a href=\"alpha.html\">alpha</a>"), std::string::npos);
  EXPECT_EQ(h.find("beta.html"), std::string::npos);  // no page: no dead link
  EXPECT_NE(h.find("expected force &gt;= 2.00 N, actual 1.50 N, at t = 1.250 s"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(ReportObserver, WritesThePageOfARun) {
  // table-contact-feedback with its contact-force bound cut to 0.01 N, which the sensor's
  // noise breaks at once: a failed criterion with a time.
  const fs::path file = std::string(HIL_SOURCE_DIR) + "/scenarios/ci/table-contact-feedback.yaml";
  std::string text = readFile(file);
  const std::string bound = "component: norm, max: 40.0}";
  ASSERT_NE(text.find(bound), std::string::npos);
  text.replace(text.find(bound), bound.size(), "component: norm, max: 0.01}");
  scenario::ParseResult parsed = scenario::parseScenarioText(text, file);
  ASSERT_TRUE(parsed.ok());
  scenario::Scenario sc = *parsed.scenario;
  sc.duration = 0.5;  // the block spawns at 0 s (an event); no contact in half a second
  const fs::path dir = tempDir("hil_report_observer");
  ReportOptions options;
  options.dir = dir;
  options.video = false;
  ReportObserver observer(options);
  engine::RunOptions run;
  run.observer = &observer;
  const engine::ScenarioResult r = engine::runScenario(sc, run);
  ASSERT_TRUE(r.completed) << r.error;
  ASSERT_EQ(observer.pagePath(), dir / "table-contact-feedback.html");
  const std::string h = readFile(observer.pagePath());
  for (const engine::CriterionResult& c : r.criteria) {
    EXPECT_NE(h.find("<td>" + htmlEscape(c.id)), std::string::npos) << c.id;
  }
  const auto failed = std::find_if(r.criteria.begin(), r.criteria.end(),
                                   [](const auto& c) { return c.id == "bounded-contact"; });
  ASSERT_NE(failed, r.criteria.end());
  ASSERT_FALSE(failed->passed);
  ASSERT_TRUE(failed->t.has_value());
  // Key frames: start, the spawn event, the failure, the end; two views each, plus the operator
  // station at the end: 9 PNG images. The failure is a red line on the plots.
  EXPECT_EQ(count(h, "<figure"), 4U);
  EXPECT_EQ(count(h, "<figure class=\"failure\">"), 1U);
  EXPECT_NE(h.find("t = 0.000 s: start"), std::string::npos);
  EXPECT_NE(h.find("t = 0.000 s: event block"), std::string::npos);
  EXPECT_NE(h.find(": criterion bounded-contact failed (at t = "), std::string::npos);
  EXPECT_NE(h.find("t = 0.500 s: end"), std::string::npos);
  EXPECT_EQ(count(h, "src=\"data:image/png;base64,iVBORw0KGgo"), 9U);  // the PNG signature
  EXPECT_NE(h.find("\"label\":\"bounded-contact failed\",\"failure\":true"), std::string::npos);
  // 0.5 s at 50 Hz: 25 points; the charts of the bimanual stations.
  EXPECT_NE(h.find("\"id\":\"tracking\""), std::string::npos);
  EXPECT_NE(h.find("\"id\":\"joints-operator-right\""), std::string::npos);
  EXPECT_NE(h.find("\"id\":\"link\""), std::string::npos);
  // The controllers' terms, one chart per arm, a column per term.
  EXPECT_NE(h.find("\"id\":\"ctrl-operator-right\""), std::string::npos);
  EXPECT_NE(h.find("\"id\":\"ctrl-avatar-left\""), std::string::npos);
  EXPECT_NE(h.find("right tau_lo"), std::string::npos);
  EXPECT_NE(h.find("left tau_init"), std::string::npos);
  // Fig. 6: the avatar's q1 measured and predicted, as the operator side has them.
  EXPECT_NE(h.find("\"id\":\"predictive-model-right\""), std::string::npos);
  EXPECT_NE(h.find("right q1 measured"), std::string::npos);
  EXPECT_NE(h.find("right q1 predicted"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hil::report
