// The model library over the wire (LoadModelLibrary, hil/devices/fci_server.hpp) and what is in
// it (hil/devices/franka_model/): a served Panda is asked for it with the tests' protocol client
// (tests/support/fci_test_client.hpp), the bytes are written to a file and dlopen()ed as
// libfranka does, and every one of libfranka 0.9.2's 30 symbols is resolved and checked over 100
// random configurations within the joint limits, each with its own end effector F_T_EE, load
// and gravity, against references the library does not compute:
//  - ArmModel on fixtures/urdf/panda.urdf (panda_link0 -> panda_link8) for the arm alone;
//  - ArmModel on that URDF plus an end-effector link and a load link on panda_link8 (built from
//    the configuration's F_T_EE and load, the load folded into link 7 by the URDF conversion and
//    KDL's composite-rigid-body mass matrix, with the configuration's gravity): the EE frame, and
//    M, C(q, dq) dq and g with the load, where the library adds the load by its own formulas;
//  - Craig's DH table of the Panda (libfranka.md 5) for the joint frames;
//  - central differences of the library's own poses for its zero Jacobians;
//  - the inverse-dynamics identity tau(q, dq, ddq) = M ddq + c + g: one Newton-Euler pass of the
//    loaded reference against the library's three separate terms.
// The library does not need a libfranka: this is libfranka's own sequence (LibraryDownloader,
// LibraryLoader), written from its source, not libfranka itself.
#include <gtest/gtest.h>

#include <dlfcn.h>
#include <elf.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "controllers/arm_model.hpp"
#include "controllers/pose_math.hpp"
#include "drivers/monotonic_clock.hpp"
#include "hil/devices/franka_model/franka_model.hpp"
#include "tests/support/fci_test_client.hpp"
#include "tests/support/panda_dh.hpp"
#include "tests/support/served_panda.hpp"

namespace hil::devices {
namespace {

using controllers::ArmData;
using controllers::ArmModel;
using controllers::Jacobian;
using controllers::Matrix7d;
using controllers::Vector7d;
using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;
using test::FciTestClient;
using test::Response;

constexpr double kTol = 1e-9;
constexpr std::uint32_t kLoadModelLibrary = 13;

/// One served Panda (tests/support/served_panda.hpp), its world stepped every millisecond by a
/// thread here: nothing in these tests answers states, so the wall clock matters only as far as
/// the TCP responses go out step by step.
class PumpedPanda {
 public:
  explicit PumpedPanda(std::uint32_t address, FciServerConfig config = {})
      : rig_(address, std::move(config)), thread_([this] {
          while (!stop_.load()) {
            rig_.server.beforeStep(rig_.world.time());
            rig_.world.step();
            rig_.server.afterStep(rig_.world.time());
            drivers::sleepUntilNs(drivers::monotonicNs() + 1'000'000);
          }
        }) {}
  ~PumpedPanda() {
    stop_.store(true);
    thread_.join();
  }
  PumpedPanda(const PumpedPanda&) = delete;
  PumpedPanda& operator=(const PumpedPanda&) = delete;

  [[nodiscard]] const FciServer& server() const { return rig_.server; }
  [[nodiscard]] const sim::SimArm& arm() const { return rig_.arm; }

