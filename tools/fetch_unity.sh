#!/bin/sh
# Fetch Unity (ThrowTheSwitch, MIT) for the firmware unit tests without
# vendoring it: Debian's ntpsec source package carries Unity 2.5.1 under
# tests/unity/ in its orig tarball. A private apt configuration under
# build/apt/ downloads that source package (no root needed, the system's apt
# state is untouched), the Unity files are extracted into DEST and their
# sha256 sums are checked against tools/unity.sha256.
#
# usage: tools/fetch_unity.sh DEST        (e.g. build/_deps/unity)
# The files land directly in DEST (DEST/unity.c, DEST/unity.h, ...).
# env:   APT_WORK (default build/apt), UNITY_SRC_PKG (default ntpsec)
set -eu

die() { echo "fetch_unity: error: $*" >&2; exit 1; }

[ $# -eq 1 ] || die "usage: $0 DEST"
dest=$1
here=$(cd "$(dirname "$0")" && pwd)
sums="$here/unity.sha256"
pkg=${UNITY_SRC_PKG:-ntpsec}
work=${APT_WORK:-build/apt}

command -v apt-get >/dev/null 2>&1 ||
    die "apt-get not found; this fetch needs a Debian-family system." \
        "Elsewhere, download Unity 2.5.1 yourself and run make with UNITY_DIR=/path/to/unity/src"
command -v tar >/dev/null 2>&1 || die "tar not found"
command -v xz >/dev/null 2>&1 || die "xz not found (Debian package xz-utils)"
command -v sha256sum >/dev/null 2>&1 || die "sha256sum not found (Debian package coreutils)"
[ -r "$sums" ] || die "missing $sums"
[ -r /etc/os-release ] || die "/etc/os-release not found; cannot tell the Debian release"

codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
[ -n "$codename" ] || die "VERSION_CODENAME is not set in /etc/os-release"

mkdir -p "$work/lists/partial" "$work/cache/archives/partial" "$work/src"
work=$(cd "$work" && pwd)
echo "deb-src http://deb.debian.org/debian $codename main" >"$work/sources.list"

user=$(id -un)
aptq() {
    apt-get -q \
        -o Dir::Etc::SourceList="$work/sources.list" \
        -o Dir::Etc::SourceParts=/dev/null \
        -o Dir::State::Lists="$work/lists" \
        -o Dir::Cache="$work/cache" \
        -o Debug::NoLocking=1 \
        -o APT::Sandbox::User="$user" \
        "$@"
}

echo "fetch_unity: downloading the $pkg source package ($codename) into $work/src"
aptq update >"$work/update.log" 2>&1 || {
    cat "$work/update.log" >&2
    die "apt-get update for deb-src $codename failed (network? proxy?); log: $work/update.log"
}
(cd "$work/src" && aptq source --download-only "$pkg") >"$work/source.log" 2>&1 || {
    cat "$work/source.log" >&2
    die "apt-get source --download-only $pkg failed; log: $work/source.log"
}

orig=
for f in "$work/src/${pkg}"_*.orig.tar.xz; do
    [ -f "$f" ] && orig=$f
done
[ -n "$orig" ] || die "no ${pkg}_*.orig.tar.xz downloaded into $work/src"

rm -rf "$dest"
mkdir -p "$dest"
tar -xJf "$orig" -C "$dest" --strip-components=3 --wildcards '*/tests/unity/?*' ||
    { rm -rf "$dest"; die "could not extract tests/unity/ from $orig"; }

# Verify against the recorded sums; on any mismatch remove what was extracted.
if ! out=$(cd "$dest" && sha256sum -c "$sums" 2>&1); then
    echo "$out" | grep -v ': OK$' >&2 || true
    rm -rf "$dest"
    die "Unity files from $orig do not match tools/unity.sha256 (see lines above); removed $dest"
fi
echo "fetch_unity: Unity from $(basename "$orig") verified into $dest"
