#!/usr/bin/env bash
# slurm-array.sh — evaluate a geartol study as a Slurm job array, then assemble the report.
#
# Submit (from the folder the study's relative paths refer to; the cache must be on a filesystem
# every node sees):
#
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm-array.sh studies/my-study.toml /shared/geartol-cache)
#   sbatch --dependency=afterok:$jid --wrap "geartol run studies/my-study.toml --cache-dir /shared/geartol-cache"
#
# Each array task runs `geartol eval STUDY --cache-dir CACHE`; geartol takes its shard from
# SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT (evaluation i goes to task i mod N), so the array
# size is the shard count. `geartol plan STUDY --shards 16` shows the split beforehand, and with
# `--cache-dir CACHE` afterwards what is still missing. A task that is killed or times out loses
# only its unfinished simulations: resubmit the array (finished ones are cache hits) or let the
# final `geartol run` compute the rest.
#
# Arguments: STUDY [CACHE]   (CACHE default: $GEARTOL_CACHE_DIR, else ./.geartol-cache)
# Environment: GEARTOL = the geartol binary (default: geartol on PATH).
#
#SBATCH --job-name=geartol-eval
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=04:00:00
#SBATCH --output=geartol-eval-%A_%a.log
set -euo pipefail

STUDY=${1:?usage: sbatch --array=0-(N-1) $0 STUDY [CACHE]}
CACHE=${2:-${GEARTOL_CACHE_DIR:-$PWD/.geartol-cache}}
GEARTOL=${GEARTOL:-geartol}

if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "slurm-array.sh: not inside a Slurm job array (submit with sbatch --array=0-(N-1))" >&2
  exit 2
fi
# One rayon thread per allocated CPU.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

echo "task ${SLURM_ARRAY_TASK_ID} of ${SLURM_ARRAY_TASK_COUNT:-?} on $(hostname): $STUDY -> $CACHE" >&2
exec "$GEARTOL" eval "$STUDY" --cache-dir "$CACHE" --json
