#!/usr/bin/env bash
# CTest render_movie: scripts/render.py as a user meets it. Its clear refusals (exit 2, before
# ParaView loads): a folder that does not exist, one that is not a run, a bad --size, --movie
# without ffmpeg on PATH. Then a short magnet_below run with [output] mesh = "ply" rendered to
# PNG frames and an mp4 (ffprobe: one video frame per particle frame, the run's 30 fps).
#   render_movie.sh FERRO SOURCE_DIR WORK_DIR PVBATCH XVFB_RUN
# Exit codes: 0 pass, 1 fail, 77 skipped (ffmpeg missing: only the refusals were checked).
set -uo pipefail
ferro=$1 src=$2 work=$3 pvbatch=$4 xvfb_run=$5
render=$src/scripts/render.py
rm -rf "$work" && mkdir -p "$work/notarun"
fail() {
  echo "render_movie: FAIL: $*"
  exit 1
}
expect2() {  # expect exit 2 and a message containing $1 from render.py "${@:2}"
  local want=$1 out rc
  shift
  out=$("$@" 2>&1)
  rc=$?
  ((rc == 2)) || fail "exit $rc (want 2) from: $* :: $out"
  [[ $out == *"$want"* ]] || fail "no '$want' in: $out"
  echo "ok: $want"
}
"$ferro" run "$src/cases/magnet_below.toml" --backend cpu --quiet --out "$work/run" \
  --set fluid.spacing=0.003 --set time.end=0.05 --set output.mesh=ply || fail "ferro run"
expect2 "no such folder" python3 "$render" "$work/missing"
expect2 "not a ferro run" python3 "$render" "$work/notarun"
expect2 "expected WIDTHxHEIGHT" python3 "$render" "$work/run" --size 640x
py=$(python3 -c "import sys; print(sys.executable)")
expect2 "needs ffmpeg" env PATH=/nonexistent "$py" "$render" "$work/run" --movie
command -v ffmpeg > /dev/null && command -v ffprobe > /dev/null || {
  echo "render_movie: ffmpeg not found: the movie itself is skipped"
  exit 77
}
rc=1
for try in 1 2; do  # one retry after a pvbatch crash under Xvfb (see paraview_loads.sh)
  "$xvfb_run" -a -n $((100 + RANDOM % 800)) -s "-screen 0 1280x720x24 -noreset" "$pvbatch" \
    "$render" "$work/run" --movie "$work/run.mp4" --size 640x360 && rc=0 && break
done
((rc == 0)) || fail "render.py --movie"
frames=$(ls "$work/run/render"/frame_*.png | wc -l)
((frames == 3)) || fail "$frames PNG frames (want 3: t = 0, 1/30, 0.05 s)"
info=$(ffprobe -v error -count_frames -show_entries stream=nb_read_frames,r_frame_rate,width,height \
  -of default=nw=1 "$work/run.mp4")
echo "$info"
[[ $info == *"nb_read_frames=3"* && $info == *"r_frame_rate=30/1"* && $info == *"width=640"* ]] \
  || fail "the mp4: $info"
echo "render_movie: ok"
