# SPDX-License-Identifier: GPL-2.0-or-later
# Shared by the scripts/ installers: messages tagged with $TAG, and running a
# command as root (directly, or through sudo). Source it after setting TAG.
say() { echo "[$TAG] $*"; }
die() { echo "[$TAG] ERROR: $*" >&2; exit 1; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"
  elif command -v sudo >/dev/null 2>&1; then sudo "$@"
  else die "need root (or sudo) to run: $*"; fi
}
