#include "hil/report/report_page.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "hil/render/png.hpp"
#include "hil/report/assets.hpp"
#include "hil/util/text.hpp"

namespace hil::report {

namespace fs = std::filesystem;

namespace {

// Installed first, before uPlot and our script: any error from then on is counted on <body>.
constexpr std::string_view kErrorHook = R"js(
window.hilErrors = [];
function hilRecordError(message) {
  window.hilErrors.push(String(message));
  const show = () => {
    document.body.dataset.jsErrors = String(window.hilErrors.length);
    const list = document.getElementById('js-errors');
    if (list) { list.hidden = false; list.textContent = window.hilErrors.join('\n'); }
  };
  if (document.body) show(); else document.addEventListener('DOMContentLoaded', show);
}
window.addEventListener('error', e => hilRecordError(e.message || e));
window.addEventListener('unhandledrejection', e => hilRecordError(e.reason));
)js";

// Draws the charts from the JSON in #report-data: one uPlot per chart, cursors synced, a drag
// zooms the time axis of every chart (double-click resets), markers for events and failures,
// and a click on a criterion's time zooms to +-1 s around it.
constexpr std::string_view kPageScript = R"js(
(function () {
  const D = JSON.parse(document.getElementById('report-data').textContent);
  const colours = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2',
                   '#7f7f7f', '#bcbd22', '#17becf'];
  const charts = [];
  let syncing = false;
  function markers() {
    return {
      hooks: {
        draw: [u => {
          const ctx = u.ctx;
          ctx.save();
          ctx.font = (10 * devicePixelRatio) + 'px sans-serif';
          for (const m of D.markers) {
            const x = u.valToPos(m.t, 'x', true);
            if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) continue;
            ctx.strokeStyle = m.failure ? '#d62728' : '#555';
            ctx.fillStyle = ctx.strokeStyle;
            ctx.setLineDash(m.failure ? [] : [4 * devicePixelRatio, 3 * devicePixelRatio]);
            ctx.lineWidth = devicePixelRatio;
            ctx.beginPath();
            ctx.moveTo(x, u.bbox.top);
            ctx.lineTo(x, u.bbox.top + u.bbox.height);
            ctx.stroke();
            ctx.fillText(m.label, x + 3 * devicePixelRatio, u.bbox.top + 10 * devicePixelRatio);
          }
          ctx.restore();
        }],
        setScale: [(u, key) => {
          if (key !== 'x' || syncing) return;
          syncing = true;
          for (const other of charts) {
            if (other !== u) other.setScale('x', {min: u.scales.x.min, max: u.scales.x.max});
          }
          syncing = false;
        }],
      },
    };
  }
  function zoomAll(lo, hi) {
    for (const c of charts) c.setScale('x', {min: lo, max: hi});
  }
  const box = document.getElementById('charts');
  for (const spec of D.charts) {
    const el = document.createElement('div');
    el.className = 'chart';
    el.id = 'chart-' + spec.id;
    box.appendChild(el);
    if (spec.note) {
      const note = document.createElement('p');
      note.className = 'note';
      note.textContent = spec.note;
      box.appendChild(note);
    }
    const series = [{label: 't [s]', value: (u, v) => v == null ? '-' : v.toFixed(3)}];
    const data = [D.t];
    spec.columns.forEach((c, i) => {
      const s = {label: D.labels[c], stroke: colours[i % colours.length], width: 1.5};
      if (spec.stepped) s.paths = uPlot.paths.stepped({align: 1});
      series.push(s);
      data.push(D.values[c]);
    });
    const opts = {
      title: spec.title,
      width: Math.max(400, box.clientWidth - 10),
      height: 240,
      cursor: {sync: {key: 'hil'}, drag: {x: true, y: false}},
      scales: {x: {time: false}, y: spec.range ? {range: spec.range} : {}},
      axes: [{label: 't [s]'}, {label: spec.y}],
      series: series,
      plugins: [markers()],
    };
    charts.push(new uPlot(opts, data, el));
  }
  window.addEventListener('resize', () => {
    for (const c of charts) c.setSize({width: Math.max(400, box.clientWidth - 10), height: 240});
  });
  document.querySelectorAll('[data-zoom-t]').forEach(a => a.addEventListener('click', e => {
    e.preventDefault();
    const t = Number(a.dataset.zoomT);
    zoomAll(Math.max(D.t.length ? D.t[0] : 0, t - 1), t + 1);
    box.scrollIntoView();
  }));
  document.getElementById('reset-zoom').addEventListener('click', () => {
    if (D.t.length) zoomAll(D.t[0], D.t[D.t.length - 1]);
  });
  window.hilCharts = charts;
  document.body.dataset.charts = String(charts.length);
  document.body.dataset.status = 'ok';
})();
)js";

