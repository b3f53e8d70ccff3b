#!/usr/bin/env bash
# check_deb.sh BUILD ARCH [ROOT]: builds the .deb of BUILD with CPack, checks its metadata and
# contents (dpkg-deb -I/-c, lintian when installed), and, given ROOT (a Debian 12 root of ARCH,
# scripts/cross/make-pi-root.sh), installs it there for real with apt, runs the installed
# programs, edits the conffile, removes, reinstalls and purges the package.
set -euo pipefail
build="$1"; arch="$2"; base="${3:-}"
work="$build/package-test"
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf --one-file-system "$work"; mkdir -p "$work"

echo "== cpack"
(cd "$build" && cpack -G DEB -B "$work/out" >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack"; }
deb="$(ls "$work"/out/pendulum_*_"$arch".deb)"
echo "$deb"

echo "== dpkg-deb -I"
dpkg-deb -I "$deb" | tee "$work/info.txt"
field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = pendulum ] || fail "Package"
[ "$(field Architecture)" = "$arch" ] || fail "Architecture is $(field Architecture), not $arch"
depends="$(field Depends)"
names="$(sed 's/([^)]*)//g; s/,/\n/g' <<<"$depends" | tr -d ' ')"
# (No libsystemd0: the daemon speaks sd_notify's protocol itself, lli/README.md.)
for lib in adduser libc6 libstdc++6 libzmq5 libprotobuf32 libyaml-cpp0.7 libgpiod2 libfmt9 libspdlog1.10-fmt9; do
  grep -qxF "$lib" <<<"$names" || fail "Depends lacks $lib: $depends"
done
# Nothing of the build machine: no -dev packages, no cross or host-only libraries.
! grep -Eq -- '-dev|-cross|amd64|arm64' <<<"$depends" || fail "odd Depends: $depends"

echo "== dpkg-deb -c"
dpkg-deb -c "$deb" | tee "$work/contents.txt"
awk '{print $6}' "$work/contents.txt" | sed 's|^\./||; s|/$||' | grep -v '^$' > "$work/paths.txt"
# Only the package's own paths: /usr/{bin,lib/...,share/...} and /etc/pendulum, and the C++ SDK's
# (cmake/install.cmake): /usr/include/pendulum, /usr/lib/libpendulum_*.a, /usr/lib/cmake/pendulum.
bad="$(grep -Ev '^(usr|usr/bin(/pendulum[-a-z]*)?|usr/lib|usr/include(/pendulum(/[A-Za-z0-9_./-]*\.(h|hpp))?)?|usr/include/pendulum/[a-z0-9_]+(/[a-z0-9_]+)*|usr/lib(/[a-z0-9_]+-linux-gnu)?(/libpendulum_[a-z]+\.a|/cmake(/pendulum(/pendulum[A-Za-z-]*\.cmake)?)?)?|usr/lib/systemd(/system(/pendulum-lli\.service)?)?|usr/lib/udev(/rules\.d(/60-pendulum-gpio\.rules)?)?|usr/share|usr/share/pendulum(/.*)?|usr/share/doc(/pendulum(/copyright)?)?|usr/share/lintian(/overrides(/pendulum)?)?|etc|etc/pendulum(/[a-z-]+\.yaml)?)$' "$work/paths.txt" || true)"
[ -z "$bad" ] || fail "paths outside the package's own: $bad"
# No empty folders and nothing of CMake's build folders (an install(DIRECTORY) of a build folder
# brings both, e.g. usr/include/CMakeFiles/...).
! grep -q 'CMakeFiles' "$work/paths.txt" || fail "CMake's build folders in the package: $(grep CMakeFiles "$work/paths.txt" | head -n 5)"
empty="$(awk '$1 ~ /^d/ {print $6}' "$work/contents.txt" | sed 's|^\./||; s|/$||' | grep -v '^$' | while read -r d; do
  grep -q "^$d/" "$work/paths.txt" || echo "$d"; done)"
[ -z "$empty" ] || fail "empty folders in the package: $empty"
for f in usr/bin/pendulum-lli usr/bin/pendulum-lli-safe-pins usr/lib/systemd/system/pendulum-lli.service \
         usr/lib/udev/rules.d/60-pendulum-gpio.rules etc/pendulum/lli-rig.yaml usr/share/doc/pendulum/copyright; do
  grep -qx "$f" "$work/paths.txt" || fail "$f not in the package"
done

echo "== control files"
dpkg-deb -e "$deb" "$work/control"
cat "$work/control/conffiles"
# Every file under /etc is a conffile, and every conffile is in the package.
diff <(awk '$1 ~ /^-/ {print $6}' "$work/contents.txt" | sed 's|^\.||' | grep '^/etc/' | sort) \
     <(sort "$work/control/conffiles") \
  || fail "conffiles differ from the files under /etc"
for s in postinst prerm postrm; do sh -n "$work/control/$s" || fail "$s: syntax"; done
grep -q 'adduser --quiet --system --group .* pendulum' "$work/control/postinst" || fail "postinst creates no user"
grep -q 'systemctl stop pendulum-lli' "$work/control/prerm" || fail "prerm does not stop the service"
dpkg-deb -x "$deb" "$work/files"
unit="$work/files/usr/lib/systemd/system/pendulum-lli.service"
grep -q '^ExecStart=/usr/bin/pendulum-lli --config /etc/pendulum/lli-rig.yaml$' "$unit" || fail "unit's ExecStart"
! grep -q '@' "$unit" || fail "unit not configured"
for b in pendulum-lli pendulum-lli-safe-pins; do
  file -b "$work/files/usr/bin/$b" | tee -a "$work/file.txt"
