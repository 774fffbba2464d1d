scenario: fig7-effort-gravity-only
description: >
  The paper's Fig. 7 ("Panda"): the strokes of fig7-effort-ft-control with the operator arms'
  F/T-based command off (force_gain 0, the paper's tau_cmd = 0): the Panda compensates its own
  gravity only, so the hand drags the arm's inertia and joint friction (Gaz et al. 2019,
  simulation: link_friction) itself, and the wrist F/T sensor measures that along the palm
  normal. Runs 8 s simulated, about 2 s.
duration: 8.0
seed: 7
world: fixtures/worlds/bimanual.yaml
simulation: {link_friction: true}
controllers:
  operator: {force_gain: 0.0}
operator:
  right: {motion: fixtures/motions/fig7-strokes-right.csv}
  left: {motion: fixtures/motions/fig7-strokes-left.csv}
criteria:
  # Peak force along the palm normal at least 1.7 N (fig7-effort-ft-control stays within
  # +-1.6 N). Measured (seeds 1-10): peaks 1.9-2.4 N; without the friction 3.0-3.1 N: Gaz et al.'s
  # model is a smooth sigmoid, zero at rest (no stiction), so at these joint speeds it adds less
  # along the palm normal than it takes out of the arm's ringing on the hand's spring, whose
  # peaks come at the strokes' ends, where the arm stands still. The paper's Panda needs up to
  # about 15 N (Fig. 7's axis): stiction and the real arm's motor inertia are not modelled.
  - {id: right-palm-force-higher, type: signal, signal: operator/right/ft/wrench, component: 2,
     reaches: 1.7, during: [1.0, 8.0]}
  - {id: left-palm-force-higher, type: signal, signal: operator/left/ft/wrench, component: 2,
     reaches: 1.7, during: [1.0, 8.0]}
  - {type: no_reflex, arm: all}