constexpr std::string_view kCss = R"css(
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em;
       color: #222; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; }
.verdict { display: inline-block; padding: 0.1em 0.6em; border-radius: 4px; color: #fff;
           font-weight: bold; }
.pass { background: #2a8a3a; } .fail { background: #c62828; }
table { border-collapse: collapse; margin: 0.6em 0; width: 100%; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.5em; text-align: left; vertical-align: top; }
th { background: #f0f2f5; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.meta { color: #555; }
.note { color: #555; font-size: 0.9em; margin: 0 0 1em 0; }
.frames { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0; border: 1px solid #ddd; padding: 0.4em; background: #fafafa; }
figure.failure { border-color: #c62828; }
figure img { width: 400px; height: auto; display: block; }
figcaption { font-size: 0.9em; margin-top: 0.3em; }
.views { display: flex; gap: 0.4em; }
#js-errors { color: #c62828; white-space: pre-wrap; }
.chart { margin-bottom: 0.4em; }
)css";

/// Compact, locale-independent number text for the JSON data: 6 significant digits (the plots
/// need no more), NaN and infinities as null (uPlot draws a gap).
void appendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, 6);
  out.append(buf, r.ec == std::errc() ? static_cast<std::size_t>(r.ptr - buf) : 0U);
}

/// A JSON string; '<' is escaped too, so "</script>" can never end the data block early.
void appendJsonString(std::string& out, std::string_view s) {
  out += '"';
  util::appendEscaped(out, s, [](std::string& o, std::int32_t cp, std::string_view) {
    if (cp == '"' || cp == '\\') {
      o += '\\';
      o += static_cast<char>(cp);
    } else if ((cp >= 0 && cp < 0x20) || cp == '<' || cp == '>' || cp == '&') {
      util::appendUnicodeEscape(o, cp);
    } else if (cp < 0) {
      o += "\\ufffd";  // JSON cannot carry the raw byte; the text is ours, so this is rare
    } else {
      return false;
    }
    return true;
  });
  out += '"';
}

std::string dataJson(const PageData& p) {
  std::string j;
  const SeriesStore* s = p.series;
  j += "{\"t\":[";
  if (s) {
    for (std::size_t i = 0; i < s->size(); ++i) {
      if (i) j += ',';
      appendNumber(j, s->times()[i]);
    }
  }
  j += "],\"labels\":[";
  if (s) {
    for (std::size_t c = 0; c < s->columns(); ++c) {
      if (c) j += ',';
      appendJsonString(j, s->label(c));
    }
  }
  j += "],\"values\":[";
  if (s) {
    for (std::size_t c = 0; c < s->columns(); ++c) {
      if (c) j += ',';
      j += '[';
      const std::vector<double>& v = s->values(c);
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (i) j += ',';
        appendNumber(j, v[i]);
      }
      j += ']';
    }
  }
  j += "],\"charts\":[";
  bool first = true;
  for (const ChartSpec& c : p.charts) {
    if (!s || c.columns.empty()) continue;
    if (!first) j += ',';
    first = false;
    j += "{\"id\":";
    appendJsonString(j, c.id);
    j += ",\"title\":";
    appendJsonString(j, c.title);
    j += ",\"y\":";
    appendJsonString(j, c.y_label);
    j += ",\"note\":";
    appendJsonString(j, c.note);
    j += ",\"stepped\":";
    j += c.stepped ? "true" : "false";
    j += ",\"range\":";
    if (c.y_range) {
      j += '[';
      appendNumber(j, (*c.y_range)[0]);
      j += ',';
      appendNumber(j, (*c.y_range)[1]);
      j += ']';
    } else {
      j += "null";
    }
    j += ",\"columns\":[";
    for (std::size_t i = 0; i < c.columns.size(); ++i) {
      if (i) j += ',';
      j += std::to_string(c.columns[i]);
    }
    j += "]}";
  }
  j += "],\"markers\":[";
  for (std::size_t i = 0; i < p.markers.size(); ++i) {
    if (i) j += ',';
    j += "{\"t\":";
    appendNumber(j, p.markers[i].t);
    j += ",\"label\":";
    appendJsonString(j, p.markers[i].label);
    j += ",\"failure\":";
    j += p.markers[i].failure ? "true" : "false";
    j += '}';
  }
  j += "]}";
  return j;
}

std::string seconds(double t) { return util::fixedNumber(t, 3) + " s"; }

void appendHead(std::string& h, std::string_view title, bool with_uplot) {
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<meta name=\"generator\" content=\"hil ";
  h += HIL_REPORT_VERSION;  // the project version, set for this file by hil/CMakeLists.txt
  h += "\">\n<title>";
  h += htmlEscape(title);
  h += "</title>\n<script>";
  h += kErrorHook;
  h += "</script>\n<style>";
  h += kCss;
  h += "</style>\n";
  if (with_uplot) {
    h += "<style>/* uPlot from npm (hil/report/uplot), MIT */\n";
    h += uplotCss();
    h += "</style>\n";
  }
  h += "</head>\n";
}

}  // namespace

