#!/usr/bin/env bash
# Same results on every CPU: the paper study, the pinned notebooks and the design search under three
# OpenBLAS kernels.
#
#   benchmarks/cross_kernel.sh [--search-only] [--search-config quick|paper] [OUT]
#                                              (default OUT: /tmp/handgrasp-cross-kernel)
#
# For each kernel -- the one OpenBLAS picks for this CPU ("native": run with OPENBLAS_CORETYPE and
# OPENBLAS_L2_SIZE removed from the environment, since a machine may preset them), then
# OPENBLAS_CORETYPE=Prescott and =Haswell, set for that command only -- it
#
# 1. runs the whole paper study from scratch into OUT/<kernel>/paper/, then the nbval check of every
#    notebook (their pinned key numbers must come back identically) with that kernel on that kernel's
#    results (the notebooks add the earlier template reading, the contact variants and the paper-scale
#    design search), and compares everything in OUT/<kernel>/ with the native run
#    (benchmarks/compare_results.py: the same files, identical discrete cells -- designs, rankings,
#    accepted steps, admissibility, flags -- and numbers equal to 1e-9 relative); skipped with
#    --search-only;
# 2. runs the design search (`handgrasp search`, scenario --search-config, default quick; one worker,
#    results do not depend on it) from scratch into OUT/search-<config>/<kernel>/ and compares its
#    search.json and its best designs (designs/*.yaml) byte for byte with the native kernel's (not the
#    provenance sidecars, which name the commit).
#
# The study part takes about 3 x 13 minutes with 2 workers (study 4, notebooks 9); the quick search
# about 3 x 1 minute, the paper-scale one 3 x 5. Prints one verdict line per kernel and part; exit 1
# on any disagreement.
set -u
cd "$(dirname "$0")/.."
search_only=0
search_config=quick
while [ $# -gt 0 ]; do
    case "$1" in
        --search-only) search_only=1; shift ;;
        --search-config)
            if [ $# -lt 2 ] || { [ "$2" != quick ] && [ "$2" != paper ]; }; then
                echo "error: --search-config ${2:-(missing)} is not allowed: expected quick or paper" >&2; exit 2
            fi
            search_config=$2; shift 2 ;;
        -*) echo "error: option $1 is not allowed: expected --search-only, --search-config quick|paper or OUT" >&2
            exit 2 ;;
        *) break ;;
    esac
done
OUT=${1:-/tmp/handgrasp-cross-kernel}
PY=.venv/bin/python
mkdir -p "$OUT"
status=0

# the environment of one kernel's commands
kernel_env() {
    if [ "$1" = native ]; then
        echo "-u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE"
    else
        echo "OPENBLAS_CORETYPE=$1"
    fi
}

for kernel in native Prescott Haswell; do
    # shellcheck disable=SC2046  # kernel_env's words are env's arguments
    set -- $(kernel_env "$kernel")
    if [ "$search_only" = 0 ]; then
        echo "== $kernel: paper study into $OUT/$kernel/paper"
        rm -rf "${OUT:?}/$kernel/paper"
        if ! env "$@" .venv/bin/handgrasp study --config paper --out "$OUT/$kernel/paper" --workers 2 \
                --no-progress > "$OUT/$kernel.study.log" 2>&1; then
            echo "$kernel: study FAILED (see $OUT/$kernel.study.log)"; status=1
        else
            echo "== $kernel: nbval of the notebooks on that study"
            if env "$@" HANDGRASP_RESULTS="$OUT/$kernel" .venv/bin/pytest notebooks -q \
                    > "$OUT/$kernel.nbval.log" 2>&1; then
                echo "$kernel: nbval $(tail -n 1 "$OUT/$kernel.nbval.log")"
            else
                echo "$kernel: nbval FAILED: $(tail -n 1 "$OUT/$kernel.nbval.log")"; status=1
            fi
            # everything this kernel computed (the study, and what the notebooks added: the earlier
            # template reading, the contact variants, the design search) against the native kernel's
            if [ "$kernel" != native ]; then
                if $PY benchmarks/compare_results.py "$OUT/native" "$OUT/$kernel" \
                        > "$OUT/$kernel.compare.log" 2>&1; then
                    echo "$kernel: results $(tail -n 1 "$OUT/$kernel.compare.log")"
                else
                    echo "$kernel: results $(tail -n 1 "$OUT/$kernel.compare.log")"; status=1
                fi
            fi
        fi
    fi
    search="$OUT/search-$search_config/$kernel"
    echo "== $kernel: $search_config design search into $search"
    rm -rf "${search:?}"
    if ! env "$@" .venv/bin/handgrasp search --config "$search_config" --out "$search" --workers 1 \
            --no-progress > "$OUT/$kernel.search-$search_config.log" 2>&1; then
        echo "$kernel: search FAILED (see $OUT/$kernel.search-$search_config.log)"; status=1; continue
    fi
    digest=$(sha256sum "$search/search.json" | cut -c1-16)
    best=$($PY -c "import json, sys; r = json.load(open(sys.argv[1])); print(r['optimisers']['local']['best_gq'], \
r['optimisers']['greedy']['best_gq'])" "$search/search.json")
    echo "$kernel: search.json sha256 $digest… (local best, greedy best GQ: $best N)"
    if [ "$kernel" != native ]; then
        ref="$OUT/search-$search_config/native"
        if [ ! -f "$ref/search.json" ]; then
            echo "$kernel: search not compared (the native search failed)"; status=1
        else
            # search.json and the design files; not their provenance sidecars (*.meta.json), which name
            # the commit and the time
            differ=""
            for f in search.json $(cd "$ref" && ls designs/*.yaml) $(cd "$search" && ls designs/*.yaml); do
                cmp -s "$ref/$f" "$search/$f" || differ="$differ $f"
            done
            if [ -z "$differ" ]; then
                echo "$kernel: search.json and designs/*.yaml byte-identical to native"
            else
                echo "$kernel: search DIFFERS from native in:$differ"; status=1
            fi
        fi
    fi
done
exit $status
