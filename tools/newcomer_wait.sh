#!/usr/bin/env bash
# The newcomer's whole wait (issue 26, docs/startup.md), measured in one run, outside the
# checkout (a temporary folder), pip's cache as it is:
#   1. the dependencies of the README's first command alone: a fresh venv and
#      `pip install` of the `.[test]` extra's packages, first and again last (the first
#      may read pip's cache from disk cold); the ratios divide by the shorter of the two;
#   2. clone -> first picture: a `git clone` of this checkout's HEAD, then the README's
#      first command (`python3 -m venv .venv && . .venv/bin/activate && pip install -e
#      ".[test]" && rasterlab render -o demo.png`) with an empty numba cache;
#      (an editable install's kernel compile runs on beside pip's install of the other
#      dependencies: the first render waits for what is left of it), and a first render
#      again once it is done (another empty numba cache);
#   3. the GPU backend's process on the demo in that venv;
#   4. the same install with the build's kernel compile skipped (RASTERLAB_NO_PREBUILD=1):
#      the install's floor, pip's build environment included, no compile;
#   5. a wheel of the clone (`pip wheel --no-deps .`) installed with its test extra in a
#      fresh venv, and its first render with an empty numba cache, on this CPU and as
#      another one (NUMBA_CPU_NAME=nehalem), each beside the GPU process;
#   6. what pip's build isolation installs (pyproject's build requires), alone.
# Usage: bash tools/newcomer_wait.sh    (about 4 minutes on a 2-core machine)
set -euo pipefail
REPO=$(cd "$(dirname "$0")/.." && pwd)
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
cd "$W"
now() { date +%s.%N; }
sub() { echo "$2 - $1" | bc; }
f1() { printf '%.1f' "$1"; }
ratio() { printf '%.2f' "$(echo "$1 / $2" | bc -l)"; }
quiet() { "$@" 2>&1 | grep -v -e '^WARNING: Location' -e "^WARNING: Running pip as" || true; }
# the packages `pip install -e ".[test]"` brings (pyproject: dependencies + the test extra)
DEPS="numpy numba pillow moderngl pytest hypothesis pytest-randomly nbclient ipykernel playwright"
[ "$(python3 -c 'import sys; print(sys.version_info < (3, 11))')" = True ] && DEPS="$DEPS tomli"
deps_alone() {  # seconds of a fresh venv and the dependencies
    local a b
    rm -rf "$W/deps"
    a=$(now); python3 -m venv "$W/deps" && quiet "$W/deps/bin/pip" install -q $DEPS; b=$(now)
    sub "$a" "$b"
}
echo "commit $(git -C "$REPO" rev-parse --short HEAD); $(python3 --version);" \
     "$(python3 -m pip --version | cut -d' ' -f1-2); load $(cut -d' ' -f1-3 /proc/loadavg)"

deps1=$(deps_alone)
echo "dependencies alone: $(f1 "$deps1") s"

git clone -q "$REPO" clone
cd clone
t2=$(now)
python3 -m venv .venv && . .venv/bin/activate && quiet pip install -q -e ".[test]"
t3=$(now)
export NUMBA_CACHE_DIR="$W/numba-cache"
RASTERLAB_NO_HOST_KERNELS=1 rasterlab render -o demo.png >/dev/null
t4=$(now)
install=$(sub "$t2" "$t3"); first=$(sub "$t3" "$t4"); clone=$(sub "$t2" "$t4")
echo "install: $(f1 "$install") s; first render: $(f1 "$first") s; clone -> first picture: $(f1 "$clone") s"
if cmp -s demo.png docs/demo.png; then echo "demo.png: the bytes of docs/demo.png"
else echo "demo.png DIFFERS from docs/demo.png"; fi
export NUMBA_CACHE_DIR="$W/numba-cache-2"
t4b=$(now); RASTERLAB_NO_HOST_KERNELS=1 rasterlab render -o demo2.png >/dev/null; t4c=$(now)
echo "first render once the compile is done (another empty numba cache): $(f1 "$(sub "$t4b" "$t4c")") s"
t5=$(now); rasterlab render --backend gpu -o gpu.png >/dev/null; t6=$(now)
gpu=$(sub "$t5" "$t6")
echo "GPU process on the demo: $(f1 "$gpu") s"
t7=$(now); quiet pip wheel -q --no-deps -w "$W/dist" .; t8=$(now)
echo "pip wheel --no-deps . of the installed clone (its kernels fresh: loaded, not compiled): $(f1 "$(sub "$t7" "$t8")") s"
deactivate
cd "$W"

git clone -q "$REPO" floor
t9=$(now)
python3 -m venv floor/.venv && (cd floor && RASTERLAB_NO_PREBUILD=1 quiet .venv/bin/pip install -q -e ".[test]")
t10=$(now)
floor=$(sub "$t9" "$t10")
echo "the same install without the kernel compile (RASTERLAB_NO_PREBUILD=1): $(f1 "$floor") s"

wheel=$(ls "$W"/dist/*.whl)
t11=$(now); python3 -m venv wv && quiet wv/bin/pip install -q "$wheel[test]"; t12=$(now)
winstall=$(sub "$t11" "$t12")
echo "wheel install: $(f1 "$winstall") s"
mkdir scratch && cd scratch
for cpu in this nehalem; do
    export NUMBA_CACHE_DIR="$W/numba-$cpu"
    if [ "$cpu" = nehalem ]; then export NUMBA_CPU_NAME=nehalem; fi
    s=$(now); RASTERLAB_NO_HOST_KERNELS=1 ../wv/bin/rasterlab render -o w.png >/dev/null; e=$(now)
    g0=$(now); ../wv/bin/rasterlab render --backend gpu -o g.png >/dev/null; g1=$(now)
    echo "wheel, $cpu CPU: first render $(f1 "$(sub "$s" "$e")") s, GPU process" \
         "$(f1 "$(sub "$g0" "$g1")") s, ratio $(ratio "$(sub "$s" "$e")" "$(sub "$g0" "$g1")")x"
    if [ "$cpu" = this ]; then wfirst=$(sub "$s" "$e"); fi
done
unset NUMBA_CPU_NAME
cd "$W"
b0=$(now); quiet python3 -m pip install -q --target "$W/benv" setuptools; b1=$(now)
echo "pip's build environment of the editable install alone (pyproject's build requires): $(f1 "$(sub "$b0" "$b1")") s"
deps2=$(deps_alone)
echo "dependencies alone, again: $(f1 "$deps2") s"
deps=$deps1
if [ "$(echo "$deps2 < $deps1" | bc)" = 1 ]; then deps=$deps2; fi
echo
echo "against the dependencies alone ($(f1 "$deps") s, the shorter run):"
echo "  clone -> first picture: $(ratio "$clone" "$deps")x"
echo "  the install without the compile: $(ratio "$floor" "$deps")x"
echo "  wheel install -> first picture: $(ratio "$(echo "$winstall + $wfirst" | bc)" "$deps")x"
echo "first render / GPU process: $(ratio "$first" "$gpu")x (once the compile is done: $(ratio "$(sub "$t4b" "$t4c")" "$gpu")x)"
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
