#!/usr/bin/env bash
# Runs every fuzz target for SECONDS (default 20) each, one after the other, under
# `ulimit -v 4000000` (libFuzzer's own limits: 20 s per input, 3500 MB RSS), starting
# from seeds/TARGET and a scratch corpus. Prints executions per target; exits 1 on the
# first crash, hang or OOM (the input is kept in fuzz/artifacts/TARGET/).
# Needs cargo-fuzz (installed here if missing) and RUSTC_BOOTSTRAP for stable Rust.
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-20}"
export RUSTC_BOOTSTRAP=1
if ! command -v cargo-fuzz >/dev/null 2>&1; then
  cargo install cargo-fuzz --version 0.13.2 --locked --quiet
fi
# No sanitizer: the Rust code is memory-safe, and an address-sanitised binary cannot run
# under a 4 GB address-space limit (ASan reserves terabytes of shadow memory).
cargo fuzz build -O -s none 2>&1 | tail -1
bin="target/x86_64-unknown-linux-gnu/release"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
printf '| target | seconds | executions | result |\n|---|---:|---:|---|\n'
status=0
for t in $(cargo fuzz list); do
  mkdir -p "$work/$t" "artifacts/$t"
  log="$work/$t.log"
  if (ulimit -v 4000000; exec "$bin/$t" "$work/$t" "seeds/$t" -max_total_time="$secs" \
      -timeout=20 -rss_limit_mb=3500 -malloc_limit_mb=3500 -print_final_stats=1 \
      -artifact_prefix="artifacts/$t/") >"$log" 2>&1; then
    result=ok
  else
    result="FAILED (see fuzz/artifacts/$t, log below)"
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
  printf '| %s | %s | %s | %s |\n' "$t" "$secs" "$runs" "$result"
  if [ "$result" != ok ]; then tail -40 "$log"; fi
done
exit "$status"
