#!/bin/bash
# SLURM job array: one array task per case of a volmesh batch manifest, then one job for the summary.
#
#   n=$(( $(grep -cv '^\s*\(#\|$\)' cases.csv) - 1 ))          # cases, without the header
#   job=$(sbatch --parsable --array=1-$n pipelines/slurm/volmesh-array.sbatch cases.csv runs --preset coarse)
#   sbatch --dependency=afterany:$job --wrap "volmesh batch cases.csv --out runs -- --preset coarse"
#
# Each task meshes case number $SLURM_ARRAY_TASK_ID (manifest order) in its own folder, runs/<case_id>/;
# a task that fails or is killed leaves no completion record, and resubmitting the array redoes only
# those (finished cases are skipped). The last job writes runs/summary.csv and summary.json, skipping
# every finished case. Options after the output folder go to every case's volmesh mesh.
#SBATCH --job-name=volmesh
#SBATCH --cpus-per-task=1
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=volmesh-%A_%a.out
set -euo pipefail
manifest=$1
out=$2
shift 2
exec "${VOLMESH:-volmesh}" batch "$manifest" --out "$out" --case-index "$SLURM_ARRAY_TASK_ID" -- "$@"
