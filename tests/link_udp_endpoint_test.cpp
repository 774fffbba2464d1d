// The UDP endpoint (hil/link/udp_endpoint.hpp) over real sockets on 127.0.0.1: every field
// crosses unchanged; forged, altered, replayed, truncated, oversized, wrong-version, malformed
// and reordered datagrams, injected by a relay socket between the two endpoints, are each
// refused and counted under their cause; a restarted sender is taken and its old datagrams are
// replays; the impairment on the UDP path makes exactly the InProcessLink's decisions for the
// same seed; the clock offset between two stations is found within the estimator's bound.
// Every wait is bounded (2 s); nothing here measures speed.
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "hil/link/udp_endpoint.hpp"

namespace hil::link {
namespace {

using Bytes = std::vector<std::uint8_t>;
using wire::Side;

TimeNs monoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Polls `e` until `done()` or 2 s have passed.
template <typename Endpoint, typename Done>
bool pollUntil(Endpoint& e, Done done, TimeNs offset = 0) {
  const TimeNs until = monoNs() + 2'000'000'000;
  while (monoNs() < until) {
    e.poll(monoNs() + offset);
    if (done()) return true;
    timespec pause{0, 100'000};
    nanosleep(&pause, nullptr);
  }
  return done();
}

// A plain UDP socket on 127.0.0.1: the relay between the stations, and the hostile sender.
class RawSocket {
 public:
  RawSocket() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~RawSocket() { ::close(fd_); }
  [[nodiscard]] std::uint16_t port() const { return port_; }
  void sendTo(std::uint16_t port, const Bytes& b) const {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    ::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  /// The next datagram, waiting at most 2 s (empty if none).
  [[nodiscard]] Bytes receive() const {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 2000) != 1) return {};
    Bytes b(4096);
    const ssize_t n = ::recv(fd_, b.data(), b.size(), 0);
    b.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return b;
  }

 private:
  int fd_{-1};
  std::uint16_t port_{0};
};

std::string local(std::uint16_t port) { return "127.0.0.1:" + std::to_string(port); }
std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

UpMessage extremeUp() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  UpMessage m;
  m.seq = 0xFFFFFFFF;
  m.sent = std::numeric_limits<std::int64_t>::min();
  m.X_RH_d = {std::numeric_limits<double>::quiet_NaN(),
              std::bit_cast<double>(0x7FF8DEADBEEF0001ULL),  // a NaN with a payload
              std::bit_cast<double>(0xFFF8000000000000ULL),  // a negative NaN
              inf,
              -inf,
              -0.0,
              0.0,
              std::numeric_limits<double>::min(),
              std::numeric_limits<double>::denorm_min(),
              std::numeric_limits<double>::max(),
              -std::numeric_limits<double>::max(),
              std::numeric_limits<double>::epsilon(),
              1.0 / 3.0,
              -123456.789,
              1e-300,
              0.7071};
  for (std::size_t i = 0; i < m.hand.position_d.size(); ++i) {
    m.hand.position_d[i] = -1.5 + 0.25 * static_cast<double>(i);
  }
  m.hand.position_d[4] = -inf;
  m.hand_valid = true;
  return m;
}

DownMessage extremeDown() {
  DownMessage m;
  m.seq = 0;
  m.sent = std::numeric_limits<std::int64_t>::max();
  m.H_F = {-0.0, 12.5, -7.25, std::numeric_limits<double>::quiet_NaN(), 1e308, -1e-308};
  m.wrench_valid = false;
  m.q = {0.1, -0.2, 0.3, -2.9, 2.8, 3.7, std::numeric_limits<double>::infinity()};
  m.fingers.current = {0.0, 0.01, 0.2, 1.75, std::numeric_limits<double>::denorm_min()};
  m.avatar_mode = 255;
  m.arm_stopped = true;
  return m;
}

TEST(LinkUdp, EveryFieldCrossesUnchangedBothWays) {
  const Key key = Key::random();
  AvatarEndpoint avatar({"127.0.0.1:0", "", key});
  OperatorEndpoint op({"127.0.0.1:0", local(avatar.port()), key});
  EXPECT_FALSE(avatar.hasPeer());

  const UpMessage up = extremeUp();
  op.send(monoNs(), Side::kLeft, up);
  ASSERT_TRUE(pollUntil(avatar, [&] { return avatar.rxCounters().received == 1; }));
  EXPECT_FALSE(avatar.receive(Side::kRight).has_value());
  const std::optional<UpMessage> got = avatar.receive(Side::kLeft);
  ASSERT_TRUE(got.has_value());
  EXPECT_FALSE(avatar.receive(Side::kLeft).has_value());  // handed out once
  EXPECT_EQ(got->seq, up.seq);
  EXPECT_EQ(got->sent, up.sent);
  for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(bits(got->X_RH_d[i]), bits(up.X_RH_d[i])) << i;
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(bits(got->hand.position_d[i]), bits(up.hand.position_d[i])) << i;
  }
  EXPECT_TRUE(got->hand_valid);