 private:
  test::ServedPandaRig rig_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

std::optional<Response> responseTo(FciTestClient& c, std::uint32_t id) {
  for (int i = 0; i < 20; ++i) {
    std::optional<Response> r = c.receive(3000);
    if (!r) return std::nullopt;
    if (r->command_id == id) return r;
  }
  return std::nullopt;
}

std::optional<Response> askForLibrary(FciTestClient& c, std::uint8_t architecture,
                                      std::uint8_t system) {
  return responseTo(c, c.request(kLoadModelLibrary, {architecture, system}));
}

std::vector<std::uint8_t> fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The names a shared object defines in its dynamic symbol table (what dlsym can find).
std::set<std::string> exportedSymbols(const std::vector<std::uint8_t>& elf) {
  std::set<std::string> names;
  if (elf.size() < sizeof(Elf64_Ehdr)) return names;
  Elf64_Ehdr eh;
  std::memcpy(&eh, elf.data(), sizeof eh);
  if (eh.e_ident[EI_CLASS] != ELFCLASS64 ||
      eh.e_shoff + eh.e_shnum * sizeof(Elf64_Shdr) > elf.size()) {
    return names;
  }
  std::vector<Elf64_Shdr> sections(eh.e_shnum);
  std::memcpy(sections.data(), elf.data() + eh.e_shoff, eh.e_shnum * sizeof(Elf64_Shdr));
  for (const Elf64_Shdr& s : sections) {
    if (s.sh_type != SHT_DYNSYM || s.sh_link >= sections.size()) continue;
    const Elf64_Shdr& strtab = sections[s.sh_link];
    for (std::size_t off = 0; off + sizeof(Elf64_Sym) <= s.sh_size; off += sizeof(Elf64_Sym)) {
      Elf64_Sym sym;
      std::memcpy(&sym, elf.data() + s.sh_offset + off, sizeof sym);
      const int bind = ELF64_ST_BIND(sym.st_info);
      if (sym.st_shndx == SHN_UNDEF || (bind != STB_GLOBAL && bind != STB_WEAK)) continue;
      names.insert(reinterpret_cast<const char*>(elf.data() + strtab.sh_offset + sym.st_name));
    }
  }
  return names;
}

/// The library as libfranka holds it: a file, dlopen()ed, its symbols by name.
struct Library {
  explicit Library(const std::vector<std::uint8_t>& bytes) {
    char name[] = "/tmp/hil_model_library_XXXXXX";
    const int fd = ::mkstemp(name);
    if (fd < 0) return;
    path = name;
    const bool written =
        ::write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
    ::close(fd);
    if (written) handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) error = ::dlerror() ? ::dlerror() : "write failed";
  }
  ~Library() {
    if (handle != nullptr) ::dlclose(handle);
    if (!path.empty()) std::filesystem::remove(path);
  }
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;

  template <typename F>
  F* symbol(const char* name) const {
    return reinterpret_cast<F*>(::dlsym(handle, name));
  }

  std::string path, error;
  void* handle{nullptr};
};

/// Every symbol, typed as libfranka's ModelLibrary types them.
struct Symbols {
  std::array<decltype(&O_T_J2), 8> O_T{};  // J1..J8: [k - 1]
  decltype(&O_T_J9) O_T_EE{};
  decltype(&O_J_J1) O_J_1{};
  std::array<decltype(&O_J_J2), 8> O_J{};  // J2..J8: [k - 1], [0] unused
  decltype(&O_J_J9) O_J_EE{};
  decltype(&Ji_J_J1) Ji_J_1{};
  std::array<decltype(&Ji_J_J2), 8> Ji_J{};
  decltype(&Ji_J_J9) Ji_J_EE{};
  decltype(&M_NE) mass{};
  decltype(&c_NE) coriolis{};
  decltype(&g_NE) gravity{};

