// The model library's C interface: the functions libfranka 0.9.2 resolves by name from the file
// LoadModelLibrary returns (src/model_library.cpp and src/libfcimodels.h of the 0.9.2 tag), with
// their argument lists. FCI's conventions, which franka::Model passes through unchanged:
//  - frames: O the base (panda_link0), J1..J7 the joint frames (panda_link1..7), J8 the flange F
//    (panda_link8), J9 the end effector EE = F * F_T_EE;
//  - every matrix column-major: poses 4x4 (16), Jacobians 6x7 (42, rows v then omega, reference
//    point the frame's origin; O_J_* expressed in O, Ji_J_* in the frame itself), M 7x7 (49);
//  - the load: everything fixed to the flange beyond the arm's own links (Desk's end effector
//    plus the payload, libfranka's "total load"): mass [kg], centre of mass F_x_C in F [m],
//    inertia about that centre in F's axes [kg m^2], 3x3 column-major;
//  - g_earth: the acceleration of gravity in O [m/s^2] (libfranka passes the state's O_ddP_O,
//    {0, 0, -9.81}); g_NE is the torque that holds the arm against it, c_NE = C(q, dq) dq.
// Frame 1's Jacobians take no q: joint 1's axis passes through frame 1's origin along its z, so
// they are the same at every q.
#pragma once

extern "C" {

void O_T_J1(const double q[7], double O_T_J1_out[16]);
void O_T_J2(const double q[7], double O_T_J2_out[16]);
void O_T_J3(const double q[7], double O_T_J3_out[16]);
void O_T_J4(const double q[7], double O_T_J4_out[16]);
void O_T_J5(const double q[7], double O_T_J5_out[16]);
void O_T_J6(const double q[7], double O_T_J6_out[16]);
void O_T_J7(const double q[7], double O_T_J7_out[16]);
void O_T_J8(const double q[7], double O_T_J8_out[16]);
void O_T_J9(const double q[7], const double F_T_EE[16], double O_T_J9_out[16]);

void O_J_J1(double O_J_J1_out[42]);
void O_J_J2(const double q[7], double O_J_J2_out[42]);
void O_J_J3(const double q[7], double O_J_J3_out[42]);
void O_J_J4(const double q[7], double O_J_J4_out[42]);
void O_J_J5(const double q[7], double O_J_J5_out[42]);
void O_J_J6(const double q[7], double O_J_J6_out[42]);
void O_J_J7(const double q[7], double O_J_J7_out[42]);
void O_J_J8(const double q[7], double O_J_J8_out[42]);
void O_J_J9(const double q[7], const double F_T_EE[16], double O_J_J9_out[42]);

void Ji_J_J1(double Ji_J_J1_out[42]);
void Ji_J_J2(const double q[7], double Ji_J_J2_out[42]);
void Ji_J_J3(const double q[7], double Ji_J_J3_out[42]);
void Ji_J_J4(const double q[7], double Ji_J_J4_out[42]);
void Ji_J_J5(const double q[7], double Ji_J_J5_out[42]);
void Ji_J_J6(const double q[7], double Ji_J_J6_out[42]);
void Ji_J_J7(const double q[7], double Ji_J_J7_out[42]);
void Ji_J_J8(const double q[7], double Ji_J_J8_out[42]);
void Ji_J_J9(const double q[7], const double F_T_EE[16], double Ji_J_J9_out[42]);

void M_NE(const double q[7], const double I_load[9], double m_load, const double F_x_Cload[3],
          double M_NE_out[49]);
void c_NE(const double q[7], const double dq[7], const double I_load[9], double m_load,
          const double F_x_Cload[3], double c_NE_out[7]);
void g_NE(const double q[7], const double g_earth[3], double m_load, const double F_x_Cload[3],
          double g_NE_out[7]);

}  // extern "C"
