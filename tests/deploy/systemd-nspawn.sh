#!/usr/bin/env bash
# The .deb under a real systemd: a minimal Debian tree (mmdebstrap) booted
# with systemd-nspawn, the package installed with dpkg, usmd.service started,
# driven with usmctl, stalled until the watchdog restarts it, and stopped.
#
#   sudo tests/deploy/systemd-nspawn.sh target/debian/usmd_<version>_<arch>.deb
#
# Prints one `ok: …` line per check; a failure is one `FAIL: …` line saying
# what did not happen (then the journal and the boot log), exit 1. Exit 77
# with a `skipped: …` line when this machine cannot run it (not root, no
# mmdebstrap or systemd-nspawn). USM_DEPLOY_TREE=DIR boots an existing tree
# instead of building one (nspawn --ephemeral: the tree is left as it was).
# The container, its mounts and processes are torn down on every exit.
set -eEuo pipefail

DEB=${1:?usage: $0 PATH/TO/usmd_VERSION_ARCH.deb}
# The deb's binaries link against this machine's libc: same release inside.
SUITE=${USM_DEPLOY_SUITE:-$(. /etc/os-release && echo "${VERSION_CODENAME:-bookworm}")}
MACHINE=${USM_DEPLOY_MACHINE:-usm-deploy-$$-${RANDOM}}
# Deadlines (seconds); generous, they catch hangs and measure nothing.
MMDEBSTRAP_LIMIT=900
BOOT_LIMIT=120
COMMAND_LIMIT=60
RESTART_LIMIT=60
SHUTDOWN_LIMIT=30

say() { printf '%s\n' "$*"; }
skip() { say "skipped: $*"; exit 77; }

[ "$(id -u)" = 0 ] || skip "not root (systemd-nspawn needs root)"
for tool in mmdebstrap systemd-nspawn nsenter timeout; do
  command -v "$tool" >/dev/null 2>&1 \
    || skip "$tool not found (apt-get install mmdebstrap systemd-container)"
done
[ -f "$DEB" ] || { say "FAIL: no package at $DEB (cargo deb -p usmd builds it)"; exit 1; }
command -v unshare >/dev/null 2>&1 || skip "unshare not found (util-linux)"

# The rest runs as PID 1 of a PID namespace of its own: nothing it starts
# (mmdebstrap, systemd-nspawn, the container) outlives it, even if it is
# killed outright (--kill-child: unshare's death kills it, and the death of
# a namespace's PID 1 kills everything in the namespace). The container's
# systemd cannot be left running by a teardown that came too early either.
if [ -z "${USM_DEPLOY_MACHINE:-}" ]; then
  USM_DEPLOY_MACHINE=$MACHINE exec unshare --pid --fork --kill-child --mount-proc \
    bash "$0" "$@"
fi

WORK=$(mktemp -d "${TMPDIR:-/tmp}/usm-deploy.XXXXXX")
BOOT_LOG="$WORK/boot.log"
NSPAWN_PID=""
LEADER=""

# Ends the container: SIGTERM makes nspawn shut the booted systemd down in
# order; past the deadline the container's PID 1 and nspawn are killed (the
# kernel then kills everything in the container's PID namespace). nspawn's
# mounts live in its own mount namespace and go with it.
teardown() {
  local status=$?
  trap - EXIT INT TERM ERR
  if [ -n "$NSPAWN_PID" ] && kill -0 "$NSPAWN_PID" 2>/dev/null; then
    kill -TERM "$NSPAWN_PID" 2>/dev/null || true
    local waited=0
    while kill -0 "$NSPAWN_PID" 2>/dev/null && [ $waited -lt $((SHUTDOWN_LIMIT * 5)) ]; do
      sleep 0.2
      waited=$((waited + 1))
    done
    if kill -0 "$NSPAWN_PID" 2>/dev/null; then
      say "warning: container $MACHINE did not shut down in ${SHUTDOWN_LIMIT}s; killing it"
      [ -n "$LEADER" ] && kill -KILL "$LEADER" 2>/dev/null || true
      kill -KILL "$NSPAWN_PID" 2>/dev/null || true
    fi
    wait "$NSPAWN_PID" 2>/dev/null || true
  fi
  # nspawn's hand-over directory for this machine (left when /run is no tmpfs).
  rmdir "/run/systemd/nspawn/propagate/$MACHINE" 2>/dev/null || true
  rm -rf --one-file-system "$WORK"
  exit "$status"
}
trap teardown EXIT
# A step without its own `|| fail` still fails in one line (in a command
# substitution only the subshell ends; the line that ran it then fails).
trap 'rc=$?; [ "$BASH_SUBSHELL" -gt 0 ] && exit $rc; fail "line $LINENO: \`$BASH_COMMAND\` exited $rc"' ERR
trap 'say "FAIL: interrupted (SIGINT)"; exit 130' INT
trap 'say "FAIL: interrupted (SIGTERM)"; exit 143' TERM

