#!/usr/bin/env bash
# Run the LF_DEM comparison's runs from a queue, one at a time, each only if it
# can finish before a deadline (a run of lfdem_compare.py cannot be resumed).
#
#   QUEUE=queue.txt DEADLINE=$(date -d 07:50 +%s) LF=.../LF_DEM LF_KEEP=.../LF_DEM \
#       bash benchmarks/lfdem_queue.sh
#
# Each queue line is "CODE N STRESS SEED" (CODE: susp, lfdem, lfdem_keep); the
# lane takes the first line whose estimate (MINUTES_<code>_<stress>, else
# MINUTES_<code>, in minutes) ends before DEADLINE (epoch seconds), runs it,
# and repeats; it stops when no line fits.  Two lanes may share one queue
# (flock).  Estimates: this 2-core AMD EPYC at N = 1000, 2026-12-24: susp 18
# min, LF_DEM 35-39 min at stress 10.  Results go to --out as usual.
set -u
: "${QUEUE:?}" "${DEADLINE:?}" "${LF:?}" "${LF_KEEP:?}"
OUT=${OUT:-benchmarks/results/lfdem_compare}
export OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 OMP_THREAD_LIMIT=1

minutes() {  # CODE STRESS
  local v="MINUTES_${1}_${2//./_}" c="MINUTES_${1}"
  echo "${!v:-${!c:-$([ "$1" = susp ] && echo 30 || echo 60)}}"
}

pop() {  # print and remove the first line that fits, under the queue's lock
  exec 9>"$QUEUE.lock"
  flock 9
  local now picked="" rest="" c n s seed
  now=$(date +%s)
  while read -r c n s seed; do
    [ -z "$c" ] && continue
    if [ -z "$picked" ] && [ $((now + $(minutes "$c" "$s") * 60)) -le "$DEADLINE" ]; then
      picked="$c $n $s $seed"
    else
      rest+="$c $n $s $seed"$'\n'
    fi
  done < "$QUEUE"
  printf "%s" "$rest" > "$QUEUE.tmp" && mv "$QUEUE.tmp" "$QUEUE"
  flock -u 9
  echo "$picked"
}

while true; do
  line=$(pop)
  [ -z "$line" ] && { echo "$(date -u +%T) nothing fits before the deadline"; exit 0; }
  set -- $line
  echo "$(date -u +%T) start $line"
  python benchmarks/lfdem_compare.py --n "$2" --stress "$3" --seeds "$4" --codes "$1" \
      --lfdem "$LF" --lfdem-keep "$LF_KEEP" --out "$OUT"
  rc=$?
  echo "$(date -u +%T) done $line (exit $rc)"
done
