#!/bin/sh
# The short version of the experiment, on the simulated hand with embedded defaults: record a demonstration
# of task 2, learn it, explore object 1 by touch, manipulate it with the method (GFO + contact model) and the baseline (virtual springs),
# 2 repetitions each, and evaluate. Usage: demo.sh PATH/TO/hx [OUT]
set -eu
HX=${1:-target/release/hx}
OUT=${2:-target/demo}
OBJ=obj1
rm -rf "$OUT/runs"
mkdir -p "$OUT/runs"
echo "== hx $($HX --version)"
echo "== record a demonstration of task 2 (simulated kinesthetic teaching on $OBJ)"
$HX record --task task2 --object $OBJ -o "$OUT/task2-demo.mcap"
echo "== learn task 2 from it"
$HX learn "$OUT/task2-demo.mcap" -o "$OUT/task2.dmp.json"
for seed in 1 2; do
  echo "== explore $OBJ (seed $seed)"
  rm -f "$OUT/contact-$OBJ-$seed.json"
  $HX explore --object $OBJ --seed $seed -o "$OUT/contact-$OBJ-$seed.json" --log "$OUT/explore-$OBJ-$seed.mcap" ||
    echo "(exploration stopped safely: no contact model, so no method run for seed $seed)"
  if [ -f "$OUT/contact-$OBJ-$seed.json" ]; then
    echo "== manipulate $OBJ, task 2, seed $seed: exploration (GFO)"
    $HX manipulate --dmp "$OUT/task2.dmp.json" --object $OBJ --contact "$OUT/contact-$OBJ-$seed.json" \
      --seed $seed -o "$OUT/runs/$OBJ-task2-exploration-$seed.mcap" || echo "(run logged as a failure)"
  fi
  echo "== manipulate $OBJ, task 2, seed $seed: baseline (virtual springs)"
  $HX manipulate --dmp "$OUT/task2.dmp.json" --object $OBJ --baseline vsf \
    --seed $seed -o "$OUT/runs/$OBJ-task2-baseline-$seed.mcap" || echo "(run logged as a failure)"
done
echo "== inspect one run log"
$HX inspect "$OUT/runs/$OBJ-task2-baseline-1.mcap"
echo "== evaluate"
$HX evaluate "$OUT"/runs/*.mcap -o "$OUT/results"
