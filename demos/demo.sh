#!/bin/sh
# The short end-to-end run of what hx can do so far, on embedded defaults. Usage: demo.sh PATH/TO/hx
set -eu
HX=${1:-target/release/hx}
OUT=${DEMO_OUT:-target/demo}
mkdir -p "$OUT"
echo "== hx $($HX --version)"
