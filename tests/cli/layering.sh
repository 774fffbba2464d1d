#!/usr/bin/env bash
# DESIGN.md's arrows, and hil/'s own (hil/CMakeLists.txt): controllers <- drivers <- hil, and
# inside hil/ each folder includes only from the folders of the targets below its own:
#
#   util <- runtime <- bench <- devices <- scenario <- record <- engine <- report <- cli
#   (link/ belongs to the engine, render/ to the report; calibration sits beside bench, and the
#   scenario parser reads calibration files with it)
#
# Controllers include no simulator, socket, thread or clock header and nothing from drivers/ or
# hil/; drivers nothing from hil/. hil::controllers links only Eigen, KDL and urdfdom.
#
#   tests/cli/layering.sh [ROOT]    check the tree at ROOT (default: this repository)
#                                   (cli.layering)
#   tests/cli/layering.sh --self-test
#       copies the tree, adds one back edge per rule (a report header included by the engine,
#       the engine by the scenario parser, ...) and shows that each is caught
#       (cli.layering_self_test)
set -u
here="$(cd "$(dirname "$0")" && pwd)"

# folder -> the hil/ folders its files may include (besides its own)
declare -A allowed=(
  [util]=""
  [runtime]="util"
  [calibration]="runtime util"
  [bench]="runtime util"
  [devices]="bench runtime util"
  [scenario]="devices calibration bench runtime util"
  [record]="scenario devices bench runtime util"
  [link]="runtime util"
  [engine]="link record scenario devices calibration bench runtime util"
  [render]="util"
  [report]="render engine link record scenario devices calibration bench runtime util"
  [cli]="report render engine link record scenario devices calibration bench runtime util"
)

check() {
  local root="$1" fail=0 bad
  bad=$(grep -rnE '#include *[<"](btBullet|Bullet|BulletDynamics|LinearMath|sys/socket|netinet|termios|thread>|chrono>|mutex>|linux/can|hil/|drivers/)' "$root/controllers" || true)
  if [ -n "$bad" ]; then echo "FAIL: controllers/ includes what it must not:"; echo "$bad"; fail=1; fi
  bad=$(grep -rnE '#include *"hil/' "$root/drivers" || true)
  if [ -n "$bad" ]; then echo "FAIL: drivers/ includes from hil/:"; echo "$bad"; fail=1; fi
  local libs lib
  libs=$(sed -n '/target_link_libraries(hil_controllers/,/)/p' "$root/controllers/CMakeLists.txt")
  for lib in $(grep -oE '(PUBLIC|PRIVATE|INTERFACE)[^)]*' <<<"$libs" | tr ' ' '\n' | grep -vE '^(PUBLIC|PRIVATE|INTERFACE|)$'); do
    case "$lib" in
      Eigen3::Eigen|'${orocos_kdl_LIBRARIES}'|'${urdfdom_LIBRARIES}'|hil_warnings) ;;
      *) echo "FAIL: hil::controllers links $lib"; fail=1 ;;
    esac
  done

  # Private headers: included only from their own folder.
  local private folder
  for private in drivers/sim/bullet/ drivers/sim/world_impl.hpp hil/scenario/parser_sections.hpp \
                 hil/scenario/yaml_reader.hpp hil/engine/bench.hpp; do
    folder=${private%/}
    folder=${folder%/*}
    bad=$(grep -rnE "#include *\"$private" "$root/controllers" "$root/drivers" "$root/hil" "$root/tests" 2>/dev/null \
          | grep -v "^$root/$folder/" || true)
    if [ -n "$bad" ]; then echo "FAIL: $private is private to $folder/:"; echo "$bad"; fail=1; fi
  done

  # Every folder of hil/ with sources must have a row, so a new folder is placed on purpose.
  local dir name file line inc target
  for dir in "$root"/hil/*/; do
    name=$(basename "$dir")
    [ -n "$(find "$dir" -maxdepth 1 \( -name '*.cpp' -o -name '*.hpp' \) -print -quit)" ] || continue
    if [ -z "${allowed[$name]+x}" ]; then
      echo "FAIL: hil/$name/ has no place in the layering (add it to tests/cli/layering.sh)"
      fail=1
      continue
    fi
    local include_re='#include *"hil/([a-z_]+)/'
    while IFS= read -r line; do
      file=${line%%:*}
      # bash's own match, not a sed per line: the self-test runs this over the tree many times
      [[ $line =~ $include_re ]] || continue
      inc=${BASH_REMATCH[1]}
      [ "$inc" = "$name" ] && continue
      # the generated version header (hil/version.hpp) has no folder: anyone may use it
      target=" ${allowed[$name]} "
      if [[ "$target" != *" $inc "* ]]; then
        echo "FAIL: ${file#"$root"/} (hil/$name) includes from hil/$inc/, a target above it"
        fail=1
      fi
    done < <(grep -rnE '#include *"hil/[a-z_]+/' "$dir" || true)
  done
  return $fail
}

if [ "${1:-}" = "--self-test" ]; then
  root="$(cd "$here/../.." && pwd)"
  scratch=$(mktemp -d)
  trap 'rm -rf "$scratch"' EXIT
  status=0
  check "$root" >/dev/null || { echo "self-test: the tree itself fails"; check "$root"; exit 1; }
  # Each case: the file to edit and the include that would be a back edge.
  while read -r file include; do
    rm -rf "$scratch/tree"
    mkdir -p "$scratch/tree"
    cp -r "$root/controllers" "$root/drivers" "$root/hil" "$scratch/tree/"
    printf '#include "%s"\n' "$include" >>"$scratch/tree/$file"
    if out=$(check "$scratch/tree"); then
      echo "self-test FAILED: $file including $include was not caught"
      status=1
    else
      echo "caught: $(head -n1 <<<"$out")"
    fi
  done <<'EOF'
hil/engine/engine.cpp hil/report/junit.hpp
hil/scenario/parser.cpp hil/engine/engine.hpp
hil/devices/registry.cpp hil/scenario/scenario.hpp
hil/util/text.cpp hil/cli/batch.hpp
hil/report/junit.cpp hil/cli/run_command.hpp
hil/render/png.cpp hil/engine/result.hpp
hil/bench/bench.cpp hil/devices/registry.hpp
drivers/rdt/rdt_protocol.cpp hil/util/text.hpp
controllers/arm_model.cpp drivers/arm.hpp
hil/engine/criteria.cpp drivers/sim/world_impl.hpp
hil/report/report_observer.cpp hil/engine/bench.hpp
EOF
  # A folder nobody placed.
  rm -rf "$scratch/tree"; mkdir -p "$scratch/tree"
  cp -r "$root/controllers" "$root/drivers" "$root/hil" "$scratch/tree/"
  mkdir -p "$scratch/tree/hil/newjob" && echo '#pragma once' >"$scratch/tree/hil/newjob/x.hpp"
  if check "$scratch/tree" >/dev/null; then
    echo "self-test FAILED: an unplaced folder hil/newjob/ was not caught"; status=1
  else
    echo "caught: hil/newjob/ has no place"
  fi
  exit $status
fi

# CTest passes the hil binary as the first argument (every cli test gets it): only a folder is
# a ROOT.
if [ -d "${1:-}" ]; then check "$1"; else check "$(cd "$here/../.." && pwd)"; fi
