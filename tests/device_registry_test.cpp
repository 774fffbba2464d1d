// The device registry (hil/devices/registry.hpp): one entry per scheme with the facts of its
// device written out here from the devices' own documents (the SVH's 9 channels and the SIH's
// 5 in reference/devices.md; FCI clocks itself), and the factories' refusals.
#include "hil/devices/registry.hpp"

#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "drivers/optional_drivers.hpp"
#include "hil/bench/bench.hpp"

namespace hil::devices {
namespace {

TEST(DeviceRegistry, OneEntryPerSchemeWithItsKindAndChannels) {
  struct Expected {
    const char* scheme;
    DeviceKind kind;
    std::size_t channels;
    drivers::Clocking clocking;
    bool has_emulator;
    bool serves;  // `hil emulate` has a standalone emulator for it
  };
  const Expected expected[] = {
      {"fci", DeviceKind::kArm, 0, drivers::Clocking::kSelf, false, true},
      {"hexe", DeviceKind::kFt, 0, drivers::Clocking::kBench, true, true},
      {"netft", DeviceKind::kFt, 0, drivers::Clocking::kBench, true, true},
      {"svh", DeviceKind::kHand, 9, drivers::Clocking::kBench, true, true},
      {"smp+can", DeviceKind::kHand, 5, drivers::Clocking::kBench, true, false},
      {"smp+unix", DeviceKind::kHand, 5, drivers::Clocking::kBench, true, true},
      {"senseglove", DeviceKind::kGlove, 0, drivers::Clocking::kBench, false, false},
  };
  ASSERT_EQ(deviceRegistry().size(), std::size(expected));
  std::set<std::string_view> seen;
  for (const Expected& x : expected) {
    const DeviceEntry* e = findDevice(x.scheme);
    ASSERT_NE(e, nullptr) << x.scheme;
    EXPECT_TRUE(seen.insert(e->scheme).second) << x.scheme;
    EXPECT_EQ(e->kind, x.kind) << x.scheme;
    EXPECT_EQ(e->channels, x.channels) << x.scheme;
    EXPECT_EQ(e->clocking, x.clocking) << x.scheme;
    EXPECT_EQ(e->has_emulator, x.has_emulator) << x.scheme;
    EXPECT_EQ(e->serve != nullptr, x.serves) << x.scheme;
    EXPECT_TRUE(e->built || x.scheme == std::string_view("fci") ||
                x.scheme == std::string_view("senseglove"))
        << x.scheme;
    EXPECT_NE(e->validate, nullptr);
    EXPECT_NE(e->make_real, nullptr);
    EXPECT_NE(e->make_emulated, nullptr);
    EXPECT_NE(e->bench, nullptr);
    EXPECT_FALSE(e->description.empty());
    // The form a user is shown starts with the scheme.
    EXPECT_EQ(e->form.substr(0, e->scheme.size() + 3), std::string(x.scheme) + "://");
  }
  EXPECT_EQ(findDevice("HEXE"), findDevice("hexe"));
  EXPECT_EQ(findDevice("sim"), nullptr);
  EXPECT_EQ(findDevice("fcii"), nullptr);
  EXPECT_EQ(findDeviceForUri("SMP+CAN://can0?module=1"), findDevice("smp+can"));
  EXPECT_EQ(findDeviceForUri("sim"), nullptr);
  EXPECT_EQ(findDeviceForUri("serial:///dev/x"), nullptr);
  EXPECT_EQ(findDevice("fci")->built, drivers::kFciDriverBuilt);
  EXPECT_EQ(findDevice("senseglove")->built, drivers::kSenseGloveDriverBuilt);
}

TEST(DeviceRegistry, SchemesByKind) {
  EXPECT_EQ(schemesOf(DeviceKind::kHand),
            (std::vector<std::string_view>{"svh", "smp+can", "smp+unix"}));
  EXPECT_EQ(schemesOf(DeviceKind::kFt), (std::vector<std::string_view>{"hexe", "netft"}));
  const DeviceKind hand = DeviceKind::kHand;
  EXPECT_EQ(schemeList(&hand), "svh://, smp+can://, smp+unix://");
  EXPECT_EQ(schemeList(nullptr, true), "hexe://, netft://, svh://, smp+can://, smp+unix://");
}

TEST(DeviceRegistry, ValidateUsesEachDriversRules) {
  const std::pair<const char*, bool> cases[] = {
      {"fci://172.16.0.2", true},
      {"fci://172.16.0.2:1337", false},
      {"hexe://127.0.0.1:30151", true},
      {"hexe://host?speed=1", false},
      {"netft://[::1]", true},
      {"svh:///dev/ttyUSB0", true},
      {"svh://", false},
      {"smp+can://can0?module=12", true},
      {"smp+can://can0", false},
      {"smp+unix:///tmp/sih.sock?module=12", true},
      {"smp+unix:///tmp/sih.sock", false},
      {"smp+unix://sih.sock?module=12", false},
      {"senseglove://left", true},
      {"senseglove://middle", false},
  };
  for (const auto& [uri, good] : cases) {
    const DeviceEntry* e = findDeviceForUri(uri);
    ASSERT_NE(e, nullptr) << uri;
    EXPECT_EQ(e->validate(uri).empty(), good) << uri << ": " << e->validate(uri);
  }
}

DeviceContext context(const std::string& uri) {
  DeviceContext c;
  c.name = "avatar/right/x";
  c.uri = uri;
  c.what = "f.yaml: avatar/right x '" + uri + "'";
  c.open = false;
  return c;
}

TEST(DeviceRegistry, FactoriesBuildTheDriverOrSayWhyNot) {
  // A real F/T driver is built without opening anything (open = false, as hil check does).
  DeviceInstance ft = findDevice("hexe")->make_real(context("hexe://127.0.0.1:30151"));
  ASSERT_NE(ft.driver, nullptr);
  EXPECT_EQ(ft.ft, ft.driver.get());
  EXPECT_EQ(ft.arm, nullptr);
  EXPECT_EQ(ft.twin, nullptr);
  EXPECT_EQ(ft.emulator, nullptr);
  EXPECT_EQ(ft.driver->lifecycle(), drivers::Lifecycle::kUnconfigured);
  EXPECT_EQ(ft.driver->name(), "avatar/right/x");

  DeviceInstance svh = findDevice("svh")->make_real(context("svh:///dev/ttyUSB0"));
  ASSERT_NE(svh.hand, nullptr);
  EXPECT_EQ(svh.hand->channelCount(), 9u);

  const auto refusal = [](const DeviceEntry* e, bool emulated, const std::string& uri) {
    try {
      (void)(emulated ? e->make_emulated : e->make_real)(context(uri));
    } catch (const DeviceError& err) {
      return std::string(err.what());
    }
    return std::string("(built)");
  };
  const std::string prefix = "f.yaml: avatar/right x '";
  EXPECT_EQ(refusal(findDevice("hexe"), false, "hexe://host?speed=1"),
            prefix +
                "hexe://host?speed=1': unknown query key 'speed' (known: rate, filter, "
                "counts_per_force, counts_per_torque, timeout_ms)");
  // hil check (open = false) builds the SVH driver for --emulate without its emulator (no pty).
  EXPECT_EQ(refusal(findDevice("svh"), true, "svh:///dev/ttyUSB0"), "(built)");
  EXPECT_EQ(refusal(findDevice("svh"), true, "svh://"),
            "f.yaml: avatar/right x 'svh://': bad URI 'svh://': path: missing serial device path "
            "(expected svh://<serial device path>, e.g. svh:///dev/ttyUSB0)");
  const std::string fci = refusal(findDevice("fci"), false, "fci://127.0.0.2");
  EXPECT_EQ(fci.substr(0, prefix.size()), prefix);
  if (!drivers::kFciDriverBuilt) {
    EXPECT_NE(fci.find("hil was built without libfranka"), std::string::npos) << fci;
  } else {
    EXPECT_EQ(fci, "(built)");  // the real driver, run on the real-time runtime
  }
  // Emulated, an FCI arm is the real driver against the FCI server in this process
  // (fci_emulated.hpp), so it needs libfranka as the real one does; a glove has no in-process
  // emulator (the tests put a stand-in behind its scheme) and says what to use instead.
  const std::string fci_emulated = refusal(findDevice("fci"), true, "fci://127.0.0.2");
  if (!drivers::kFciDriverBuilt) {
    EXPECT_NE(fci_emulated.find("hil was built without libfranka"), std::string::npos)
        << fci_emulated;
  } else {
    EXPECT_EQ(fci_emulated, "(built)");
  }
  EXPECT_NE(
      refusal(findDevice("senseglove"), true, "senseglove://right").find("has no wire emulator"),
      std::string::npos);
  const std::string glove = refusal(findDevice("senseglove"), false, "senseglove://right");
  if (!drivers::kSenseGloveDriverBuilt) {
    EXPECT_NE(glove.find("SGCore"), std::string::npos) << glove;
  } else {
    EXPECT_EQ(glove, "(built)");
  }
  // SocketCAN: a kernel without AF_CAN (this one) or without the interface both refuse.
  const std::string can = refusal(findDevice("smp+can"), false, "smp+can://hilnosuch0?module=1");
  EXPECT_TRUE(can.find("this kernel has no CAN sockets") != std::string::npos ||
              can.find("no CAN interface 'hilnosuch0'") != std::string::npos)
      << can;
  // smp+unix:// needs no CAN: the driver is built and connects to the path at configure.
  DeviceInstance unix_hand =
      findDevice("smp+unix")->make_real(context("smp+unix:///tmp/sih.sock?module=12"));
  ASSERT_NE(unix_hand.hand, nullptr);
  EXPECT_EQ(unix_hand.hand->channelCount(), 5u);
  EXPECT_EQ(unix_hand.driver->lifecycle(), drivers::Lifecycle::kUnconfigured);
}

TEST(DeviceRegistry, BenchDispatchRefusesWhatItCannotBench) {
  bench::BenchOptions o;
  std::ostringstream out, err;
  EXPECT_EQ(runDeviceBench("serial:///dev/x", o, out, err), 2);
  EXPECT_EQ(err.str(),
            "hil: bench: unknown device URI 'serial:///dev/x' (expected fci://, hexe://, "
            "netft://, svh://, smp+can://, smp+unix://, senseglove://)\n");
  err.str("");
  o.arm_move = true;
  EXPECT_EQ(runDeviceBench("hexe://127.0.0.1", o, out, err), 2);
  EXPECT_EQ(err.str(), "hil: bench: --move is for arms (fci://); 'hexe://127.0.0.1' is not one\n");
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
}  // namespace hil::devices
