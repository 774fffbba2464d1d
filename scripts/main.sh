#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs what the bench runs end to end.
# Today that is `hil inspect` over every fixture (each arm's model built from its URDF);
# it becomes `hil run scenarios/ci` when the scenario engine lands.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/hil/hil inspect fixtures/urdf/*.urdf
