#!/usr/bin/env bash
# Create .venv/ at the repository root with a Python the ROS 2 Jazzy wheels support
# (3.12 preferred, 3.11 accepted) and install every pinned set (requirements.txt: the runtime,
# test, bench and dev sets of requirements/) plus wpg itself, editable; a no-op when done.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
lock="$root/requirements.txt"
# The stamp names a hash of everything the install reads: a change to any pin redoes it.
stamp="$venv/.wpg-installed-$(cd "$root" && sha256sum requirements.txt requirements/*.txt \
  pyproject.toml setup.py | sha256sum | cut -c1-16)"

find_python() {
  # Candidates in order of preference; each must really run (a pyenv shim may exist but fail).
  local c v cands=()
  for v in 3.12 3.11; do
    cands+=("python$v")
    if command -v pyenv >/dev/null 2>&1; then
      for c in $(pyenv root)/versions/$v*/bin/python$v; do cands+=("$c"); done
    fi
    cands+=("/usr/bin/python$v" "/usr/local/bin/python$v")
  done
  for c in "${cands[@]}"; do
    if "$c" -c 'import sys, venv, ensurepip; sys.exit(sys.version_info[:2] not in ((3, 12), (3, 11)))' >/dev/null 2>&1; then
      command -v "$c"; return 0
    fi
  done
  return 1
}

if [ -f "$stamp" ] && [ -x "$venv/bin/python" ]; then
  exit 0
fi
if [ ! -x "$venv/bin/python" ]; then
  py="$(find_python)" || { echo "error: no Python 3.12 or 3.11 found (ROS 2 Jazzy wheels need one)" >&2; exit 1; }
  echo "[setup] creating .venv with $py ($("$py" --version 2>&1))"
  "$py" -m venv "$venv"
fi
echo "[setup] installing pinned dependencies into .venv (once)"
"$venv/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
"$venv/bin/python" -m pip install -q -r "$lock"
"$venv/bin/python" -m pip install -q --no-deps -e "$root"
rm -f "$venv"/.wpg-installed-*
touch "$stamp"
echo "[setup] done"
