// SmpHand against SmpEmulator over a socket pair: the configure sequence on the bus, the unit
// conversion, command rate limiting, error replies and impulses, fast stop, malformed frames,
// silence and a vanished peer; and what opening a real CAN_RAW socket says on this kernel. And
// the same driver over smp+unix://: a Unix SOCK_SEQPACKET socket listening at a path, the
// emulator on the connection it accepts (as `hil emulate` serves it).
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "drivers/monotonic_clock.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"

namespace hil::drivers {
namespace {

using smp::Command;
using smp::SmpEmulator;
using smp::SmpEmulatorConfig;

void sleepMs(int ms) { sleepNs(TimeNs{ms} * 1'000'000); }

struct Bench {
  explicit Bench(SmpEmulatorConfig ec = {}, SmpHandConfig hc = {})
      : emulator(std::make_unique<SmpEmulator>(std::move(ec))) {
    hc.uri = hc.uri.empty() ? "smp+can://socketpair?module=12" : hc.uri;
    hc.transport_fd = emulator->takeHostFd();
    hand = std::make_unique<SmpHand>("test/smp", hc);
  }
  ~Bench() { hand.reset(); }
  /// write (when given) + read every 1 ms for `ms`; returns the last read status.
  Status loop(int ms, const HandCommand* cmd = nullptr) {
    Status s;
    for (int k = 0; k < ms; ++k) {
      if (cmd != nullptr) (void)hand->write(monotonicNs(), *cmd);
      s = hand->read(monotonicNs(), state);
      sleepMs(1);
    }
    return s;
  }
  std::unique_ptr<SmpEmulator> emulator;
  std::unique_ptr<SmpHand> hand;
  HandState state;
};

std::uint8_t cmdOf(const smp::ReceivedMessage& r) { return r.message.command(); }

TEST(SmpHand, ConfigureAcknowledgesReferencesInOrderThenStartsStreams) {
  Bench b;
  b.hand->configure();
  const std::vector<smp::ReceivedMessage> rx = b.emulator->received();
  ASSERT_GE(rx.size(), 20u);
  // ACK then a one-shot GET_STATE, module by module.
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(rx[2 * i].message.module, 12 + i);
    EXPECT_EQ(cmdOf(rx[2 * i]), static_cast<std::uint8_t>(Command::kAck));
    EXPECT_EQ(rx[2 * i].message.d_len, 1);
    EXPECT_EQ(rx[2 * i + 1].message.module, 12 + i);
    float period = -1;
    std::uint8_t mode = 0;
    ASSERT_TRUE(smp::decodeGetState(rx[2 * i + 1].message, period, mode));
    EXPECT_EQ(period, 0.0F);
    EXPECT_EQ(mode, 0x05);
  }
  // References: index, middle, ring+little, thumb flexion, thumb opposition = 14 15 16 13 12.
  std::vector<int> referenced;
  for (const auto& r : rx) {
    if (cmdOf(r) == static_cast<std::uint8_t>(Command::kReference))
      referenced.push_back(r.message.module);
  }
  EXPECT_EQ(referenced, (std::vector<int>{14, 15, 16, 13, 12}));
  // Last: the streams, 10 ms (0.01f), position + current.
  for (std::size_t i = 0; i < 5; ++i) {
    const smp::Message& m = rx[rx.size() - 5 + i].message;
    float period = 0;
    std::uint8_t mode = 0;
    ASSERT_TRUE(smp::decodeGetState(m, period, mode));
    EXPECT_EQ(m.module, 12 + i);
    EXPECT_EQ(period, 0.01F);
    EXPECT_EQ(mode, 0x05);
  }
  EXPECT_TRUE(b.hand->read(monotonicNs(), b.state).ok());
  EXPECT_TRUE(b.state.homed);
  // Referenced at the open stop: every channel reads 0 rad.
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(b.state.position[i], 0.0, 1e-9) << i;
}

TEST(SmpHand, ModulesAlreadyReferencedAreNotReferencedAgain) {
  SmpEmulatorConfig ec;
  ec.referenced_at_start = true;
  ec.power_on_deg = 30.0;  // referenced: reads 30 deg = 0.5235987756 rad
  Bench b(std::move(ec));
  b.hand->configure();
  for (const auto& r : b.emulator->received()) {
    EXPECT_NE(cmdOf(r), static_cast<std::uint8_t>(Command::kReference));
  }
  ASSERT_TRUE(b.hand->read(monotonicNs(), b.state).ok());
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(b.state.position[i], 0.5235987756, 1e-6) << i;
}

TEST(SmpHand, RadiansBecomeDegreesOnTheWireAndBack) {
  Bench b;
  b.hand->configure();
  b.hand->activate();
  HandCommand cmd;
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.1 * static_cast<double>(i + 1);
  ASSERT_TRUE(b.loop(400, &cmd).ok());
  // 0.1 rad = 5.729577951 deg, ..., 0.5 rad = 28.64788976 deg.
  const double deg[5] = {5.729577951, 11.459155903, 17.188733854, 22.918311805, 28.647889757};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(b.emulator->targetDeg(i), deg[i], 1e-5) << i;
    EXPECT_NEAR(b.state.position[i], 0.1 * static_cast<double>(i + 1), 1e-6) << i;
  }
}

