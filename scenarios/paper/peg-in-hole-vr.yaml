scenario: peg-in-hole-vr
description: >
  The user study's mode 3 (paper, "User Study"): the peg-in-hole task of scenarios/ci/peg-in-hole
  with two VR controllers as the only inputs. The avatar arm follows a controller only while its
  trigger is held (re-anchored at each press); a button toggles the hand between a defined open
  and closed pose. The operator arms stay idle on their brakes and the gloves are not worn, so
  nothing at all is rendered to the operator.
duration: 18.0
seed: 23
world: fixtures/worlds/bimanual.yaml
events:
  # Each part lies along y on two stands under its hand, 20 mm below the lowered palm and 67 mm
  # ahead of its centre (the hooked fingers' cage); the stands hold the parts' ends clear of
  # the fingers.
  - {id: peg-stand-a, at: 0.0, action: spawn, object: peg_stand_a, shape: box,
     size: [0.04, 0.03, 0.10], mass: 0.0, xyz: [0.622, -0.33, 0.772]}
  - {id: peg-stand-b, at: 0.0, action: spawn, object: peg_stand_b, shape: box,
     size: [0.04, 0.03, 0.10], mass: 0.0, xyz: [0.622, -0.12, 0.772]}
  # Aluminium, r 8 mm, 240 mm (2700 kg/m^3 x pi x 0.008^2 x 0.24 = 0.130 kg), 3 cm off the
  # palm's centre toward the middle, so that 15 cm of it reach out of the hand.
  - {id: peg, at: 0.0, action: spawn, object: peg, shape: cylinder, radius: 0.008, length: 0.24,
     mass: 0.13, xyz: [0.622, -0.22, 0.83], rpy: [1.5708, 0, 0]}
  - {id: part-stand-a, at: 0.0, action: spawn, object: part_stand_a, shape: box,
     size: [0.04, 0.03, 0.10], mass: 0.0, xyz: [0.622, 0.33, 0.771]}
  - {id: part-stand-b, at: 0.0, action: spawn, object: part_stand_b, shape: box,
     size: [0.04, 0.03, 0.10], mass: 0.0, xyz: [0.622, 0.17, 0.771]}
  # A square tube, 26 mm outside, 20 mm hole (2 mm of clearance around the peg), 180 mm long,
  # its hole along y; PLA (1240 kg/m^3 x (0.026^2 - 0.020^2) x 0.18 = 0.062 kg). The SIH's
  # hooked fingers hold it at their current limit; a 32 mm tube they push out of the hook.
  - {id: part, at: 0.0, action: spawn, object: part, shape: box, size: [0.026, 0.026, 0.18],
     hole: [0.020, 0.020], mass: 0.062, xyz: [0.622, 0.25, 0.834], rpy: [1.5708, 0, 0]}
  - id: touch
    description: the left index finger's motor current (SIH channel 2) rises on the tube
    when: {signal: avatar/left/hand/current, component: 2, above: 0.25}
    action: mark
operator:
  # The hands carry the controllers along the recorded palm poses; the trigger is pressed at
  # 0.2 s (the clutch anchors the avatar hand where it stands) and held to the end; the button
  # closes the hand when the recording's fingers pass half flexion.
  right: {input: vr_controller, motion: fixtures/motions/peg-in-hole-right.csv,
          trigger: [[0.2, 19.0]], button: [6.26]}
  left: {input: vr_controller, motion: fixtures/motions/peg-in-hole-left.csv,
         trigger: [[0.2, 19.0]], button: [6.26]}
criteria:
  # The operator arms are not used: never commanded, they stay on their brakes.
  - {id: right-arm-idle, type: signal, signal: operator/right/arm/dq, component: norm, max: 0.001}
  - {id: left-arm-idle, type: signal, signal: operator/left/arm/dq, component: norm, max: 0.001}
  - {id: peg-held, type: grasp, object: peg, hand: avatar/right, during: [8.0, 18.0]}
  - {id: part-held, type: grasp, object: part, hand: avatar/left, during: [8.0, 18.0]}
  # Inserted 3 cm. Expected: the tube where the left palm's final target puts it (avatar palm
  # (0.5611, 0.11, 1.029) m) with the tube's offset in the hand measured at 9.4 s, after the lift
  # and before anything touched it (+0.051 m ahead, -0.0014 m in y, 0.0214 m below); the peg
  # coaxial with it, its tip 3 cm past the tube's mouth (y 0.1086 - 0.09 + 0.03 - 0.12). A peg
  # beside the tube would be >= 21 mm off that axis (13 mm wall + 8 mm radius), one stopped at
  # the mouth 30 mm short of it; the tube's 1 cm covers the arms' lag under the push, the peg's
  # 15 mm its pivoting in the SVH's hook about the mouth (up to ~8 degrees, 1.2 cm at its centre).
  - {id: part-placed, type: object_pose, object: part, xyz: [0.612, 0.1086, 1.0076], tolerance: 0.01, at: 17.5}
  - {id: peg-inserted, type: object_pose, object: peg, xyz: [0.612, -0.0714, 1.0076], tolerance: 0.015, at: 17.5}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