  explicit Symbols(const Library& l) {
    for (int k = 1; k <= 8; ++k) {
      const auto i = static_cast<std::size_t>(k - 1);
      const std::string n = std::to_string(k);
      O_T[i] = l.symbol<decltype(O_T_J2)>(("O_T_J" + n).c_str());
      if (k >= 2) {
        O_J[i] = l.symbol<decltype(O_J_J2)>(("O_J_J" + n).c_str());
        Ji_J[i] = l.symbol<decltype(Ji_J_J2)>(("Ji_J_J" + n).c_str());
      }
    }
    O_T_EE = l.symbol<decltype(O_T_J9)>("O_T_J9");
    O_J_1 = l.symbol<decltype(O_J_J1)>("O_J_J1");
    O_J_EE = l.symbol<decltype(O_J_J9)>("O_J_J9");
    Ji_J_1 = l.symbol<decltype(Ji_J_J1)>("Ji_J_J1");
    Ji_J_EE = l.symbol<decltype(Ji_J_J9)>("Ji_J_J9");
    mass = l.symbol<decltype(M_NE)>("M_NE");
    coriolis = l.symbol<decltype(c_NE)>("c_NE");
    gravity = l.symbol<decltype(g_NE)>("g_NE");
  }
  [[nodiscard]] bool complete() const {
    bool ok = O_T_EE && O_J_1 && O_J_EE && Ji_J_1 && Ji_J_EE && mass && coriolis && gravity;
    for (std::size_t i = 0; i < 8; ++i) ok = ok && O_T[i] && (i == 0 || (O_J[i] && Ji_J[i]));
    return ok;
  }
};

// --- references -------------------------------------------------------------------------------

std::string pandaUrdfPath() { return std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda.urdf"; }

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// One random configuration: joints, velocities, accelerations, end effector, load, gravity.
struct Case {
  Vector7d q, dq, ddq;
  Vector3d ee_xyz, ee_rpy;  // F_T_EE as URDF writes it [m], [rad]
  double m_load{0};         // [kg]
  Vector3d F_x_C;           // [m]
  Matrix3d I_C;             // about the centre, F's axes [kg m^2]
  Vector3d g_O;             // [m/s^2]
};

Matrix3d rpy(const Vector3d& a) {  // URDF: fixed axes x, y, z, i.e. Rz(yaw) Ry(pitch) Rx(roll)
  return (Eigen::AngleAxisd(a.z(), Vector3d::UnitZ()) *
          Eigen::AngleAxisd(a.y(), Vector3d::UnitY()) * Eigen::AngleAxisd(a.x(), Vector3d::UnitX()))
      .toRotationMatrix();
}

Matrix4d F_T_EE(const Case& c) {
  Matrix4d T = Matrix4d::Identity();
  T.block<3, 3>(0, 0) = rpy(c.ee_rpy);
  T.block<3, 1>(0, 3) = c.ee_xyz;
  return T;
}

Case randomCase(std::mt19937& rng, const controllers::JointLimits& limits) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  Case c;
  for (int j = 0; j < 7; ++j) {
    c.q(j) = in(limits.q_min(j), limits.q_max(j));
    c.dq(j) = in(-limits.dq_max(j), limits.dq_max(j));
    c.ddq(j) = in(-10.0, 10.0);
  }
  c.ee_xyz = Vector3d(in(-0.1, 0.1), in(-0.1, 0.1), in(0.0, 0.2));
  c.ee_rpy = Vector3d(in(-3, 3), in(-1.5, 1.5), in(-3, 3));
  c.m_load = in(0.1, 3.0);
  c.F_x_C = Vector3d(in(-0.05, 0.05), in(-0.05, 0.05), in(0.0, 0.15));
  // Principal moments that a body can have (each at most the sum of the other two), turned.
  const double a = in(1e-3, 2e-2), b = in(1e-3, 2e-2);
  const double d = in(std::abs(a - b), a + b);
  const Matrix3d R = rpy(Vector3d(in(-3, 3), in(-1.5, 1.5), in(-3, 3)));
  c.I_C = R * Vector3d(a, b, d).asDiagonal() * R.transpose();
  // Gravity of a tilted mount, not libfranka's default.
  const Vector3d down = Vector3d(in(-0.5, 0.5), in(-0.5, 0.5), -1.0).normalized();
  c.g_O = 9.81 * down;
  return c;
}

/// The URDF with the case's end effector (link test_ee) and load (link test_load, its centre at
/// F_x_C and its inertia about that centre in F's axes) on the flange.
std::string loadedUrdf(const std::string& panda, const Case& c) {
  const Matrix3d& I = c.I_C;
  std::string extra =
      "  <link name=\"test_load\"><inertial><origin xyz=\"" + num(c.F_x_C.x()) + " " +
      num(c.F_x_C.y()) + " " + num(c.F_x_C.z()) + "\" rpy=\"0 0 0\"/><mass value=\"" +
      num(c.m_load) + "\"/><inertia ixx=\"" + num(I(0, 0)) + "\" ixy=\"" + num(I(0, 1)) +
      "\" ixz=\"" + num(I(0, 2)) + "\" iyy=\"" + num(I(1, 1)) + "\" iyz=\"" + num(I(1, 2)) +
      "\" izz=\"" + num(I(2, 2)) +
      "\"/></inertial></link>\n"
      "  <joint name=\"test_load_mount\" type=\"fixed\"><parent link=\"panda_link8\"/>"
      "<child link=\"test_load\"/><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/></joint>\n"
      "  <link name=\"test_ee\"/>\n"
      "  <joint name=\"test_ee_mount\" type=\"fixed\"><parent link=\"panda_link8\"/>"
      "<child link=\"test_ee\"/><origin xyz=\"" +
      num(c.ee_xyz.x()) + " " + num(c.ee_xyz.y()) + " " + num(c.ee_xyz.z()) + "\" rpy=\"" +
      num(c.ee_rpy.x()) + " " + num(c.ee_rpy.y()) + " " + num(c.ee_rpy.z()) + "\"/></joint>\n";
  std::string out = panda;
  out.insert(out.rfind("</robot>"), extra);
  return out;
}

/// O_T_Jk from the Panda's DH table, k = 1..8.
Matrix4d frameByDh(const Vector7d& q, int k) {
  std::array<double, 7> qa{};
  for (std::size_t i = 0; i < 7; ++i) qa[i] = q(static_cast<int>(i));
  return test::pandaFrameByDh(qa, k);
}

double maxAbs(const Eigen::MatrixXd& a) { return a.cwiseAbs().maxCoeff(); }

Matrix4d poseOut(const std::array<double, 16>& a) { return Eigen::Map<const Matrix4d>(a.data()); }
Jacobian jacobianOut(const std::array<double, 42>& a) {
  return Eigen::Map<const Jacobian>(a.data());
}

/// O_J by central differences of a pose function of q.
template <typename PoseOf>
Jacobian numericJacobian(const Vector7d& q, PoseOf poseOf) {
  const double h = 1e-6;
  Jacobian J;
  for (int i = 0; i < 7; ++i) {
    Vector7d qp = q, qm = q;
    qp(i) += h;
    qm(i) -= h;
    const Matrix4d Tp = poseOf(qp), Tm = poseOf(qm);
    J.block<3, 1>(0, i) = (Tp.block<3, 1>(0, 3) - Tm.block<3, 1>(0, 3)) / (2 * h);
    J.block<3, 1>(3, i) = controllers::rotationVector(
                              Matrix3d(Tp.block<3, 3>(0, 0) * Tm.block<3, 3>(0, 0).transpose())) /
                          (2 * h);
  }
  return J;
}

/// Connect, then LoadModelLibrary for x64 Linux: the file's bytes (after the status byte).
std::vector<std::uint8_t> fetchLibrary(const char* address) {
  FciTestClient c(address, 1337);
  EXPECT_TRUE(c.tcpConnected());
  const std::optional<Response> connected = c.connect();
  EXPECT_TRUE(connected && connected->status() == 0);
  const std::optional<Response> r = askForLibrary(c, 0, 0);  // x64, Linux
  if (!r) {
    ADD_FAILURE() << "no LoadModelLibrary response";
    return {};
  }
  EXPECT_EQ(r->command, kLoadModelLibrary);
  EXPECT_EQ(r->status(), 0);
  EXPECT_EQ(r->size, 12u + r->payload.size());
  return {r->payload.begin() + 1, r->payload.end()};
}

// --- tests ------------------------------------------------------------------------------------

TEST(ServedFciModel, TheServedLibraryExportsLibfrankasSymbolsAndAgreesWithArmModel) {
  const PumpedPanda panda(0x7F001301);  // 127.0.19.1
  const FciModelLibrary& info = panda.server().modelLibrary();
  ASSERT_TRUE(info.error.empty()) << info.path << ": " << info.error;
  const std::vector<std::uint8_t> bytes = fetchLibrary("127.0.19.1");
  ASSERT_FALSE(bytes.empty());
  // The header's size is 12 + 1 + the file's; the bytes are the file's, as built.
  EXPECT_EQ(bytes.size(), info.bytes);
  EXPECT_EQ(bytes, fileBytes(info.path));

  // Exactly libfranka 0.9.2's names (src/model_library.cpp), nothing of ours besides.
  std::set<std::string> expected{"M_NE", "c_NE", "g_NE"};
  for (const char* family : {"O_T_J", "O_J_J", "Ji_J_J"}) {
    for (int k = 1; k <= 9; ++k) expected.insert(family + std::to_string(k));
  }
  EXPECT_EQ(exportedSymbols(bytes), expected);

  const Library lib(bytes);
  ASSERT_NE(lib.handle, nullptr) << lib.error;
  const Symbols f(lib);
  ASSERT_TRUE(f.complete());

  const std::string panda_xml = readText(pandaUrdfPath());
  const ArmModel arm = ArmModel::fromString(panda_xml, "panda.urdf", "panda_link0", "panda_link8");
  ArmData arm_data = arm.makeData();
  std::mt19937 rng(20240916);
  double worst_pose = 0, worst_dh = 0, worst_J = 0, worst_Jfd = 0, worst_M = 0, worst_c = 0,
         worst_g = 0, worst_id = 0;
  for (int n = 0; n < 100; ++n) {
    const Case c = randomCase(rng, arm.limits());
    SCOPED_TRACE("configuration " + std::to_string(n));
    const ArmModel loaded = [&] {
      controllers::ArmModelOptions o;
      o.gravity_O = c.g_O;
      return ArmModel::fromString(loadedUrdf(panda_xml, c), "panda+load.urdf", "panda_link0",
                                  "test_ee", o);
    }();
    ArmData loaded_data = loaded.makeData();
    const Matrix4d ee = F_T_EE(c);
    std::array<double, 16> T{};
    std::array<double, 42> J{};

    // Frames J1..J8: ArmModel's link frames and the DH table.
    for (int k = 1; k <= 8; ++k) {
      f.O_T[static_cast<std::size_t>(k - 1)](c.q.data(), T.data());
      const controllers::FrameId frame = arm.frame("panda_link" + std::to_string(k));
      worst_pose =
          std::max(worst_pose, maxAbs(poseOut(T) - arm.pose(arm_data, c.q, frame).matrix()));
      worst_dh = std::max(worst_dh, maxAbs(poseOut(T) - frameByDh(c.q, k)));

      Jacobian O_J, F_J;
      arm.zeroJacobian(arm_data, c.q, frame, O_J);
      arm.bodyJacobian(arm_data, c.q, frame, F_J);
      if (k == 1) {
        f.O_J_1(J.data());
      } else {
        f.O_J[static_cast<std::size_t>(k - 1)](c.q.data(), J.data());
      }
      const Jacobian lib_O_J = jacobianOut(J);
      worst_J = std::max(worst_J, maxAbs(lib_O_J - O_J));
      if (k == 1) {
        f.Ji_J_1(J.data());
      } else {
        f.Ji_J[static_cast<std::size_t>(k - 1)](c.q.data(), J.data());
      }
      worst_J = std::max(worst_J, maxAbs(jacobianOut(J) - F_J));
      const auto pose_k = f.O_T[static_cast<std::size_t>(k - 1)];
      worst_Jfd = std::max(worst_Jfd, maxAbs(lib_O_J - numericJacobian(c.q, [&](const Vector7d& x) {
                                               std::array<double, 16> t{};
                                               pose_k(x.data(), t.data());
                                               return poseOut(t);
                                             })));
    }
    // The end effector: the URDF's test_ee frame.
    const controllers::FrameId ee_frame = loaded.frame("test_ee");
    f.O_T_EE(c.q.data(), ee.data(), T.data());
    worst_pose =
        std::max(worst_pose, maxAbs(poseOut(T) - loaded.pose(loaded_data, c.q, ee_frame).matrix()));
    Jacobian O_J_EE, EE_J_EE;
    loaded.zeroJacobian(loaded_data, c.q, ee_frame, O_J_EE);
    loaded.bodyJacobian(loaded_data, c.q, ee_frame, EE_J_EE);
    f.O_J_EE(c.q.data(), ee.data(), J.data());
    const Jacobian lib_O_J_EE = jacobianOut(J);
    worst_J = std::max(worst_J, maxAbs(lib_O_J_EE - O_J_EE));
    worst_Jfd =
        std::max(worst_Jfd, maxAbs(lib_O_J_EE - numericJacobian(c.q, [&](const Vector7d& x) {
                                     std::array<double, 16> t{};
                                     f.O_T_EE(x.data(), ee.data(), t.data());
                                     return poseOut(t);
                                   })));
    f.Ji_J_EE(c.q.data(), ee.data(), J.data());
    worst_J = std::max(worst_J, maxAbs(jacobianOut(J) - EE_J_EE));

    // Dynamics without a load: the arm's own.
    const std::array<double, 9> no_I{};
    const std::array<double, 3> no_c{};
    std::array<double, 49> M{};
    std::array<double, 7> v{};
    Matrix7d M_ref;
    Vector7d v_ref;
    f.mass(c.q.data(), no_I.data(), 0.0, no_c.data(), M.data());
    arm.mass(arm_data, c.q, M_ref);
    worst_M = std::max(worst_M, maxAbs(Eigen::Map<const Matrix7d>(M.data()) - M_ref));
    f.coriolis(c.q.data(), c.dq.data(), no_I.data(), 0.0, no_c.data(), v.data());
    arm.coriolis(arm_data, c.q, c.dq, v_ref);
    worst_c = std::max(worst_c, maxAbs(Eigen::Map<const Vector7d>(v.data()) - v_ref));
    const std::array<double, 3> g_default{0, 0, -9.81};
    f.gravity(c.q.data(), g_default.data(), 0.0, no_c.data(), v.data());
    arm.gravity(arm_data, c.q, v_ref);
    worst_g = std::max(worst_g, maxAbs(Eigen::Map<const Vector7d>(v.data()) - v_ref));

    // With the load, and gravity along the case's g_O: the loaded URDF's model.
    f.mass(c.q.data(), c.I_C.data(), c.m_load, c.F_x_C.data(), M.data());
    loaded.mass(loaded_data, c.q, M_ref);
    const Matrix7d lib_M = Eigen::Map<const Matrix7d>(M.data());
    worst_M = std::max(worst_M, maxAbs(lib_M - M_ref));
    f.coriolis(c.q.data(), c.dq.data(), c.I_C.data(), c.m_load, c.F_x_C.data(), v.data());
    const Vector7d lib_c = Eigen::Map<const Vector7d>(v.data());
    loaded.coriolis(loaded_data, c.q, c.dq, v_ref);
    worst_c = std::max(worst_c, maxAbs(lib_c - v_ref));
    f.gravity(c.q.data(), c.g_O.data(), c.m_load, c.F_x_C.data(), v.data());
    const Vector7d lib_g = Eigen::Map<const Vector7d>(v.data());
    loaded.gravity(loaded_data, c.q, v_ref);
    worst_g = std::max(worst_g, maxAbs(lib_g - v_ref));
    // One Newton-Euler pass against the three terms.
    loaded.inverseDynamics(loaded_data, c.q, c.dq, c.ddq, v_ref);
    worst_id = std::max(worst_id, maxAbs(lib_M * c.ddq + lib_c + lib_g - v_ref));
  }
  EXPECT_LT(worst_pose, kTol);
  EXPECT_LT(worst_dh, kTol);  // the URDF writes pi/2 to 13 digits
  EXPECT_LT(worst_J, kTol);
  EXPECT_LT(worst_Jfd, 1e-6);  // central differences, h = 1e-6
  EXPECT_LT(worst_M, kTol);
  EXPECT_LT(worst_c, kTol);
  EXPECT_LT(worst_g, kTol);
  EXPECT_LT(worst_id, kTol);
  std::printf(
      "worst differences: pose %.2g, DH %.2g, J %.2g, J by differences %.2g, M %.2g, "
      "c %.2g, g %.2g, inverse dynamics %.2g\n",
      worst_pose, worst_dh, worst_J, worst_Jfd, worst_M, worst_c, worst_g, worst_id);
}

// What libfranka's Model computes from the served state (Model::mass(state) passes q and the
// state's total load; m_ee is 0 here, so the total is the load) is what the served arm's own
// model (SimArm::model(), the Panda with its hand folded in) computes.
TEST(ServedFciModel, TheLibraryOnTheServedStateAgreesWithTheServedArm) {
  const PumpedPanda panda(0x7F001302);  // 127.0.19.2
  FciTestClient c("127.0.19.2", 1337);
  ASSERT_TRUE(c.tcpConnected());
  const std::optional<Response> connected = c.connect();
  ASSERT_TRUE(connected && connected->status() == 0);
  const std::optional<Response> r = askForLibrary(c, 0, 0);
  ASSERT_TRUE(r && r->status() == 0);
  const Library lib(std::vector<std::uint8_t>(r->payload.begin() + 1, r->payload.end()));
  ASSERT_NE(lib.handle, nullptr) << lib.error;
  const Symbols f(lib);
  ASSERT_TRUE(f.complete());
  test::State s;
  ASSERT_TRUE(c.freshState(s));
  ASSERT_EQ(s.m_ee(), 0.0);
  ASSERT_GT(s.m_load(), 1.0);  // the URDF's sensor and hand: 1.347 kg

  Vector7d q;
  for (std::size_t i = 0; i < 7; ++i) q(static_cast<int>(i)) = s.q(i);
  std::array<double, 9> I_load{};
  std::array<double, 3> F_x_C{}, g{};
  std::array<double, 16> F_T_EE{}, O_T_EE{};
  for (std::size_t i = 0; i < 9; ++i) I_load[i] = s.I_load(i);
  for (std::size_t i = 0; i < 3; ++i) {
    F_x_C[i] = s.F_x_Cload(i);
    g[i] = s.O_ddP_O(i);
  }
  for (std::size_t i = 0; i < 16; ++i) {
    F_T_EE[i] = s.F_T_EE(i);
    O_T_EE[i] = s.O_T_EE(i);
  }
  const ArmModel& served = *panda.arm().model();
  ArmData d = served.makeData();
  const Vector7d dq = (Vector7d() << 0.5, -0.4, 0.3, -0.6, 0.7, -0.2, 0.9).finished();  // [rad/s]

  std::array<double, 16> T{};
  f.O_T_EE(q.data(), F_T_EE.data(), T.data());
  EXPECT_LT(maxAbs(poseOut(T) - poseOut(O_T_EE)), kTol);
  std::array<double, 42> J{};
  f.O_J[7](q.data(), J.data());
  Jacobian O_J_F;
  served.zeroJacobian(d, q, served.tipFrame(), O_J_F);
  EXPECT_LT(maxAbs(jacobianOut(J) - O_J_F), kTol);

  std::array<double, 49> M{};
  f.mass(q.data(), I_load.data(), s.m_load(), F_x_C.data(), M.data());
  Matrix7d M_served;
  served.mass(d, q, M_served);
  EXPECT_LT(maxAbs(Eigen::Map<const Matrix7d>(M.data()) - M_served), kTol);
  std::array<double, 7> v{};
  Vector7d v_served;
  f.coriolis(q.data(), dq.data(), I_load.data(), s.m_load(), F_x_C.data(), v.data());
  served.coriolis(d, q, dq, v_served);
  EXPECT_LT(maxAbs(Eigen::Map<const Vector7d>(v.data()) - v_served), kTol);
  f.gravity(q.data(), g.data(), s.m_load(), F_x_C.data(), v.data());
  served.gravity(d, q, v_served);
  EXPECT_LT(maxAbs(Eigen::Map<const Vector7d>(v.data()) - v_served), kTol);
}

// libfranka asks for its own build's architecture and system; the library is an x64 Linux one.
TEST(ServedFciModel, AnotherArchitectureOrSystemGetsTheErrorStatus) {
  const PumpedPanda panda(0x7F001303);  // 127.0.19.3
  FciTestClient c("127.0.19.3", 1337);
  ASSERT_TRUE(c.tcpConnected());
  ASSERT_TRUE(c.connect().has_value());
  // x86, ARM, ARM64 on Linux; x64 on Windows; an architecture the protocol does not name.
  const std::array<std::array<std::uint8_t, 2>, 5> others{{{1, 0}, {2, 0}, {3, 0}, {0, 1}, {4, 0}}};
  for (const auto& [architecture, system] : others) {
    const std::optional<Response> r = askForLibrary(c, architecture, system);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->status(), 1) << int{architecture} << "/" << int{system};
    EXPECT_EQ(r->size, 13u);  // the status alone
  }
  const std::optional<Response> r = askForLibrary(c, 0, 0);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status(), 0);
  EXPECT_EQ(r->payload.size(), 1 + panda.server().modelLibrary().bytes);
  const FciServerStats stats = panda.server().stats();
  EXPECT_EQ(stats.model_library_errors, 5u);
  EXPECT_EQ(stats.model_libraries_sent, 1u);
}

