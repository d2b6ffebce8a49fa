#!/usr/bin/env bash
# The CAN lab: a small Linux guest whose kernel has SocketCAN, vcan and
# can-utils, for running handctl's SocketCAN code against the kernel's CAN
# stack on a machine whose own kernel has none (docs/architecture.md, "The
# CAN lab").
#
#   scripts/can-lab.sh [--timeout SECONDS] COMMAND [ARG...]
#
# boots QEMU x86_64 (KVM where /dev/kvm is usable, TCG otherwise) on
# Debian's kernel with a minimal initramfs (busybox, virtio, 9p and the CAN
# modules), shares the host's root read-only and an output folder
# read-write over 9p, and runs COMMAND in a chroot of the host's root, in
# this repository: the guest runs the very binaries the host built. It
# prints the guest's console, and exits with COMMAND's status (125 when the
# guest could not run it, 124 when it ran out of time). Without COMMAND it
# runs scripts/can-lab/guest.sh, the lab's test suite.
#
# Needs qemu-system-x86_64, a static busybox and can-utils
# (apt-get install -y qemu-system-x86 busybox-static can-utils); the kernel
# is downloaded once with apt-get download and unpacked into
# target/can-lab, never installed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
lab=${HANDCTL_LAB_DIR:-$root/target/can-lab}
timeout=900
if [ "${1:-}" = "--timeout" ]; then
    timeout=$2
    shift 2
