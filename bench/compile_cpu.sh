#!/bin/bash
# A compiler launcher that appends "<object> <user s> <system s> <wall s>" for each compile to
# $FLEXARM_COMPILE_LOG (default ./compile-cpu.log): the CPU time of each unit, which the machine's
# load changes far less than the wall times of .ninja_log. docs/performance.md, "Build time":
#   CMAKE_CXX_COMPILER_LAUNCHER=$PWD/bench/compile_cpu.sh FLEXARM_COMPILE_LOG=$PWD/cpu.log make test
#   awk '{c += $2 + $3} END {print NR, c}' cpu.log
set -u
obj=""
prev=""
for arg in "$@"; do
  [ "$prev" = "-o" ] && obj="$arg"
  prev="$arg"
done
times=$(mktemp)
/usr/bin/time -f "%U %S %e" -o "$times" "$@"
status=$?
echo "$obj $(tail -1 "$times")" >> "${FLEXARM_COMPILE_LOG:-compile-cpu.log}"
rm -f "$times"
exit $status
