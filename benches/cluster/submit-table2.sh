#!/usr/bin/env bash
# Submit table2 as a job array of N slices, then a merge job that runs once every slice is done.
#   bash benches/cluster/submit-table2.sh N [table2 args...]
#   e.g. bash benches/cluster/submit-table2.sh 4 --envs cartpole,mountaincar-continuous --seeds 0,1
# The merged table lands in $TABLE_OUT (default runs/table2-slurm): table2.json, table2.md, figure8.png.
set -euo pipefail
n=${1:?usage: submit-table2.sh N [table2 args...]}
shift
: "${MAGNETS:=target/release/magnets}"
: "${TABLE_OUT:=runs/table2-slurm}"
export MAGNETS TABLE_OUT
here=$(dirname "$0")
array=$(sbatch --parsable --array=0-$((n - 1)) "$here/table2.sbatch" "$@")
merge=$(sbatch --parsable --dependency=afterok:"$array" --job-name=magnets-table2-merge \
    --output="slurm-%x-%j.out" --wrap="$MAGNETS table2 merge $TABLE_OUT/slice-* --out $TABLE_OUT")
echo "array job $array ($n slices), merge job $merge; watch with: squeue; the table: $TABLE_OUT/table2.md"
