# Shell functions shared by the real-kernel tests that boot Debian's kernel
# under qemu-system-x86_64 with a busybox initramfs (tests/port_v4l2/vivid,
# tests/port_libcamera/vimc). Sourced (POSIX sh), not run.

# guest_require_qemu
#   Exits 77 (CTest's skip) when qemu-system-x86_64 is not installed.
guest_require_qemu() {
  if ! command -v qemu-system-x86_64 >/dev/null 2>&1; then
    echo "SKIP: qemu-system-x86_64 not installed (apt-get install qemu-system-x86)"
    exit 77
  fi
}

# guest_copy_modules MODULES_DIR DEST_DIR MODULE...
#   Copies each MODULE (name without .ko) found under MODULES_DIR to
#   DEST_DIR/MODULE.ko, decompressed; fails naming the first one missing.
guest_copy_modules() {
  _modules=$1
  _dest=$2
  shift 2
  for _m in "$@"; do
    _f=$(find "$_modules" -name "$_m.ko" -o -name "$_m.ko.xz" -o -name "$_m.ko.zst" | head -n 1)
    if [ -z "$_f" ]; then
      echo "make-initramfs: module $_m not found under $_modules" >&2
      return 1
    fi
    case $_f in
      *.ko.xz) xz -dc "$_f" > "$_dest/$_m.ko" ;;
      *.ko.zst) zstd -dc "$_f" > "$_dest/$_m.ko" ;;
      *) cp "$_f" "$_dest/$_m.ko" ;;
    esac
  done
}

# guest_exit LOG NAME
#   Returns 0 if the guest printed NAME=0 (its /init's report of a
#   program's exit code), 1 otherwise, saying why.
guest_exit() {
  _code=$(tr -d '\r' <"$1" | sed -n "s/^$2=\([0-9]*\)\$/\1/p" | tail -n 1)
  if [ -z "$_code" ]; then
    echo "FAIL: the guest never reported $2"
    return 1
  fi
  if [ "$_code" != 0 ]; then
    echo "FAIL: $2=$_code"
    return 1
  fi
}

# guest_boot VMLINUZ INITRD LOG TAG
#   Boots the guest (TCG: no KVM needed; -no-reboot: the guest's poweroff,
#   or a panic, ends qemu; a 600 s timeout guards a guest that hangs),
#   prints its console lines without the serial console's carriage returns
#   and escape sequences, and returns guest_exit LOG PIRFNAV_<TAG>_EXIT:
#   whether the capture test passed.
guest_boot() {
  _start=$(date +%s)
  _qemu=0
  timeout 600 qemu-system-x86_64 -accel tcg -m 512 -smp 1 -nographic \
    -no-reboot -kernel "$1" -initrd "$2" \
    -append "console=ttyS0 quiet panic=-1" </dev/null >"$3" 2>&1 || _qemu=$?
  _end=$(date +%s)
  tr -d '\r' <"$3" | sed 's/\x1b\[[0-9;?]*[a-zA-Z]//g; s/\x1bc//g' | grep -vE '^\s*$' |
    grep -vE '^(SeaBIOS|iPXE|Press Ctrl-B|Booting|Machine UUID)' || true
  echo "qemu exit $_qemu after $((_end - _start)) s"
  guest_exit "$3" "PIRFNAV_$4_EXIT"
}
