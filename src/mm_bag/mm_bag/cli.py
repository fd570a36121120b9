"""``mm-bag``: ``info``, ``export`` and ``play`` for recorded bags (reference: docs/mm_bag.md).

Exit status: 0 done (problems in a partly readable file are reported on stderr, one line each,
and what can be read is used); 1 the bag cannot be read; 2 bad arguments.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import threading

from .bag import Bag, BagError

PROG = 'mm-bag'


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f'{self.prog}: error: {message}\n')


def _nonneg(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if v != v or v < 0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {text}')
    return v


def _positive(text: str) -> float:
    v = _nonneg(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text}')
    return v


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description='Inspect, export and play recorded MCAP bags '
                '(docs/mm_bag.md).')
    sub = p.add_subparsers(dest='command', required=True, parser_class=_Parser)

    i = sub.add_parser('info', help='what a bag holds')
    i.add_argument('bag', help='an .mcap file, a run directory or a rosbag2 directory')
    i.add_argument('--json', action='store_true', help='print the information as JSON')

    e = sub.add_parser('export', help='topics to CSV files')
    e.add_argument('bag')
    e.add_argument('--topics', nargs='+', metavar='T', help='topics to export (default: all)')
    e.add_argument('--csv', required=True, metavar='DIR', help='directory for <topic>.csv')

    pl = sub.add_parser('play', help='publish the recorded messages')
    pl.add_argument('bag')
    pl.add_argument('-r', '--rate', type=_positive, default=1.0,
                    help='playback rate (bag time per wall time; default 1.0)')
    pl.add_argument('-l', '--loop', action='store_true', help='start over after the end')
    pl.add_argument('--topics', nargs='+', metavar='T', help='play only these topics')
    pl.add_argument('-e', '--regex', help='play the topics matching this regex')
    pl.add_argument('-x', '--exclude', '--exclude-regex', dest='exclude', metavar='REGEX',
                    help='do not play the topics matching this regex')
    pl.add_argument('-m', '--remap', nargs='+', default=[], metavar='FROM:=TO',
                    help='publish recorded topic FROM on TO')
    pl.add_argument('--start-offset', type=_nonneg, default=0.0, metavar='S',
                    help='start S seconds after the bag\'s first message')
    pl.add_argument('--playback-duration', type=_number, default=-1.0, metavar='S',
                    help='play S seconds of bag time (negative: to the end)')
    pl.add_argument('-d', '--delay', type=_nonneg, default=0.0, metavar='S',
                    help='wait S wall seconds before playing')
    pl.add_argument('--clock', type=_positive, nargs='?', const=40.0, default=None,
                    metavar='HZ', help='publish /clock (bag time) at HZ (default 40 when given)')
    pl.add_argument('--follow-clock', type=_nonneg, nargs='?', const=0.0, default=None,
                    metavar='LEAD', help='play on the graph\'s /clock (a simulation\'s): a '
                    'message goes out once /clock + LEAD seconds (default 0) reaches its '
                    'log time')
    pl.add_argument('--qos-profile-overrides-path', metavar='FILE',
                    help='QoS per topic, rosbag2 YAML form')
    pl.add_argument('-p', '--start-paused', action='store_true', help='start paused')
    pl.add_argument('--disable-keyboard-controls', action='store_true',
                    help='no key controls and no status line even on a terminal')
    pl.add_argument('--node-name', default=None, help='player node name (mm_bag_player)')
    return p


def _split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    if '--ros-args' in argv:
        k = argv.index('--ros-args')
        return argv[:k], argv[k:]
    return argv, []


def _err(text: str) -> None:
    print(f'{PROG}: {text}', file=sys.stderr, flush=True)


def _open(path, **kwargs) -> Bag:
    bag = Bag(path, **kwargs)
    for problem in bag.problems:
        _err(f'warning: {problem}')
    return bag


def cmd_info(args) -> int:
    from .info import format_info, info_dict
    bag = _open(args.bag, with_data=False)
    d = info_dict(bag)
    print(json.dumps(d, indent=2, default=str) if args.json else format_info(d))
    return 0


def cmd_export(args) -> int:
    from .export import export_csv
    bag = _open(args.bag, topics=args.topics)
    if args.topics:
        missing = [t for t in args.topics if t not in bag.topics]
        for t in missing:
            _err(f'{t}: not in {args.bag} (topics: {", ".join(sorted(bag.topics))})')
    try:
        written = export_csv(bag, args.csv, args.topics, log=_err)
    except OSError as exc:
        _err(f'{args.csv}: {exc.strerror or exc}')
        return 1
    for topic, path in written.items():
        print(f'{topic} -> {path} ({bag.topics[topic].count} rows)')
    return 0


def play_options(args):
    """argparse namespace -> PlayOptions (OptionError / OSError on bad values or files)."""
    from .player import PlayOptions, load_qos_overrides, parse_remap
    overrides = {}
    if args.qos_profile_overrides_path:
        overrides = load_qos_overrides(args.qos_profile_overrides_path)
    return PlayOptions(rate=args.rate, loop=args.loop, topics=args.topics, regex=args.regex,
                       exclude=args.exclude, remap=parse_remap(args.remap),
                       start_offset=args.start_offset,
                       playback_duration=(None if args.playback_duration < 0
                                          else args.playback_duration),
                       delay=args.delay, clock_hz=args.clock, start_paused=args.start_paused,
                       qos_overrides=overrides, follow_lead=args.follow_clock)


class KeyboardControls:
    """rosbag2's keys on a terminal: space pause/resume, up/down arrows rate +/-10 %, right arrow
    or ``s`` one message while paused; a status line on stdout."""

    KEYS_HELP = ('keys: space pause/resume, up/down rate +/-10%, right arrow or s: next message '
                 '(paused), Ctrl-C quit')

    def __init__(self, player, keys: bool = True):
        self.player = player
        self.keys = keys
        self._stop = threading.Event()
        self._saved = None
        self._threads = []

    def __enter__(self):
        import termios
        import tty
        if self.keys:
            fd = sys.stdin.fileno()
            self._saved = termios.tcgetattr(fd)
            tty.setcbreak(fd)
            self._threads.append(threading.Thread(target=self._read_keys, daemon=True))
        self._threads.append(threading.Thread(target=self._status, daemon=True))
        print(self.KEYS_HELP, flush=True)
        for t in self._threads:
            t.start()
        return self

    def __exit__(self, *exc):
        import termios
        self._stop.set()
        for t in self._threads:
            t.join(timeout=1.0)
        if self._saved is not None:
            termios.tcsetattr(sys.stdin.fileno(), termios.TCSADRAIN, self._saved)
        print(flush=True)
        return False

    def handle(self, key: bytes) -> None:
        p = self.player
        if key == b' ':
            p.core.toggle_paused()
        elif key == b'\x1b[A':
            p.set_rate(p.core.rate * 1.1)
        elif key == b'\x1b[B':
            p.set_rate(p.core.rate * 0.9)
        elif key in (b'\x1b[C', b's', b'S'):
            p.play_next()

    def _read_keys(self) -> None:
        import select
        fd = sys.stdin.fileno()
        while not self._stop.is_set():
            r, _, _ = select.select([fd], [], [], 0.1)
            if not r:
                continue
            data = os.read(fd, 32)
            if not data:
                return
            while data:
                n = 3 if data.startswith(b'\x1b[') and len(data) >= 3 else 1
                self.handle(data[:n])
                data = data[n:]

    def _status(self) -> None:
        from .player import status_line
        while not self._stop.wait(0.1):
            sys.stdout.write('\r' + status_line(self.player.core.status()) + '\x1b[K')
            sys.stdout.flush()


def cmd_play(args, ros_args: list[str]) -> int:
    from .player import OptionError
    try:
        opts = play_options(args)
    except OptionError as exc:
        _err(f'error: {exc}')
        return 2
    except OSError as exc:
        _err(f'{args.qos_profile_overrides_path}: {exc.strerror or exc}')
        return 1
    from mm_common.ros_env import apply_ros_env_defaults
    apply_ros_env_defaults()
    from .player import selected
    skip_clock = opts.clock_hz is not None or opts.follow_lead is not None
    bag = _open(args.bag, topics=lambda t: selected(t, opts) and not (skip_clock
                                                                     and t == '/clock'))
    import signal

    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from .player_node import NODE_NAME, BagPlayer
    ctx = rclpy.Context()
    try:
        rclpy.init(args=['mm-bag'] + ros_args, context=ctx,
                   signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - bad --ros-args
        _err(f'error: --ros-args: {exc}')
        return 2
    player = None
    previous = {}
    try:
        player = BagPlayer(bag, opts, context=ctx, node_name=args.node_name or NODE_NAME,
                           log=_err)
        for topic, (q, why) in sorted(player.qos.items()):
            _err(f"{topic}: {q['reliability']}, {q['durability']}, {q['history']} "
                 f"{q['depth']} ({why})")
        core = player.core
        _err(f'playing {len(core.items)} messages on {len(player.publishers)} topics from '
             f'{args.bag} (rate {core.rate:g}{", loop" if opts.loop else ""}'
             f'{f", /clock at {opts.clock_hz:g} Hz" if opts.clock_hz else ""}'
             f'{f", following /clock + {opts.follow_lead:g} s" if opts.follow_lead is not None else ""})')
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: player.core.stop())
        player.start()
        tty = sys.stdin.isatty() and sys.stdout.isatty() and not args.disable_keyboard_controls
        if tty:
            with KeyboardControls(player):
                while not player.done.wait(0.1):
                    pass
        else:
            while not player.done.wait(0.1):
                pass
        player.wait(0)
        _err(f'published {core.published} messages')
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if player is not None:
            player.close()
        rclpy.try_shutdown(context=ctx)
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    argv, ros_args = _split_ros_args(argv)
    args = build_parser().parse_args(argv)
    try:
        if args.command == 'info':
            status = cmd_info(args)
        elif args.command == 'export':
            status = cmd_export(args)
        else:
            status = cmd_play(args, ros_args)
    except BagError as exc:
        _err(str(exc))
        status = 1
    except KeyboardInterrupt:
        status = 130
    except BrokenPipeError:
        status = 0
    return status


if __name__ == '__main__':
    sys.exit(main())
