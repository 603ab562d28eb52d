#!/usr/bin/env bash
# The HTML pages in headless Chromium (Debian's /usr/bin/chromium, driven by playwright-core):
# `rollgen reproduce`'s index.html and the pages of `view`, `simulate`, `study` and
# `analyze --html`, written into a scratch folder by the given binary. Usage:
#   tests/browser/run.sh [ROLLGEN]
# Exit 77 when there is no Chromium (the caller says "skipped"); otherwise the tests' result.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../.."
ROLLGEN=${1:-target/release/rollgen}
[ -x "${CHROMIUM:-/usr/bin/chromium}" ] || { echo "SKIPPED: no Chromium at /usr/bin/chromium (Debian: apt-get install chromium)"; exit 77; }
(cd "$here" && npm ci --no-audit --no-fund --silent)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$ROLLGEN" reproduce --out "$out/report" > "$out/reproduce.log" 2>&1 || { cat "$out/reproduce.log"; exit 1; }
"$ROLLGEN" view model-specs/bicycle_whipple.toml --out "$out/view" 2>/dev/null
"$ROLLGEN" view model-specs/gyrover_system2.toml --out "$out/view-gyrover" 2>/dev/null
"$ROLLGEN" simulate model-specs/scenarios/incline_state_feedback.toml --out "$out/sim" > /dev/null 2>&1
"$ROLLGEN" study model-specs/studies/radius_ratio.toml --out "$out/study" > /dev/null
"$ROLLGEN" analyze model-specs/gyrover_system1.toml --html "$out/analyze" > /dev/null 2>&1
node "$here/report.test.js" "$out/report" "$out/view/index.html" "$out/view-gyrover/index.html" \
  "$out/sim/incline_state_feedback.html" "$out/study/radius_ratio.html" "$out/analyze/index.html"