fi
if [ $# -eq 0 ]; then
    set -- bash scripts/can-lab/guest.sh
fi

need() {
    command -v "$1" >/dev/null 2>&1 || {
        echo "can-lab: $1 not found (apt-get install -y qemu-system-x86 busybox-static can-utils)" >&2
        exit 125
    }
}
need qemu-system-x86_64
need busybox
need candump
need dpkg-deb

mkdir -p "$lab/kernel" "$lab/out"

# The kernel and the modules the guest loads, from the package that
# linux-image-amd64 names (with can, can-raw and vcan as modules).
if [ ! -f "$lab/kernel/vmlinuz" ]; then
    package=$(apt-cache depends linux-image-amd64 | awk '/Depends: linux-image-[0-9]/ { print $2; exit }')
    [ -n "$package" ] || { echo "can-lab: apt-cache does not know linux-image-amd64 (apt-get update)" >&2; exit 125; }
    echo "can-lab: downloading $package"
    rm -rf "$lab/kernel/unpacked" && mkdir -p "$lab/kernel/unpacked"
    (cd "$lab/kernel" && rm -f ./*.deb && apt-get download "$package" >/dev/null)
    dpkg-deb --fsys-tarfile "$lab/kernel/"*.deb | tar -x -C "$lab/kernel/unpacked" \
        --wildcards './boot/vmlinuz-*' \
        './lib/modules/*/kernel/drivers/virtio/virtio*.ko' \
        './lib/modules/*/kernel/fs/9p/9p.ko' './lib/modules/*/kernel/fs/netfs/netfs.ko' \
        './lib/modules/*/kernel/fs/fscache/fscache.ko' './lib/modules/*/kernel/net/9p/9pnet*.ko' \
        './lib/modules/*/kernel/net/can/can.ko' './lib/modules/*/kernel/net/can/can-raw.ko' \
        './lib/modules/*/kernel/drivers/net/can/vcan.ko' \
        './lib/modules/*/kernel/drivers/net/can/dev/can-dev.ko'
    rm -f "$lab/kernel/"*.deb
    mkdir -p "$lab/kernel/modules"
    find "$lab/kernel/unpacked/lib/modules" -name '*.ko' -exec cp {} "$lab/kernel/modules/" \;
    cp "$lab/kernel/unpacked/boot/"vmlinuz-* "$lab/kernel/vmlinuz.new"
    mv "$lab/kernel/vmlinuz.new" "$lab/kernel/vmlinuz"
fi

# The order the guest loads the modules in: each after the modules its
# .modinfo says it depends on (the kernel's own list, so that a new kernel
# package that moves a symbol between modules needs nothing here).
module_order=()
load_after_depends() {
    local module=$1 file seen depends dependency
    for seen in "${module_order[@]}"; do [ "$seen" = "$module" ] && return 0; done
    file=$lab/kernel/modules/$module.ko
    [ -f "$file" ] || file=$lab/kernel/modules/${module//_/-}.ko
    [ -f "$file" ] || file=$lab/kernel/modules/${module//-/_}.ko
    [ -f "$file" ] || { echo "can-lab: module $module is not in the kernel package" >&2; exit 125; }
    depends=$(tr '\0' '\n' < "$file" | grep -a -m 1 '^depends=' | cut -d= -f2 || true)
    local IFS=,
    for dependency in $depends; do
        [ -n "$dependency" ] && load_after_depends "$dependency"
    done
    module_order+=("$(basename "$file" .ko)")
}
for module in virtio_pci 9pnet_virtio 9p can-raw vcan; do
    load_after_depends "$module"
done

# The initramfs: busybox, the modules and their order, the init.
initramfs=$lab/initramfs.cpio.gz
if [ ! -f "$initramfs" ] || [ "$root/scripts/can-lab/init" -nt "$initramfs" ] \
    || [ "$root/scripts/can-lab.sh" -nt "$initramfs" ]; then
    staging=$lab/initramfs
    rm -rf "$staging" && mkdir -p "$staging/bin" "$staging/modules"
    if ! command -v ldd >/dev/null 2>&1 || ldd "$(command -v busybox)" 2>&1 | grep -q '=>'; then
        echo "can-lab: $(command -v busybox) is not static (apt-get install -y busybox-static)" >&2
        exit 125
    fi
    cp "$(command -v busybox)" "$staging/bin/busybox"
    for module in "${module_order[@]}"; do
        cp "$lab/kernel/modules/$module.ko" "$staging/modules/"
    done
    printf '%s\n' "${module_order[@]}" > "$staging/modules/order"
    cp "$root/scripts/can-lab/init" "$staging/init"
    chmod +x "$staging/init"
    (cd "$staging" && find . | busybox cpio -o -H newc 2>/dev/null | gzip -1) > "$initramfs.new"
    mv "$initramfs.new" "$initramfs"
fi

# The command, as a script the guest's init runs in the chroot.
out=$lab/out
rm -f "$out/command.sh" "$out/console.log"
{
    echo "cd $(printf %q "$root")"
    echo "mkdir -p /run/tmp"
    echo "export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/run/tmp TMPDIR=/run/tmp"
    echo "export HANDCTL_LAB_OUT=$(printf %q "$out") PYTHONDONTWRITEBYTECODE=1"
    printf 'exec'
    printf ' %q' "$@"
    echo
} > "$out/command.sh"

# Boots the guest with the accelerator options given; its console goes to
# console.log (and this script's output). Returns QEMU's status.
boot() {
    : > "$out/console.log"
    timeout --kill-after=10 "$timeout" qemu-system-x86_64 "$@" -m 2048 -smp 2 \
        -kernel "$lab/kernel/vmlinuz" -initrd "$initramfs" \
        -append "console=ttyS0 panic=-1 ${HANDCTL_LAB_KERNEL_ARGS:-quiet loglevel=3} LAB_OUT=$out" \
        -virtfs "local,path=/,mount_tag=host,security_model=none,readonly=on" \
        -virtfs "local,path=$out,mount_tag=out,security_model=none" \
        -nographic -no-reboot -nodefaults -serial "file:$out/console.log" -monitor none \
        </dev/null > "$out/qemu.log" 2>&1 &
    qemu=$!
    tail -n +1 -f --pid=$qemu "$out/console.log" &
    follower=$!
}

started=$(date +%s)
qemu_status=
# KVM where it is usable: /dev/kvm can be there and still not run a guest
# (a nested machine without the CPU's virtualisation), so KVM must bring the
# guest to its init within 30 s, or the run starts again on TCG.
if [ "${HANDCTL_LAB_ACCEL:-auto}" != tcg ] && [ -r /dev/kvm ] && [ -w /dev/kvm ]; then
    echo "can-lab: trying KVM"
    boot -enable-kvm -cpu host
    for _ in $(seq 60); do
        grep -q '^can-lab: guest up' "$out/console.log" && break
        kill -0 "$qemu" 2>/dev/null || break
        sleep 0.5
    done
    if grep -q '^can-lab: guest up' "$out/console.log"; then
        set +e; wait "$qemu"; qemu_status=$?; set -e
    else
        echo "can-lab: KVM did not boot the guest in 30 s; TCG instead"
        kill "$qemu" 2>/dev/null || true
        wait "$qemu" 2>/dev/null || true
    fi
    wait "$follower" 2>/dev/null || true
fi
if [ -z "$qemu_status" ]; then
    echo "can-lab: TCG"
    boot -accel tcg -cpu max
    set +e; wait "$qemu"; qemu_status=$?; set -e
    wait "$follower" 2>/dev/null || true
fi
elapsed=$(($(date +%s) - started))
status=$(sed -n 's/^can-lab: exit \([0-9]*\).*/\1/p' "$out/console.log" | tr -d '\r' | tail -n 1)
if [ "$qemu_status" -eq 124 ] || [ "$qemu_status" -eq 137 ]; then
    echo "can-lab: the guest ran out of its $timeout s" >&2
    exit 124
fi
if [ -z "$status" ]; then
    echo "can-lab: the guest ended without an exit status (QEMU: $qemu_status); console in $out/console.log" >&2
    exit 125
fi
echo "can-lab: exit $status after $elapsed s"
exit "$status"
