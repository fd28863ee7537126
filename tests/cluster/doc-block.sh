#!/usr/bin/env bash
# doc-block.sh FILE SECTION N: prints the N-th ```sh block (1-based) under the `## SECTION`
# heading of FILE, as written, so that the cluster tests run the documented recipe itself.
set -euo pipefail
file=$1 section=$2 n=$3
out=$(awk -v section="## $section" -v n="$n" '
    /^## / { inside = ($0 == section) }
    inside && /^```sh$/ { block++; copying = (block == n); next }
    copying && /^```$/ { copying = 0; found = 1; next }
    copying { print }
    END { if (!found) exit 1 }
' "$file") || { echo "doc-block.sh: no block $n under \"## $section\" in $file" >&2; exit 1; }
printf '%s\n' "$out"