# A command inside the container: every namespace of its PID 1 (so
# systemctl, journalctl and usmctl see what the container's services see),
# a clean environment, bounded in time.
in_container() {
  timeout --kill-after=5 "$COMMAND_LIMIT" \
    nsenter --target "$LEADER" --all -- \
    env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 "$@"
}

# usmctl as the usmd user: iceoryx2's shared memory is owner-only.
usmctl_as_usmd() {
  in_container runuser -u usmd -- usmctl "$@"
}

show() { in_container systemctl show --value -p "$1" usmd.service; }

# What the journal holds for usmd.service (optionally only from one PID),
# as text: grepping it then cannot break a pipe under pipefail.
unit_journal() {
  in_container journalctl --no-pager -o cat -u usmd.service ${1:+"_PID=$1"} 2>&1 || true
}

diagnose() {
  say "--- systemctl status usmd"
  in_container systemctl status --no-pager --full --lines=0 usmd.service 2>&1 || true
  say "--- journalctl -u usmd"
  in_container journalctl --no-pager -o short-monotonic -u usmd.service 2>&1 | tail -n 40 || true
  say "--- boot log (tail)"
  tail -n 30 "$BOOT_LOG" 2>/dev/null || true
}

fail() {
  say "FAIL: $*"
  [ -n "$LEADER" ] && diagnose
  exit 1
}

# Waits until `$@` succeeds, at most $1 seconds.
wait_until() {
  local limit=$1
  shift
  local deadline=$((SECONDS + limit))
  until "$@"; do
    [ $SECONDS -lt $deadline ] || return 1
    sleep 0.5
  done
}

# 1. The tree.
if [ -n "${USM_DEPLOY_TREE:-}" ]; then
  TREE=$USM_DEPLOY_TREE
  EPHEMERAL=(--ephemeral)
  say "ok: using the tree $TREE (ephemeral copy)"
else
  TREE="$WORK/tree"
  EPHEMERAL=()
  started=$SECONDS
  timeout --kill-after=10 "$MMDEBSTRAP_LIMIT" \
    mmdebstrap --variant=minbase --include=systemd,systemd-sysv,dbus \
    "$SUITE" "$TREE" >"$WORK/mmdebstrap.log" 2>&1 \
    || { tail -n 20 "$WORK/mmdebstrap.log"; fail "mmdebstrap did not build a $SUITE tree"; }
  say "ok: mmdebstrap built a minbase $SUITE tree with systemd in $((SECONDS - started))s"
fi

# 2. Boot. --register=no --keep-unit: no systemd-machined or host systemd is
# needed (there may be none), so the container is ours to end by PID rather
# than by machinectl. CAP_IPC_LOCK is not in nspawn's default set; see the
# drop-in below for why the unit needs it here.
systemd-nspawn --quiet --register=no --keep-unit "${EPHEMERAL[@]}" \
  --directory="$TREE" --machine="$MACHINE" --private-network \
  --capability=CAP_IPC_LOCK --bind-ro="$(realpath "$DEB"):/mnt/usmd.deb" \
  --setenv=SYSTEMD_LOG_COLOR=0 --console=read-only --boot </dev/null >"$BOOT_LOG" 2>&1 &
NSPAWN_PID=$!

container_init() {
  kill -0 "$NSPAWN_PID" 2>/dev/null || fail "systemd-nspawn exited while booting $MACHINE"
  local child
  for child in $(cat "/proc/$NSPAWN_PID/task/$NSPAWN_PID/children" 2>/dev/null || true); do
    if [ "$(cat "/proc/$child/comm" 2>/dev/null)" = systemd ]; then
      LEADER=$child
      return 0
    fi
  done
  return 1
}
wait_until "$BOOT_LIMIT" container_init || fail "systemd did not start as PID 1 of $MACHINE"
booted() {
  local state
  state=$(in_container systemctl is-system-running 2>/dev/null || true)
  [ "$state" = running ] || [ "$state" = degraded ]
}
wait_until "$BOOT_LIMIT" booted || fail "$MACHINE did not finish booting"
say "ok: $MACHINE booted ($(in_container systemctl is-system-running || true))"

