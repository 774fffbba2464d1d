// RdtFtSensor on loopback: against RdtEmulator (streaming, scaling, commands, injected faults,
// disconnect timing) and against a hand-driven UDP socket that plays the sensor byte by byte
// (the exact request bytes the driver sends, sequence wrap, stale records, malformed sizes).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "drivers/monotonic_clock.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"

namespace hil::drivers {
namespace {

using controllers::TimeNs;
using rdt::Malformed;
using rdt::RdtEmulator;
using rdt::RdtEmulatorConfig;

constexpr TimeNs kMs = 1'000'000;

std::string uriFor(std::uint16_t port, const std::string& query = "") {
  return "hexe://127.0.0.1:" + std::to_string(port) + query;
}

/// Reads every 1 ms for `duration`; returns the number of Ok reads and keeps the last sample.
struct Poller {
  RdtFtSensor& sensor;
  WrenchSample last{};
  Status last_status{};
  int ok{0};
  int reads{0};
  void run(TimeNs duration) {
    const TimeNs t0 = monotonicNs();
    while (monotonicNs() - t0 < duration) {
      last_status = sensor.read(monotonicNs(), last);
      ++reads;
      ok += last_status.ok();
      sleepNs(kMs);
    }
  }
};

struct Bench {
  explicit Bench(RdtEmulatorConfig config = {}, const std::string& query = "")
      : emulator(std::make_unique<RdtEmulator>(config)),
        sensor("test/ft", RdtFtSensorConfig{uriFor(emulator->port(), query)}) {
    sensor.configure();
    sensor.activate();
  }
  std::unique_ptr<RdtEmulator> emulator;
  RdtFtSensor sensor;
};

TEST(RdtFtSensor, StreamsAt500HzWithoutGaps) {
  Bench b;
  Poller p{b.sensor};
  p.run(1000 * kMs);
  (void)b.sensor.read(monotonicNs(), p.last);  // collect what is in flight
  const RdtCounters& c = b.sensor.counters();
  const rdt::RdtEmulatorStats e = b.emulator->stats();
  // 500 Hz for 1 s (the emulator skips a deadline it wakes a period late for, under load).
  EXPECT_GE(e.records_sent, 450u);
  EXPECT_LE(e.records_sent, 505u);
  // Everything sent arrived (one may still be in flight), in order.
  EXPECT_GE(c.received + 1, e.records_sent);
  EXPECT_LE(c.received, e.records_sent);
  EXPECT_EQ(c.gaps, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.stale, 0u);
  // Every 1 ms read is Ok and the stream was never restarted, unless the machine starved the
  // emulator's thread for most of the 100 ms timeout (then a timeout is the right answer).
  if (e.max_late < 80 * kMs) {
    EXPECT_EQ(p.ok, p.reads) << c.restarts << " restarts, emulator worst lateness "
                             << e.max_late / 1e6 << " ms";
    EXPECT_EQ(e.starts, 1u);
  } else {
    std::printf("emulator starved for %.1f ms: not checking that every read was Ok\n",
                e.max_late / 1e6);
  }
  EXPECT_TRUE(p.last_status.ok()) << p.last_status.reason;
}

TEST(RdtEmulator, BindsOnlyLoopbackAddresses) {
  // 127.0.0.2 is loopback (all of 127.0.0.0/8 is): the driver reaches the emulator there.
  RdtEmulatorConfig c;
  c.loopback_address = 0x7F00'0002;
  RdtEmulator at2(c);
  RdtFtSensor sensor("test/ft",
                     RdtFtSensorConfig{"hexe://127.0.0.2:" + std::to_string(at2.port())});
  sensor.configure();
  sensor.activate();  // waits for the first record from 127.0.0.2
  EXPECT_GE(sensor.counters().received, 1u);
  sensor.shutdown();
  // 10.0.0.1 and 0.0.0.0 (every interface) are not: refused before any socket exists.
  for (const std::uint32_t off : {0x0A00'0001u, 0x0000'0000u}) {
    c.loopback_address = off;
    try {
      RdtEmulator e(c);
      FAIL() << "bound a non-loopback address";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("is not a loopback address (127.0.0.0/8)"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(RdtFtSensor, ScalesHexECountsToNewtonsAndNewtonMetres) {
  RdtEmulatorConfig cfg;  // HEX-E scaling, no noise
  cfg.S_F_constant = {1.23456, -2.5, 100.0, 0.123456, -0.5, 0.00002};
  Bench b(cfg);
  Poller p{b.sensor};
  p.run(20 * kMs);
  ASSERT_TRUE(p.last_status.ok());
  // Counts on the wire: round(F * 10000) and round(T * 100000), then / the same.
  EXPECT_DOUBLE_EQ(p.last.S_F[0], 12346.0 / 10000.0);
  EXPECT_DOUBLE_EQ(p.last.S_F[1], -25000.0 / 10000.0);
  EXPECT_DOUBLE_EQ(p.last.S_F[2], 1000000.0 / 10000.0);
  EXPECT_DOUBLE_EQ(p.last.S_F[3], 12346.0 / 100000.0);
  EXPECT_DOUBLE_EQ(p.last.S_F[4], -50000.0 / 100000.0);
  EXPECT_DOUBLE_EQ(p.last.S_F[5], 2.0 / 100000.0);
}

TEST(RdtFtSensor, UriCountsPerUnitOverrideTheDefault) {
  RdtEmulatorConfig cfg;
  cfg.S_F_constant = {4.0, 0, 0, 2.0, 0, 0};  // 40000 and 200000 counts on the wire
  Bench b(cfg, "?counts_per_force=20000&counts_per_torque=400000");
  Poller p{b.sensor};
  p.run(20 * kMs);
  ASSERT_TRUE(p.last_status.ok());
  EXPECT_DOUBLE_EQ(p.last.S_F[0], 2.0);  // 40000 / 20000
  EXPECT_DOUBLE_EQ(p.last.S_F[3], 0.5);  // 200000 / 400000
}

TEST(RdtFtSensor, SendsRateAndFilterFromTheUri) {
  Bench b({}, "?rate=100&filter=15");
  const rdt::RdtEmulatorStats s0 = b.emulator->stats();
  EXPECT_EQ(s0.rate_hz, 100u);
  EXPECT_EQ(s0.filter_code, 4u);  // 15 Hz
  const std::uint64_t before = b.sensor.counters().received;
  Poller p{b.sensor};
  p.run(500 * kMs);
  const std::uint64_t got = b.sensor.counters().received - before;
  EXPECT_GE(got, 45u);  // 100 Hz for 0.5 s
  EXPECT_LE(got, 55u);
  EXPECT_TRUE(p.last_status.ok());
}

TEST(RdtFtSensor, BiasCommandZeroesTheOutputAndClearRestoresIt) {
  RdtEmulatorConfig cfg;
  cfg.S_F_constant = {3.0, -4.0, 5.0, 0.3, -0.4, 0.5};
  Bench b(cfg);
  Poller p{b.sensor};
  p.run(20 * kMs);
  EXPECT_DOUBLE_EQ(p.last.S_F[2], 5.0);
  b.sensor.setSensorBias();
  p.run(20 * kMs);
  EXPECT_EQ(b.emulator->stats().bias_requests, 1u);
  EXPECT_TRUE(b.emulator->stats().biased);
  for (std::size_t k = 0; k < 6; ++k) EXPECT_EQ(p.last.S_F[k], 0.0) << "axis " << k;
  b.emulator->setWrench({4.0, -4.0, 5.0, 0.3, -0.4, 0.5});  // +1 N on x after the bias
  p.run(20 * kMs);
  EXPECT_DOUBLE_EQ(p.last.S_F[0], 1.0);
  b.sensor.clearSensorBias();
  p.run(20 * kMs);
  EXPECT_FALSE(b.emulator->stats().biased);
  EXPECT_DOUBLE_EQ(p.last.S_F[0], 4.0);
}

TEST(RdtFtSensor, CountsSequenceGapsAndKeepsStreaming) {
  Bench b;
  Poller p{b.sensor};
  p.run(20 * kMs);
  b.emulator->injectGap(5);
  p.run(20 * kMs);
  b.emulator->injectGap(1);
  p.run(20 * kMs);
  EXPECT_EQ(b.sensor.counters().gaps, 2u);
  EXPECT_EQ(b.sensor.counters().lost, 6u);
  EXPECT_TRUE(p.last_status.ok());
}

TEST(RdtFtSensor, NonzeroStatusWordIsAFaultUntilHealthyAgain) {
  RdtEmulatorConfig cfg;
  cfg.S_F_constant = {1.0, 0, 0, 0, 0, 0};
  Bench b(cfg);
  Poller p{b.sensor};
  p.run(10 * kMs);
  ASSERT_TRUE(p.last_status.ok());
  b.emulator->setStatus(0x80010000u);
  b.emulator->setWrench({9.0, 0, 0, 0, 0, 0});  // must not be trusted from faulted records
  p.run(20 * kMs);
  EXPECT_EQ(p.last_status.code, StatusCode::kFault);
  EXPECT_STREQ(p.last_status.reason, "sensor status word reports an error");
  EXPECT_GT(b.sensor.counters().status_errors, 0u);
  EXPECT_EQ(b.sensor.counters().last_status, 0x80010000u);
  EXPECT_DOUBLE_EQ(p.last.S_F[0], 1.0);  // the last healthy sample
  b.emulator->setStatus(0);
  p.run(20 * kMs);
  EXPECT_TRUE(p.last_status.ok());
  EXPECT_DOUBLE_EQ(p.last.S_F[0], 9.0);
}

TEST(RdtFtSensor, MalformedDatagramsAreCountedAndDropped) {
  RdtEmulatorConfig cfg;
  cfg.S_F_constant = {2.0, 0, 0, 0, 0, 0};
  Bench b(cfg);
  Poller p{b.sensor};
  p.run(10 * kMs);
  b.emulator->injectMalformed(Malformed::kEmpty, 3);
  p.run(30 * kMs);
  b.emulator->injectMalformed(Malformed::kTruncated, 3);
  p.run(30 * kMs);
  b.emulator->injectMalformed(Malformed::kOversize, 3);
  p.run(30 * kMs);
  b.emulator->injectMalformed(Malformed::kHuge, 3);
  p.run(30 * kMs);
  const RdtCounters& c = b.sensor.counters();
  EXPECT_EQ(b.emulator->stats().malformed_sent, 12u);
  EXPECT_EQ(c.malformed, 12u);
  EXPECT_EQ(c.last_malformed, rdt::ParseResult::kTooLong);
  EXPECT_EQ(c.gaps, 0u);  // malformed datagrams take no sequence number
  EXPECT_TRUE(p.last_status.ok());
  EXPECT_DOUBLE_EQ(p.last.S_F[0], 2.0);
  // Rate-limited: one line for the first burst (1 s interval), taken off the loop.
  std::array<char, 160> line{};
  ASSERT_TRUE(b.sensor.takeLogLine(line));
  EXPECT_NE(std::string(line.data()).find("malformed datagram(s) dropped"), std::string::npos)
      << line.data();
  EXPECT_FALSE(b.sensor.takeLogLine(line));
}

TEST(RdtFtSensor, EmulatorKilledIsDisconnectedAfterTheTimeout) {
  Bench b;
  // Poll as a loop would, noting when the driver last took in a new record: its timeout runs
  // from there (on a loaded machine the emulator's last record may be several ms older than
  // the kill, so the kill is the wrong origin for the lower bound).
  WrenchSample s;
  std::uint32_t sequence = 0;
  TimeNs t_record = 0;
  auto poll = [&]() {
    const TimeNs now = monotonicNs();
    const Status status = b.sensor.read(now, s);
    if (status.ok() && s.sequence != sequence) {
      sequence = s.sequence;
      t_record = now;
    }
    return status;
  };
  const TimeNs t_start = monotonicNs();
  while (monotonicNs() - t_start < 50 * kMs) {
    ASSERT_TRUE(poll().ok());
    sleepNs(kMs / 2);
  }
  b.emulator.reset();  // the process is gone
  const TimeNs t_kill = monotonicNs();
  Status status = poll();
  while (status.code != StatusCode::kDisconnected && monotonicNs() - t_kill < 1000 * kMs) {
    sleepNs(kMs / 2);
    status = poll();
  }
  const TimeNs t_disconnected = monotonicNs();
  const TimeNs elapsed = t_disconnected - t_kill;
  RecordProperty("disconnected_after_us", static_cast<int>(elapsed / 1000));
  std::printf("disconnected %.1f ms after the emulator was killed, %.1f ms after its last record\n",
              elapsed / 1e6, (t_disconnected - t_record) / 1e6);
  ASSERT_EQ(status.code, StatusCode::kDisconnected);
  EXPECT_STREQ(status.reason, "no data from sensor");
  // Not before the 100 ms timeout has run from the last record (one 0.5 ms poll of slack: the
  // record's arrival is known to within the poll that took it in), and reported no later than
  // 100 ms plus scheduling slack after the kill.
  EXPECT_GE(t_disconnected - t_record, 99 * kMs) << (t_disconnected - t_record) / 1e6 << " ms";
  EXPECT_LE(elapsed, 115 * kMs) << elapsed / 1e6 << " ms";
  EXPECT_EQ(b.sensor.timeout(), 100 * kMs);
}

TEST(RdtFtSensor, TimeoutFromTheUri) {
  Bench b({}, "?timeout_ms=30");
  EXPECT_EQ(b.sensor.timeout(), 30 * kMs);
  b.emulator->setSilent(true);
  const TimeNs t0 = monotonicNs();
  WrenchSample s;
  while (b.sensor.read(monotonicNs(), s).code != StatusCode::kDisconnected &&
         monotonicNs() - t0 < 1000 * kMs) {
    sleepNs(kMs / 2);
  }
  EXPECT_LE(monotonicNs() - t0, 45 * kMs);
}

TEST(RdtFtSensor, UnpluggedThenPluggedBackRecoversWithoutReconfiguring) {
  Bench b;
  Poller p{b.sensor};
  p.run(20 * kMs);
  b.emulator->setSilent(true);
  p.run(150 * kMs);
  EXPECT_EQ(p.last_status.code, StatusCode::kDisconnected);
  b.emulator->setSilent(false);
  p.ok = 0;
  p.reads = 0;
  p.run(100 * kMs);
  EXPECT_TRUE(p.last_status.ok()) << p.last_status.reason;
  // Plugged back: Ok within a few ms (the stream resumes on its own; no restart needed).
  EXPECT_GE(p.ok, p.reads - 10);
  // The sensor kept counting behind the cable; after a timeout the driver resynchronises
  // instead of calling that a gap.
  EXPECT_EQ(b.sensor.counters().gaps, 0u);
}

TEST(RdtFtSensor, BadUriIsAConfigurationErrorNamingIt) {
  RdtFtSensor sensor("left/ft", RdtFtSensorConfig{"hexe://127.0.0.1?rate=300"});
  try {
    sensor.configure();
    FAIL() << "configure() accepted a bad URI";
  } catch (const ConfigurationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("left/ft"), std::string::npos) << what;
    EXPECT_NE(what.find("hexe://127.0.0.1?rate=300"), std::string::npos) << what;
    EXPECT_NE(what.find("divides 1000"), std::string::npos) << what;
  }
  EXPECT_EQ(sensor.lifecycle(), Lifecycle::kUnconfigured);
  WrenchSample s;
  EXPECT_EQ(sensor.read(0, s).code, StatusCode::kRefused);
  EXPECT_THROW(sensor.setSensorBias(), ConfigurationError);

  RdtFtSensor other("right/ft", RdtFtSensorConfig{"tcp://127.0.0.1"});
  EXPECT_THROW(other.configure(), ConfigurationError);
}

TEST(RdtFtSensor, ActivateWithoutASensorThrowsInBoundedTime) {
  // A port that nobody serves: bind one, note it, close it.
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  ::close(fd);
  RdtFtSensorConfig cfg{uriFor(ntohs(a.sin_port))};
  cfg.first_record_wait = 200 * kMs;
  RdtFtSensor sensor("test/ft", cfg);
  sensor.configure();
  const TimeNs t0 = monotonicNs();
  try {
    sensor.activate();
    FAIL() << "activate() without a sensor";
  } catch (const ConfigurationError& e) {
    EXPECT_NE(std::string(e.what()).find("no record from the sensor"), std::string::npos)
        << e.what();
  }
  EXPECT_LT(monotonicNs() - t0, 400 * kMs);
  EXPECT_EQ(sensor.lifecycle(), Lifecycle::kInactive);
}

// ---------------------------------------------------------------------------------------------
// A UDP socket on loopback playing the sensor, so every byte is written by the test.

class HandSensor {
 public:
  HandSensor() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    EXPECT_EQ(::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len), 0);
    port_ = ntohs(a.sin_port);
  }
  ~HandSensor() { ::close(fd_); }
  std::uint16_t port() const { return port_; }

  /// The next request's bytes (waits at most 1 s; empty on timeout). Remembers the sender.
  std::vector<std::uint8_t> receive() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 1000) != 1) return {};
    std::vector<std::uint8_t> b(64);
    peer_len_ = sizeof peer_;
    const ssize_t n =
        ::recvfrom(fd_, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&peer_), &peer_len_);
    b.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return b;
  }
  void send(const std::vector<std::uint8_t>& bytes) {
    ASSERT_EQ(::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&peer_),
                       peer_len_),
              static_cast<ssize_t>(bytes.size()));
  }

 private:
  int fd_{-1};
  std::uint16_t port_{0};
  sockaddr_in peer_{};
  socklen_t peer_len_{sizeof(sockaddr_in)};
};

