scenario: grasp-carry-bar
description: >
  The avatar's right hand (SVH) takes a 0.2 kg aluminium tube (r 15 mm, 240 mm) off two stands:
  the operator lowers the palm over it and closes the hand; the fingers stall on the tube and
  press it against the palm, so their currents rise and the glove brakes engage, as the paper's
  brakes render a grasp. The operator lifts it 8 cm and carries it 9 cm sideways; the tube moves
  with the hand without slipping. With hand feedback off (tests/cli/run_scenarios.sh) the
  brakes never engage and `brakes-on` fails.
duration: 13.0
seed: 21
world: fixtures/worlds/bimanual.yaml
events:
  # The stands hold the bar's ends clear of the fingers (the fingers curl under the bar); 0.10 m
  # high (tops at 0.815 m), so that the lowered palm keeps the wrist above the table.
  - {id: stand-a, at: 0.0, action: spawn, object: stand_a, shape: box, size: [0.04, 0.03, 0.10],
     mass: 0.0, xyz: [0.622, -0.33, 0.765]}
  - {id: stand-b, at: 0.0, action: spawn, object: stand_b, shape: box, size: [0.04, 0.03, 0.10],
     mass: 0.0, xyz: [0.622, -0.13, 0.765]}
  # Why 30 mm and not a 20 mm bar (issue 19): the closed fingers' cage is about 30 mm across. A
  # 20 mm bar left 1 cm of play: the fingers closed to their range ends around it, the index
  # distal current read only the bar's weight (0.10 A, below the brake's 0.12 A release and
  # 0.20 A engage), and the brake engaged only on the transient when a finger first met the
  # rolling bar (80-220 ms, then off for the whole hold on every seed), whether `touch`'s
  # 0.25 A was passed depending on the seed. A tube that fills the cage stops the fingers short
  # of their targets, so the position controllers press on it with up to their current limits:
  # the grasp the brakes are for. A tube, 4 mm wall: 2700 kg/m^3 x pi x (0.015^2 - 0.011^2) x
  # 0.24 = 0.212 kg (simulated as a solid cylinder of that mass). Lying along y on the stands
  # (axis at 0.83 m), 72 mm ahead of the palm centre; its top 4 mm below the lowered palm.
  - {id: bar, at: 0.0, action: spawn, object: bar, shape: cylinder, radius: 0.015, length: 0.24,
     mass: 0.2, xyz: [0.622, -0.23, 0.83], rpy: [1.5708, 0, 0]}
  - id: touch
    description: the index finger's distal motor current (SVH channel 2) rises on the tube
    when: {signal: avatar/right/hand/current, component: 2, above: 0.25}
    action: mark
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, pose: start}
      - {t: 5.0, offset: [0.0, 0.0, -0.071]}   # palm 19 mm above the tube's axis
      - {t: 7.5, offset: [0.0, 0.0, -0.071]}
      - {t: 9.5, offset: [0.0, 0.0, 0.01]}     # lift 8 cm
      - {t: 11.0, offset: [0.0, 0.09, 0.01]}   # carry 9 cm toward the middle
    fingers:
      - {t: 0.0, flexion: 0.0}
      - {t: 5.5, flexion: 0.0}
      - {t: 7.0, flexion: [0.2, 1.0, 1.0, 1.0, 1.0]}
criteria:
  - {id: brakes-on, type: brake, side: right, finger: index, engaged: true, after: touch, within: 0.05}
  - {id: held, type: grasp, object: bar, hand: avatar/right, during: [8.0, 13.0]}
  # Lifted with the hand (palm from 0.849 to 0.93 m): 0.83 + 0.08, checked at 9.5 s, where the
  # lift ends and before the carry starts; and carried 9 cm in y. The tolerance is the tube's
  # diameter: closing, the fingers pull the tube toward the palm before they hold it.
  - {id: lifted, type: object_pose, object: bar, xyz: [0.622, -0.23, 0.91], tolerance: 0.03, at: 9.5}
  - {id: carried, type: object_pose, object: bar, xyz: [0.622, -0.14, 0.91], tolerance: 0.03, at: 12.9}
  - {type: within_limits, arm: all}
