scenario: operator-station-feels-avatar
description: >
  The real operator station (both Pandas over FCI, their wrist F/T sensors, both SenseGloves)
  against the simulated avatar: a person holding the handles brings the avatar's right palm
  down onto a block on the simulated table, presses gently, and lifts it again, and feels the
  contact in the handle within 100 ms. Nothing may stop in a reflex, no limit may be crossed.
  Run it on the operator PC with both arms in FCI mode and SenseCom running: `hil run
  scenarios/hil/operator-station-feels-avatar.yaml --rt`, after calibrating each wrist sensor
  with `hil calibrate-ft --arm <its arm> --ft <its URI> --out FILE` and naming those files
  below (hil run refuses the shipped ones, which describe the simulated sensors, for real
  sensors). The operator script is the modelled person who holds the handles when the arms are
  emulated (--emulate, the tests); a real arm has a real person at its handle and the script is
  not used. Needs hil built with libfranka 0.9 and SGCore.
duration: 60.0
seed: 1
world: fixtures/worlds/bimanual.yaml
stations:
  operator:
    arms: {left: "fci://172.16.0.3", right: "fci://172.16.0.2"}
    ft: {left: "hexe://192.168.2.3", right: "hexe://192.168.2.2"}
    gloves: {left: "senseglove://left", right: "senseglove://right"}
calibration:
  operator:
    left: fixtures/calibration/operator-left.yaml
    right: fixtures/calibration/operator-right.yaml
link: {latency: 0.001}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 2.0, pose: start}
      - {t: 4.0, offset: [0.05, 0.0, -0.05]}
      - {t: 6.0, offset: [0.05, 0.0, -0.10]}    # below the block top: the avatar presses down
      - {t: 8.0, offset: [0.05, 0.0, 0.0]}
events:
  # A block on the table under the avatar's right palm (scenarios/ci/table-contact-feedback's).
  - {id: block, at: 0.0, action: spawn, object: block, shape: box, size: [0.12, 0.16, 0.12],
     mass: 0, xyz: [0.64, -0.25, 0.78]}
  - id: contact
    description: the avatar's right palm touches the block, seen by the avatar's sensor
    when: {signal: avatar/right/ft/wrench, component: norm, above: 3.0}
    action: mark
criteria:
  - {id: felt, type: feedback, side: right, min_force: 2.0, after: contact, within: 0.1,
     description: the person's hand is pushed up by the rendered contact}
  - {id: avatar-gentle, type: no_reflex, arm: avatar/right}
  - {id: operator-arms-run, type: no_reflex, arm: operator/right}
  - {id: operator-left-runs, type: no_reflex, arm: operator/left}
  - {id: bounded-contact, type: signal, signal: avatar/right/ft/wrench, component: norm, max: 40.0}
  - {type: within_limits, arm: all}
