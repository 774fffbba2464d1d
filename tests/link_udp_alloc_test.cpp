// The UDP link's real-time calls allocate nothing: send (with and without an impairment),
// service, poll (accepting, and refusing forged and truncated datagrams) and receive, on both
// endpoints, counted by the counting allocator (tests/support/alloc_counter.hpp) after a
// warm-up of 100 exchanges.
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cstdint>

#include "hil/link/udp_endpoint.hpp"
#include "tests/support/alloc_counter.hpp"

namespace hil::link {
namespace {

using wire::Side;

TimeNs monoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

TEST(LinkUdpAlloc, SendServicePollReceiveAllocateNothing) {
  ASSERT_TRUE(test::allocationCountingActive());
  const Key key = Key::random();
  AvatarEndpoint avatar({"127.0.0.1:0", "", key});
  OperatorEndpoint op({"127.0.0.1:0", "127.0.0.1:" + std::to_string(avatar.port()), key});
  op.setImpairment(Side::kRight, LinkParams{0.002, 0.0005, 0.1, 0.1}, runtime::Rng(5));

  // A hostile sender's datagrams go into the same polls: refusing them must not allocate either.
  const int hostile = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(hostile, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(avatar.port());
  std::array<std::uint8_t, wire::kUpDatagramSize> junk{0x48, 0x4C, 0x4E, 0x4B, 1, 1, 0, 0};

  std::size_t allocations = 0;
  std::uint64_t cycles = 0;
  for (std::uint32_t i = 0; i < 400; ++i) {
    ::sendto(hostile, junk.data(), i % 2 ? junk.size() : 20, 0, reinterpret_cast<sockaddr*>(&to),
             sizeof to);
    UpMessage up;
    up.seq = i + 1;
    DownMessage down;
    down.seq = i + 1;
    std::size_t n = 0;
    {
      test::AllocationCounter counter;
      const TimeNs now = static_cast<TimeNs>(i) * 1'000'000;
      up.sent = now;
      op.send(now, Side::kLeft, up);
      op.send(now, Side::kRight, up);
      op.service(now);
      avatar.poll(monoNs());
      (void)avatar.receive(Side::kLeft);
      (void)avatar.receive(Side::kRight);
      down.sent = monoNs();
      avatar.send(down.sent, Side::kLeft, down);
      avatar.send(down.sent, Side::kRight, down);
      op.poll(monoNs());
      (void)op.receive(Side::kLeft);
      (void)op.receive(Side::kRight);
      n = counter.allocations();
    }
    if (i < 100) continue;  // first touches
    allocations += n;
    ++cycles;
    timespec pause{0, 50'000};
    nanosleep(&pause, nullptr);  // let datagrams arrive, outside the counted calls
  }
  ::close(hostile);
  EXPECT_EQ(cycles, 300U);
  EXPECT_EQ(allocations, 0U);
  // The calls did their work: messages crossed both ways, the junk was refused.
  EXPECT_GT(avatar.rxCounters().received, 300U);
  EXPECT_GT(op.rxCounters().received, 300U);
  EXPECT_GT(avatar.rxCounters().bad_tag + avatar.rxCounters().truncated, 300U);
}

}  // namespace
}  // namespace hil::link
