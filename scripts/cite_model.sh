#!/usr/bin/env bash
# Rewrite the citations of the mathematical contract in the code (src/,
# tests/, benches/: Rust files and insta snapshots, since the report prints
# one), the experiment files' comments (experiments/) and the committed
# reports (reports/, which `report` wrote with that printed citation) to the
# page of this repository that states it, docs/model.md, whose sections keep
# the contract's numbers (§1 … §12):
#
#   SPEC §10, §11 step 3     ->  docs/model.md §10, §11 step 3
#   SPEC.md §7               ->  docs/model.md §7
#   ../shared/SPEC.md        ->  docs/model.md
#   (SPEC defaults)          ->  (docs/model.md defaults)
#
# Only the citation forms are touched; what follows the § number (a range
# §2–3, a list §4, §6, "step 3") stays as written, so the numbers are the
# same before and after. Idempotent: a second run changes nothing.
# tests/docs_model.rs checks that every `docs/model.md §N` names a section
# that exists.
#
# Usage: scripts/cite_model.sh            rewrite, and list the files changed
#        scripts/cite_model.sh --check    change nothing; exit 1 if a citation is left
set -euo pipefail
cd "$(dirname "$0")/.."

dirs=(src tests benches experiments reports)
kinds=(--include='*.rs' --include='*.snap' --include='*.yaml' --include='README.md')
# A citation: `SPEC §`, `SPEC.md §`, a path ending in `shared/SPEC.md`, `(SPEC defaults)`.
pattern='(\.\./)*shared/SPEC\.md|SPEC(\.md)? §|\(SPEC defaults\)'

# tests/docs_model.rs names the old forms on purpose (it parses them, and
# compares docs/model.md with the contract beside the checkout): left alone.
mapfile -t files < <(grep -rlE "${kinds[@]}" --exclude=docs_model.rs "$pattern" "${dirs[@]}" || true)

if [[ "${1:-}" == "--check" ]]; then
    if ((${#files[@]})); then
        grep -rnE "${kinds[@]}" --exclude=docs_model.rs "$pattern" "${dirs[@]}"
        echo "${#files[@]} file(s) still cite the contract by its old name; run scripts/cite_model.sh" >&2
        exit 1
    fi
    echo "no old citations left"
    exit 0
fi

for f in "${files[@]}"; do
    before=$(grep -cE "$pattern" "$f" || true)
    sed -i -E \
        -e 's#(\.\./)*shared/SPEC\.md#docs/model.md#g' \
        -e 's#SPEC\.md §#docs/model.md §#g' \
        -e 's#SPEC §#docs/model.md §#g' \
        -e 's#\(SPEC defaults\)#(docs/model.md defaults)#g' \
        "$f"
    echo "$f: $before line(s)"
done
echo "${#files[@]} file(s) rewritten"
