#!/bin/bash
# Build the core and every C test (tests/c/test_*.c) with AddressSanitizer + UBSan and run them.
# Usage (from the repository root): tests/fuzz/sanitize_tests.sh [OUTDIR]   (default /tmp/ptdyn-san)
set -u
OUT=${1:-/tmp/ptdyn-san}
CC=${CC:-clang}
SAN="-g -O1 -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
INC="-Iinclude -Icsrc -I/usr/include/suitesparse"
LIBS="-lklu -lamd -lcolamd -lbtf -lsuitesparseconfig -lm"
mkdir -p "$OUT/obj" "$OUT/tests"
for f in csrc/*.c; do
    $CC -std=c89 $SAN $INC -c "$f" -o "$OUT/obj/$(basename "$f" .c).o" || exit 1
done
rm -f "$OUT/libptdyn_san.a"
ar rcs "$OUT/libptdyn_san.a" "$OUT"/obj/*.o
fail=0
for t in tests/c/test_*.c; do
    n=$(basename "$t" .c)
    extra=""
    if [ "$n" = test_modelica ]; then
        extra="-Itests/c/modelica_stub modelica/PtDyn/Resources/C-Sources/ptdyn_modelica.c tests/c/modelica_stub/ModelicaUtilities.c"
    fi
    if ! $CC -std=c99 $SAN $INC $t tests/c/support.c $extra "$OUT/libptdyn_san.a" -lcmocka $LIBS -o "$OUT/tests/$n"; then
        echo "BUILD FAILED: $n"; fail=1; continue
    fi
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 "$OUT/tests/$n" > "$OUT/tests/$n.log" 2>&1
    rc=$?
    printf '%-22s rc=%d  %s\n' "$n" "$rc" "$(grep -cE 'ERROR: (Address|Leak)Sanitizer|runtime error' "$OUT/tests/$n.log") sanitizer report(s)"
    [ $rc -ne 0 ] && fail=1
done
exit $fail
