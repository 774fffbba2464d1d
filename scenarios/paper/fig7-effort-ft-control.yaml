scenario: fig7-effort-ft-control
description: >
  The paper's Fig. 7 ("Ours"): the force along the palm normal (hand frame z) that the operator's
  wrist F/T sensor measures while the hand moves the operator arm in a repetitive motion, three
  smooth 6 cm strokes along the palm normal (the palms face down;
  fixtures/tools/make_fig7_motion.py), with the paper's
  F/T-based operator control (tau_cmd = J^T F). The simulated Panda carries Gaz et al.'s joint
  friction (simulation: link_friction), which the gravity compensation alone does not remove:
  fig7-effort-gravity-only is the same motion with tau_cmd = 0 (the paper's "Panda"). Runs 8 s
  simulated, about 2 s.
duration: 8.0
seed: 7
world: fixtures/worlds/bimanual.yaml
simulation: {link_friction: true}
operator:
  right: {motion: fixtures/motions/fig7-strokes-right.csv}
  left: {motion: fixtures/motions/fig7-strokes-left.csv}
criteria:
  # Measured (seeds 1-10): within about +-1.3 N; the same strokes with gravity compensation only
  # need up to 1.9-2.4 N (fig7-effort-gravity-only: at least 1.7 N). Both palms face down;
  # component 2 of the wrench in the palm frame is the palm normal.
  - {id: right-palm-force, type: signal, signal: operator/right/ft/wrench, component: 2,
     min: -1.6, max: 1.6, during: [1.0, 8.0]}
  - {id: left-palm-force, type: signal, signal: operator/left/ft/wrench, component: 2,
     min: -1.6, max: 1.6, during: [1.0, 8.0]}
  - {type: no_reflex, arm: all}
