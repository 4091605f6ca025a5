#!/usr/bin/env bash
# Measures what the README's test command costs on a fresh clone: `cargo test --workspace` in
# an empty target directory (compiling and running), its CPU time, the number of test
# binaries and the size of the target directory it leaves. Writes docs/results.md, section
# `first-test-run` (benches/results.py). The machine's other load inflates wall time, never
# CPU time: both are reported, with the load average.
#
#     bash benches/first_test_run.sh
set -euo pipefail
cd "$(dirname "$0")/.."
target=$(mktemp -d)
trap 'rm -rf "$target"' EXIT
cores=$(nproc)
load_before=$(cut -d' ' -f1 /proc/loadavg)
start=$(date +%s.%N)
# CPU time of cargo and everything it runs (rustc, the linker, the tests), from bash's `times`.
( CARGO_TARGET_DIR=$target cargo test --workspace --locked >"$target/log" 2>&1 || echo $? >"$target/failed"
  times >"$target/times" )
if [[ -e $target/failed ]]; then
    tail -n 40 "$target/log"; echo "first_test_run.sh: cargo test failed, nothing written"; exit 1
fi
end=$(date +%s.%N)
load_after=$(cut -d' ' -f1 /proc/loadavg)
compiled=$(grep -m1 -oE 'Finished .* in [0-9.]+m? ?[0-9.]*s' "$target/log" | sed 's/.* in //')
binaries=$(grep -cE '^ *Running ' "$target/log")
doc_crates=$(grep -cE '^ *Doc-tests ' "$target/log")
disk=$(du -sh "$target" | cut -f1)
# The second line of `times`: children's user and system time, e.g. "6m30.420s 0m23.363s".
read -r cpu_user cpu_sys < <(sed -n 2p "$target/times")
python3 benches/results.py first-test-run "bash benches/first_test_run.sh" <<EOF
| what | figure |
|---|---|
| \`cargo test --workspace\`, empty target directory, $cores cores: wall time, compiling and running | $(python3 -c "print(f'{$end - $start:.0f} s')") |
| of which compiling (cargo's \`Finished\` line) | $compiled |
| CPU time (user, system) of cargo and all it ran | $cpu_user, $cpu_sys |
| test binaries run (unit and integration tests), crates with doc tests | $binaries, $doc_crates |
| target directory afterwards | $disk |
| load average before, after (other builds on the machine) | $load_before, $load_after |
EOF
