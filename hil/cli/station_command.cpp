#include "hil/cli/station_command.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <vector>

#include "hil/cli/batch.hpp"
#include "hil/engine/engine.hpp"
#include "hil/link/udp_endpoint.hpp"
#include "hil/link/udp_key.hpp"
#include "hil/report/json_report.hpp"
#include "hil/report/summary.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::cli {

namespace {

using engine::ScenarioResult;
using scenario::Station;

/// Without --duration the station runs until a signal; this stands for "no end" (115 days).
constexpr double kUntilStopped = 1e7;  // [s]

const engine::Figure* figure(const ScenarioResult& r, const std::string& name) {
  for (const engine::Figure& f : r.figures) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

double value(const ScenarioResult& r, const std::string& name) {
  const engine::Figure* f = figure(r, name);
  return f ? f->value : std::nan("");
}

void printLinkSummary(std::ostream& out, const ScenarioResult& r, Station role) {
  const std::string rx = role == Station::kOperator ? "down" : "up";
  const std::string tx = role == Station::kOperator ? "up" : "down";
  const auto n = [&r](const std::string& name) {
    const double v = value(r, name);
    return std::isnan(v) ? std::string("-") : std::to_string(static_cast<long long>(v));
  };
  out << "link over UDP, " << rx << " (received here): received " << n("udp_" + rx + "_received")
      << ", late " << n("udp_" + rx + "_late") << ", rejected: bad tag "
      << n("udp_" + rx + "_bad_tag") << ", replay " << n("udp_" + rx + "_replay") << ", truncated "
      << n("udp_" + rx + "_truncated") << ", oversized " << n("udp_" + rx + "_oversized")
      << ", malformed " << n("udp_" + rx + "_malformed") << ", wrong version "
      << n("udp_" + rx + "_wrong_version") << '\n';
  out << "link over UDP, " << tx << " (sent from here): sent " << n("udp_" + tx + "_sent")
      << ", send failed " << n("udp_" + tx + "_send_failed") << ", no peer yet "
      << n("udp_" + tx + "_no_peer") << '\n';
  for (const char* side : {"left", "right"}) {
    const std::string p = std::string("udp_") + side + "_";
    std::ostringstream line;
    line << std::fixed << std::setprecision(1);
    line << "  " << side << ": round trip " << value(r, p + "rtt") * 1e6 << " us (smallest of the "
         << "last 8: " << value(r, p + "rtt_min") * 1e6 << " us), clock offset (peer - own) "
         << value(r, p + "clock_offset") * 1e6 << " us, " << n(p + "clock_samples") << " samples";
    out << line.str() << '\n';
  }
}

}  // namespace

scenario::Scenario stationPart(const scenario::Scenario& in, Station role) {
  // This station judges its own criteria (engine::criterionStation); the peer's are the
  // peer's: its arms are not stepped here.
  scenario::Scenario sc = in;
  sc.criteria.clear();
  for (const scenario::Criterion& c : in.criteria) {
    const std::optional<Station> judge = engine::criterionStation(c);
    if (!judge || *judge == role) sc.criteria.push_back(c);
  }
  sc.expect_fail.clear();
  for (const std::string& id : in.expect_fail) {
    for (const scenario::Criterion& c : sc.criteria) {
      if (c.id == id) sc.expect_fail.push_back(id);
    }
  }
  return sc;
}

int stationCommand(const StationCommandOptions& o, std::ostream& out, std::ostream& err) {
  engine::RunOptions::StationRun station;
  if (o.role == "operator") {
    station.role = Station::kOperator;
  } else if (o.role == "avatar") {
    station.role = Station::kAvatar;
  } else {
    err << "hil station: the role is operator or avatar, got '" << o.role << "'\n";
    return 2;
  }
  if (o.listen.empty() == o.peer.empty()) {
    err << "hil station: give exactly one of --listen ADDR:PORT (wait for the peer) and --peer "
           "ADDR:PORT (send to it)\n";
    return 2;
  }
  try {
    if (!o.listen.empty()) {
      (void)link::parseLoopbackAddress(o.listen, true);  // port 0: an ephemeral one
      station.bind = o.listen;
    } else {
      const link::LoopbackAddress peer = link::parseLoopbackAddress(o.peer, false);
      station.peer = o.peer;
      station.bind = peer.storage.ss_family == AF_INET6 ? "[::1]:0" : "127.0.0.1:0";
    }
  } catch (const link::UdpLinkError& e) {
    err << "hil station: " << e.what() << '\n';
    return 2;
  }
  if (o.key_file.empty()) {
    err << "hil station: --key FILE is required (make one with hil keygen FILE)\n";
    return 2;
  }
  try {
    station.key = link::readKeyFile(o.key_file);
  } catch (const link::KeyFileError& e) {
    err << "hil station: " << e.what() << '\n';
    return 2;
  }
  if (o.duration && !(*o.duration > 0.0 && *o.duration < kUntilStopped)) {
    err << "hil station: --duration must be a positive number of seconds\n";
    return 2;
  }

  scenario::ParseResult parsed = scenario::parseScenarioFile(o.file);
  for (const scenario::Diagnostic& d : parsed.errors) err << d.str() << '\n';
  if (!parsed.ok()) return 2;
  scenario::Scenario sc = *parsed.scenario;
  const Station peer_station =
      station.role == Station::kOperator ? Station::kAvatar : Station::kOperator;
  for (scenario::Side side : scenario::kSides) {
    for (devices::DeviceKind k : {devices::DeviceKind::kArm, devices::DeviceKind::kFt,
                                  devices::DeviceKind::kHand, devices::DeviceKind::kGlove}) {
      const scenario::DeviceBinding& b = sc.stations.binding(peer_station, side, k);
      if (b.kind != scenario::DeviceBinding::Kind::kReal) continue;
      err << sc.file.string() << ":" << b.where.line << ":" << b.where.column << ": the "
          << scenario::toString(peer_station) << " station's devices belong to its own station "
          << "file; this one runs the " << o.role << " station only (a real device '" << b.uri
          << "' here would be opened by the wrong process)\n";
      return 2;
    }
  }
  sc = stationPart(sc, station.role);
  sc.name += "-" + o.role;  // its recording and result: <scenario>-<role>
  sc.duration = o.duration.value_or(kUntilStopped);

  station.start_at = o.start_at;
  engine::RunOptions run;
  run.seed = o.seed;
  run.record_dir = o.record_dir;
  run.stop = &stopRequested;
  run.station = station;
  std::ostream* note = &err;
  run.station->on_bound = [note, &o](std::uint16_t port) {
    // The port actually bound (an ephemeral one for --listen ADDR:0): tests start the peer on it.
    if (o.listen.empty()) {
      *note << "hil station " << o.role << ": sending to " << o.peer << " from port " << port;
    } else {
      *note << "hil station " << o.role << ": listening on "
            << o.listen.substr(0, o.listen.rfind(':')) << ":" << port;
    }
    *note << std::endl;
  };
  try {
    engine::checkRunnable(sc, run);
  } catch (const engine::SetupError& e) {
    err << e.what() << '\n';
    return 2;
  }

  BatchOptions batch;
  batch.jobs = 1;
  const RunItemFn run_one = [&sc, &run](const RunItem&) { return engine::runScenario(sc, run); };
  BatchResult results = runBatch({RunItem{sc.file, std::nullopt}}, run_one, batch);
  if (results.results.empty()) return 1;
  ScenarioResult& r = results.results.front();
  // Without --duration a signal is how a station ends: a completed run, stopped where it was.
  const bool stopped = results.interrupted_by != 0 || r.error.rfind("interrupted by", 0) == 0;
  if (!o.duration && stopped && r.error.rfind("interrupted by", 0) == 0) {
    r.error.clear();
    r.completed = true;
    r.duration_s = r.simulated_s;
  }
  if (!o.result_file.empty()) {
    std::ofstream f(o.result_file, std::ios::binary | std::ios::trunc);
    f << serializeResult(r);
    if (!f.flush()) err << "hil station: cannot write " << o.result_file << '\n';
  }
  if (!o.json.empty()) {
    try {
      report::writeJsonReport(o.json, results.results);
    } catch (const std::exception& e) {
      err << "hil station: " << e.what() << '\n';
    }
  }
  report::printSummary(out, results.results);
  printLinkSummary(out, r, station.role);
  return r.passed() ? 0 : 1;
}

}  // namespace hil::cli
