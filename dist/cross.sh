#!/usr/bin/env bash
# dist/cross.sh: usmd on the SoC beside the FPGA core (docs/fpga-core.md,
# "usmd on the SoC"). From a fresh Debian machine with the Rust toolchain
# (rustup), gcc and python3, as root:
#   1. installs what is missing: the rustup targets, Debian's cross gcc and
#      libc for each, and qemu-user;
#   2. builds usmd, usm-fpga-emu (package usmd) and usmctl (package usmctl)
#      natively (the dev profile `cargo test --workspace` already built) and
#      usmd, usm-fpga-emu (and for armv7 usmctl) for each target (a cheaper
#      dev profile, see 2.), in target/<triple>/;
#   3. runs `usmd reproduce table2` and a 36 deg step (`usmd simulate --json
#      --csv`: every tick's state, shortest round-trip floats) natively and
#      under qemu-user, and fails with a diff unless every output is
#      byte-identical to x86_64's;
#   4. a usmd of each target under qemu-user, simulated motor, is moved
#      36 deg over shared memory (iceoryx2) by the native usmctl (aarch64)
#      or by the armv7 usmctl under qemu (armv7: see 4.).
# Idempotent; quiet on success but for a summary line. Log and outputs:
# target/cross/. CROSS_TARGETS="aarch64-unknown-linux-gnu ..." picks targets.
set -euo pipefail

cd "$(dirname "$0")/.."
started=$SECONDS
out=target/cross
mkdir -p "$out"
log=$out/cross.log
: >"$log"

fail() {
    echo "dist/cross.sh: FAILED: $1 (log: $log)" >&2
    tail -n 40 "$log" >&2
    exit 1
}
quiet() { "$@" >>"$log" 2>&1; }

read -r -a targets <<<"${CROSS_TARGETS:-aarch64-unknown-linux-gnu armv7-unknown-linux-gnueabihf}"
# Per target: Debian's GNU triple (gcc prefix and qemu's -L sysroot), the
# Debian architecture of its cross libc, and the qemu-user binary.
gnu_triple() {
    case $1 in
        aarch64-unknown-linux-gnu) echo aarch64-linux-gnu ;;
        armv7-unknown-linux-gnueabihf) echo arm-linux-gnueabihf ;;
    esac
}
deb_arch() {
    case $1 in
        aarch64-unknown-linux-gnu) echo arm64 ;;
        armv7-unknown-linux-gnueabihf) echo armhf ;;
    esac
}
qemu_of() {
    case $1 in
        aarch64-unknown-linux-gnu) echo qemu-aarch64 ;;
        armv7-unknown-linux-gnueabihf) echo qemu-arm ;;
    esac
}

for t in "${targets[@]}"; do
    case $t in
        aarch64-unknown-linux-gnu | armv7-unknown-linux-gnueabihf) ;;
        *) fail "unknown target '$t' (CROSS_TARGETS): aarch64-unknown-linux-gnu or armv7-unknown-linux-gnueabihf" ;;
    esac
done

# ---- 1. tools ---------------------------------------------------------------
command -v rustup >/dev/null || fail "no rustup (the targets' standard libraries come from it)"
installed=$(rustup target list --installed)
want_targets=()
missing=()
for t in "${targets[@]}"; do
    grep -qx "$t" <<<"$installed" || want_targets+=("$t")
    g=$(gnu_triple "$t")
    command -v "$g-gcc" >/dev/null || missing+=("gcc-$g")
    [ -e "/usr/$g/include/stdio.h" ] || missing+=("libc6-dev-$(deb_arch "$t")-cross")
    command -v "$(qemu_of "$t")" >/dev/null || missing+=(qemu-user)
