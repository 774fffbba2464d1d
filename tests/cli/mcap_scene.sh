#!/usr/bin/env bash
# The scene in `hil run --record` files (hil/record/README.md, "The scene"), read with the
# official MCAP reader (@mcap/core) by tests/mcap/check_scene.mjs: Foxglove's FrameTransforms and
# SceneUpdate, every message validated against Foxglove's published JSON schemas, the link poses
# against forward kinematics of the attached URDFs, the objects' start poses and the cube's
# weight against the world file:
#   - a lockstep run at the default 50 Hz, and the same run again: identical bytes;
#   - --scene-rate 25: half the messages; --scene-rate 0: no scene channels, no attachments,
#     the signals as they were; a rate out of range is refused (exit 2);
#   - a real-time run (an emulated wrist sensor under --realtime 1): the world loop samples the
#     scene and the supervisor writes it (no sample lost on an idle machine).
# Node.js and npm are required (tests/cli/mcap_reader.sh installs the pinned @mcap/core).
# Run from the repository root: bash tests/cli/mcap_scene.sh path/to/hil
source "$(dirname "$0")/lib/harness.bash" "$@"
if [ ! -d tests/mcap/node_modules/@mcap/core ]; then
  (cd tests/mcap && npm ci --prefer-offline --no-audit --no-fund --loglevel=error) || {
    echo "FAIL: npm ci in tests/mcap failed"; exit 1; }
fi
scenario() {  # name duration [stations...]
  {
    printf "scenario: %s\nduration: %s\nworld: %s/fixtures/worlds/bimanual.yaml\n" "$1" "$2" "$PWD"
    [ $# -gt 2 ] && printf "%s\n" "$3"
    printf "operator:\n  right:\n    hand:\n      - {t: 0.0, pose: start}\n      - {t: 1.0, offset: [0.05, 0.0, 0.03]}\ncriteria:\n  - {type: no_reflex, arm: all}\n"
  } >"$tmp/$1.yaml"
}
urdf="$PWD/fixtures/urdf"

scenario scene 2.0
"$hil" run "$tmp/scene.yaml" --record "$tmp/a" >/dev/null 2>&1; rc=$?
check "a 2 s run with the scene passes" '[ $rc -eq 0 ]'
check "the scene at 50 Hz: Foxglove's schemas, forward kinematics, start poses, the cube's weight" \
  '(cd tests/mcap && node check_scene.mjs "$tmp/a/scene.mcap" 2.0 50 "$urdf")'
check "the signals beside it are as without the scene" \
  '(cd tests/mcap && node check_run.mjs "$tmp/a/scene.mcap" 2.0 >/dev/null)'
"$hil" run "$tmp/scene.yaml" --record "$tmp/b" >/dev/null 2>&1
check "same run, same bytes (scene included)" 'cmp -s "$tmp/a/scene.mcap" "$tmp/b/scene.mcap"'

"$hil" run "$tmp/scene.yaml" --record "$tmp/c" --scene-rate 25 >/dev/null 2>&1
check "--scene-rate 25: 50 messages in 2 s, still valid" \
  '(cd tests/mcap && node check_scene.mjs "$tmp/c/scene.mcap" 2.0 25 "$urdf")'

"$hil" run "$tmp/scene.yaml" --record "$tmp/d" --scene-rate 0 >/dev/null 2>&1
check "--scene-rate 0: the signals alone" \
  '(cd tests/mcap && node check_run.mjs "$tmp/d/scene.mcap" 2.0 >/dev/null)'
check "--scene-rate 0: no scene channel and no attachment" \
  '(cd tests/mcap && node -e "
    import(\"@mcap/core\").then(async ({ McapIndexedReader }) => {
      const h = await (await import(\"node:fs/promises\")).open(process.argv[1]);
      const readable = { size: async () => BigInt((await h.stat()).size),
        read: async (o, l) => { const b = new Uint8Array(Number(l)); await h.read(b, 0, Number(l), Number(o)); return b; } };
      const r = await McapIndexedReader.Initialize({ readable });
      const scene = [...r.channelsById.values()].filter((c) => c.topic.startsWith(\"/scene/\")).length;
      process.exit(scene === 0 && r.attachmentIndexes.length === 0 ? 0 : 1);
    });" "$tmp/d/scene.mcap")'
"$hil" run "$tmp/scene.yaml" --record "$tmp/e" --scene-rate -1 >/dev/null 2>&1; rc=$?
check "--scene-rate -1 is refused (exit 2)" '[ $rc -eq 2 ]'

# ---- real time: the supervisor writes what the world loop sampled ------------------------------
scenario rt 2.0 "stations:
  avatar: {ft: {right: \"hexe://127.0.0.1:30152\"}}
calibration: {avatar: {right: $PWD/fixtures/calibration/avatar-right.yaml}}"
"$hil" run "$tmp/rt.yaml" --emulate --realtime 1 --record "$tmp/rt" --json "$tmp/rt.json" >/dev/null 2>&1; rc=$?
check "real time: the run passes" '[ $rc -eq 0 ]'
check "real time: the scene is valid and complete within 2 %" \
  '(cd tests/mcap && node check_scene.mjs "$tmp/rt/rt.mcap" 2.0 50 "$urdf" realtime)'
lost=$(python3 -c 'import json,sys; s = json.load(open(sys.argv[1]))["scenarios"][0]; print([f["value"] for f in s["figures"] if f["name"] == "scene_samples_lost"][0])' "$tmp/rt.json")
echo "real time: scene samples lost: $lost"
exit $fail
