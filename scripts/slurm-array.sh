#!/usr/bin/env bash
# slurm-array.sh — evaluate a geartol study as a Slurm job array, then assemble the report.
#
# Submit (from the folder the study's relative paths refer to; the cache must be on a filesystem
# every node sees), with the shard count N as the third argument and --array=0-(N-1):
#
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm-array.sh studies/my-study.toml /shared/geartol-cache 16)
#   sbatch --dependency=afterok:$jid --wrap "geartol run studies/my-study.toml --cache-dir /shared/geartol-cache"
#
# Each array task runs `geartol eval STUDY --shards N --cache-dir CACHE`: its shard index is
# SLURM_ARRAY_TASK_ID (evaluation i goes to task i mod N), its shard count is N. The count is
# passed explicitly, never taken from the array, so resubmitting single tasks works:
#
#   sbatch --array=2 scripts/slurm-array.sh studies/my-study.toml /shared/geartol-cache 16
#   sbatch --array=3,7 scripts/slurm-array.sh studies/my-study.toml /shared/geartol-cache 16
#
# evaluates only shards 2 (then 3 and 7) of 16. `geartol plan STUDY --shards 16` shows the split
# beforehand, and with `--cache-dir CACHE` afterwards what is still missing. A task that is killed
# or times out loses only its unfinished simulations: resubmit it (finished ones are cache hits)
# or let the final `geartol run` compute the rest.
#
# Arguments: STUDY CACHE N   (CACHE "" or "-": $GEARTOL_CACHE_DIR, else ./.geartol-cache)
# Environment: GEARTOL = the geartol binary (default: geartol on PATH).
#
#SBATCH --job-name=geartol-eval
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=04:00:00
#SBATCH --output=geartol-eval-%A_%a.log
set -euo pipefail

usage="usage: sbatch --array=0-(N-1) $0 STUDY CACHE N   (N = the shard count, the same for every task)"
if [ $# -ne 3 ]; then
  echo "slurm-array.sh: expected 3 arguments, got $#. $usage" >&2
  exit 2
fi
STUDY=$1
CACHE=$2
SHARDS=$3
if [ -z "$CACHE" ] || [ "$CACHE" = "-" ]; then
  CACHE=${GEARTOL_CACHE_DIR:-$PWD/.geartol-cache}
fi
case "$SHARDS" in
  '' | *[!0-9]*)
    echo "slurm-array.sh: the shard count N = '$SHARDS' is not a whole number. $usage" >&2
    exit 2
    ;;
esac
GEARTOL=${GEARTOL:-geartol}

if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "slurm-array.sh: not inside a Slurm job array (submit with sbatch --array=0-$((10#$SHARDS - 1)))" >&2
  exit 2
fi
# One rayon thread per allocated CPU.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

echo "shard ${SLURM_ARRAY_TASK_ID} of $SHARDS on $(hostname): $STUDY -> $CACHE" >&2
exec "$GEARTOL" eval "$STUDY" --shards "$SHARDS" --cache-dir "$CACHE" --json
