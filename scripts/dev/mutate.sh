#!/bin/bash
# Mutation testing (tests/mutants/mutants.toml): see scripts/dev/mutate.py. Works on a copy of the tree
# in a work folder (default $TMPDIR/dfmrac-mutate); 43 minutes on 2 cores for the full list
# (with ninja and ccache, which scripts/dev/deps.sh installs; docs/testing.md, "Mutation testing").
set -euo pipefail
exec /usr/bin/python3 "$(dirname "$0")/mutate.py" "$@"
