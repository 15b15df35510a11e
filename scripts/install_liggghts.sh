#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-2.0-or-later
# Make sure a working `liggghts` (Debian's LIGGGHTS-PUBLIC 3.8) is on PATH:
# nothing to do when one runs; else `apt-get install liggghts` (as root or via
# sudo), then check that it starts. Used by `make liggghts` / `make test`.
set -euo pipefail

TAG=liggghts
# shellcheck source=common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

works() {   # the binary starts and runs a one-line input
  local d out; d="$(mktemp -d)"
  printf 'print "pyhidem-liggghts-ok"\n' > "$d/in.check"
  out="$(cd "$d" && liggghts -in in.check -log none 2>&1)" || { rm -rf "$d"; return 1; }
  rm -rf "$d"
  grep -q "pyhidem-liggghts-ok" <<<"$out" && grep -q "LIGGGHTS" <<<"$out"
}

if command -v liggghts >/dev/null 2>&1 && works; then
  exit 0
fi
command -v apt-get >/dev/null 2>&1 || die "no liggghts and no apt-get: install LIGGGHTS-PUBLIC 3.8 (binary 'liggghts') by hand"
say "installing Debian's liggghts (apt-get install liggghts; about 1 min)"
t0=$(date +%s)
as_root apt-get update -qq || die "apt-get update failed (is the Debian mirror reachable?)"
as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends liggghts \
  || die "apt-get install liggghts failed"
command -v liggghts >/dev/null 2>&1 || die "apt-get installed liggghts but no 'liggghts' is on PATH"
works || die "liggghts is installed but does not run a one-line input"
say "ok: $(command -v liggghts) ($(( $(date +%s) - t0 )) s)"
