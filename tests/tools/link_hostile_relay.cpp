// A hostile party on loopback between two `hil station` processes (tests/cli/station_hostile.sh).
//
//   link_hostile_relay AVATAR_PORT DURATION_S COUNTS_FILE
//
// It relays: the operator station is started with --peer at the relay's port (printed first,
// "relay on 127.0.0.1:PORT"), the relay forwards what the operator sends to the avatar at
// AVATAR_PORT and what the avatar answers back, and keeps copies. From its second second on, ten
// times 200 ms apart, it attacks both stations: on the path it reorders one datagram of the
// right side per direction (held back and sent after the next datagram of that side: the
// receiver takes the newer and finds the held one late), and from a second socket of its own (a
// third address) it sends each station one datagram of each kind:
//   forged         a well-formed datagram of the right type sealed with another key -> bad_tag
//   replayed       an authentic datagram captured in the first second -> replay
//   truncated      a recent authentic datagram cut to 100 bytes -> truncated
//   oversized      a recent authentic datagram with one byte more -> oversized
//   wrong version  a recent authentic datagram with version byte 2 -> wrong_version
// It writes how many of each it sent to each station into COUNTS_FILE ("operator forged 10").
// Loopback only; at most a few hundred datagrams; it ends after DURATION_S.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hil/link/messages.hpp"
#include "hil/link/udp_crypto.hpp"
#include "hil/link/udp_wire.hpp"

namespace {

using Bytes = std::vector<std::uint8_t>;
namespace wire = hil::link::wire;

sockaddr_in loopback(std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

int bound(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
  const sockaddr_in a = loopback(port);
  if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    std::perror("bind");
    std::exit(2);
  }
  return fd;
}

std::uint16_t portOf(int fd) {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  return ntohs(a.sin_port);
}

void sendTo(int fd, const Bytes& b, const sockaddr_in& to) {
  (void)::sendto(fd, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
}

bool sameAddress(const sockaddr_in& a, const sockaddr_in& b) {
  return a.sin_port == b.sin_port && a.sin_addr.s_addr == b.sin_addr.s_addr;
}

/// A well-formed datagram of `type`, side right, sealed with a key nobody else has.
Bytes forged(wire::MessageType type, const hil::link::Key& key) {
  static hil::link::Sealer sealer(key);
  wire::Header h;
  h.type = type;
  h.side = wire::Side::kRight;
  h.t_tx = 1'000'000'000;
  Bytes payload(type == wire::MessageType::kUp ? wire::kUpPayloadSize : wire::kDownPayloadSize);
  if (type == wire::MessageType::kUp) {
    hil::link::UpMessage m;
    m.seq = 1;
    wire::encodePayload(
        m, std::span<std::uint8_t, wire::kUpPayloadSize>(payload.data(), wire::kUpPayloadSize));
  } else {
    hil::link::DownMessage m;
    m.seq = 1;
    wire::encodePayload(
        m, std::span<std::uint8_t, wire::kDownPayloadSize>(payload.data(), wire::kDownPayloadSize));
  }
  Bytes out(wire::kMaxDatagramSize);
  out.resize(sealer.seal(h, payload, out));
  return out;
}

/// One direction: what the relay saw of it.
struct Direction {
  std::optional<Bytes> early;  ///< captured in the first second: replayed later
  Bytes recent;                ///< the newest
  std::optional<Bytes> held;   ///< held back to be sent after the next of its side
  bool hold_next{false};       ///< hold the next right-side datagram
  std::map<std::string, int> sent;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: link_hostile_relay AVATAR_PORT DURATION_S COUNTS_FILE\n");
    return 2;
  }
  const sockaddr_in avatar = loopback(static_cast<std::uint16_t>(std::atoi(argv[1])));
  const double duration = std::atof(argv[2]);
  const int mid = bound(0);      // the operator's peer
  const int hostile = bound(0);  // a third address
  std::printf("relay on 127.0.0.1:%u\n", portOf(mid));
  std::fflush(stdout);
  const hil::link::Key other_key = hil::link::Key::random();

  std::optional<sockaddr_in> op;
  Direction up, down;  // up: operator -> avatar (relayed to the avatar)
  const auto t0 = std::chrono::steady_clock::now();
  const auto since = [&t0] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  int round = 0;
  std::array<std::uint8_t, 4096> buf{};
  while (since() < duration) {
    pollfd p{mid, POLLIN, 0};
    if (::poll(&p, 1, 1) > 0) {
      for (;;) {
        sockaddr_in from{};
        socklen_t n = sizeof from;
        const ssize_t got =
            ::recvfrom(mid, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &n);
        if (got <= 0) break;
        const Bytes b(buf.begin(), buf.begin() + got);
        const bool from_avatar = sameAddress(from, avatar);
        if (!from_avatar && !op) op = from;
        if (!from_avatar && !sameAddress(from, *op)) continue;
        Direction& d = from_avatar ? down : up;
        const sockaddr_in& to = from_avatar ? *op : avatar;
        if (!d.early && since() > 1.0) d.early = b;
        d.recent = b;
        const bool right = b.size() > 6 && b[6] == static_cast<std::uint8_t>(wire::Side::kRight);
        if (right && d.hold_next) {
          d.held = b;  // sent after the next right-side one
          d.hold_next = false;
          continue;
        }
        sendTo(mid, b, to);
        if (right && d.held) {
          sendTo(mid, *d.held, to);
          d.held.reset();
          ++d.sent["late"];
        }
      }
    }
    if (round < 10 && op && up.early && down.early && since() >= 2.0 + 0.2 * round) {
      ++round;
      for (Direction* d : {&up, &down}) {
        const bool to_avatar = d == &up;
        const sockaddr_in& to = to_avatar ? avatar : *op;
        const wire::MessageType type =
            to_avatar ? wire::MessageType::kUp : wire::MessageType::kDown;
        d->hold_next = true;
        sendTo(hostile, forged(type, other_key), to);
        ++d->sent["bad_tag"];
        sendTo(hostile, *d->early, to);
        ++d->sent["replay"];
        Bytes cut(d->recent.begin(), d->recent.begin() + 100);
        sendTo(hostile, cut, to);
        ++d->sent["truncated"];
        Bytes longer = d->recent;
        longer.push_back(0);
        sendTo(hostile, longer, to);
        ++d->sent["oversized"];
        Bytes v2 = d->recent;
        v2[4] = 2;
        sendTo(hostile, v2, to);
        ++d->sent["wrong_version"];
      }
    }
  }
  std::ofstream out(argv[3]);
  for (const auto& [what, n] : up.sent) out << "avatar " << what << ' ' << n << '\n';
  for (const auto& [what, n] : down.sent) out << "operator " << what << ' ' << n << '\n';
  return 0;
}
