#!/usr/bin/env bash
# sae-eval over a Slurm cluster: one array task per shard, then a merge job that waits for them.
#
#   tools/sae-eval/scale-out/slurm.sh SHARDS OUT [SAE-EVAL ARGUMENTS...]
#
# submits `sbatch --array=0-(SHARDS-1)`, whose task I runs
#   sae-eval ARGUMENTS --shard I/SHARDS --out OUT/shard-I
# (I = SLURM_ARRAY_TASK_ID, SHARDS checked against SLURM_ARRAY_TASK_COUNT), and a job that
# depends on the whole array (afterany: shards whose episodes had errors exit 1 and are merged
# all the same, their errors listed) and runs
#   sae-eval --merge --out OUT/merged OUT/shard-0 ... OUT/shard-(SHARDS-1)
# which refuses a shard that is missing or was made by another build or with other settings.
# Slurm's own logs go to OUT/slurm/. Cluster options through sbatch's environment (SBATCH_PARTITION,
# SBATCH_TIMELIMIT, SBATCH_ACCOUNT, ...); SAE_EVAL names the sae-eval program (default: this
# tree's build/release/bin/sae-eval). Each task runs -j SLURM_CPUS_PER_TASK episodes at once
# unless the arguments give -j. Submitting again with the same OUT resumes every shard.
#SBATCH --job-name=sae-eval
#SBATCH --cpus-per-task=2
set -euo pipefail

usage() { # usage STATUS: the header above, on stdout for --help, on stderr for a mistake
  if [ "$1" -eq 0 ]; then exec 3>&1; else exec 3>&2; fi
  sed -n '2,/^#SBATCH/p' "$0" | grep -v '^#SBATCH' | sed 's/^# \{0,1\}//' >&3
  exit "$1"
}
refuse() {
  echo "slurm.sh: $*" >&2
  exit 2
}
is_count() { [[ "$1" =~ ^[1-9][0-9]{0,4}$ ]]; }

case "${1:-}" in
  shard)
    # An array task: shard SLURM_ARRAY_TASK_ID of SHARDS.
    [ $# -ge 4 ] || refuse "shard needs SHARDS OUT SAE-EVAL"
    shards=$2 out=$3 eval=$4
    shift 4
    index=${SLURM_ARRAY_TASK_ID:-}
    [[ "$index" =~ ^[0-9]+$ ]] || refuse "shard: not in a Slurm array task (SLURM_ARRAY_TASK_ID is '$index')"
    count=${SLURM_ARRAY_TASK_COUNT:-$shards}
    [ "$count" = "$shards" ] ||
      refuse "shard: the array has $count tasks, the run was submitted for $shards shards (submit with --array=0-$((shards - 1)))"
    [ "$index" -lt "$shards" ] || refuse "shard: task $index is not below $shards shards"
    exec "$eval" -j "${SLURM_CPUS_PER_TASK:-2}" "$@" --shard "$index/$shards" --out "$out/shard-$index"
    ;;
  merge)
    [ $# -eq 4 ] || refuse "merge needs SHARDS OUT SAE-EVAL"
    shards=$2 out=$3 eval=$4
    dirs=()
    for ((i = 0; i < shards; ++i)); do dirs+=("$out/shard-$i"); done
    exec "$eval" --merge --out "$out/merged" "${dirs[@]}"
    ;;
  -h | --help) usage 0 ;;
  "") usage 2 ;;
esac

# Submission, on the login node.
[ $# -ge 2 ] || usage 2
shards=$1 out=$2
shift 2
is_count "$shards" || refuse "SHARDS must be a shard count in [1, 99999], not '$shards'"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
eval=${SAE_EVAL:-$here/../../../build/release/bin/sae-eval}
if ! [ -f "$eval" ] || ! [ -x "$eval" ]; then
  refuse "$eval: not an executable sae-eval (set SAE_EVAL)"
fi
eval=$(readlink -f "$eval")
# Every job gets absolute paths: a task may start in another folder than this one.
mkdir -p "$out/slurm" || refuse "$out: cannot create the output folder"
out=$(cd "$out" && pwd)
script=$(readlink -f "${BASH_SOURCE[0]}")
array=$(sbatch --parsable --array="0-$((shards - 1))" --output="$out/slurm/shard-%a.out" \
  "$script" shard "$shards" "$out" "$eval" "$@")
array=${array%%;*} # --parsable prints "id" or "id;cluster"
[[ "$array" =~ ^[0-9]+$ ]] || refuse "sbatch gave no job id for the shards ('$array')"
merge=$(sbatch --parsable --dependency="afterany:$array" --cpus-per-task=1 \
  --job-name=sae-eval-merge --output="$out/slurm/merge.out" "$script" merge "$shards" "$out" "$eval")
merge=${merge%%;*}
echo "submitted: shards job $array (tasks 0-$((shards - 1)), results in $out/shard-*), merge job $merge after them (report in $out/merged)"
