#!/usr/bin/env bash
# Runs the paper's scenes (cases/*.toml with [spikes]) on the GPU for the README pictures, each
# to the time its picture shows, writing only the first and that frame; packs surface, seeds
# and field lines into $OUT/scenes.tgz (rendered on the CPU side by scripts/render.py).
# Usage on the device, after scripts/device_build.sh --build-only:
#   SCENE_SET="--set fluid.spacing=0.0015" bash scripts/device_scenes.sh [case:t_end ...]
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out=${OUT:-device-out}
mkdir -p "$out" /tmp/scenes
scenes=${*:-"magnet_below:0.5 magnet_approach:0.8 strength_sweep:0.8 magnet_recede:0.45 artwork:0.6 fieldlines:0.5"}
for s in $scenes; do
  name=${s%%:*}
  t=${s##*:}
  fps=$(python3 -c "print(1.0/$t)")
  echo "== $name to t = $t s"
  build-dev/ferro run "cases/$name.toml" --backend cuda --out "/tmp/scenes/$name" --overwrite --quiet \
    --set time.end="$t" --set output.fps="$fps" --set output.checkpoint_every=0 \
    --set 'output.fields=["velocity"]' ${SCENE_SET:-} || echo "$name failed"
  python3 -c "
import json; j=json.load(open('/tmp/scenes/$name/run.json'))
k=j.get('spikes', {})
print(j['status'], j['device'], j['particles']['fluid'], 'fluid', j['steps'], 'steps', round(j['wall_s'],1), 's;',
      'seeds at updates', k.get('update_seeds', [])[::5])
print({s['name']: round(1e3*s['seconds']/max(1,s['calls']),3) for s in j['stages']})" | tee -a "$out/scenes.log"
done
tar -C /tmp -czf "$out/scenes.tgz" scenes
du -sh "$out/scenes.tgz"
