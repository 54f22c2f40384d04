# Print an optspec for argparse to handle cmd's options that are independent of any subcommand.
function __fish_usmctl_global_optspecs
    string join \n instance= connect= zenoh-config= host= h/help V/version
end

function __fish_usmctl_needs_command
    # Figure out if the current invocation already has a command.
    set -l cmd (commandline -opc)
    set -e cmd[1]
    argparse -s (__fish_usmctl_global_optspecs) -- $cmd 2>/dev/null
    or return
    if set -q argv[1]
        # Also print the command, so this can be used to figure out what it is.
        echo $argv[1]
        return 1
    end
    return 0
end

function __fish_usmctl_using_subcommand
    set -l cmd (__fish_usmctl_needs_command)
    test -z "$cmd"
    and return 1
    contains -- $cmd[1] $argv
end

complete -c usmctl -n "__fish_usmctl_needs_command" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_needs_command" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_needs_command" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_needs_command" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_needs_command" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_needs_command" -s V -l version -d 'Print version'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "list" -d 'The axes there are: this host\'s, or (--connect) every reachable host\'s'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "setpoint" -d 'Step to a position (36deg, 0.1rev, 1000counts, …): the paper\'s unprofiled setpoint'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "move" -d 'Profiled move with velocity, acceleration and jerk limits (S-curve or trapezoid)'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "stop" -d 'Slow to rest within the [motion] limits, then hold (the drive stays on)'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "home" -d 'Find the reference mark (index, home or limit switch) and set the position from it'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "track" -d 'Follow the loop\'s wave generator: a sine or triangle about a centre'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "set" -d 'Change gains, the law or the motion defaults while the axis runs'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "get" -d 'The values in force of what `set` may change'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "status" -d 'Print the newest state once'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "watch" -d 'Live view of the axis; Ctrl-C to leave'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "stats" -d 'Loop timing: wake-up latency and execution-time percentiles, histogram'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "doctor" -d 'Real-time self-check: kernel, scheduling, memory lock, CPU, cgroup'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "enable" -d 'Drive on: closed-loop control holding the present position'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "disable" -d 'Drive off, phase 0'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "reset" -d 'Leave a latched fault (its cause is shown first); the drive stays off'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "events" -d 'Changes of mode and fault, with their reasons (the last 16; --follow for new ones)'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "foxglove" -d 'Serve the live view to Foxglove (WebSocket): states, events, stats, doctor'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "record" -d 'Record the daemon\'s state, snapshots and commands to MCAP'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "replay" -d 'Publish a recording at its pace, or re-execute it (--verify)'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "plot" -d 'Draw a recording: position, phase, θ, tick timing'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "recover" -d 'Rewrite the readable part of an unfinished recording'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "completions" -d 'Print a shell completion script (bash, zsh, fish, …)'
complete -c usmctl -n "__fish_usmctl_needs_command" -f -a "help" -d 'Print this message or the help of the given subcommand(s)'
complete -c usmctl -n "__fish_usmctl_using_subcommand list" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand list" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand list" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand list" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand list" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l timeout -d 'Give up waiting after this long (e.g. 10s, 500ms)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l hold -d 'How long the position must stay within ±1 count (e.g. 100ms)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l relative -d 'Move by POS from the present setpoint instead of to POS'
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -l wait -d 'Block until the position has held within ±1 count of the setpoint for the hold time, then print how long it took and the final error'
complete -c usmctl -n "__fish_usmctl_using_subcommand setpoint" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l velocity -d 'Speed limit, e.g. 50deg/s (default: [motion] velocity_deg_per_s)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l acceleration -d 'Acceleration limit, e.g. 500deg/s2 (default: [motion] acceleration_deg_per_s2)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l jerk -d 'Jerk limit, e.g. 20000deg/s3; an S-curve (default: [motion], whose shape may be a trapezoid)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l timeout -d 'Give up waiting after this long (e.g. 10s, 500ms)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l relative -d 'Move by POS from the present target instead of to POS'
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -l wait -d 'Block until the daemon reports the axis on target, then print the move time and the final error'
complete -c usmctl -n "__fish_usmctl_using_subcommand move" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand stop" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand stop" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand stop" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand stop" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand stop" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l method -d 'index, home-switch, limit-negative, limit-positive or here (default: [homing] method)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l velocity -d 'Search speed, e.g. 20deg/s (default: [homing] search_velocity_deg_per_s)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l timeout -d 'Give up waiting after this long (e.g. 60s)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -l wait -d 'Block until homing has ended; fail with its reason if it did not reference the axis'
complete -c usmctl -n "__fish_usmctl_using_subcommand home" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l amplitude -d 'Half the peak-to-peak swing, with a unit: 10deg, 0.1rev, 200counts' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l frequency -d 'Frequency, e.g. 1Hz or 0.5hz (0.01 to 50 Hz)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l offset -d 'The wave\'s centre (default: the present target)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l cycles -d 'Run this many whole cycles, ending at the wave\'s lowest point' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l duration -d 'Run this long (default: until `usmctl stop`)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l timeout -d 'Give up waiting this long after the wave should have ended' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -l wait -d 'Block until the wave is over and print the tracking error (needs --cycles or --duration)'
complete -c usmctl -n "__fish_usmctl_using_subcommand track" -s h -l help -d 'Print help (see more with \'--help\')'
complete -c usmctl -n "__fish_usmctl_using_subcommand set" -l timeout -d 'Give up waiting for the loop to apply the change after this long' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand set" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand set" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand set" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand set" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand set" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand get" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand get" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand get" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand get" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand get" -l json -d 'Print one JSON object ({"controller": {…}, "motion": {…}})'
complete -c usmctl -n "__fish_usmctl_using_subcommand get" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand status" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand status" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand status" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand status" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand status" -l json -d 'One JSON object instead of text'
complete -c usmctl -n "__fish_usmctl_using_subcommand status" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand watch" -l interval -d 'Time between refreshes (e.g. 100ms, 1s)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand watch" -l count -d 'Stop after this many refreshes (default: until Ctrl-C)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand watch" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand watch" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand watch" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand watch" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand watch" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand stats" -l window -d 'Statistics over the next DURATION (e.g. 10s, 1min) instead of since start' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand stats" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand stats" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand stats" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand stats" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand stats" -l json -d 'One JSON object instead of text'
complete -c usmctl -n "__fish_usmctl_using_subcommand stats" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand doctor" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand doctor" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand doctor" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand doctor" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand doctor" -l json -d 'One JSON object instead of text'
complete -c usmctl -n "__fish_usmctl_using_subcommand doctor" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand enable" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand enable" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand enable" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand enable" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand enable" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand disable" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand disable" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand disable" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand disable" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand disable" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand reset" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand reset" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand reset" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand reset" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand reset" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand events" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand events" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand events" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand events" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand events" -l json -d 'One JSON object per line instead of text'
complete -c usmctl -n "__fish_usmctl_using_subcommand events" -l follow -d 'Keep printing new events until Ctrl-C'
complete -c usmctl -n "__fish_usmctl_using_subcommand events" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -l bind -d 'Address and port to serve on; 0.0.0.0:8765 opens it to every host that reaches this one, port 0 takes a free port' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -l rate -d 'States per second to send (default: every tick, 976.6 per second)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -l allow-commands -d 'Accept setpoint, move, stop, enable, disable, reset and snapshot from viewers (refused otherwise). Anyone who reaches the port can then move the axis'
complete -c usmctl -n "__fish_usmctl_using_subcommand foxglove" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand record" -l duration -d 'Stop after this long (e.g. 3s, 10min is 600s); until Ctrl-C without it' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand record" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand record" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand record" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand record" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand record" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l rate -d 'Playback speed: 2 plays twice as fast' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l set -d 'With --verify: re-run with a changed controller setting (e.g. kp=4); repeatable' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l loop -d 'Start over at the end (sequence numbers keep counting up)'
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l verify -d 'Re-execute the recording through the controller instead of publishing it'
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -l json -d 'With --verify: print one JSON object'
complete -c usmctl -n "__fish_usmctl_using_subcommand replay" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand plot" -s o -l output -d 'The figure to write: .png or .svg' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand plot" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand plot" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand plot" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand plot" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand plot" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand recover" -s o -l output -d 'Where to write the complete one' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand recover" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand recover" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand recover" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand recover" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand recover" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand completions" -l instance -d 'Instance (axis) to talk to' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand completions" -l connect -d 'Reach the axes through a usm-gateway (tcp/HOST:PORT, docs/remote.md) instead of this host\'s shared memory' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand completions" -l zenoh-config -d 'A zenoh configuration (json5) for the remote connection: endpoints, TLS, user and password (--connect replaces its endpoints)' -r -F
complete -c usmctl -n "__fish_usmctl_using_subcommand completions" -l host -d 'The host of the instance, when several reachable hosts have one of that name (remote only)' -r
complete -c usmctl -n "__fish_usmctl_using_subcommand completions" -s h -l help -d 'Print help'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "list" -d 'The axes there are: this host\'s, or (--connect) every reachable host\'s'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "setpoint" -d 'Step to a position (36deg, 0.1rev, 1000counts, …): the paper\'s unprofiled setpoint'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "move" -d 'Profiled move with velocity, acceleration and jerk limits (S-curve or trapezoid)'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "stop" -d 'Slow to rest within the [motion] limits, then hold (the drive stays on)'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "home" -d 'Find the reference mark (index, home or limit switch) and set the position from it'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "track" -d 'Follow the loop\'s wave generator: a sine or triangle about a centre'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "set" -d 'Change gains, the law or the motion defaults while the axis runs'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "get" -d 'The values in force of what `set` may change'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "status" -d 'Print the newest state once'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "watch" -d 'Live view of the axis; Ctrl-C to leave'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "stats" -d 'Loop timing: wake-up latency and execution-time percentiles, histogram'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "doctor" -d 'Real-time self-check: kernel, scheduling, memory lock, CPU, cgroup'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "enable" -d 'Drive on: closed-loop control holding the present position'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "disable" -d 'Drive off, phase 0'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "reset" -d 'Leave a latched fault (its cause is shown first); the drive stays off'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "events" -d 'Changes of mode and fault, with their reasons (the last 16; --follow for new ones)'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "foxglove" -d 'Serve the live view to Foxglove (WebSocket): states, events, stats, doctor'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "record" -d 'Record the daemon\'s state, snapshots and commands to MCAP'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "replay" -d 'Publish a recording at its pace, or re-execute it (--verify)'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "plot" -d 'Draw a recording: position, phase, θ, tick timing'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "recover" -d 'Rewrite the readable part of an unfinished recording'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "completions" -d 'Print a shell completion script (bash, zsh, fish, …)'
complete -c usmctl -n "__fish_usmctl_using_subcommand help; and not __fish_seen_subcommand_from list setpoint move stop home track set get status watch stats doctor enable disable reset events foxglove record replay plot recover completions help" -f -a "help" -d 'Print this message or the help of the given subcommand(s)'