// The file is larger than the server's response buffer and goes out from its own, as the socket
// takes it (in one step or in several): what is asked after it, even before the client reads
// it, comes after it, and each copy comes whole.
TEST(ServedFciModel, ResponsesAskedWhileTheLibraryGoesOutFollowIt) {
  const PumpedPanda panda(0x7F001304);  // 127.0.19.4
  FciTestClient c("127.0.19.4", 1337);
  ASSERT_TRUE(c.tcpConnected());
  ASSERT_TRUE(c.connect().has_value());
  const std::vector<std::uint8_t> file = fileBytes(panda.server().modelLibrary().path);
  ASSERT_GT(file.size(), 4096u);
  std::vector<std::uint8_t> filters(40);
  for (std::size_t i = 0; i < 5; ++i) test::putAt(filters.data(), 8 * i, 100.0);
  const std::uint32_t first = c.request(kLoadModelLibrary, {0, 0});
  const std::uint32_t second = c.request(kLoadModelLibrary, {0, 0});
  const std::uint32_t setter = c.request(11, filters);  // SetFilters
  for (const std::uint32_t id : {first, second}) {
    const std::optional<Response> r = c.receive(3000);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->command_id, id);
    EXPECT_EQ(r->status(), 0);
    EXPECT_TRUE(std::equal(file.begin(), file.end(), r->payload.begin() + 1, r->payload.end()));
  }
  const std::optional<Response> r = c.receive(3000);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->command_id, setter);
  EXPECT_EQ(r->status(), 0);
}

