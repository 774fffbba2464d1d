// One simulated Panda (fixtures/urdf/panda_ft_hand.urdf) in its own world, behind an FCI
// protocol-5 server on a loopback address: what the server's tests, its allocation test and its
// benchmark stand on. Who steps the world (the test's thread, a 1 kHz loop) is theirs.
#pragma once

#include <cstdint>
#include <string>

#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/fci_server.hpp"

namespace hil::test {

inline sim::WorldDescription servedPandaWorld() {
  sim::WorldDescription d;
  d.source = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
  sim::AssemblyDescription a;
  a.urdf_path = d.source;
  d.assemblies.push_back(a);
  return d;
}

struct ServedPandaRig {
  /// `config.address` is replaced by `address` (host byte order, 127.0.0.0/8).
  explicit ServedPandaRig(std::uint32_t address, devices::FciServerConfig config = {})
      : world(servedPandaWorld()),
        arm(world, "panda", sim::SimArmConfig{}),
        server(world, activated(arm), withAddress(config, address)) {}

  sim::World world;
  sim::SimArm arm;
  devices::FciServer server;

 private:
  // The server is built on an active arm (members are initialised in declaration order).
  static sim::SimArm& activated(sim::SimArm& a) {
    a.configure();
    a.activate();
    return a;
  }
  static devices::FciServerConfig withAddress(devices::FciServerConfig c, std::uint32_t a) {
    c.address = a;
    return c;
  }
};

}  // namespace hil::test
