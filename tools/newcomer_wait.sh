#!/usr/bin/env bash
# The newcomer's whole wait (issue 26, docs/startup.md), measured in one run, outside the
# checkout (a temporary folder), pip's cache as it is:
#   1. the dependencies of the README's first command alone: a fresh venv and
#      `pip install` of the `.[test]` extra's packages;
#   2. clone -> first picture: a `git clone` of this checkout's HEAD, then the README's
#      first command (`python3 -m venv .venv && . .venv/bin/activate && pip install -e
#      ".[test]" && rasterlab render -o demo.png`) with an empty numba cache;
#   3. the GPU backend's process on the demo in that venv;
#   4. the same install with the build's kernel compile skipped (RASTERLAB_NO_PREBUILD=1):
#      the install's floor with pip's build environment but no compile;
#   5. a wheel of the clone (`pip wheel --no-deps .`) installed with its test extra in a
#      fresh venv, and its first render with an empty numba cache, on this CPU and as
#      another one (NUMBA_CPU_NAME=nehalem), each beside the GPU process;
#   6. what pip's build isolation installs, alone.
# Usage: bash tools/newcomer_wait.sh    (about 4 minutes on a 2-core machine)
set -euo pipefail
REPO=$(cd "$(dirname "$0")/.." && pwd)
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
cd "$W"
now() { date +%s.%N; }
secs() { printf '%.1f' "$(echo "$2 - $1" | bc)"; }
ratio() { printf '%.2f' "$(echo "$1 / $2" | bc -l)"; }
quiet() { "$@" 2>&1 | grep -v '^WARNING: Location' || true; }
# the packages `pip install -e ".[test]"` brings (pyproject: dependencies + the test extra)
DEPS="numpy numba pillow moderngl pytest hypothesis pytest-randomly nbclient ipykernel playwright"
[ "$(python3 -c 'import sys; print(sys.version_info < (3, 11))')" = True ] && DEPS="$DEPS tomli"
echo "commit $(git -C "$REPO" rev-parse --short HEAD); $(python3 --version); $(python3 -m pip --version | cut -d' ' -f1-2); load $(cut -d' ' -f1-3 /proc/loadavg)"

t0=$(now); python3 -m venv deps && quiet deps/bin/pip install -q $DEPS; t1=$(now)
deps=$(echo "$t1 - $t0" | bc)
echo "dependencies alone: $(secs "$t0" "$t1") s"

git clone -q "$REPO" clone
cd clone
t2=$(now)
python3 -m venv .venv && . .venv/bin/activate && quiet pip install -q -e ".[test]"
t3=$(now)
export NUMBA_CACHE_DIR="$W/numba-cache"
RASTERLAB_NO_HOST_KERNELS=1 rasterlab render -o demo.png >/dev/null
t4=$(now)
echo "install: $(secs "$t2" "$t3") s; first render: $(secs "$t3" "$t4") s"
echo "clone -> first picture: $(secs "$t2" "$t4") s = $(ratio "$(echo "$t4 - $t2" | bc)" "$deps")x the dependencies alone"
cmp -s demo.png docs/demo.png && echo "demo.png: the bytes of docs/demo.png" || echo "demo.png DIFFERS from docs/demo.png"
t5=$(now); rasterlab render --backend gpu -o gpu.png >/dev/null; t6=$(now)
echo "GPU process on the demo: $(secs "$t5" "$t6") s; first render / GPU process: $(ratio "$(echo "$t4 - $t3" | bc)" "$(echo "$t6 - $t5" | bc)")x"
t7=$(now); quiet pip wheel -q --no-deps -w "$W/dist" .; t8=$(now)
echo "pip wheel --no-deps . of the installed clone (its kernels fresh, so loaded, not compiled): $(secs "$t7" "$t8") s"
deactivate
cd "$W"

git clone -q "$REPO" floor
t9=$(now); python3 -m venv floor/.venv && (cd floor && RASTERLAB_NO_PREBUILD=1 quiet .venv/bin/pip install -q -e ".[test]"); t10=$(now)
echo "the same install without the kernel compile (RASTERLAB_NO_PREBUILD=1): $(secs "$t9" "$t10") s = $(ratio "$(echo "$t10 - $t9" | bc)" "$deps")x"

wheel=$(ls "$W"/dist/*.whl)
t11=$(now); python3 -m venv wv && quiet wv/bin/pip install -q "$wheel[test]"; t12=$(now)
echo "wheel install: $(secs "$t11" "$t12") s"
mkdir scratch && cd scratch
for cpu in this nehalem; do
    export NUMBA_CACHE_DIR="$W/numba-$cpu"
    if [ "$cpu" = nehalem ]; then export NUMBA_CPU_NAME=nehalem; fi
    s=$(now); RASTERLAB_NO_HOST_KERNELS=1 ../wv/bin/rasterlab render -o w.png >/dev/null; e=$(now)
    g0=$(now); ../wv/bin/rasterlab render --backend gpu -o g.png >/dev/null; g1=$(now)
    echo "wheel, $cpu CPU: first render $(secs "$s" "$e") s, GPU process $(secs "$g0" "$g1") s, ratio $(ratio "$(echo "$e - $s" | bc)" "$(echo "$g1 - $g0" | bc)")x"
    if [ "$cpu" = this ]; then
        echo "wheel install -> first picture: $(secs 0 "$(echo "$t12 - $t11 + $e - $s" | bc)") s = $(ratio "$(echo "$t12 - $t11 + $e - $s" | bc)" "$deps")x the dependencies alone"
    fi
done
unset NUMBA_CPU_NAME
cd "$W"
t13=$(now); quiet python3 -m pip install -q --target "$W/benv" setuptools wheel numpy numba pillow; t14=$(now)
echo "pip's build environment alone (pyproject's build requires): $(secs "$t13" "$t14") s"
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
