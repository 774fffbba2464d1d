// ATI Net F/T "Raw Data Transfer" (RDT) over UDP, as the OnRobot Compute Box speaks it for the
// HEX-E/H sensors (shared/reference/devices.md section 4), plus the sensor URI the driver takes.
//
// Wire format (every integer big-endian, UDP port 49152):
//   request  (8 bytes, host -> sensor): u16 header 0x1234, u16 command, u32 sample_count / data
//   record  (36 bytes, sensor -> host): u32 rdt_sequence, u32 ft_sequence, u32 status,
//                                       i32 Fx, Fy, Fz, Tx, Ty, Tz  (counts)
// A value in SI units is counts / counts_per_unit (counts_per_force [counts/N],
// counts_per_torque [counts/Nm]).
//
// Everything here is pure: no sockets, no clock, no allocation except in parseUri (which builds
// strings and runs at configuration time). The encode/decode functions never throw and never
// read or write outside the spans they are given; malformed input is reported as a ParseResult.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace hil::drivers::rdt {

inline constexpr std::uint16_t kDefaultPort = 49152;  ///< RDT's UDP port (ATI and OnRobot)
inline constexpr std::uint16_t kHeader = 0x1234;      ///< first u16 of every request
inline constexpr std::size_t kRequestSize = 8;        ///< [bytes]
inline constexpr std::size_t kRecordSize = 36;        ///< [bytes]

/// Request commands. ATI's are from its `load_cell` header (devices.md: some samples wrongly
/// write 0x41/0x42 as decimal 41/42; the hex values are the right ones). The OnRobot Compute Box
/// adds 0x81 (filter) and 0x82 (rate).
enum class Command : std::uint16_t {
  kStopStreaming = 0x0000,        ///< stop any stream
  kStartRealtime = 0x0002,        ///< one record per datagram; data = sample count, 0 = infinite
  kStartBuffered = 0x0003,        ///< ATI buffered mode (not used by the driver)
  kStartMultiUnit = 0x0004,       ///< ATI multi-unit mode (not used by the driver)
  kResetThresholdLatch = 0x0041,  ///< ATI: clear the latched threshold monitor
  kSetSoftwareBias = 0x0042,      ///< bias; OnRobot: data 0xFF = on, 0x00 = off
  kSetFilter = 0x0081,            ///< OnRobot: data = Filter code
  kSetRate = 0x0082,              ///< OnRobot: data = 1000 / rate, i.e. the period [ms]
};
[[nodiscard]] bool isKnownCommand(std::uint16_t raw) noexcept;
[[nodiscard]] std::string_view toString(Command command) noexcept;

/// Data word of kSetSoftwareBias.
inline constexpr std::uint32_t kBiasOn = 0xFF;
inline constexpr std::uint32_t kBiasOff = 0x00;

/// OnRobot's sensor-side low-pass (data word of kSetFilter) and its cut-off.
enum class Filter : std::uint32_t {
  kNone = 0,
  k500Hz = 1,
  k150Hz = 2,
  k50Hz = 3,
  k15Hz = 4,
  k5Hz = 5,
  k1_5Hz = 6,
};
/// Cut-off [Hz]; 0 for kNone and for codes outside the table.
[[nodiscard]] double cutoffHz(Filter filter) noexcept;
/// The Filter whose cut-off is `hz` exactly (500, 150, 50, 15, 5, 1.5); nullopt otherwise.
[[nodiscard]] std::optional<Filter> filterFromCutoff(double hz) noexcept;

/// Period word of kSetRate for `rate_hz`: 1000 / rate_hz [ms]. The sensor only knows whole
/// milliseconds, so only rates that divide 1000 (1, 2, 4, 5, 8, 10, ..., 500, 1000 Hz) are
/// representable; nullopt for any other (the caller must refuse them, not round them).
[[nodiscard]] std::optional<std::uint32_t> ratePeriodMs(std::uint32_t rate_hz) noexcept;

struct Request {
  std::uint16_t header{kHeader};
  Command command{Command::kStopStreaming};  ///< may hold an unknown raw value after parsing
  std::uint32_t data{0};                     ///< RDT's sample_count, or the command's argument
};

struct Record {
  std::uint32_t rdt_sequence{0};         ///< datagram counter; wraps; gaps mean lost datagrams
  std::uint32_t ft_sequence{0};          ///< the sensor's internal sample counter
  std::uint32_t status{0};               ///< 0 = healthy; ATI 0x80010000 = monitor warning
  std::array<std::int32_t, 6> counts{};  ///< Fx, Fy, Fz, Tx, Ty, Tz [counts]
};