// No file to serve: the error status, the reason on stderr when the server is built, and the
// server serves on.
TEST(ServedFciModel, WithoutAFileTheErrorStatusAndTheReasonInTheLog) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hil_model_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "not_a_library.so") << "not an ELF file\n";
  struct Missing {
    std::string path, reason;
  };
  const std::array<Missing, 2> cases{
      {{(dir / "missing.so").string(), "cannot open it"},
       {(dir / "not_a_library.so").string(), "not a shared library"}}};
  std::uint32_t address = 0x7F001305;  // 127.0.19.5, .6
  for (const Missing& k : cases) {
    SCOPED_TRACE(k.path);
    FciServerConfig config;
    config.model_library_path = k.path;
    testing::internal::CaptureStderr();
    const PumpedPanda panda(address, config);
    const std::string log = testing::internal::GetCapturedStderr();
    EXPECT_NE(log.find(k.path), std::string::npos) << log;
    EXPECT_NE(log.find(k.reason), std::string::npos) << log;
    EXPECT_NE(log.find("status 1"), std::string::npos) << log;
    EXPECT_EQ(panda.server().modelLibrary().path, k.path);
    EXPECT_EQ(panda.server().modelLibrary().bytes, 0u);
    EXPECT_NE(panda.server().modelLibrary().error.find(k.reason), std::string::npos);

    const std::string ip = "127.0.19." + std::to_string(address & 0xFF);
    FciTestClient c(ip, 1337);
    ASSERT_TRUE(c.tcpConnected());
    ASSERT_TRUE(c.connect().has_value());
    const std::optional<Response> r = askForLibrary(c, 0, 0);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->status(), 1);
    EXPECT_EQ(r->size, 13u);
    std::vector<std::uint8_t> filters(40);
    for (std::size_t i = 0; i < 5; ++i) test::putAt(filters.data(), 8 * i, 100.0);
    const std::optional<Response> after = responseTo(c, c.request(11, filters));
    ASSERT_TRUE(after.has_value());
    EXPECT_EQ(after->status(), 0);
    ++address;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hil::devices