TEST(SmpHand, AnUnchangedTargetIsNotResentAndChangesAreRateLimited) {
  Bench b;
  b.hand->configure();
  b.hand->activate();
  const std::uint64_t moves0 = b.emulator->stats().moves;  // the 5 hold moves
  EXPECT_EQ(moves0, 5u);
  HandCommand cmd;
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.3;
  (void)b.loop(100, &cmd);
  EXPECT_EQ(b.emulator->stats().moves - moves0, 5u);  // once per module
  // A ramp at every 1 ms cycle: at most one MOVE_POS per module per 5 ms.
  const TimeNs t0 = monotonicNs();
  for (int k = 0; k < 100; ++k) {
    for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.3 + 0.001 * k;
    (void)b.hand->write(monotonicNs(), cmd);
    (void)b.hand->read(monotonicNs(), b.state);
    sleepMs(1);
  }
  const double elapsed_ms = static_cast<double>(monotonicNs() - t0) * 1e-6;
  sleepMs(20);
  const std::uint64_t ramp = b.emulator->stats().moves - moves0 - 5;
  EXPECT_LE(static_cast<double>(ramp), 5.0 * (elapsed_ms / 5.0 + 1.0));
  EXPECT_GE(ramp, 5u * 10u);  // and they do go out
}

TEST(SmpHand, MalformedFramesAreCountedAndTheHandStaysOk) {
  Bench b;
  b.hand->configure();
  b.hand->activate();
  const smp::ParserCounters before = b.hand->counters().parser;
  b.emulator->injectMalformed(12);  // two rounds of the six kinds
  Status s = b.loop(50);
  EXPECT_TRUE(s.ok()) << s.reason;
  const smp::ParserCounters& p = b.hand->counters().parser;
  EXPECT_EQ(p.bad_length - before.bad_length, 4u);            // len 0, D-Len mismatch
  EXPECT_EQ(p.fragment_orphan - before.fragment_orphan, 2u);  // END without START
  EXPECT_EQ(p.foreign_id - before.foreign_id, 2u);            // module 11
  EXPECT_EQ(p.bad_frame - before.bad_frame, 2u);              // RTR
  EXPECT_EQ(p.fragment_broken - before.fragment_broken, 2u);  // END with the wrong count
}

TEST(SmpHand, AnErrorImpulseIsAFaultUntilAcknowledged) {
  Bench b;
  b.hand->configure();
  b.hand->activate();
  ASSERT_TRUE(b.loop(20).ok());
  b.emulator->injectError(2, smp::ErrorCode::kCurrent);
  const Status s = b.loop(20);
  EXPECT_EQ(s.code, StatusCode::kFault) << s.reason;
  EXPECT_EQ(b.hand->counters().last_error_module, 14);
  EXPECT_EQ(b.hand->counters().last_error_code, 0xDE);
  EXPECT_GE(b.hand->counters().error_impulses, 1u);
  EXPECT_EQ(b.hand->moduleState(2).error, 0xDE);
  b.hand->acknowledgeErrors();
  EXPECT_TRUE(b.loop(30).ok());
}

