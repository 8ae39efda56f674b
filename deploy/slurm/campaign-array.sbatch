#!/usr/bin/env bash
# One part of a campaign per task of a Slurm job array: `disasm trials ...` or
# `disasm figure6 ...` with --shard I/N (I from the task, N the array's size), its trials at a
# time from the CPUs Slurm gives the task, its output in OUT/part-I. A task that is requeued
# (preempted, its node lost, `scontrol requeue`) goes on with --resume: the trials its first
# run finished are kept, only the rest run. Join the parts with merge.sbatch.
#
#   job=$(sbatch --parsable --array=1-8 deploy/slurm/campaign-array.sbatch OUT figure6 --trials 400)
#   sbatch --dependency=afterok:$job deploy/slurm/merge.sbatch OUT
#
# The array must be contiguous (1-8, 0-15, 1-40%4, ...). `disasm` is found on PATH (sbatch
# passes the submitting shell's environment) or at $DISASM.
#SBATCH --job-name=disasm-campaign
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --cpus-per-task=2
#SBATCH --output=disasm-campaign-%A_%a.out
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: sbatch --array=1-N $0 OUT trials|figure6 [OPTIONS...]" >&2
    exit 2
fi
: "${SLURM_ARRAY_TASK_ID:?not a task of a job array: submit with sbatch --array=1-N}"
out=$1
shift
count=$SLURM_ARRAY_TASK_COUNT
index=$((SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1))
echo "disasm-campaign: part $index/$count on $(hostname), restart ${SLURM_RESTART_COUNT:-0}, $(date -u +%FT%TZ)"
exec "${DISASM:-disasm}" "$@" --shard "$index/$count" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$out/part-$index" --resume