/// 36 record bytes: sequence, ft_sequence 0, status, Fx counts, other counts 0.
std::vector<std::uint8_t> record(std::uint32_t seq, std::uint32_t status, std::int32_t fx) {
  const auto ufx = static_cast<std::uint32_t>(fx);
  std::vector<std::uint8_t> b{static_cast<std::uint8_t>(seq >> 24),
                              static_cast<std::uint8_t>(seq >> 16),
                              static_cast<std::uint8_t>(seq >> 8),
                              static_cast<std::uint8_t>(seq),
                              0,
                              0,
                              0,
                              0,
                              static_cast<std::uint8_t>(status >> 24),
                              static_cast<std::uint8_t>(status >> 16),
                              static_cast<std::uint8_t>(status >> 8),
                              static_cast<std::uint8_t>(status),
                              static_cast<std::uint8_t>(ufx >> 24),
                              static_cast<std::uint8_t>(ufx >> 16),
                              static_cast<std::uint8_t>(ufx >> 8),
                              static_cast<std::uint8_t>(ufx)};
  b.resize(36, 0);
  return b;
}

TEST(RdtFtSensorBytes, RequestsOnTheWireAndSequenceRules) {
  HandSensor hand;
  RdtFtSensor sensor("test/ft",
                     RdtFtSensorConfig{"netft://127.0.0.1:" + std::to_string(hand.port()) +
                                       "?rate=500&filter=15"});
  sensor.configure();
  WrenchSample s;
  EXPECT_EQ(sensor.read(0, s).code, StatusCode::kDisconnected);  // inactive: nothing streams
  std::thread activating([&] { sensor.activate(); });
  const std::vector<std::uint8_t> rate = hand.receive();
  const std::vector<std::uint8_t> filter = hand.receive();
  const std::vector<std::uint8_t> start = hand.receive();
  EXPECT_EQ(rate, (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x82, 0x00, 0x00, 0x00, 0x02}));
  EXPECT_EQ(filter, (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x81, 0x00, 0x00, 0x00, 0x04}));
  EXPECT_EQ(start, (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00}));
  hand.send(record(0xFFFFFFFEu, 0, 1'500'000));  // Net F/T: 1e6 counts/N -> 1.5 N
  activating.join();
  ASSERT_TRUE(sensor.active());

  hand.send(record(0xFFFFFFFFu, 0, 2'000'000));
  hand.send(record(0x00000000u, 0, 2'500'000));  // wraps: not a gap
  sleepNs(5 * kMs);
  ASSERT_TRUE(sensor.read(0, s).ok());
  EXPECT_EQ(s.sequence, 0u);
  EXPECT_DOUBLE_EQ(s.S_F[0], 2.5);
  EXPECT_EQ(sensor.counters().gaps, 0u);

  hand.send(record(0x00000000u, 0, 9'000'000));  // repeated
  hand.send(record(0xFFFFFFF0u, 0, 9'000'000));  // older
  std::vector<std::uint8_t> short_one = record(1, 0, 0);
  short_one.pop_back();
  std::vector<std::uint8_t> long_one = record(1, 0, 0);
  long_one.push_back(0);
  hand.send(short_one);
  hand.send(long_one);
  hand.send(record(0x00000003u, 0, -250'000));  // skips 1 and 2
  sleepNs(5 * kMs);
  ASSERT_TRUE(sensor.read(0, s).ok());
  EXPECT_EQ(s.sequence, 3u);
  EXPECT_DOUBLE_EQ(s.S_F[0], -0.25);
  const RdtCounters& c = sensor.counters();
  EXPECT_EQ(c.received, 4u);
  EXPECT_EQ(c.stale, 2u);
  EXPECT_EQ(c.malformed, 2u);
  EXPECT_EQ(c.gaps, 1u);
  EXPECT_EQ(c.lost, 2u);

  sensor.setSensorBias();
  EXPECT_EQ(hand.receive(),
            (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x42, 0x00, 0x00, 0x00, 0xFF}));
  sensor.deactivate();
  EXPECT_EQ(hand.receive(),
            (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
}

// ---------------------------------------------------------------------------------------------
// The emulator on its own, driven by hand-written request bytes.

/// A host-side socket talking to an emulator.
class HandHost {
 public:
  explicit HandHost(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  }
  ~HandHost() { ::close(fd_); }
  void send(const std::vector<std::uint8_t>& b) {
    ASSERT_EQ(::send(fd_, b.data(), b.size(), 0), static_cast<ssize_t>(b.size()));
  }
  /// The next datagram, or empty after `timeout_ms`.
  std::vector<std::uint8_t> receive(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return {};
    std::vector<std::uint8_t> b(256);
    const ssize_t n = ::recv(fd_, b.data(), b.size(), 0);
    b.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return b;
  }

 private:
  int fd_{-1};
};

TEST(RdtEmulator, FiniteStreamOfHandCheckedRecords) {
  RdtEmulatorConfig cfg;
  cfg.S_F_constant = {1.0, -1.0, 0.0, 0.5, 0.0, 0.0};  // HEX-E: 10000, -10000, 0, 50000 counts
  RdtEmulator emulator(cfg);
  HandHost host(emulator.port());
  host.send({0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x03});  // start, 3 samples
  for (std::uint8_t seq = 1; seq <= 3; ++seq) {
    const std::vector<std::uint8_t> r = host.receive(1000);
    ASSERT_EQ(r.size(), 36u);
    const std::vector<std::uint8_t> expected{
        0x00, 0x00, 0x00, seq,                                 // rdt_sequence (first_sequence 1)
        0x00, 0x00, 0x00, static_cast<std::uint8_t>(seq - 1),  // ft_sequence from 0
        0x00, 0x00, 0x00, 0x00,                                // status
        0x00, 0x00, 0x27, 0x10,                                // Fx 10000
        0xFF, 0xFF, 0xD8, 0xF0,                                // Fy -10000
        0x00, 0x00, 0x00, 0x00,                                // Fz
        0x00, 0x00, 0xC3, 0x50,                                // Tx 50000
        0x00, 0x00, 0x00, 0x00,
        0x00, 0x00, 0x00, 0x00};
    EXPECT_EQ(r, expected) << "record " << int{seq};
  }
  EXPECT_TRUE(host.receive(50).empty()) << "a 3-sample stream sent a 4th record";
  EXPECT_FALSE(emulator.stats().streaming);
  host.send({0x12, 0x34, 0x00, 0x03, 0x00, 0x00, 0x00, 0x00});  // buffered: not emulated
  host.send({0x21, 0x43, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00});  // bad header
  sleepNs(10 * kMs);
  EXPECT_EQ(emulator.stats().bad_requests, 2u);
  EXPECT_TRUE(host.receive(20).empty());
}

TEST(RdtEmulator, WrenchSourceThroughTheSensorSideFilter) {
  RdtEmulatorConfig cfg;
  cfg.filter = rdt::Filter::k15Hz;
  int calls = 0;
  cfg.source = [&calls](TimeNs) {  // a step: 0 N on the first sample, 10 N on x afterwards
    return std::array<double, 6>{calls++ == 0 ? 0.0 : 10.0, 0, 0, 0, 0, 0};
  };
  RdtEmulator emulator(cfg);
  HandHost host(emulator.port());
  host.send({0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x03});
  // alpha = 1 - exp(-2 pi 15 Hz 2 ms) = 0.171796; y = 0, 1.717958, 3.140778 N, i.e. 0, 17180,
  // 31408 counts (worked out separately).
  const std::uint32_t expected_fx[] = {0, 17180, 31408};
  for (std::uint32_t fx : expected_fx) {
    const std::vector<std::uint8_t> r = host.receive(1000);
    ASSERT_EQ(r.size(), 36u);
    const std::uint32_t got = (std::uint32_t{r[12]} << 24) | (std::uint32_t{r[13]} << 16) |
                              (std::uint32_t{r[14]} << 8) | r[15];
    EXPECT_EQ(got, fx);
  }
}

}  // namespace
}  // namespace hil::drivers