std::string htmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  util::appendEscaped(out, text, [](std::string& o, std::int32_t cp, std::string_view bytes) {
    switch (cp) {
      case '&': o += "&amp;"; return true;
      case '<': o += "&lt;"; return true;
      case '>': o += "&gt;"; return true;
      case '"': o += "&quot;"; return true;
      case '\'': o += "&#39;"; return true;
      case '\n':
      case '\t': return false;
      default: break;
    }
    // Other controls and bytes that are not UTF-8.
    if (cp < 0x20 || cp == 0x7F) {
      util::appendByteEscapes(o, bytes);
      return true;
    }
    return false;
  });
  return out;
}

std::string reportFileStem(std::string_view scenario_name) {
  std::string s;
  for (const char c : scenario_name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    s += ok ? c : '_';
  }
  if (s.empty() || s == "." || s == "..") s = "scenario" + s;
  if (s == "index") s = "index_";  // the run's index page is index.html
  return s;
}

std::string scenarioPageHtml(const PageData& p) {
  const engine::ScenarioResult& r = p.result;
  std::string h;
  h.reserve(uplotJs().size() + 64 * 1024);
  appendHead(h, r.name + (r.passed() ? " PASS" : " FAIL") + " - hil report", true);
  h += "<body data-status=\"loading\" data-charts=\"0\" data-js-errors=\"0\">\n";
  h += "<p><a href=\"index.html\">&larr; all scenarios of the run</a></p>\n";
  h += "<h1>" + htmlEscape(r.name) + " <span class=\"verdict " + (r.passed() ? "pass" : "fail") +
       "\">" + (r.passed() ? "PASS" : "FAIL") + "</span></h1>\n";
  h += "<p class=\"meta\">" + htmlEscape(r.file) + " &middot; seed " + std::to_string(r.seed) +
       " &middot; " + seconds(r.simulated_s) + " of " + seconds(r.duration_s) + " simulated</p>\n";
  if (!p.description.empty()) h += "<p>" + htmlEscape(p.description) + "</p>\n";
  if (!r.completed) {
    h += "<p class=\"verdict fail\">The run broke off: " +
         htmlEscape(r.error.empty() ? std::string("no reason given") : r.error) + "</p>\n";
  }
  h += "<pre id=\"js-errors\" hidden></pre>\n";

  h += "<h2>Criteria</h2>\n";
  if (r.negative_control) {
    // The scenario's verdict is the expectation; each row keeps the criterion's own.
    const std::string mismatch = r.expectationMismatch();
    h += "<p class=\"meta\">A negative control: it passes only when exactly the criteria marked "
         "\"expected to fail\" fail. " +
         htmlEscape(mismatch.empty() ? std::string("They did.") : mismatch) + "</p>\n";
  }
  h += "<table id=\"criteria\">\n<tr><th>criterion</th><th>type</th>"
       "<th>expected</th><th>actual</th><th>at</th><th>verdict</th></tr>\n";
  for (const engine::CriterionResult& c : r.criteria) {
    h += std::string("<tr class=\"") + (c.passed ? "pass-row" : "fail-row") + "\"><td>" +
         htmlEscape(c.id);
    if (!c.description.empty())
      h += "<br><span class=\"meta\">" + htmlEscape(c.description) + "</span>";
    h += "</td><td>" + htmlEscape(c.type) + "</td><td>" + htmlEscape(c.expected) + "</td><td>" +
         htmlEscape(c.actual) + "</td><td class=\"num\">";
    if (c.t) {
      h += "<a href=\"#charts\" data-zoom-t=\"" + util::shortestNumber(*c.t) + "\">" +
           seconds(*c.t) + "</a>";
    }
    h += std::string("</td><td><span class=\"verdict ") + (c.passed ? "pass" : "fail") + "\">" +
         (c.passed ? "PASS" : "FAIL") + "</span>";
    if (c.expect_fail) h += "<br><span class=\"meta\">expected to fail</span>";
    h += "</td></tr>\n";
  }
  if (r.criteria.empty()) h += "<tr><td colspan=\"6\">no criteria</td></tr>\n";
  h += "</table>\n";

  h += "<h2>Signals</h2>\n<p class=\"note\">Drag across a plot to zoom every plot to that time "
       "span; <button id=\"reset-zoom\" type=\"button\">show all</button> or double-click to go "
       "back. Dashed lines: events; red lines: where a criterion failed.";
  if (p.series) {
    h += " Decimated to one point per " + util::fixedNumber(p.series->interval() * 1e3, 0) +
         " ms (peaks of errors, forces and delays kept).";
  }
  h += "</p>\n<div id=\"charts\"></div>\n";

  h += "<h2>Key frames</h2>\n";
  if (p.frames.empty()) h += "<p class=\"note\">none rendered</p>\n";
  h += "<div class=\"frames\">\n";
  for (const KeyFrame& f : p.frames) {
    h +=
        std::string("<figure") + (f.failure ? " class=\"failure\"" : "") + "><div class=\"views\">";
    for (const KeyFrameImage& img : f.images) {
      h += "<img alt=\"" + htmlEscape(f.caption + ", " + img.view) + "\" title=\"" +
           htmlEscape(img.view) + "\" src=\"data:image/png;base64," + render::base64(img.png) +
           "\">";
    }
    h += "</div><figcaption>t = " + seconds(f.t) + ": " + htmlEscape(f.caption) +
         "</figcaption></figure>\n";
  }
  h += "</div>\n";
  if (!p.video_file.empty()) {
    h += "<h2>Video</h2>\n<video controls preload=\"metadata\" width=\"640\" src=\"" +
         htmlEscape(p.video_file) + "\"></video>\n";
  }
  for (const std::string& n : p.notes) h += "<p class=\"note\">" + htmlEscape(n) + "</p>\n";

  if (!r.figures.empty()) {
    h += "<h2>Figures</h2>\n<table>\n";
    for (const engine::Figure& f : r.figures) {
      h += "<tr><td>" + htmlEscape(f.name) + "</td><td class=\"num\">" +
           htmlEscape(util::shortestNumber(f.value)) + "</td><td>" + htmlEscape(f.unit) +
           "</td></tr>\n";
    }
    h += "</table>\n";
  }
  h += "<p class=\"note\">Plots drawn with uPlot (MIT licence, embedded in this page).</p>\n";

  // The data; '<' is escaped inside JSON strings, so the block cannot end early.
  h += "<script type=\"application/json\" id=\"report-data\">";
  h += dataJson(p);
  h += "</script>\n<script>/* uPlot from npm (hil/report/uplot), MIT */\n";
  h += uplotJs();
  h += "</script>\n<script>";
  h += kPageScript;
  h += "</script>\n</body>\n</html>\n";
  return h;
}