  // The avatar answers whoever spoke: the operator, on the right side this time.
  ASSERT_TRUE(avatar.hasPeer());
  const DownMessage down = extremeDown();
  avatar.send(monoNs(), Side::kRight, down);
  ASSERT_TRUE(pollUntil(op, [&] { return op.rxCounters().received == 1; }));
  EXPECT_FALSE(op.receive(Side::kLeft).has_value());
  const std::optional<DownMessage> back = op.receive(Side::kRight);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->seq, 0U);
  EXPECT_EQ(back->sent, down.sent);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(bits(back->H_F[i]), bits(down.H_F[i])) << i;
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(bits(back->q[i]), bits(down.q[i])) << i;
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(bits(back->fingers.current[i]), bits(down.fingers.current[i])) << i;
  }
  EXPECT_FALSE(back->wrench_valid);
  EXPECT_EQ(back->avatar_mode, 255);
  EXPECT_TRUE(back->arm_stopped);
  EXPECT_EQ(op.txCounters().sent, 1U);
  EXPECT_EQ(avatar.txCounters().sent, 1U);
}

TEST(LinkUdp, NoPeerNoSend) {
  AvatarEndpoint avatar({"127.0.0.1:0", "", Key::random()});
  avatar.send(monoNs(), Side::kLeft, DownMessage{});
  EXPECT_EQ(avatar.txCounters().no_peer, 1U);
  EXPECT_EQ(avatar.txCounters().sent, 0U);
}

// The operator sends through `relay`, which hands the bytes to the test.
struct Relayed {
  Key key = Key::random();
  RawSocket relay;
  AvatarEndpoint avatar{{"127.0.0.1:0", "", key}};
  std::unique_ptr<OperatorEndpoint> op = std::make_unique<OperatorEndpoint>(
      UdpEndpointConfig{"127.0.0.1:0", local(relay.port()), key});

  Bytes capture(std::uint32_t seq, Side side = Side::kLeft) {
    UpMessage m;
    m.seq = seq;
    m.sent = monoNs();
    op->send(monoNs(), side, m);
    return relay.receive();
  }
  void inject(const Bytes& b) { relay.sendTo(avatar.port(), b); }
  template <typename Field>
  bool counted(Field field, std::uint64_t expected) {
    return pollUntil(avatar, [&] { return avatar.rxCounters().*field == expected; });
  }
};

