#!/usr/bin/env bash
# DESIGN.md's arrows: hil -> drivers -> controllers. Controllers include no simulator, socket,
# thread or clock header and nothing from drivers/ or hil/; drivers nothing from
# hil/. hil::controllers links only Eigen, KDL and urdfdom.
set -u
cd "$(dirname "$0")/../.."
fail=0
bad=$(grep -rnE '#include *[<"](btBullet|Bullet|BulletDynamics|LinearMath|sys/socket|netinet|termios|thread>|chrono>|mutex>|linux/can|hil/|drivers/)' controllers || true)
if [ -n "$bad" ]; then echo "FAIL: controllers/ includes what it must not:"; echo "$bad"; fail=1; fi
bad=$(grep -rnE '#include *"hil/' drivers || true)
if [ -n "$bad" ]; then echo "FAIL: drivers/ includes from hil/:"; echo "$bad"; fail=1; fi
libs=$(sed -n '/target_link_libraries(hil_controllers/,/)/p' controllers/CMakeLists.txt)
for lib in $(grep -oE '(PUBLIC|PRIVATE|INTERFACE)[^)]*' <<<"$libs" | tr ' ' '\n' | grep -vE '^(PUBLIC|PRIVATE|INTERFACE|)$'); do
  case "$lib" in
    Eigen3::Eigen|'${orocos_kdl_LIBRARIES}'|'${urdfdom_LIBRARIES}'|hil_warnings) ;;
    *) echo "FAIL: hil::controllers links $lib"; fail=1 ;;
  esac
done
exit $fail
