#!/usr/bin/env bash
# CTest paraview_loads_output: runs the ferro CLI on cases/dam_break.toml for a short time, then
# checks with pvbatch (tests/cli/pv_load.py) that ParaView opens particles.pvd and boundary.vtu.
#   paraview_loads.sh FERRO SOURCE_DIR WORK_DIR [PVBATCH] [XVFB_RUN]
# Optional environment: FERRO_PV_ARRAYS (comma-separated point arrays particles.pvd must have),
# FERRO_PV_CASE (case file instead of cases/dam_break.toml), FERRO_PV_SET (extra --set
# arguments, space-separated), FERRO_PV_LINES=1 (also check fieldlines.pvd: |H|, direction).
# Exit codes: 0 pass, 1 fail, 77 skipped (pvbatch or xvfb-run missing).
set -euo pipefail

if [[ $# -lt 3 ]]; then
  echo "usage: $0 FERRO SOURCE_DIR WORK_DIR [PVBATCH] [XVFB_RUN]" >&2
  exit 1
fi
ferro=$1
src=$2
work=$3
pvbatch=${4:-$(command -v pvbatch || true)}
xvfb_run=${5:-$(command -v xvfb-run || true)}
if [[ -z $pvbatch || -z $xvfb_run ]]; then
  echo "paraview_loads: pvbatch or xvfb-run not found: skipped"
  exit 77
fi

out=$work/out
rm -rf "$work"
mkdir -p "$work"

case_file=${FERRO_PV_CASE:-$src/cases/dam_break.toml}
sets=(--set time.end=0.02)
for kv in ${FERRO_PV_SET:-}; do sets+=(--set "$kv"); done
echo "paraview_loads: $ferro run $case_file --out $out ${sets[*]} ..."
"$ferro" run "$case_file" --out "$out" --overwrite --quiet "${sets[@]}"

files=(particles.pvd boundary.vtu)
if [[ -n ${FERRO_PV_LINES:-} ]]; then files+=(fieldlines.pvd); fi
for f in "${files[@]}"; do
  if [[ ! -s $out/$f ]]; then
    echo "paraview_loads: FAIL: the run wrote no $out/$f" >&2
    ls -la "$out" >&2 || true
    exit 1
  fi
done

# All pvbatch runs share one X server: xvfb-run -a picks a free display from -n on (a random start
# lowers the chance that concurrent tests race for one); 24-bit screen: GLX needs true colour;
# -noreset: pvbatch connects twice, and under load its second connection otherwise lands in the
# server reset that follows the first one ("bad X server connection", SIGABRT).
# (No empty arguments: pvbatch dies on them, "unable to decode the command line argument".)
arrays=()
if [[ -n ${FERRO_PV_ARRAYS:-} ]]; then arrays=(--arrays "$FERRO_PV_ARRAYS"); fi
pv_load_all() {
  # shellcheck disable=SC2016  # expanded by the inner bash
  "$xvfb_run" -a -n $((100 + RANDOM % 800)) -s "-screen 0 1024x768x24 -noreset" bash -c '
    set -e
    pvbatch=$1 script=$2 work=$3 out=$4
    shift 4
    "$pvbatch" "$script" "$out/particles.pvd" "$@" --png "$work/particles.png"
    "$pvbatch" "$script" "$out/boundary.vtu" --png "$work/boundary.png"
    if [[ -f $out/fieldlines.pvd ]]; then
      "$pvbatch" "$script" "$out/fieldlines.pvd" --arrays "|H|,direction" --png "$work/lines.png"
    fi
  ' pv_load_all "$pvbatch" "$src/tests/cli/pv_load.py" "$work" "$out" "${arrays[@]}"
}
rc=0
pv_load_all || rc=$?
if ((rc > 1)); then  # a crash (signal), not a failed check: X server start races; once more
  echo "paraview_loads: pvbatch crashed (exit $rc), retrying once"
  rc=0
  pv_load_all || rc=$?
fi
if ((rc != 0)); then
  echo "paraview_loads: FAIL (exit $rc)" >&2
  exit 1
fi
echo "paraview_loads: OK (images in $work)"