TEST(LinkUdp, HostileDatagramsAreRefusedAndCountedByCause) {
  Relayed r;
  const Bytes d1 = r.capture(1), d2 = r.capture(2), d3 = r.capture(3);
  ASSERT_EQ(d1.size(), wire::kUpDatagramSize);
  ASSERT_EQ(d3.size(), wire::kUpDatagramSize);

  r.inject(d1);
  ASSERT_TRUE(r.counted(&RxCounters::received, 1));
  ASSERT_EQ(r.avatar.receive(Side::kLeft)->seq, 1U);

  r.inject(d1);  // replayed
  ASSERT_TRUE(r.counted(&RxCounters::replay, 1));

  {  // forged: a well-formed datagram sealed with another key
    Sealer forger(Key::random());
    UpMessage m;
    m.seq = 99;
    std::array<std::uint8_t, wire::kUpPayloadSize> payload{};
    wire::encodePayload(m, payload);
    wire::Header h;
    Bytes forged(wire::kUpDatagramSize);
    ASSERT_EQ(forger.seal(h, payload, forged), wire::kUpDatagramSize);
    r.inject(forged);
    ASSERT_TRUE(r.counted(&RxCounters::bad_tag, 1));
  }
  Bytes altered = d2;
  altered[33] ^= 0x10;  // t_tx, in the clear but authenticated
  r.inject(altered);
  ASSERT_TRUE(r.counted(&RxCounters::bad_tag, 2));

  r.inject(Bytes(d2.begin(), d2.end() - 1));  // one byte short
  ASSERT_TRUE(r.counted(&RxCounters::truncated, 1));
  r.inject(Bytes(d2.begin(), d2.begin() + 3));  // not even magic and version
  ASSERT_TRUE(r.counted(&RxCounters::truncated, 2));
  r.inject(Bytes(d2.begin(), d2.begin() + wire::kHeaderSize));  // header only
  ASSERT_TRUE(r.counted(&RxCounters::truncated, 3));

  Bytes longer = d2;
  longer.push_back(0);
  r.inject(longer);
  ASSERT_TRUE(r.counted(&RxCounters::oversized, 1));
  Bytes huge = d2;
  huge.resize(4000, 0xAA);  // beyond the receive buffer
  r.inject(huge);
  ASSERT_TRUE(r.counted(&RxCounters::oversized, 2));

  Bytes v2 = d2;
  v2[4] = 2;
  r.inject(v2);
  ASSERT_TRUE(r.counted(&RxCounters::wrong_version, 1));

  Bytes magic = d2;
  magic[0] = 'X';
  r.inject(magic);
  ASSERT_TRUE(r.counted(&RxCounters::malformed, 1));
  Bytes side = d2;
  side[6] = 5;
  r.inject(side);
  ASSERT_TRUE(r.counted(&RxCounters::malformed, 2));
  {  // a down datagram (the avatar's own type), properly sealed: reflected, not for us
    Sealer own(r.key);
    std::array<std::uint8_t, wire::kDownPayloadSize> payload{};
    wire::encodePayload(DownMessage{}, payload);
    wire::Header h;
    h.type = wire::MessageType::kDown;
    Bytes reflected(wire::kDownDatagramSize);
    ASSERT_EQ(own.seal(h, payload, reflected), wire::kDownDatagramSize);
    r.inject(reflected);
    ASSERT_TRUE(r.counted(&RxCounters::malformed, 3));
  }

  // Reordered: 3 overtakes 2; 2 is then late (and a replay the second time).
  r.inject(d3);
  ASSERT_TRUE(r.counted(&RxCounters::received, 2));
  r.inject(d2);
  ASSERT_TRUE(r.counted(&RxCounters::late, 1));
  r.inject(d2);
  ASSERT_TRUE(r.counted(&RxCounters::replay, 2));

  const RxCounters& c = r.avatar.rxCounters();
  EXPECT_EQ(c.received, 2U);
  EXPECT_EQ(c.late, 1U);
  EXPECT_EQ(c.replay, 2U);
  EXPECT_EQ(c.bad_tag, 2U);
  EXPECT_EQ(c.truncated, 3U);
  EXPECT_EQ(c.oversized, 2U);
  EXPECT_EQ(c.wrong_version, 1U);
  EXPECT_EQ(c.malformed, 3U);
  // Only what was accepted as newest is handed out: 3, once.
  const std::optional<UpMessage> newest = r.avatar.receive(Side::kLeft);
  ASSERT_TRUE(newest.has_value());
  EXPECT_EQ(newest->seq, 3U);
  EXPECT_FALSE(r.avatar.receive(Side::kLeft).has_value());
  EXPECT_FALSE(r.avatar.receive(Side::kRight).has_value());
}

TEST(LinkUdp, SidesHaveTheirOwnWindows) {
  // The packet counter is the sender's, shared by both sides: left gets 1, 3, right 2, 4. A
  // left datagram overtaken by a right one is not late: each side keeps its own newest.
  Relayed r;
  const Bytes l1 = r.capture(1, Side::kLeft), r1 = r.capture(1, Side::kRight);
  r.inject(r1);
  ASSERT_TRUE(r.counted(&RxCounters::received, 1));
  r.inject(l1);
  ASSERT_TRUE(r.counted(&RxCounters::received, 2));
  EXPECT_EQ(r.avatar.rxCounters().late, 0U);
  EXPECT_TRUE(r.avatar.receive(Side::kLeft).has_value());
  EXPECT_TRUE(r.avatar.receive(Side::kRight).has_value());
}

