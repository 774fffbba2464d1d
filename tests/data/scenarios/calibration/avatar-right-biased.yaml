# The avatar's right wrist load of fixtures/urdf/avatar.urdf (1.3 kg beyond right_ft_sensor_frame)
# with a known bias, for the tests: tests/scenario_parser_test.cpp reads it back,
# tests/engine_calibration_test.cpp compensates a sensor biased by exactly this much.
sensor: avatar/right/ft
force_bias: [1.5, -2.0, 3.0]     # N
torque_bias: [0.1, -0.05, 0.2]   # Nm
mass: 1.3                        # kg
com: [-0.001153846154, 0, 0.100769230769]   # m
poses: 20
residuals: {rms_force: 0.01, rms_torque: 0.0005, max_force: 0.03, max_torque: 0.001}
