"""What every ``parksuite`` command shares: exit codes, the one-line input error, the parser
that raises it, and the argument types and checks (one module, so a command module and
``python -m experiments.cli`` raise and catch the same ``InputError``)."""

from __future__ import annotations

import argparse
from pathlib import Path

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2


class InputError(Exception):
    """Bad command-line input; the message is one line naming the option and the fix."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        if message.endswith("expected one argument"):
            message += " (a value that starts with '-' goes as --option=VALUE)"
        raise InputError(message)


def _pair(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected X,Y in metres (for example 8.05,3.60), got {text!r}") from None
    return x, y


def _seed(text: str) -> int:
    """A random seed: a non-negative integer (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0 or str(value) != text.strip().lstrip("+"):
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text!r}")
    return value


FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _figure_path(option: str, path: str | None) -> None:
    """A figure file ``path`` that can be written (checked before any work), or a one-line
    error naming ``option``."""
    if path is None:
        return
    p = Path(path)
    if p.suffix.lower() not in FIGURE_SUFFIXES:
        raise InputError(f"{option}: expected a {'/'.join(FIGURE_SUFFIXES)} file, got {path!r}")
    if p.is_dir():
        raise InputError(f"{option}: {path!r} is a folder; give a file name in it")
    _out_dir(option, str(p.parent) if str(p.parent) else ".")


def _check_executor(args: argparse.Namespace) -> None:
    """The executor options, checked before any folder is made or work done."""
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be >= 1, got {args.workers}")
    if args.address is not None and args.executor != "ray":
        raise InputError("--address: joins a Ray cluster; add --executor ray")


def _executor(args: argparse.Namespace):
    from experiments.executors import make_executor

    _check_executor(args)
    try:
        return make_executor(args.executor, args.workers, args.address)
    except ImportError as exc:
        raise InputError(f"--executor ray: {exc}") from None
    except ConnectionError as exc:  # Ray's AuthenticationError is one too
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"--address: cannot join the Ray cluster at {args.address} ({first[:160]}"
                         "); check the address, and give the cluster's token in "
                         "RAY_AUTH_TOKEN or ~/.ray/auth_token") from None


def _out_dir(option: str, folder: str) -> Path:
    """``folder`` created (before any work is done), or a one-line error naming ``option``."""
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".parksuite_write_probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"{option}: cannot write to {folder!r} ({exc.strerror}); choose a "
                         "writable folder") from None
    return path


def _controller_spec(text: str) -> str:
    """A controller: mpc, pp, NAME (entry point), FILE.py:ATTR or module:ATTR (argparse
    type); a file path is made absolute, so workers in other folders load the same file."""
    from control.plugin import resolve_controller
    from planner.plugin_loader import PluginSpecError, absolute_spec

    try:
        resolve_controller(text)
    except PluginSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return absolute_spec(text)


def _planner_spec(text: str) -> str:
    """A planner: a built-in name, NAME (entry point), FILE.py:ATTR or module:ATTR."""
    from planner.planners import BUILTIN_PLANNERS
    from planner.plugin import resolve_planner
    from planner.plugin_loader import PluginSpecError, absolute_spec

    try:
        resolve_planner(text, BUILTIN_PLANNERS)
    except PluginSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return absolute_spec(text)


def _option(text: str) -> tuple[str, object]:
    """KEY=VALUE, the value read as JSON where it parses (numbers, true/false), else text."""
    import json

    key, sep, value = text.partition("=")
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE (for example decay_wb=0.8), "
                                         f"got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def _budget(text: str) -> float:
    """A per-step wall-time budget, s: a positive number."""
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive time in s, got {text!r}")
    return value
