#!/usr/bin/env bash
# One-step set-up for a fresh machine. Idempotent: a second run checks and exits quickly.
#   - project-local Python venv (.venv) with pinned mujoco (carries libmujoco.so.3.17.0 + headers),
#     and dm-control + pytest for the dm_control compatibility test (tests/python/)
#   - .mujoco/lib with the links mujoco-rs and the run path need
#   - Debian packages the build needs, installed only when missing
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

MUJOCO_VERSION="3.17.0"
# dm-control 1.0.50 is the release that pairs with mujoco 3.17.0 (it requires mujoco>=3.17.0;
# installing both in one pip call keeps the pin).
PY_REQS=("mujoco==${MUJOCO_VERSION}" "dm-control==1.0.50" "pytest==9.2.0")
VENV="$ROOT/.venv"
LINKDIR="$ROOT/.mujoco/lib"
STAMP="$ROOT/.venv/.flowbot-setup-ok"

say() { printf 'setup: %s\n' "$*"; }
die() { printf 'setup: error: %s\n' "$*" >&2; exit 1; }

# --- Debian packages (only when a tool is missing) -----------------------------------
need_pkgs=()
command -v python3 >/dev/null 2>&1 || need_pkgs+=(python3)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need_pkgs+=(python3-venv)
command -v cc >/dev/null 2>&1 || need_pkgs+=(gcc)
command -v cargo >/dev/null 2>&1 || die "cargo is not on PATH; install the Rust toolchain first"
if ((${#need_pkgs[@]})); then
  command -v apt-get >/dev/null 2>&1 || die "missing ${need_pkgs[*]} and no apt-get to install them"
  say "installing Debian packages: ${need_pkgs[*]}"
  if ! apt-get update -qq >/dev/null 2>&1; then
    die "the Debian package registry cannot be reached (apt-get update failed)"
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_pkgs[@]}" >/dev/null \
    || die "apt-get install ${need_pkgs[*]} failed"
fi

# --- Python venv with pinned MuJoCo ---------------------------------------------------
want="$(printf '%s\n' "${PY_REQS[@]}")"
# What is installed, checked before pip is called: every "name==version" must be present at that
# version (package metadata only, nothing imported, well under a second).
reqs_installed() {
  [[ -x "$VENV/bin/python" ]] || return 1
  "$VENV/bin/python" - "${PY_REQS[@]}" >/dev/null 2>&1 <<'PY'
import sys
from importlib.metadata import version, PackageNotFoundError
for req in sys.argv[1:]:
    name, _, want = req.partition("==")
    try:
        have = version(name)
    except PackageNotFoundError:
        sys.exit(1)
    if want and have != want:
        sys.exit(1)
PY
}
if [[ -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]] && reqs_installed; then
  say "venv up to date (${PY_REQS[*]})"
else
  if [[ ! -x "$VENV/bin/python" ]]; then
    say "creating venv at .venv"
    python3 -m venv "$VENV" || die "python3 -m venv failed"
  fi
  say "installing ${PY_REQS[*]} into .venv"
  if ! "$VENV/bin/pip" install -q --disable-pip-version-check "${PY_REQS[@]}" 2>"$VENV/pip-error.log"; then
    if grep -qiE 'connection|resolve|network|timed out|unreachable|No matching distribution' "$VENV/pip-error.log"; then
      die "the Python package registry cannot be reached (pip install ${PY_REQS[*]} failed; see .venv/pip-error.log)"
    fi
    die "pip install ${PY_REQS[*]} failed; see .venv/pip-error.log"
  fi
  printf '%s' "$want" >"$STAMP"
fi

# --- links for mujoco-rs (build: libmujoco.so; run: libmujoco.so.3.17.0) --------------
SITE="$("$VENV/bin/python" -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))')" \
  || die "the venv's mujoco package does not import"
LIB="$SITE/libmujoco.so.${MUJOCO_VERSION}"
[[ -f "$LIB" ]] || die "expected $LIB inside the mujoco wheel"
mkdir -p "$LINKDIR"
for name in libmujoco.so "libmujoco.so.${MUJOCO_VERSION}"; do
  if [[ "$(readlink "$LINKDIR/$name" 2>/dev/null)" != "$LIB" ]]; then
    ln -sfn "$LIB" "$LINKDIR/$name"
    say "linked .mujoco/lib/$name"
  fi
done
if [[ ! -e "$ROOT/.mujoco/include" ]]; then
  ln -sfn "$SITE/include" "$ROOT/.mujoco/include"
fi
say "ready: MuJoCo ${MUJOCO_VERSION} at .mujoco/lib (cargo picks it up through .cargo/config.toml)"
