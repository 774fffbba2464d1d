// Writes the known recording that tests/mcap/check.mjs reads back with the official MCAP reader.
// Usage: record_sample_writer OUT.mcap. Prints nothing on success; exit 2 with a message on
// stderr for bad usage or a failed write.
//
// The sequence (check.mjs computes the same one independently), for k = 0 .. 3499 at t = k ms:
//   avatar/right/arm/q       7 values, every k:        value[j] = (7k + j) / 64
//   avatar/right/ft/wrench   6 values, k even:         value[j] = -(k + j) / 8, except value[0]
//                                                     is NaN when k % 1000 == 500 (written null)
//   avatar/right/arm/mode    scalar,   k % 10 == 0:    value = (k / 10) % 6
// All values are multiples of a power of two, so their decimal text reads back exactly.
#include <array>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>

#include "hil/record/recorder.hpp"
#include "hil/version.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: record_sample_writer OUT.mcap\n");
    return 2;
  }
  try {
    hil::record::RecorderOptions options;
    options.mcap.library = std::string("hil ") + HIL_VERSION_STRING;
    auto rec = hil::record::Recorder::toFile(argv[1], options);
    const auto q = rec->addSignal("avatar/right/arm/q", 7, "rad", "measured joint positions");
    const auto w = rec->addSignal("avatar/right/ft/wrench", 6, "N, Nm", "wrist wrench, palm frame");
    const auto m = rec->addSignal("avatar/right/arm/mode", 1, "enum", "robot mode");
    bool ok = true;
    for (std::int64_t k = 0; k < 3500; ++k) {
      const std::int64_t t = k * 1'000'000;
      std::array<double, 7> qv{};
      for (std::size_t j = 0; j < qv.size(); ++j) {
        qv[j] = static_cast<double>(7 * k + static_cast<std::int64_t>(j)) / 64.0;
      }
      ok = rec->record(q, t, qv) && ok;
      if (k % 2 == 0) {
        std::array<double, 6> wv{};
        for (std::size_t j = 0; j < wv.size(); ++j) {
          wv[j] = -static_cast<double>(k + static_cast<std::int64_t>(j)) / 8.0;
        }
        if (k % 1000 == 500) wv[0] = std::numeric_limits<double>::quiet_NaN();
        ok = rec->record(w, t, wv) && ok;
      }
      if (k % 10 == 0) ok = rec->record(m, t, static_cast<double>((k / 10) % 6)) && ok;
    }
    if (!rec->close() || !ok) {
      std::fprintf(stderr, "record_sample_writer: %s\n", rec->error().c_str());
      return 2;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "record_sample_writer: %s\n", e.what());
    return 2;
  }
  return 0;
}
