#!/usr/bin/env bash
# chroot.sh CMD...: run CMD inside the Debian 13 root, with /proc, /dev and the checkout (at the same
# path) bind-mounted, cwd kept.  The mounts are made once and left for the next call.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/env.sh"
root="$PICKBALL_CACHE/trixie"
repo=$(cd "$here/.." && pwd)
[ -d "$root/usr" ] || { echo "chroot.sh: no Debian root at $root: run scripts/setup.sh" >&2; exit 2; }
mounted() { grep -qs " $1 " /proc/mounts; }
mounted "$root/proc" || mount -t proc proc "$root/proc"
mounted "$root/dev" || mount --rbind /dev "$root/dev"
mkdir -p "$root/tmp" && chmod 1777 "$root/tmp"
# The checkout at its own path inside the root; one under /tmp is there already through the /tmp
# mount below (binding it too would make the checkout a mount point, which could not be removed).
case "$repo/" in
    /tmp/*) ;;
    *) mkdir -p "$root$repo"
       # A mount left by an earlier checkout at this path that has since been removed and cloned
       # again shows the old, deleted folder: the same path, another inode. Unmount it first.
       while mounted "$root$repo" && [ "$(stat -c %d:%i "$root$repo")" != "$(stat -c %d:%i "$repo")" ]; do
           umount -l "$root$repo"
       done
       mounted "$root$repo" || mount --bind "$repo" "$root$repo" ;;
esac
# The shared lecture folder and temp files the tests write live outside the repo: share /tmp too.
mounted "$root/tmp" || mount --bind /tmp "$root/tmp"
# Blender warns "Could not get a list of mounted file-systems" without /etc/mtab.
[ -e "$root/etc/mtab" ] || [ -L "$root/etc/mtab" ] || ln -s ../proc/self/mounts "$root/etc/mtab"
[ -f "$root/etc/resolv.conf" ] || cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
exec chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 \
    ${DISPLAY:+DISPLAY=$DISPLAY} ${PICKBALL_TEST_OUT:+PICKBALL_TEST_OUT=$PICKBALL_TEST_OUT} \
    ${PICKBALL_UI_ONLY:+PICKBALL_UI_ONLY=$PICKBALL_UI_ONLY} \
    sh -c 'cd "$1" 2>/dev/null || cd /; shift; exec "$@"' sh "$(pwd)" "$@"
