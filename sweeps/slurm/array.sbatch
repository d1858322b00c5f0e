#!/bin/bash
# One shard of an ilgm sweep as one task of a Slurm job array (submitted by Makefile.jobs submit).
# Environment (set by Makefile.jobs): ILGM_BIN, ILGM_SWEEP, ILGM_OUT, ILGM_SHARDS, ILGM_EXTRA.
# Shard K = SLURM_ARRAY_TASK_ID (1-based); threads = SLURM_CPUS_PER_TASK.
#
# Preemption and requeue: Slurm sends SIGTERM first; ilgm then starts no new run, discards the
# runs in progress (their temporary files are never taken for complete) and exits. A requeued or
# resubmitted task skips every run that is already complete and reruns the rest from scratch.
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
: "${ILGM_BIN:?}" "${ILGM_SWEEP:?}" "${ILGM_OUT:?}" "${ILGM_SHARDS:?}"
echo "[slurm] job ${SLURM_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID:?} of ${ILGM_SHARDS} on $(hostname) at $(date -u +%FT%TZ)"
# shellcheck disable=SC2086  # ILGM_EXTRA holds several arguments
exec "$ILGM_BIN" run "$ILGM_SWEEP" --output "$ILGM_OUT" \
  --shard "$SLURM_ARRAY_TASK_ID" --of "$ILGM_SHARDS" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --no-index ${ILGM_EXTRA:-}
