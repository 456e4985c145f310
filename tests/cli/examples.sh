#!/usr/bin/env bash
# The Python examples and the user guide notebook, run as a user would (ctest python_examples):
# each script's own checks (bounds hold, closed forms, the tuning lowers the cost) must pass, each
# figure must be written, and the notebook must execute cell by cell without an error.
# Usage: examples.sh PYTHON SOURCE_DIR NBCONVERT (PYTHONPATH must reach the module).
set -u
py=$1; src=$(cd "$2" && pwd); nbconvert=$3
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
export TMPDIR=$work MPLCONFIGDIR=$work/mpl PYTHONDONTWRITEBYTECODE=1 PYDEVD_DISABLE_FILE_VALIDATION=1
export JUPYTER_CONFIG_DIR=$work/jupyter JUPYTER_DATA_DIR=$work/jupyter_data IPYTHONDIR=$work/ipython
fail=0
for e in compare_gains tradeoff_sweep tune_gain; do
  if ! "$py" "$src/examples/$e.py" "$work/out" >"$work/$e.log" 2>&1; then
    echo "FAIL: examples/$e.py:"; tail -5 "$work/$e.log"; fail=1
  elif [ ! -s "$work/out/$e.png" ]; then
    echo "FAIL: examples/$e.py wrote no $e.png"; fail=1
  fi
done
if ! (cd "$src/examples" && DFMRAC_ROOT=$src "$nbconvert" --to notebook --execute --output-dir "$work/nb" \
      user_guide.ipynb >"$work/nb.log" 2>&1); then
  echo "FAIL: examples/user_guide.ipynb:"; grep -E "Error|error" "$work/nb.log" | tail -5; fail=1
elif [ "$(grep -c '"image/png"' "$work/nb/user_guide.ipynb")" != 2 ]; then
  echo "FAIL: the executed notebook lacks its two figures"; fail=1
fi
[ $fail = 0 ] && echo "examples: three scripts and the user guide notebook ran, with their checks and figures"
exit $fail
