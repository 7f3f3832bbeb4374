#!/usr/bin/env bash
# Checks a quadsmc .deb as a user on Debian 12 would use it: `apt-get install ./quadsmc_*.deb`, then
# the program, the Python module and the CMake package (tests/consumer) from /usr, then removes it.
# As root (CI) it installs for real; otherwise, or with QUADSMC_DEB_EXTRACT_ONLY=1 (a shared machine whose
# /usr must stay as it is), it resolves the dependencies with apt-get's dry run, unpacks the package
# (dpkg -x) and checks the program, the Python module and the consumer against the unpacked tree.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
deb="$(realpath "$1")"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "check-deb: $(dpkg-deb -f "$deb" Package Version Architecture | tr '\n' ' ')"
echo "check-deb: Depends: $(dpkg-deb -f "$deb" Depends)"

if [ "$(id -u)" -eq 0 ] && [ "${QUADSMC_DEB_EXTRACT_ONLY:-0}" != 1 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq "$deb" >/dev/null
  trap 'apt-get remove -y -qq quadsmc >/dev/null || true; rm -rf "$work"' EXIT
  prefix=/usr
  pythonpath=""
else
  # Without installing: apt-get's dry run still checks that the dependencies resolve.
  if command -v apt-get >/dev/null 2>&1; then
    apt-get install -s "$deb" | grep -E "^(Inst|Conf) quadsmc" >/dev/null
  fi
  dpkg -x "$deb" "$work/root"
  prefix="$work/root/usr"
  pythonpath="$prefix/lib/python3/dist-packages"
fi

# The program.
"$prefix/bin/quadsmc" simulate --scenario helix --no-plots --out "$work/sim_out" >/dev/null
test -s "$work/sim_out/metrics.json"
mkdir "$work/empty"
# The Python module, from a folder where no build tree is in sight.
(cd "$work/empty" && PYTHONPATH="$pythonpath" /usr/bin/python3 -c \
  "import quadsmc; m = quadsmc.simulate('helix').metrics; assert not m['diverged']; print('check-deb: python', quadsmc.__file__)")
# The CMake package, with the consumer project.
cmake -S "$root/tests/consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
grep -q "^quadsmc_DIR:PATH=$prefix/lib/cmake/quadsmc" "$work/consumer/CMakeCache.txt"
cmake --build "$work/consumer" >/dev/null
"$work/consumer/helix_check"
echo "check-deb: ok"