# 3. Install.
in_container dpkg -i /mnt/usmd.deb >"$WORK/dpkg.log" 2>&1 \
  || { cat "$WORK/dpkg.log"; fail "dpkg -i did not install $(basename "$DEB")"; }
in_container id usmd >/dev/null || fail "the package did not create the usmd user"
in_container test -d /run/usm || fail "the package did not create /run/usm (tmpfiles.d)"
say "ok: dpkg -i installed $(basename "$DEB"), user usmd exists"

# Test-only: this container cannot have what the unit asks for. The hard
# RLIMIT_RTPRIO and RLIMIT_MEMLOCK here are 0 and 8 MiB and root lacks
# CAP_SYS_RESOURCE, so systemd cannot raise them to the unit's
# LimitRTPRIO=99 / LimitMEMLOCK=infinity (it sets them as close as it can,
# 0 and 8 MiB, and says nothing). On a real host those limits are what lets
# the unprivileged usmd take SCHED_FIFO and mlockall, with no capability;
# here the two capabilities do that job instead, and the rest of the unit
# is unchanged.
in_container mkdir -p /etc/systemd/system/usmd.service.d
in_container sh -c 'cat > /etc/systemd/system/usmd.service.d/test.conf' <<'EOF'
# systemd-nspawn test only: replaces LimitRTPRIO=/LimitMEMLOCK=, which this
# container cannot grant, by the capabilities that do the same.
[Service]
CapabilityBoundingSet=CAP_SYS_NICE CAP_IPC_LOCK
AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK
EOF
in_container systemctl daemon-reload

# 4. Start: Type=notify, so `systemctl start` returns once READY=1 came.
in_container systemctl start usmd.service || fail "systemctl start usmd did not succeed (no READY=1?)"
[ "$(in_container systemctl is-active usmd.service)" = active ] || fail "usmd.service is not active after start"
status_text=$(show StatusText)
case "$status_text" in
  *"instance 'default'"*) ;;
  *) fail "usmd.service has no READY=1 status text (StatusText='$status_text')" ;;
esac
first_pid=$(show MainPID)
say "ok: usmd.service active through READY=1 (MainPID $first_pid, StatusText: $status_text)"

# 5. usmctl as the usmd user.
usmctl_as_usmd status >"$WORK/status.txt" 2>&1 \
  || { cat "$WORK/status.txt"; fail "usmctl status as usmd did not answer"; }
say "ok: usmctl status answered as user usmd"
move=$(usmctl_as_usmd setpoint 36deg --wait 2>&1) || fail "usmctl setpoint 36deg --wait did not succeed: $move"
reached=$(grep -m1 'reached 1000 counts' <<<"$move" || true)
[ -n "$reached" ] || fail "usmctl setpoint 36deg --wait did not reach 1000 counts: $move"
say "ok: usmctl setpoint 36deg --wait: $reached"
# Past WatchdogSec=2s several times over: systemd accepted the pings.
sleep 5
[ "$(show NRestarts)" = 0 ] && [ "$(show MainPID)" = "$first_pid" ] \
  || fail "usmd.service was restarted while its loop ticked (NRestarts $(show NRestarts))"
say "ok: still the same usmd after 5s (watchdog pings accepted)"
# --require-rt already makes a start without real time fail; this says what
# the loop got under the unit's sandbox.
doctor=$(usmctl_as_usmd doctor 2>&1 || true)
for check in "loop scheduling" "memory lock"; do
  line=$(grep -m1 -E "^OK +$check" <<<"$doctor" || true)
  [ -n "$line" ] || fail "usmctl doctor does not say OK for $check: $(grep -m1 "$check" <<<"$doctor" || echo "no such line")"
  say "ok: usmctl doctor: $(tr -s ' ' <<<"$line")"
done

# 5b. usm-gateway.service as shipped (/etc/usm/gateway.json5: localhost
# only), reached by a remote-mode usmctl; doctor judges its exposure.
in_container systemctl start usm-gateway.service || fail "systemctl start usm-gateway did not succeed"
remote=""
for _ in $(seq 100); do
  remote=$(usmctl_as_usmd --connect tcp/127.0.0.1:7447 status 2>&1) && break
  sleep 0.2
