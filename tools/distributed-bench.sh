#!/usr/bin/env bash
# docs/distributed.md's tables: memory per rank and compositing time against N and image
# size, and the N = 2 speed-up of both modes against one process (one run each: this 2-core
# machine is shared, so the figures are noisy). Needs an MPI build (build/tools/mfrt) and data/.
# MEMORY_ONLY=1: the memory table alone.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mfrt=${MFRT:-$root/build/tools/mfrt}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
data=(--spp 1 --set integrator.terminationTransparency=0)
stat() { python3 -c "
import json,sys
j=json.load(open(sys.argv[1])); d=j.get('distributed')
if sys.argv[2]=='mem': print(' / '.join('%.0f'%r['peakMemoryMiB'] for r in d['perRank']) if d else '%.0f'%j['peakMemoryMiB'])
elif sys.argv[2]=='compose': print('%.4f'%d['gatherSeconds'])
elif sys.argv[2]=='voxels': print(' / '.join(str(r['activeVoxels']) for r in d['perRank']))
elif sys.argv[2]=='loaded': print(' / '.join('%.3f'%(r['loadedActiveVoxels']/d['activeVoxels']) for r in d['perRank']))
elif sys.argv[2]=='render': print('%.3f'%(j['seconds']['render'] + (d['gatherSeconds'] if d else 0)))
" "$1" "$2"; }
mpi() { mpirun --oversubscribe --bind-to none "$@"; }

echo "## memory per rank (peak resident MiB), mni_brain.json 160x120"
echo "| N | image-parallel | data-parallel | active voxels of each rank's brick (data) | loaded active voxels per rank / whole volume (data) |"
echo "|---|---|---|---|---|"
"$mfrt" render "$root/scenes/mni_brain.json" --resolution 160x120 -q "${data[@]}" -o "$out/a.exr" --stats "$out/s.json" >/dev/null
echo "| 1 (no MPI) | $(stat "$out/s.json" mem) | | | |"
for n in 1 2 3 4; do
  mpi -np $n "$mfrt" render "$root/scenes/mni_brain.json" --resolution 160x120 -q "${data[@]}" -o "$out/i.exr" --stats "$out/i.json" >/dev/null
  mpi -np $n "$mfrt" render "$root/scenes/mni_brain.json" --resolution 160x120 -q "${data[@]}" --distribute data -o "$out/d.exr" --stats "$out/d.json" >/dev/null
  echo "| $n | $(stat "$out/i.json" mem) | $(stat "$out/d.json" mem) | $(stat "$out/d.json" voxels) | $(stat "$out/d.json" loaded) |"
done
[ "${MEMORY_ONLY:-0}" = 1 ] && exit 0

echo
echo "## data-parallel compositing on rank 0 (gather + composite + filter, seconds), default.json --spp 1"
echo "| image | N = 1 | N = 2 | N = 4 |"
echo "|---|---|---|---|"
for r in 64x48 128x96 256x192 512x384; do
  row="| $r |"
  for n in 1 2 4; do
    mpi -np $n "$mfrt" render "$root/scenes/default.json" --resolution $r -q "${data[@]}" --distribute data --threads 1 \
      -o "$out/c.exr" --stats "$out/c.json" >/dev/null
    row="$row $(stat "$out/c.json" compose) |"
  done
  echo "$row"
done

echo
echo "## speed-up at N = 2 (render phase, with rank 0's gather/compositing under MPI; seconds, one run each), default.json 320x240 --spp 1, no termination"
echo "| run | seconds | speed-up |"
echo "|---|---|---|"
"$mfrt" render "$root/scenes/default.json" --resolution 320x240 -q "${data[@]}" --threads 2 -o "$out/a.exr" --stats "$out/a.json" >/dev/null
"$mfrt" render "$root/scenes/default.json" --resolution 320x240 -q "${data[@]}" --threads 1 -o "$out/b.exr" --stats "$out/b.json" >/dev/null
t1=$(stat "$out/b.json" render); t2=$(stat "$out/a.json" render)
mpi -np 2 "$mfrt" render "$root/scenes/default.json" --resolution 320x240 -q "${data[@]}" --threads 1 -o "$out/i.exr" --stats "$out/i.json" >/dev/null
mpi -np 2 "$mfrt" render "$root/scenes/default.json" --resolution 320x240 -q "${data[@]}" --threads 1 --distribute data -o "$out/d.exr" --stats "$out/d.json" >/dev/null
ti=$(stat "$out/i.json" render); td=$(stat "$out/d.json" render)
ratio() { python3 -c "print('%.2f' % ($1 / $2))"; }
echo "| one process, 1 thread | $t1 | 1.00 |"
echo "| one process, 2 threads | $t2 | $(ratio $t1 $t2) |"
echo "| image-parallel, 2 ranks x 1 thread | $ti | $(ratio $t1 $ti) |"
echo "| data-parallel, 2 ranks x 1 thread (slowest rank + compositing) | $td | $(ratio $t1 $td) |"
