#!/usr/bin/env bash
# A Slurm job array that compiles one nurbs job per array task, each into its
# own folder; `nurbs report out/*` rebuilds the batch table afterwards.
#
#   sbatch --array=0-$(( $(ls jobs/*.yaml | wc -l) - 1 )) examples/slurm_array.sh jobs out
#
# Every task is independent (no shared state but the output folder), so the
# same script runs under GNU parallel across hosts as well:
#
#   ls jobs/*.yaml | parallel --sshloginfile hosts.txt \
#       'SLURM_ARRAY_TASK_ID={#} nurbs run {} -o out/{/.} --quiet'
#SBATCH --job-name=nurbs
#SBATCH --cpus-per-task=1
set -euo pipefail
jobs_dir=${1:?usage: slurm_array.sh JOBS_DIR OUT_DIR}
out_dir=${2:?usage: slurm_array.sh JOBS_DIR OUT_DIR}
mapfile -t files < <(ls "$jobs_dir"/*.yaml | sort)
file=${files[$SLURM_ARRAY_TASK_ID]}
name=$(basename "$file" .yaml)
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
exec "${NURBS:-nurbs}" run "$file" -o "$out_dir/$name" --quiet