done
grep -q "instance default .*mode enabled" <<<"$remote" \
  || fail "usmctl --connect tcp/127.0.0.1:7447 status did not answer through usm-gateway: $remote ($(in_container journalctl -u usm-gateway --no-pager -n 5 2>&1 | tr '\n' ' '))"
say "ok: usm-gateway.service as shipped: usmctl --connect tcp/127.0.0.1:7447 status answered"
line=$(usmctl_as_usmd doctor 2>&1 | grep -m1 -E "^(OK|WARN) +gateway" || true)
case "$line" in
  OK*) say "ok: usmctl doctor: $(tr -s ' ' <<<"$line")" ;;
  *) fail "usmctl doctor does not say OK for the shipped gateway: ${line:-no gateway line}" ;;
esac

# 6. The watchdog. SIGSTOP to the loop thread's tid stops the whole process
# (kill(2) with a tid is process-directed, and a stop is group-wide), so no
# WATCHDOG=1 comes; systemd then aborts it and Restart=on-failure starts a
# new one. (The loop thread stalled alone, with the main thread running,
# stops the pings too: tests/tests/systemd_notify.rs.)
loop_tid=""
for task in $(in_container sh -c "ls /proc/$first_pid/task"); do
  if [ "$(in_container cat "/proc/$first_pid/task/$task/comm" 2>/dev/null)" = usmd-loop ]; then
    loop_tid=$task
  fi
done
[ -n "$loop_tid" ] || fail "usmd (pid $first_pid) has no thread named usmd-loop"
# (No /bin/kill in minbase: the shell's.)
in_container sh -c 'kill -STOP "$1"' sh "$loop_tid" || fail "kill -STOP $loop_tid did not succeed"
restarted() {
  local pid restarts
  pid=$(show MainPID || true)
  restarts=$(show NRestarts || true)
  [ "${restarts:-0}" -ge 1 ] && [ -n "$pid" ] && [ "$pid" != 0 ] && [ "$pid" != "$first_pid" ] \
    && [ "$(in_container systemctl is-active usmd.service || true)" = active ]
}
wait_until "$RESTART_LIMIT" restarted \
  || fail "the watchdog did not restart usmd.service within ${RESTART_LIMIT}s after SIGSTOP of thread $loop_tid"
second_pid=$(show MainPID)
grep -q 'Watchdog timeout' <<<"$(unit_journal)" \
  || fail "the journal has no 'Watchdog timeout' line for usmd.service"
say "ok: watchdog restarted usmd.service after SIGSTOP of usmd-loop (tid $loop_tid): MainPID $first_pid -> $second_pid, NRestarts $(show NRestarts)"
# The new usmd saw that the old one died and starts with the drive off.
safe_mode() {
  grep -q 'safe mode' <<<"$(unit_journal "$second_pid")"
}
wait_until 10 safe_mode || fail "the restarted usmd did not say it starts in safe mode"
# The "mode" of `usmctl status --json` (no jq in minbase).
mode() {
  local json
  json=$(usmctl_as_usmd status --json 2>/dev/null || true)
  grep -oE '"mode": ?"[a-z_]+"' <<<"$json" | grep -oE '[a-z_]+"$' | tr -d '"' || true
}
[ "$(mode)" = disabled ] || fail "the restarted usmd is in mode '$(mode)', not disabled (safe mode)"
usmctl_as_usmd enable >/dev/null 2>&1 || fail "usmctl enable after the restart did not succeed"
drive_on() { [ "$(mode)" = enabled ]; }
wait_until 10 drive_on || fail "usmctl enable did not switch the drive on (mode '$(mode)')"
say "ok: the restarted usmd started in safe mode (drive off); usmctl enable switched the drive on"

# 7. Stop: SIGTERM, the loop switches the drive off, usmd exits 0.
in_container systemctl stop usmd.service || fail "systemctl stop usmd did not succeed"
state=$(in_container systemctl is-active usmd.service || true)
[ "$state" = inactive ] || fail "usmd.service is $state after stop, not inactive"
[ "$(show Result)" = success ] || fail "usmd.service stopped with result $(show Result), not success (exit 0)"
drive_off=$(grep -m1 'usmd stopped: drive off' <<<"$(unit_journal "$second_pid")" || true)
[ -n "$drive_off" ] || fail "usmd (pid $second_pid) logged no 'usmd stopped: drive off' line at stop"
say "ok: systemctl stop: inactive, exit 0, journal: $drive_off"
say "ok: all deployment checks passed"