TEST(SmpHand, FastStopHoldsRefusesMovesAndClearsOnAcknowledge) {
  Bench b;
  b.hand->configure();
  b.hand->activate();
  HandCommand cmd;
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 1.5;
  (void)b.loop(60, &cmd);  // 86 deg at 360 deg/s: still moving after 60 ms
  ASSERT_TRUE(b.hand->fastStop().ok());
  Status s = b.loop(20);
  EXPECT_EQ(s.code, StatusCode::kFault);
  const double stopped = b.state.position[0];
  EXPECT_GT(stopped, 0.1);
  EXPECT_LT(stopped, 1.4);
  // Moves are refused with ERROR_FAST_STOP while latched.
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.2;
  (void)b.loop(30, &cmd);
  EXPECT_EQ(b.hand->counters().last_failed_command, 0xB0);
  EXPECT_EQ(b.hand->counters().last_error_code, 0xD9);
  EXPECT_NEAR(b.state.position[0], stopped, 1e-6);
  b.hand->acknowledgeErrors();
  s = b.loop(400, &cmd);
  EXPECT_TRUE(s.ok()) << s.reason;
  EXPECT_NEAR(b.state.position[0], 0.2, 1e-4);
}

TEST(SmpHand, SilenceIsDisconnectedWithinTheTimeoutAndRecovers) {
  Bench b;
  b.hand->configure();
  b.hand->activate();
  ASSERT_TRUE(b.loop(20).ok());
  b.emulator->setSilent(true);
  const TimeNs t0 = monotonicNs();
  Status s = b.hand->read(monotonicNs(), b.state);
  while (s.ok() && monotonicNs() - t0 < 1'000'000'000) {
    sleepMs(1);
    s = b.hand->read(monotonicNs(), b.state);
  }
  const TimeNs elapsed = monotonicNs() - t0;
  EXPECT_EQ(s.code, StatusCode::kDisconnected);
  EXPECT_STREQ(s.reason, "no state from module");
  EXPECT_LE(elapsed, 100'000'000 + 20'000'000);
  EXPECT_GE(elapsed, 100'000'000 - 12'000'000);  // not before the timeout (less one period)
  (void)b.loop(150);
  EXPECT_GE(b.hand->counters().restarts, 1u);
  b.emulator->setSilent(false);
  EXPECT_TRUE(b.loop(50).ok());
}

TEST(SmpHand, AVanishedPeerIsDisconnectedAtOnce) {
  Bench b;
  b.hand->configure();
  b.hand->activate();
  ASSERT_TRUE(b.loop(10).ok());
  b.emulator->stop();
  const Status s = b.hand->read(monotonicNs(), b.state);
  EXPECT_EQ(s.code, StatusCode::kDisconnected);
  EXPECT_STREQ(s.reason, "CAN transport closed");
  HandCommand cmd;
  EXPECT_EQ(b.hand->write(monotonicNs(), cmd).code, StatusCode::kDisconnected);
}

