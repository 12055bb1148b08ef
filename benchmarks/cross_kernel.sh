#!/usr/bin/env bash
# Same results on every CPU: the paper study and the pinned notebooks under three OpenBLAS kernels.
#
#   benchmarks/cross_kernel.sh [OUT]          (default OUT: /tmp/handgrasp-cross-kernel)
#
# For each kernel (the one OpenBLAS picks for this CPU, then OPENBLAS_CORETYPE=Prescott and
# =Haswell, set for that command only) it runs the whole paper study from scratch into
# OUT/<kernel>/paper/, then the nbval check of every notebook (their pinned key numbers must come
# back identically) with that kernel on that kernel's results (the notebooks add the earlier
# template reading, the contact variants and the design search), and finally compares everything
# in OUT/<kernel>/ with the native run (benchmarks/compare_results.py: the same files, identical
# discrete cells -- designs, rankings, accepted steps, admissibility, flags -- and numbers equal
# to 1e-9 relative).
# Takes about 3 x 13 minutes with 2 workers (study 4, notebooks 9). Prints one verdict line per kernel; exit 1 on any
# disagreement.
set -u
cd "$(dirname "$0")/.."
OUT=${1:-/tmp/handgrasp-cross-kernel}
PY=.venv/bin/python
mkdir -p "$OUT"
status=0
for kernel in native Prescott Haswell; do
    if [ "$kernel" = native ]; then env_kernel=(); else env_kernel=(OPENBLAS_CORETYPE="$kernel"); fi
    echo "== $kernel: paper study into $OUT/$kernel/paper"
    rm -rf "${OUT:?}/$kernel"
    if ! env "${env_kernel[@]}" .venv/bin/handgrasp study --config paper --out "$OUT/$kernel/paper" --workers 2 \
            --no-progress > "$OUT/$kernel.study.log" 2>&1; then
        echo "$kernel: study FAILED (see $OUT/$kernel.study.log)"; status=1; continue
    fi
    echo "== $kernel: nbval of the notebooks on that study"
    if env "${env_kernel[@]}" HANDGRASP_RESULTS="$OUT/$kernel" .venv/bin/pytest notebooks -q \
            > "$OUT/$kernel.nbval.log" 2>&1; then
        echo "$kernel: nbval $(tail -n 1 "$OUT/$kernel.nbval.log")"
    else
        echo "$kernel: nbval FAILED: $(tail -n 1 "$OUT/$kernel.nbval.log")"; status=1
    fi
    # everything this kernel computed (the study, and what the notebooks added: the earlier template
    # reading, the contact variants, the design search) against the native kernel's
    if [ "$kernel" != native ]; then
        if $PY benchmarks/compare_results.py "$OUT/native" "$OUT/$kernel" > "$OUT/$kernel.compare.log" 2>&1; then
            echo "$kernel: results $(tail -n 1 "$OUT/$kernel.compare.log")"
        else
            echo "$kernel: results $(tail -n 1 "$OUT/$kernel.compare.log")"; status=1
        fi
    fi
done
exit $status
