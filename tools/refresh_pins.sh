#!/usr/bin/env bash
# Refreshes constraints.txt, the exact versions behind the committed tables, to what pip
# resolves today, and regenerates those tables with them:
#   docs/benchmarks.md  (fic compare),  docs/stability.md and its figures (fic stability-report),
#   out/paper/metrics.md (fic reproduce: the acceptance numbers quoted in docs/rcid.md).
# Then run the full test suite (`.venv/bin/python -m pytest`) and commit constraints.txt
# with the regenerated pages. The library's own dependencies (pyproject.toml) keep ranges.
#
# Usage: tools/refresh_pins.sh            (from anywhere in the checkout; ~10 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
python3 -m venv "$scratch/venv"
py="$scratch/venv/bin/python"
"$py" -m pip install -q -e '.[test]'
{
    echo "# Exact versions behind docs/benchmarks.md, docs/stability.md and the acceptance"
    echo "# numbers: pip install -c constraints.txt -e '.[test]' (README, .ci/run)."
    echo "# Made by tools/refresh_pins.sh on $(date -u +%Y-%m-%d) with $("$py" --version)."
    "$py" -m pip freeze --exclude-editable | grep -v '^#'
} > constraints.txt
"$scratch/venv/bin/fic" compare --out out/compare --doc docs/benchmarks.md
"$scratch/venv/bin/fic" stability-report --out docs
"$scratch/venv/bin/fic" reproduce --out out/paper
echo "constraints.txt and the tables refreshed; now: .venv/bin/python -m pytest (full run)"
