#!/usr/bin/env bash
# `rollgen derive SPEC --format latex` of every shipped spec, built by pdflatex: each must
# compile (-halt-on-error) to a PDF. Usage: tests/latex/build.sh [ROLLGEN]. Exit 77 when no
# pdflatex is installed (the caller says "skipped").
set -euo pipefail
cd "$(dirname "$0")/../.."
ROLLGEN=${1:-target/release/rollgen}
command -v pdflatex >/dev/null || { echo "SKIPPED: no pdflatex (Debian: texlive-latex-base)"; exit 77; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
n=0
for spec in model-specs/*.toml; do
  name=$(basename "$spec" .toml)
  "$ROLLGEN" derive "$spec" --format latex > "$dir/$name.tex"
  if ! (cd "$dir" && pdflatex -interaction=nonstopmode -halt-on-error "$name.tex" > "$name.out" 2>&1); then
    echo "FAIL $spec: pdflatex could not build its document:"
    grep -A4 '^!' "$dir/$name.out" | head -20
    exit 1
  fi
  pages=$(grep -o 'Output written on [^ ]* ([0-9]* pages\?' "$dir/$name.log" | grep -o '[0-9]* pages\?' || true)
  echo "ok   $name.tex: $pages, $(grep -c '^Overfull' "$dir/$name.log" || true) overfull lines"
  n=$((n + 1))
done
echo "all $n LaTeX documents built"
