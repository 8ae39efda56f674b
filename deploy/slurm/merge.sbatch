#!/usr/bin/env bash
# Joins the parts campaign-array.sbatch left in OUT/part-* into OUT/merged: the trials.csv,
# summary.json, report.md and charts one machine would have written. Submit it to run after
# the array: `sbatch --dependency=afterok:$job deploy/slurm/merge.sbatch OUT`. It fails,
# naming each trial, if a part is missing or a trial was run by two parts.
#SBATCH --job-name=disasm-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=disasm-merge-%j.out
set -euo pipefail

if [ $# -ne 1 ]; then
    echo "usage: sbatch --dependency=afterok:JOB $0 OUT" >&2
    exit 2
fi
out=$1
exec "${DISASM:-disasm}" merge "$out/merged" "$out"/part-*
