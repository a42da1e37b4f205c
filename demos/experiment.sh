#!/bin/sh
# The Table I experiment on the simulated hand: 2 tasks x 3 objects x 2 methods x 10 repetitions.
# Exploration runs once per object and seed; the trials of one (object, seed) form one job, and the jobs run
# in parallel on the available cores. Then `hx evaluate`. The tasks are recorded (hx record) and learned first.
#
# Usage: experiment.sh PATH/TO/hx [OUT] [SHARD]
#   SHARD i/n runs only the jobs k with k mod n = i (k = 0..29), e.g. from a Slurm array
#   (SHARD=$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT) or GNU parallel; evaluate afterwards with
#   `hx evaluate OUT/runs/*.mcap -o OUT/results` (run without SHARD, the script does it itself).
#   REPS (default 10) and JOBS (default: nproc) override the repetitions and parallel jobs; FIDELITY
#   (articulated or fingertips; default: hx's, the articulated hand) the simulated hand of the explorations
#   and runs (the demonstrations are recorded with `hx record`'s default); OBJECTS (default "obj1 obj2 obj3")
#   the objects, built-in names or object files (a file's runs are named by its file name without .json);
#   METHOD_ARGS (default empty) more options of the method's `hx manipulate` runs, e.g. "--f-min 1";
#   TIP_CONTACT (point, patch or dome; default: hx's, point) the fingertip contact of the explorations and runs.
set -eu
HX=${1:-target/release/hx}
OUT=${2:-results/experiment}
SHARD=${3:-0/1}
REPS=${REPS:-10}
JOBS=${JOBS:-$(nproc 2>/dev/null || echo 2)}
FID=${FIDELITY:+--fidelity $FIDELITY}${TIP_CONTACT:+ --tip-contact $TIP_CONTACT}
OBJECTS=${OBJECTS:-obj1 obj2 obj3}
METHOD_ARGS=${METHOD_ARGS:-}
i=${SHARD%/*}
n=${SHARD#*/}
mkdir -p "$OUT/runs" "$OUT/contact" "$OUT/logs"
job() { # object seed
  obj=$1; seed=$2
  name=$(basename "$obj" .json)
  log="$OUT/logs/$name-$seed.txt"
  {
    if $HX explore --object "$obj" --seed "$seed" $FID -o "$OUT/contact/$name-$seed.json"; then :; else
      echo "exploration of $obj seed $seed failed: the exploration runs of this job are skipped"; fi
    for task in task1 task2; do
      if [ -f "$OUT/contact/$name-$seed.json" ]; then
        $HX manipulate --dmp "$OUT/$task.dmp.json" --task "$task" --object "$obj" --seed "$seed" $FID \
          $METHOD_ARGS --contact "$OUT/contact/$name-$seed.json" -o "$OUT/runs/$name-$task-exploration-$seed.mcap" || true
      fi
      $HX manipulate --dmp "$OUT/$task.dmp.json" --task "$task" --object "$obj" --seed "$seed" $FID \
        --baseline vsf -o "$OUT/runs/$name-$task-baseline-$seed.mcap" || true
    done
  } > "$log" 2>&1
  echo "done: $obj seed $seed"
}
# Job mode: the script re-entered by xargs for one (object, seed).
if [ "${HX_EXPERIMENT_JOB:-}" = 1 ]; then
  job "$4" "$5"
  exit 0
fi
if [ "$n" = 1 ]; then rm -f "$OUT"/runs/*.mcap; fi
# Each task is demonstrated once (hx record, on obj1, seed 0: the shipped demos/TASK.mcap) and learned.
for task in task1 task2; do
  if [ ! -f "$OUT/$task.dmp.json" ]; then
    $HX record --task "$task" --object obj1 --seed 0 -o "$OUT/$task-demo.mcap" >/dev/null
    $HX learn "$OUT/$task-demo.mcap" -o "$OUT/$task.dmp.json" >/dev/null
  fi
done
k=0
for obj in $OBJECTS; do
  seed=1
  while [ "$seed" -le "$REPS" ]; do
    if [ $((k % n)) -eq "$i" ]; then echo "$obj $seed"; fi
    k=$((k + 1)); seed=$((seed + 1))
  done
done > "$OUT/jobs-$i-of-$n.txt"
HX_EXPERIMENT_JOB=1 xargs -P "$JOBS" -L 1 sh "$0" "$HX" "$OUT" "$SHARD" < "$OUT/jobs-$i-of-$n.txt"
if [ "$n" = 1 ]; then
  $HX evaluate "$OUT"/runs/*.mcap -o "$OUT/results"
fi
