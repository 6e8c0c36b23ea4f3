# Sourced by the one-call device scripts (scripts/device_*.sh): the output folder, the build if
# it is not there yet, and the card's name. Sets `out` and `card`; exits 1 (the build log's tail
# printed) when the build fails.
#   source scripts/device_common.sh NAME      (from the repository root, as they run)
out=${OUT:-device-out}
mkdir -p "$out"
[[ -x build-dev/ferro ]] || bash scripts/device_build.sh --build-only > "$out/build.log" 2>&1 || {
  tail -40 "$out/build.log"
  exit 1
}
card=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)
echo "$1: commit ${GIT_REV:-?} on ${card:-no GPU}"
