#!/bin/bash
# One shard of an ilgm sweep as one task of a Slurm job array (submitted by Makefile.jobs submit).
# Environment (set by Makefile.jobs): ILGM_BIN, ILGM_SWEEP, ILGM_OUT, ILGM_SHARDS, ILGM_EXTRA,
# ILGM_SHARD_OFFSET (default 0). Shard K = ILGM_SHARD_OFFSET + SLURM_ARRAY_TASK_ID (tasks are
# numbered from 1; a sweep with more shards than one array may hold is submitted as several
# arrays, each with its offset); threads = SLURM_CPUS_PER_TASK.
#
# Preemption and requeue: Slurm sends SIGTERM first; ilgm then starts no new run, discards the
# runs in progress (their temporary files are never taken for complete) and exits. A requeued or
# resubmitted task skips every run that is already complete and reruns the rest from scratch.
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
: "${ILGM_BIN:?}" "${ILGM_SWEEP:?}" "${ILGM_OUT:?}" "${ILGM_SHARDS:?}"
offset=${ILGM_SHARD_OFFSET:-0}
[[ $offset =~ ^(0|[1-9][0-9]*)$ ]] || { echo "array.sbatch: ILGM_SHARD_OFFSET=$offset is not a whole number" >&2; exit 2; }
shard=$(( offset + ${SLURM_ARRAY_TASK_ID:?} ))
# Slurm names the log by job and task (Makefile.jobs: --output=OUT/slurm/tasks/%A_%a.out), which
# does not say the shard once there are several arrays: OUT/slurm/shard-K.out links to the log
# of the latest task that ran shard K.
log=${SLURM_ARRAY_JOB_ID:-}_${SLURM_ARRAY_TASK_ID}.out
if [[ -e $ILGM_OUT/slurm/tasks/$log ]]; then
  ln -sfn "tasks/$log" "$ILGM_OUT/slurm/shard-$shard.out"
fi
echo "[slurm] job ${SLURM_JOB_ID:-?} (array ${SLURM_ARRAY_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID})" \
     "runs shard $shard of ${ILGM_SHARDS} on $(hostname) at $(date -u +%FT%TZ)"
# shellcheck disable=SC2086  # ILGM_EXTRA holds several arguments
exec "$ILGM_BIN" run "$ILGM_SWEEP" --output "$ILGM_OUT" \
  --shard "$shard" --of "$ILGM_SHARDS" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --no-index ${ILGM_EXTRA:-}
