#!/bin/sh
# Installs row-follow on the robot's Raspberry Pi: the binary, a drive
# configuration, a service user and the systemd unit. Run as root on the Pi:
#
#   sudo ./install.sh [BINARY] [CONFIG] [--enable]
#
# BINARY defaults to ./row-follow, CONFIG to ./terrasentia.toml (both next to
# where you run it from). An existing /etc/row-follow/drive.toml and
# /etc/default/row-follow are kept. The service is not started; --enable
# makes it start at every boot (in observe mode until ROW_FOLLOW_ARGS in
# /etc/default/row-follow says otherwise).
#
# ROOT=/some/dir installs into that folder instead of / and skips the user,
# group and systemctl steps (for trying the script out).
set -eu

ROOT=${ROOT:-}
here=$(cd "$(dirname "$0")" && pwd)
bin=./row-follow
config=./terrasentia.toml
enable=no
n=0
for arg in "$@"; do
    case "$arg" in
        --enable) enable=yes ;;
        -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
        *)
            n=$((n + 1))
            if [ "$n" -eq 1 ]; then bin=$arg; elif [ "$n" -eq 2 ]; then config=$arg; else
                echo "install.sh: unexpected argument $arg" >&2; exit 2
            fi ;;
    esac
done
[ -f "$bin" ] || { echo "install.sh: no binary at $bin (build it first, see docs/bring-up.md)" >&2; exit 2; }
[ -f "$config" ] || { echo "install.sh: no configuration at $config" >&2; exit 2; }
[ -f "$here/row-follow.service" ] || { echo "install.sh: row-follow.service is not next to this script" >&2; exit 2; }

install -d -m 0755 "$ROOT/usr/local/bin" "$ROOT/etc/row-follow" "$ROOT/etc/default" "$ROOT/etc/systemd/system"
install -m 0755 "$bin" "$ROOT/usr/local/bin/row-follow"
if [ -e "$ROOT/etc/row-follow/drive.toml" ]; then
    echo "keeping $ROOT/etc/row-follow/drive.toml"
else
    install -m 0644 "$config" "$ROOT/etc/row-follow/drive.toml"
fi
if [ -e "$ROOT/etc/default/row-follow" ]; then
    echo "keeping $ROOT/etc/default/row-follow"
else
    cat > "$ROOT/etc/default/row-follow" <<'ARGS'
# Extra arguments of `row-follow drive` in the row-follow service.
# --motors off: observe mode, both outputs held at neutral.
# --live 0.0.0.0:8765: live view for Foxglove (no authentication: robot network only).
# --record /var/lib/row-follow/last.mcap: record every run (overwritten at each start).
ROW_FOLLOW_ARGS="--motors off"
ARGS
fi
install -m 0644 "$here/row-follow.service" "$ROOT/etc/systemd/system/row-follow.service"

if [ -n "$ROOT" ]; then
    echo "installed under $ROOT (user, groups and systemd skipped)"
    exit 0
fi

if ! id row-follow >/dev/null 2>&1; then
    useradd --system --no-create-home --home-dir /var/lib/row-follow --shell /usr/sbin/nologin row-follow
fi
# Device access: gpio (GPIO and, on Raspberry Pi OS, /sys/class/pwm), i2c.
for g in gpio i2c; do
    getent group "$g" >/dev/null || groupadd --system "$g"
    usermod -a -G "$g" row-follow
done
install -d -o row-follow -g row-follow -m 0755 /var/lib/row-follow
systemctl daemon-reload
if [ "$enable" = yes ]; then
    systemctl enable row-follow.service
    echo "row-follow starts at the next boot (start it now with: sudo systemctl start row-follow)"
else
    echo "installed; start with: sudo systemctl start row-follow; at every boot: sudo systemctl enable row-follow"
fi
echo "first run: row-follow check --config /etc/row-follow/drive.toml"
