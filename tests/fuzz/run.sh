#!/bin/bash
# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
# Run the libFuzzer targets of a fuzz build, niced, --jobs at a time (default 1).
#   run.sh --build DIR [--seconds N] [--jobs N] [--smoke] [TARGET...]
# For each target (default: every fuzz_* in DIR/bin):
#   1. replay tests/fuzz/regressions/<target>/* (every past crash must now pass);
#   2. fuzz for N seconds over DIR/fuzz/corpus/<target> (kept between runs) plus the seeds that
#      make_seeds.py generates into DIR/fuzz/seeds (from the fixtures, at run time).
# Crashes land in DIR/fuzz/artifacts/<target>/; the last lines of each log and a summary with
# libFuzzer's final stats go to DIR/fuzz/summary.txt. Exit 1 if any replay or run failed.
# --smoke: the short run `make fuzz-smoke` does (same steps, usually --seconds 20).
set -u
here=$(cd "$(dirname "$0")" && pwd)
build= seconds=60 smoke=0 jobs=1 targets=()
while [ $# -gt 0 ]; do
    case "$1" in
        --build) build=$2; shift 2 ;;
        --seconds) seconds=$2; shift 2 ;;
        --smoke) smoke=1; shift ;;
        --jobs) jobs=$2; shift 2 ;;
        -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
        *) targets+=("$1"); shift ;;
    esac
done
[ -n "$build" ] || { echo "run.sh: --build DIR is required" >&2; exit 2; }
build=$(cd "$build" && pwd) || exit 2
PYTHON=${PYTHON:-/usr/bin/python3}
export IDMATTE_FIXTURES=${IDMATTE_FIXTURES:-$(cd "$here/../data" && pwd)}
work=$build/fuzz
mkdir -p "$work"/{corpus,artifacts,logs,tmp}
if [ ${#targets[@]} -eq 0 ]; then
    for b in "$build"/bin/fuzz_*; do [ -x "$b" ] && targets+=("$(basename "$b")"); done
fi
[ ${#targets[@]} -gt 0 ] || { echo "run.sh: no fuzz targets in $build/bin" >&2; exit 2; }

# Seeds: regenerate when the generator changed.
stamp=$work/seeds/.stamp
if [ ! -f "$stamp" ] || [ "$here/make_seeds.py" -nt "$stamp" ] || [ "$here/../reliability/exrgen.py" -nt "$stamp" ] || [ "$here/../support/idmatte_reference.py" -nt "$stamp" ]; then
    rm -rf "$work/seeds"
    cli=${IDMATTE_CLI:-$here/../../build/bin/idmatte}
    "$PYTHON" "$here/make_seeds.py" "$work/seeds" --cli "$cli" >"$work/logs/seeds.log" 2>&1 \
        || { echo "run.sh: seed generation failed, see $work/logs/seeds.log" >&2; cat "$work/logs/seeds.log" >&2; exit 2; }
    touch "$stamp"
fi

# Leaks are bugs too; OIIO's process-wide caches are freed at exit, so leak checks are sound.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:quarantine_size_mb=64:malloc_context_size=20}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export TMPDIR=$work/tmp

# One target: replay, then fuzz. Prints its summary row; exit 1 if either failed.
fuzz_one() {
    local t=$1 status=0
    local bin=$build/bin/$t
    [ -x "$bin" ] || { echo "run.sh: no $bin" >&2; return 1; }
    local corpus=$work/corpus/$t art=$work/artifacts/$t log=$work/logs/$t.log
    mkdir -p "$corpus" "$art"
    local result=ok
    # 1. Regressions.
    local reg=$here/regressions/$t
    if [ -d "$reg" ] && [ -n "$(ls -A "$reg" 2>/dev/null)" ]; then
        if ! nice -n 10 "$bin" -timeout=30 -rss_limit_mb=2048 "$reg"/* >"$work/logs/$t.replay.log" 2>&1; then
            echo "FAIL $t: a regression input crashes again; see $work/logs/$t.replay.log" >&2
            grep -E 'FUZZ CHECK|ERROR:|Running:' "$work/logs/$t.replay.log" | tail -5 >&2
            result=regression-failed
            status=1
        fi
    fi
    # 2. Fuzzing.
    # Whole EXR files need room; the other targets' inputs are short texts.
    local maxlen=()
    [ "$t" = fuzz_header ] || maxlen=(-max_len=4096)
    local dict=()
    [ -f "$here/$t.dict" ] && dict=(-dict="$here/$t.dict")
    local before after rc execs rate
    before=$(ls "$art" | wc -l)
    nice -n 10 "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 -artifact_prefix="$art/" "${maxlen[@]}" "${dict[@]}" \
        "$corpus" "$work/seeds/$t" >"$log" 2>&1
    rc=$?
    after=$(ls "$art" | wc -l)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    if [ $rc -ne 0 ] || [ "$after" -gt "$before" ]; then
        [ "$result" = ok ] && result=crash
        status=1
        echo "FAIL $t (exit $rc): new artefacts in $art:" >&2
        ls -t "$art" | head -3 >&2
        grep -E 'FUZZ CHECK|ERROR:|SUMMARY' "$log" | head -5 >&2
    fi
    printf '%-18s %8s %12s %8s %8s %s\n' "$t" "$seconds" "${execs:-?}" "${rate:-?}" \
        "$((after - before))" "$result"
    return $status
}

# Up to $jobs targets at once, each single-threaded for its $seconds; rows in the order given.
status=0
summary=$work/summary.txt
printf '%-18s %8s %12s %8s %8s %s\n' target seconds executions exec/s crashes result >"$summary.new"
pids=()
for t in "${targets[@]}"; do
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
    fuzz_one "$t" >"$work/logs/$t.row" &
    pids+=($!)
done
for i in "${!targets[@]}"; do
    wait "${pids[$i]}" || status=1
    tee -a "$summary.new" <"$work/logs/${targets[$i]}.row"
done
mv "$summary.new" "$summary"
[ $status -eq 0 ] && echo "fuzz: all targets clean ($summary)" || echo "fuzz: FAILURES ($summary)" >&2
exit $status