enum class ParseResult : std::uint8_t {
  kOk,
  kTooShort,        ///< fewer bytes than the message has
  kTooLong,         ///< more bytes than the message has (or a truncated oversize datagram)
  kBadHeader,       ///< request whose first u16 is not 0x1234
  kUnknownCommand,  ///< request with a command this protocol does not define
};
[[nodiscard]] std::string_view toString(ParseResult result) noexcept;

/// Writes the 8 request bytes.
void encodeRequest(const Request& request, std::span<std::uint8_t, kRequestSize> out) noexcept;
[[nodiscard]] std::array<std::uint8_t, kRequestSize> encodeRequest(Command command,
                                                                   std::uint32_t data) noexcept;
/// Decodes a request (the sensor side). On kUnknownCommand `out` is filled with the raw
/// command; on any other failure `out` is left unchanged.
[[nodiscard]] ParseResult parseRequest(std::span<const std::uint8_t> bytes, Request& out) noexcept;

/// Writes the 36 record bytes.
void encodeRecord(const Record& record, std::span<std::uint8_t, kRecordSize> out) noexcept;
/// Decodes one realtime-mode record: exactly 36 bytes. On failure `out` is left unchanged.
[[nodiscard]] ParseResult parseRecord(std::span<const std::uint8_t> bytes, Record& out) noexcept;

/// Counts per unit of one sensor's calibration.
struct Scaling {
  double counts_per_force{1'000'000.0};   ///< [counts/N]
  double counts_per_torque{1'000'000.0};  ///< [counts/Nm]
};
/// ATI Net F/T: 1,000,000 counts per unit is the Net F/T's default calibration setting; the
/// sensor's own values are on its READCALINFO reply (TCP 49151), which a URI can override.
inline constexpr Scaling kNetFtScaling{1'000'000.0, 1'000'000.0};
/// OnRobot HEX-E/H through the Compute Box: OnRobot's example divides force counts by 10000
/// (N) and torque counts by 100000 (Nm). devices.md marks this unverified for the HEX, so the
/// URI can override it.
inline constexpr Scaling kHexEScaling{10'000.0, 100'000.0};

/// S_F [N, N, N, Nm, Nm, Nm] from a record's counts.
[[nodiscard]] std::array<double, 6> toWrench(const Record& record, const Scaling& scaling) noexcept;
/// Counts for S_F [N, N, N, Nm, Nm, Nm], rounded to nearest and saturated to the int32 range
/// (NaN gives 0): what a sensor would put on the wire.
[[nodiscard]] std::array<std::int32_t, 6> toCounts(const std::array<double, 6>& S_F,
                                                   const Scaling& scaling) noexcept;

// ---------------------------------------------------------------------------------------------
// Sensor URI:
//   hexe://HOST[:PORT][/][?key=value&...]    OnRobot HEX-E/H via the Compute Box
//   netft://HOST[:PORT][/][?key=value&...]   ATI Net F/T
// HOST is a name (letters, digits, '.', '-'), a dotted IPv4 address or a bracketed IPv6
// literal; PORT defaults to 49152. Keys (each at most once):
//   rate=HZ                 sensor output rate, a divisor of 1000 (OnRobot kSetRate)
//   filter=none|HZ          sensor-side low-pass: none, 500, 150, 50, 15, 5, 1.5 (kSetFilter)
//   counts_per_force=C      [counts/N], positive, overrides the flavour's default
//   counts_per_torque=C     [counts/Nm], positive
//   timeout_ms=MS           no-data timeout [ms], 1..60000 (default: the driver's, 100 ms)

enum class Flavor : std::uint8_t { kHexE, kNetFt };

struct Endpoint {
  Flavor flavor{Flavor::kHexE};
  std::string host;
  std::uint16_t port{kDefaultPort};
  Scaling scaling{kHexEScaling};
  std::optional<std::uint32_t> rate_hz;     ///< [Hz]; nullopt: leave the sensor's setting
  std::optional<Filter> filter;             ///< nullopt: leave the sensor's setting
  std::optional<std::uint32_t> timeout_ms;  ///< [ms]; nullopt: the driver's default
};

struct UriParse {
  bool ok{false};
  std::string error;  ///< why parsing failed (empty when ok)
  Endpoint endpoint;
};

/// Parses a sensor URI. Never throws except std::bad_alloc; every rejection says why.
[[nodiscard]] UriParse parseUri(std::string_view uri);

}  // namespace hil::drivers::rdt