TEST(LinkUdp, ARestartedOperatorIsTakenAndItsOldDatagramsAreReplays) {
  Relayed r;
  const Bytes old1 = r.capture(1), old2 = r.capture(2);
  r.inject(old1);
  ASSERT_TRUE(r.counted(&RxCounters::received, 1));
  // The operator process restarts: a new session, seq from 1 again, same key.
  const wire::Session first_session = r.op->session();
  r.op.reset();
  timespec pause{0, 1'000'000};
  nanosleep(&pause, nullptr);
  r.op = std::make_unique<OperatorEndpoint>(
      UdpEndpointConfig{"127.0.0.1:0", local(r.relay.port()), r.key});
  EXPECT_NE(r.op->session(), first_session);
  const Bytes fresh = r.capture(1);
  r.inject(fresh);
  ASSERT_TRUE(r.counted(&RxCounters::received, 2));
  EXPECT_EQ(r.avatar.receive(Side::kLeft)->seq, 1U);
  // The old session's datagrams, captured before: far below the window now.
  r.inject(old2);
  ASSERT_TRUE(r.counted(&RxCounters::replay, 1));
  r.inject(old1);
  ASSERT_TRUE(r.counted(&RxCounters::replay, 2));
  EXPECT_EQ(r.avatar.rxCounters().late, 0U);
}

TEST(LinkUdp, TheImpairmentDecidesExactlyAsTheInProcessLink) {
  // Same parameters, same seed: the UDP path sends what InProcessLink delivers, step by step,
  // through latency, jitter (about one send period: reordering), loss, holding back and an
  // outage from 100 to 150 ms.
  const Key key = Key::random();
  AvatarEndpoint avatar({"127.0.0.1:0", "", key});
  OperatorEndpoint op({"127.0.0.1:0", local(avatar.port()), key});
  const LinkParams params{0.003, 0.001, 0.2, 0.1};
  op.setImpairment(Side::kRight, params, runtime::Rng::stream(42, 3));
  op.setOutage(Side::kRight, 100'000'000, 150'000'000);
  InProcessLink<UpMessage> reference(params, runtime::Rng::stream(42, 3));
  reference.setOutage(100'000'000, 150'000'000);

  std::uint64_t delivered = 0;
  for (std::uint32_t i = 0; i < 300; ++i) {
    const TimeNs now = static_cast<TimeNs>(i) * 1'000'000;
    UpMessage m;
    m.seq = i + 1;
    m.sent = now;
    op.send(now, Side::kRight, m);
    reference.send(now, m);
    const std::optional<UpMessage> expected = reference.receive(now);
    if (!expected) {
      ASSERT_EQ(op.txCounters().sent, delivered) << "step " << i;
      continue;
    }
    ++delivered;
    ASSERT_EQ(op.txCounters().sent, delivered) << "step " << i;
    ASSERT_TRUE(pollUntil(avatar, [&] { return avatar.rxCounters().received == delivered; }));
    const std::optional<UpMessage> got = avatar.receive(Side::kRight);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->seq, expected->seq) << "step " << i;
  }
  const LinkCounters& a = *op.impairmentCounters(Side::kRight);
  const LinkCounters& b = reference.counters();
  EXPECT_EQ(a.sent, 300U);
  EXPECT_EQ(a.lost, b.lost);
  EXPECT_EQ(a.blocked, b.blocked);
  EXPECT_EQ(a.held, b.held);
  EXPECT_EQ(a.stale, b.stale);
  EXPECT_EQ(a.delivered, b.delivered);
  // InProcessLink counts as delivered every in-order message of a receive() call, but hands
  // out (and the endpoint sends) only the newest of them: as many datagrams as steps with one.
  EXPECT_EQ(op.txCounters().sent, delivered);
  EXPECT_GE(a.delivered, delivered);
  // The script did something: 50 blocked by the outage, some lost, some overtaken.
  EXPECT_EQ(a.blocked, 50U);
  EXPECT_GT(a.lost, 0U);
  EXPECT_GT(a.stale, 0U);
  EXPECT_EQ(avatar.rxCounters().late, 0U);  // the sender's impairment dropped the overtaken
  EXPECT_EQ(op.impairmentCounters(Side::kLeft), nullptr);
}