done
if [ ${#want_targets[@]} -gt 0 ]; then
    quiet rustup target add "${want_targets[@]}" || fail "rustup target add ${want_targets[*]}"
fi
if [ ${#missing[@]} -gt 0 ]; then
    [ "$(id -u)" = 0 ] || fail "need root to apt-get install ${missing[*]}"
    quiet apt-get update -qq || fail "apt-get update"
    # shellcheck disable=SC2046 # word splitting wanted: one package a word
    DEBIAN_FRONTEND=noninteractive quiet apt-get install -y -qq \
        $(printf '%s\n' "${missing[@]}" | sort -u) || fail "apt-get install ${missing[*]}"
fi

# The linker and the C compiler per target (zstd-sys, under mcap, builds C).
for t in "${targets[@]}"; do
    g=$(gnu_triple "$t")
    upper=$(tr 'a-z-' 'A-Z_' <<<"$t")
    lower=${t//-/_}
    export "CARGO_TARGET_${upper}_LINKER=$g-gcc" "CC_${lower}=$g-gcc" "AR_${lower}=$g-ar"
done

# ---- 2. builds ----------------------------------------------------------------
# Natively: the dev profile that `cargo test --workspace` has already built
# (nothing to do in CI). For the targets: the dev profile unoptimised,
# without debug info or incremental data (the plain dev profile was past
# 1400 CPU-s for aarch64 and unfinished; dependencies at opt-level 1 took
# 1157 from scratch, at 0 385: docs/fpga-core.md).
# Rust floats are IEEE at every opt-level (no fast-math, no FMA contraction),
# so this compares the same source at another instruction set and another
# opt-level: a stricter check than the same profile, and a cheaper one.
cross_profile=(--config 'profile.dev.debug=false' --config 'profile.dev.opt-level=0'
    --config 'profile.dev.package."*".opt-level=0' --config 'profile.dev.package."*".debug=false')
declare -A build_s
build() { # triple or "native"
    local s=$SECONDS cmd=(cargo build --locked -p usmd)
    # usmctl of the target runs only for armv7 (4.); for a 64-bit target
    # the native one moves the daemon, and building it would cross-compile
    # zenoh (its remote mode) for nothing.
    if [ "$1" = armv7-unknown-linux-gnueabihf ]; then cmd+=(-p usmctl); fi
    if [ "$1" = native ]; then
        # The binaries `cargo test --workspace` builds (the same features):
        # nothing to do after the tests.
        cmd=(cargo test --locked --workspace --no-run)
    else
        # Without .ci/run's clippy-driver: the lints ran on the native
        # build, and some (unnecessary_cast) differ with the C types of
        # another target.
        cmd=(env -u RUSTC_WORKSPACE_WRAPPER -u CLIPPY_ARGS CARGO_INCREMENTAL=0
            "${cmd[@]}" --target "$1" "${cross_profile[@]}")
    fi
    quiet "${cmd[@]}" || fail "${cmd[*]}"
    build_s[$1]=$((SECONDS - s))
}
build native
for t in "${targets[@]}"; do build "$t"; done

# ---- 3. the same numbers ------------------------------------------------------------
# Each case: a name and usmd's arguments; `@` stands for its output dir.
cases=(
    "table2|reproduce table2"
    "step36|simulate --from 0.72deg --to 36deg --json --csv @/step36.csv"
)
run_cases() { # dir, then the command prefix (empty natively)
    local dir=$1 c name args
    shift
    mkdir -p "$dir"
    for c in "${cases[@]}"; do
        name=${c%%|*}
        args=${c#*|}
        args=${args//@/$dir}
        # shellcheck disable=SC2086 # args are words
        "$@" $args >"$dir/$name.out" 2>>"$log" || fail "usmd $args under ${*:-native}"
    done
}
usmd_of() { if [ "$1" = native ]; then echo target/debug/usmd; else echo "target/$1/debug/usmd"; fi; }
run_cases "$out/native" "$(usmd_of native)"
declare -A qemu_s
for t in "${targets[@]}"; do
    s=$SECONDS
    run_cases "$out/$t" "$(qemu_of "$t")" -L "/usr/$(gnu_triple "$t")" "$(usmd_of "$t")"
    qemu_s[$t]=$((SECONDS - s))
    for f in "$out/native"/*; do
        other=$out/$t/${f##*/}
        if ! cmp -s "$f" "$other"; then
            diff -u "$f" "$other" | head -n 40 >&2 || true
            fail "$t: ${f##*/} differs from x86_64's (diff above: - x86_64, + $t)"
        fi
    done
done

# ---- 4. over shared memory ------------------------------------------------------------
# A foreign-architecture usmd under qemu-user, simulated motor, own instance;
# a usmctl enables it and moves it 36 deg. For a 64-bit target that is the
# native x86_64 usmctl. For armv7 it is the armv7 usmctl under qemu too:
# iceoryx2 0.10's shared-memory layouts follow the pointer width, so an
# x86_64 usmctl cannot open a 32-bit usmd's services (it is refused with
# IsMarkedForDestruction); on a Zynq-7000 every process is armv7 anyway.
# Bounded waits; the daemon is stopped (SIGTERM, then SIGKILL) and its
# /dev/shm files removed on any exit.
daemon_pid=
instance=
cleanup() {
    if [ -n "$daemon_pid" ]; then
        kill -TERM "$daemon_pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$daemon_pid" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$daemon_pid" 2>/dev/null || true
        wait "$daemon_pid" 2>/dev/null || true
        daemon_pid=
    fi
    if [ -n "$instance" ]; then
        # iceoryx2's segments (usm_<instance>_*) and the instance's directory
        # (shm-schema: services.rs, instance_dir.rs); usmd removes them on
        # SIGTERM, this is for a daemon that had to be killed.
        rm -rf /dev/shm/usm_"${instance}"_* "/run/usm/$instance" "/tmp/usm-$(id -u)/$instance"
        instance=
    fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM
declare -A ipc_result ipc_client
for t in "${targets[@]}"; do
    instance=cross-${t%%-*}-$$
    qemu=("$(qemu_of "$t")" -L "/usr/$(gnu_triple "$t")")
    if [ "$t" = armv7-unknown-linux-gnueabihf ]; then
        usmctl=("${qemu[@]}" "target/$t/debug/usmctl" --instance "$instance")
        ipc_client[$t]="armv7 usmctl"
    else
        usmctl=(target/debug/usmctl --instance "$instance")
        ipc_client[$t]="x86_64 usmctl"
    fi
    # Unoptimised code under an emulator: its ticks often take longer than
    # the 1.024 ms period, which the supervisor would call a stalled loop.
    # That says nothing of the build; off for this run only.
    printf '[supervisor]\nmax_missed_periods = 0\n' >"$out/$t/usmd.toml"
    "${qemu[@]}" "$(usmd_of "$t")" --instance "$instance" --backend sim --config "$out/$t/usmd.toml" \
        >"$out/$t/daemon.log" 2>&1 &
    daemon_pid=$!
    up=
    for _ in $(seq 100); do # 30 s at most for the daemon to answer
        if timeout 10 "${usmctl[@]}" status >/dev/null 2>>"$out/$t/status.err"; then up=1; break; fi
        kill -0 "$daemon_pid" 2>/dev/null || break
        sleep 0.3
    done
    [ -n "$up" ] || {
        cat "$out/$t/daemon.log" >>"$log"
        tail -n 1 "$out/$t/status.err" >>"$log"
        fail "$t: usmd under ${qemu[0]} did not answer ${ipc_client[$t]} status in 30 s"
    }
    quiet timeout 20 "${usmctl[@]}" enable || fail "$t: usmctl enable"
    ipc_result[$t]=$(timeout 40 "${usmctl[@]}" setpoint 36deg --wait --timeout 30s 2>>"$log") \
        || { cat "$out/$t/daemon.log" >>"$log"; fail "$t: ${ipc_client[$t]} setpoint 36deg --wait"; }
    echo "$t: ${ipc_client[$t]}: ${ipc_result[$t]}" >>"$log"
    cleanup
done

summary=
for t in "${targets[@]}"; do
    summary+="; ${t%%-*}: build ${build_s[$t]} s, qemu runs ${qemu_s[$t]} s, identical, ${ipc_client[$t]} moved it 36 deg"
done
echo "dist/cross.sh: OK in $((SECONDS - started)) s (native build ${build_s[native]} s$summary)"