done
case "$arch" in
  arm64) grep -c 'ARM aarch64' "$work/file.txt" | grep -qx 2 || fail "not aarch64 programs" ;;
  amd64) grep -c 'x86-64' "$work/file.txt" | grep -qx 2 || fail "not x86-64 programs" ;;
esac

echo "== lintian"
if command -v lintian >/dev/null; then
  # Offline; errors fail the test, warnings are shown.
  lintian --tag-display-limit 0 --fail-on error "$deb" || fail "lintian errors"
  echo "lintian: no errors"
else
  echo "lintian not installed: not run"
fi

[ -n "$base" ] || { echo "no $arch root given: no install test"; echo "passed"; exit 0; }
if [ "$(id -u)" -ne 0 ] || [ ! -f "$base/.complete" ]; then
  echo "SKIPPED: the install test needs root and a $arch root ($base, scripts/cross/make-pi-root.sh)"
  exit 0
fi

echo "== install into a throwaway Debian 12 $arch root (apt, maintainer scripts under qemu)"
root="$work/root"
cp -a "$base" "$root"
cp "$deb" "$root/tmp/pendulum.deb"
cp /etc/resolv.conf "$root/etc/resolv.conf"
touch "$work/stamp"; sleep 1
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive "$@"; }
in_root apt-get install -y -q --no-install-recommends /tmp/pendulum.deb >"$work/apt.log" 2>&1 \
  || { cat "$work/apt.log"; fail "apt-get install"; }
grep -E '^(Setting up|The following NEW|  )' "$work/apt.log" || true
in_root dpkg-query -W -f='${Package} ${Version} ${Architecture} ${Status}\n' pendulum | tee "$work/status.txt"
grep -q 'install ok installed' "$work/status.txt" || fail "not installed"
in_root getent passwd pendulum || fail "no pendulum user"
in_root id -nG pendulum | tee -a /dev/stderr | grep -qw gpio || fail "pendulum is not in group gpio"
# The programs run with only the package's declared dependencies installed.
in_root /usr/bin/pendulum-lli --help | head -n 1 | grep '^pendulum-lli: ' || fail "pendulum-lli does not run in the $arch root"
# The daemon itself, on its twin (the package's sim configuration), until it reports its endpoints.
# exec: $! is then the daemon itself (chroot and env exec it), so that the kill below reaches it; a
# daemon left running would hold the test's output open and ctest would wait for it.
(exec chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin /usr/bin/pendulum-lli \
  --config /usr/share/pendulum/config/lli-sim.yaml \
  --control ipc:///tmp/lli-control --telemetry ipc:///tmp/lli-telemetry --ready-file /tmp/lli-ready) &
daemon=$!
for _ in $(seq 600); do [ -s "$root/tmp/lli-ready" ] && break; sleep 0.1; done
kill "$daemon" 2>/dev/null || true; wait "$daemon" 2>/dev/null || true
[ -s "$root/tmp/lli-ready" ] || fail "the installed daemon did not become ready"
cat "$root/tmp/lli-ready"
in_root /usr/bin/pendulum-lli-safe-pins --config /etc/pendulum/lli-rig.yaml --print || fail "safe-pins"
in_root dpkg-query -W -f='${Conffiles}\n' pendulum | tee -a /dev/stderr | grep -q '/etc/pendulum/lli-rig.yaml' \
  || fail "lli-rig.yaml not a registered conffile"
# What changed in the root: files of the packages apt installed (ours and its dependencies), dpkg's
# and apt's state, runtime files (/run), the user database; anything else was written by a maintainer script outside
# the package's paths. (Merged /usr: dpkg may list /lib/... for what lives in /usr/lib/...)
canon() { sed -E 's|^/||; s#^(lib|lib64|bin|sbin)/#usr/\1/#'; }
cat "$root"/var/lib/dpkg/info/*.list | canon | sort -u > "$work/owned.txt"
(cd "$root" && find . -xdev -cnewer "$work/stamp" ! -type d | sed 's|^\./||' |
  grep -Ev '^(var/lib/(dpkg|apt)/|run/|var/cache/(apt|debconf|ldconfig)/|var/log/|tmp/|etc/(passwd|group|shadow|gshadow|subuid|subgid)-?$|etc/\.pwd\.lock$|etc/ld\.so\.cache$)' |
  sort) > "$work/changed.txt"
extra="$(comm -23 "$work/changed.txt" "$work/owned.txt")"
echo "changed in the root: $(wc -l <"$work/changed.txt") files, all of installed packages"
[ -z "$extra" ] || fail "written outside any package's paths: $extra"

echo "# edited by the operator" >> "$root/etc/pendulum/lli-rig.yaml"
in_root apt-get remove -y -q pendulum >/dev/null
[ ! -e "$root/usr/bin/pendulum-lli" ] || fail "remove left the program"
grep -q 'edited by the operator' "$root/etc/pendulum/lli-rig.yaml" || fail "remove lost the configuration"
in_root getent passwd pendulum >/dev/null || fail "remove deleted the user"
in_root apt-get install -y -q --no-install-recommends /tmp/pendulum.deb >/dev/null
grep -q 'edited by the operator' "$root/etc/pendulum/lli-rig.yaml" || fail "reinstall replaced the edited configuration"
in_root apt-get purge -y -q pendulum >/dev/null
[ ! -e "$root/etc/pendulum" ] || fail "purge left /etc/pendulum"
echo "install, run, remove (configuration and user kept), reinstall (edit kept), purge: passed"
rm -rf --one-file-system "$root"
echo "passed"
