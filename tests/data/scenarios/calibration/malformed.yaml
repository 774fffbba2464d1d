sensor: x
force_bias: [0, 0, 0]
torque_bias: [0, 0, 0]
mass: heavy
com: [0, 0, 0]
