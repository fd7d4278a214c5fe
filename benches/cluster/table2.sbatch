#!/usr/bin/env bash
# One slice of `magnets table2` per task of a Slurm job array; the slices share the runs
# directory (a filesystem every node sees), and `submit-table2.sh` merges them afterwards.
#   sbatch --array=0-3 benches/cluster/table2.sbatch --envs cartpole,acrobot --seeds 0,1
# Environment: MAGNETS (the binary; default target/release/magnets under the submit directory),
# TABLE_OUT (default runs/table2-slurm): units in $TABLE_OUT/runs, slice k's file in $TABLE_OUT/slice-k.
#SBATCH --job-name=magnets-table2
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
: "${MAGNETS:=target/release/magnets}"
: "${TABLE_OUT:=runs/table2-slurm}"
k=$SLURM_ARRAY_TASK_ID
n=$SLURM_ARRAY_TASK_COUNT
exec "$MAGNETS" table2 "$@" --runs "$TABLE_OUT/runs" --out "$TABLE_OUT/slice-$k" --shard "$k/$n" </dev/null