TEST(SmpHand, NoReplyAtConfigureNamesTheModuleAndStep) {
  SmpHandConfig hc;
  hc.reply_wait = 20'000'000;
  Bench b({}, hc);
  b.emulator->setSilent(true);
  try {
    b.hand->configure();
    FAIL() << "configure() did not throw";
  } catch (const ConfigurationError& e) {
    EXPECT_NE(std::string(e.what()).find("no reply to CMD_ACK from module 12 (Thumb_Opposition)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(b.hand->lifecycle(), Lifecycle::kUnconfigured);
}

TEST(SmpHand, TheRealCanSocketExplainsItself) {
  // On this kernel socket(PF_CAN, ...) fails with EAFNOSUPPORT; where CAN exists, the interface
  // below does not. Either way configure() throws naming the URI and the cause.
  SmpHandConfig hc;
  hc.uri = "smp+can://hilnocan0?module=12";
  SmpHand hand("test/can", hc);
  try {
    hand.configure();
    FAIL() << "configure() did not throw";
  } catch (const ConfigurationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("smp+can://hilnocan0?module=12"), std::string::npos) << what;
    const bool no_can = what.find("this kernel has no CAN sockets") != std::string::npos;
    const bool no_if = what.find("no CAN interface 'hilnocan0'") != std::string::npos;
    EXPECT_TRUE(no_can || no_if) << what;
    if (no_can) std::printf("[ note ] %s\n", what.c_str());
  }
}

TEST(SmpHand, BadUriIsAConfigurationError) {
  SmpHandConfig hc;
  hc.uri = "smp+can://can0";
  SmpHand hand("test/bad", hc);
  EXPECT_THROW(hand.configure(), ConfigurationError);
}

// ---- smp+unix:// --------------------------------------------------------------------------

/// A SOCK_SEQPACKET socket listening at a fresh path in a temporary folder.
struct UnixListener {
  UnixListener() {
    char folder[] = "/tmp/hil_smp_unix_XXXXXX";
    EXPECT_NE(::mkdtemp(folder), nullptr);
    dir = folder;
    path = dir + "/sih.sock";
    fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, path.c_str(), path.size());
    EXPECT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
    EXPECT_EQ(::listen(fd, 1), 0);
  }
  ~UnixListener() {
    ::close(fd);
    ::unlink(path.c_str());
    ::rmdir(dir.c_str());
  }
  std::string dir, path;
  int fd{-1};
};

TEST(SmpHand, OverAUnixSocketConfiguresAndMoves) {
  UnixListener listener;
  SmpHandConfig hc;
  hc.uri = "smp+unix://" + listener.path + "?module=12";
  SmpHand hand("test/smp+unix", hc);
  // The driver connects at configure; the emulator takes the accepted end. connect() completes
  // against the backlog, so accept after the driver has connected, in this thread: configure()
  // then waits for replies, which the emulator's thread sends once it has the connection.
  std::unique_ptr<SmpEmulator> emulator;
  std::thread acceptor([&] {
    const int conn = ::accept4(listener.fd, nullptr, nullptr, SOCK_CLOEXEC);
    ASSERT_GE(conn, 0);
    SmpEmulatorConfig ec;
    ec.module_fd = conn;
    emulator = std::make_unique<SmpEmulator>(std::move(ec));
  });
  hand.configure();  // ACK, GET_STATE, reference runs, streams: all over the socket
  acceptor.join();
  ASSERT_TRUE(emulator);
  EXPECT_EQ(emulator->takeHostFd(), -1);  // no socket pair: the host is the other process
  hand.activate();
  HandCommand cmd;
  for (std::size_t i = 0; i < 5; ++i) cmd.position_d[i] = 0.2;  // 11.459155903 deg
  HandState state;
  for (int k = 0; k < 400; ++k) {
    (void)hand.write(monotonicNs(), cmd);
    ASSERT_TRUE(hand.read(monotonicNs(), state).ok()) << k;
    sleepMs(1);
  }
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(emulator->targetDeg(i), 11.459155903, 1e-5) << i;
    EXPECT_NEAR(state.position[i], 0.2, 1e-6) << i;
  }
  emulator->stop();  // the modules' process is gone: the driver sees its peer closed
  Status s;
  for (int k = 0; k < 20 && s.ok(); ++k) {
    s = hand.read(monotonicNs(), state);
    sleepMs(1);
  }
  EXPECT_EQ(s.code, StatusCode::kDisconnected);
  hand.shutdown();
}

TEST(SmpHand, OverAUnixSocketWithNobodyThereSaysSo) {
  SmpHandConfig hc;
  hc.uri = "smp+unix:///tmp/hil-no-such-dir/sih.sock?module=12";
  SmpHand hand("test/smp+unix", hc);
  try {
    hand.configure();
    FAIL() << "configured without a socket";
  } catch (const ConfigurationError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "connect to the Unix socket '/tmp/hil-no-such-dir/sih.sock': No such file"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(hand.lifecycle(), Lifecycle::kUnconfigured);
}

}  // namespace
}  // namespace hil::drivers