TEST(LinkUdp, ADelayedMessageLeavesOnlyWhenDue) {
  const Key key = Key::random();
  AvatarEndpoint avatar({"127.0.0.1:0", "", key});
  OperatorEndpoint op({"127.0.0.1:0", local(avatar.port()), key});
  op.setImpairment(Side::kLeft, LinkParams{0.050, 0.0, 0.0, 0.0}, runtime::Rng(1));
  op.send(0, Side::kLeft, UpMessage{});
  op.service(49'999'999);
  EXPECT_EQ(op.txCounters().sent, 0U);
  op.service(50'000'000);
  EXPECT_EQ(op.txCounters().sent, 1U);
  ASSERT_TRUE(pollUntil(avatar, [&] { return avatar.rxCounters().received == 1; }));
}

TEST(LinkUdp, ClockOffsetBetweenStationsWithinTheBound) {
  // The avatar's clock is the operator's plus 5 s. After a few exchanges each side's offset
  // estimate is within half the smallest round trip of the truth (NTP's bound, exact here
  // since both clocks are one monotonic clock), and latencies are small and finite.
  constexpr TimeNs kAhead = 5'000'000'000;
  const Key key = Key::random();
  AvatarEndpoint avatar({"127.0.0.1:0", "", key});
  OperatorEndpoint op({"127.0.0.1:0", local(avatar.port()), key});
  for (std::uint32_t i = 1; i <= 20; ++i) {
    UpMessage up;
    up.seq = i;
    up.sent = monoNs();
    op.send(up.sent, Side::kLeft, up);
    ASSERT_TRUE(pollUntil(
        avatar, [&] { return avatar.receive(Side::kLeft).has_value(); }, kAhead));
    DownMessage down;
    down.seq = i;
    down.sent = monoNs() + kAhead;
    avatar.send(down.sent, Side::kLeft, down);
    ASSERT_TRUE(pollUntil(op, [&] { return op.receive(Side::kLeft).has_value(); }));
  }
  const ClockEstimator& at_op = op.clock(Side::kLeft);
  const ClockEstimator& at_avatar = avatar.clock(Side::kLeft);
  ASSERT_TRUE(at_op.valid());
  ASSERT_TRUE(at_avatar.valid());
  EXPECT_EQ(at_op.samples(), 20U);      // every down message echoed an up one
  EXPECT_EQ(at_avatar.samples(), 19U);  // the first up message had nothing to echo
  EXPECT_LE(std::fabs(at_op.offset() - 5.0), at_op.minRtt() / 2 + 1e-9);
  EXPECT_LE(std::fabs(at_avatar.offset() + 5.0), at_avatar.minRtt() / 2 + 1e-9);
  EXPECT_LT(at_op.minRtt(), 0.5);
  // The newest message's latency: its true value is >= 0; the estimate errs by <= minRtt / 2.
  EXPECT_GE(op.latency(Side::kLeft), -at_op.minRtt() / 2);
  EXPECT_LT(op.latency(Side::kLeft), 0.5);
  EXPECT_TRUE(std::isnan(op.latency(Side::kRight)));
}

TEST(LinkUdp, LoopbackOnly) {
  const Key key = Key::random();
  const auto error = [&](const std::string& bind, const std::string& peer) -> std::string {
    try {
      OperatorEndpoint e({bind, peer, key});
    } catch (const UdpLinkError& ex) {
      return ex.what();
    }
    return "";
  };
  for (const char* bad : {"10.0.0.1:0", "0.0.0.0:0", "192.168.1.2:9000", "[::]:0",
                          "[2001:db8::1]:0", "128.0.0.1:0"}) {
    EXPECT_NE(error(bad, "").find("not a loopback address"), std::string::npos) << bad;
  }
  EXPECT_NE(error("127.0.0.1:0", "8.8.8.8:53").find("not a loopback address"), std::string::npos);
  EXPECT_NE(error("localhost:0", "").find("not a numeric"), std::string::npos);
  EXPECT_NE(error("127.0.0.1", "").find("ADDR:PORT"), std::string::npos);
  EXPECT_NE(error("127.0.0.1:65536", "").find("out of range"), std::string::npos);
  EXPECT_NE(error("127.0.0.1:0", "127.0.0.1:0").find("port 0"), std::string::npos);
  EXPECT_NE(error("127.0.0.1:0", "[::1]:9000").find("family"), std::string::npos);
  EXPECT_EQ(error("127.0.0.2:0", ""), "");  // all of 127.0.0.0/8
  const std::string v6 = error("[::1]:0", "");
  EXPECT_TRUE(v6.empty() || v6.find("cannot bind") != std::string::npos) << v6;
}

}  // namespace
}  // namespace hil::link
