# Every block, every action and every criterion type once (tests/scenario_parser_test.cpp
# checks the values read from here).
scenario: full
description: Every key of the format.
duration: 30
seed: 42
world: ../worlds/test-world.yaml
stations:
  operator: {arms: sim, ft: sim, gloves: {right: "senseglove://right", left: none}}
  avatar:
    arms: {right: "fci://172.16.0.2", left: sim}
    ft: {right: "hexe://192.168.1.1"}
    hands: {right: "svh:///dev/ttyUSB0", left: "smp+can://can0?module=12"}
calibration: {avatar: {right: ../calibration/avatar-right-biased.yaml}}
link:
  latency: 0.002
  jitter: 0.0005
  loss: 0.01
  reorder: 0.001
  down: {latency: 0.004}
controllers:
  operator: {predictive_model: false, limit_avoidance: true, force_gain: 1.0, feedback_gain: 0.5,
             hand_feedback: false}
  avatar:
    stiffness: [800, 800, 800, 40, 40, 40]
    damping: [56.6, 56.6, 56.6, 12.6, 12.6, 12.6]
    init_duration: 2.0
    stale_timeout: 0.1
    recovery_delay: 0.5
    recovery_retry: 2.0
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, xyz: [0.50, -0.20, 0.15], rpy: [0.0, 1.57, 0.0]}
      - {t: 5.0, offset: [0.10, 0.0, -0.05]}
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 5.0, flexion: [0.6, 0.8, 0.8, 0.8, 0.8]}
    stiffness: 300
    damping: 30
  left: {motion: ../motions/left-reach.csv}
events:
  - id: push
    at: 5.0
    action: push
    body: avatar/right/palm
    force: [0, 0, -60]
    duration: 0.2
  - id: cut
    when: {signal: avatar/right/hand/current, component: max, above: 0.25}
    delay: 0.1
    action: link_outage
    direction: up
    duration: 1.5
  - {id: obstacle, at: 6, action: spawn, object: box1, shape: box, size: [0.1, 0.1, 0.1], mass: 0.5, xyz: [0.5, 0, 0.8]}
  - {id: sweep, at: 7, action: move, object: box1, xyz: [0.5, -0.3, 0.8], duration: 2}
  - {id: slow, at: 8, action: link, latency: 0.2, duration: 3}
  - {id: bias, at: 9, action: sensor_fault, sensor: avatar/right/ft, kind: bias, value: [1, 2, 3, 0, 0, 0], duration: 1}
  - {id: noisy, at: 9, action: sensor_fault, sensor: avatar/left/arm, kind: noise, value: 0.5}
  - {id: unplug, at: 10, action: device_fault, device: avatar/left/hand, kind: disconnect, duration: 0.5}
  - {id: stop, at: 12, action: user_stop, arm: all}
  - {id: release, at: 13, action: user_release, arm: avatar/right}
  - id: sensitive
    at: 14
    action: collision_thresholds
    arm: avatar/left
    force: [20, 20, 20, 25, 25, 25]
    torque: [20, 20, 18, 18, 16, 14, 12]
    force_contact: [10, 10, 10, 12, 12, 12]
  - {id: overload, at: 15, action: controller_stall, loop: avatar/right/arm, duration: 0.05}
criteria:
  - {id: stops, type: reflex, arm: avatar/right, after: push, within: 0.02, description: the push stops the arm}
  - {type: no_reflex, arm: avatar/left, during: [0, 4.5]}
  - {id: back, type: recovered, arm: avatar/right, after: push, within: 8.0}
  - {type: tracking, arm: avatar/right, max_error: 0.01, max_angle: 0.05, during: [1, 4]}
  - {type: holds_pose, arm: avatar/right, during: cut, max_drift: 0.005}
  - {type: feedback, side: right, min_force: 5, after: push, within: 0.1}
  - {type: brake, side: right, finger: index, engaged: true, after: push, within: 0.5}
  - {type: within_limits, arm: all}
  - {type: grasp, object: box1, hand: avatar/right, during: [20, 25]}
  - {type: object_pose, object: box1, xyz: [0.5, -0.3, 0.8], tolerance: 0.01, at: 29}
  - {type: signal, signal: link/down/delay, max: 0.25, during: slow}