std::string reportIndexHtml(const fs::path& dir, const std::vector<engine::ScenarioResult>& results,
                            RunNaming naming) {
  std::size_t passed = 0;
  for (const auto& r : results) passed += r.passed() ? 1U : 0U;
  const bool all = passed == results.size();
  std::string h;
  appendHead(h,
             std::string("hil run: ") + std::to_string(passed) + " of " +
                 std::to_string(results.size()) + " scenarios passed",
             false);
  h += "<body data-status=\"ok\">\n<h1>hil run <span class=\"verdict " +
       std::string(all ? "pass" : "fail") + "\">" + (all ? "PASS" : "FAIL") + "</span></h1>\n";
  h += "<p>" + std::to_string(passed) + " of " + std::to_string(results.size()) +
       " scenarios passed.</p>\n";
  h += "<table id=\"scenarios\">\n<tr><th>scenario</th><th>verdict</th><th>criteria passed</th>"
       "<th>simulated</th><th>wall</th><th>file</th><th>note</th></tr>\n";
  for (const engine::ScenarioResult& r : results) {
    std::size_t ok = 0;
    for (const auto& c : r.criteria) ok += c.passed ? 1U : 0U;
    const std::string page = reportFileStem(r.name) + runFileSuffix(r.seed, naming) + ".html";
    const std::string name = runName(r, naming);
    std::error_code ec;
    const bool has_page = fs::exists(dir / page, ec);
    h += "<tr><td>";
    h += has_page ? "<a href=\"" + htmlEscape(page) + "\">" + htmlEscape(name) + "</a>"
                  : htmlEscape(name);
    h += std::string("</td><td><span class=\"verdict ") + (r.passed() ? "pass" : "fail") + "\">" +
         (r.passed() ? "PASS" : "FAIL") + "</span></td><td class=\"num\">" + std::to_string(ok) +
         " / " + std::to_string(r.criteria.size()) + "</td><td class=\"num\">" +
         seconds(r.simulated_s) + "</td><td class=\"num\">" + seconds(r.wall_s) + "</td><td>" +
         htmlEscape(r.file) + "</td><td>";
    if (!r.completed) h += "broke off: " + htmlEscape(r.error);
    for (const auto& c : r.criteria) {
      if (!c.passed) h += "<div>" + htmlEscape(c.id) + ": " + htmlEscape(c.message()) + "</div>";
    }
    h += "</td></tr>\n";
  }
  h += "</table>\n</body>\n</html>\n";
  return h;
}

void writeReportIndex(const fs::path& dir, const std::vector<engine::ScenarioResult>& results,
                      RunNaming naming) {
  util::writeFileAtomically(dir / "index.html", reportIndexHtml(dir, results, naming));
}

}  // namespace hil::report
