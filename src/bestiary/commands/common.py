"""What every command shares: where output goes, one-line errors, files written, end reasons,
help that reads well (`Command`, `Group`), species named A, B, ... (`species_index`), and progress
bars with a count and the time left (`Bar`).

Streams. Data (result tables, per-generation lines, genomes) go to standard output; banners,
progress bars, notes and errors to standard error, so `bestiary evolve | tee log` keeps exactly
the data. On a stream that is not a terminal nothing is wrapped: every line stays whole for grep
and tee, whatever COLUMNS says.

Errors are one line, `error: <what>: <why>`, never a traceback. Exit status: 0 done; 1 the
command failed while running (`EXIT_FAILURE`); 2 the command line or a configuration value is
wrong (`EXIT_USAGE`, also what click's usage errors exit with); 130 interrupted.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import sqlite3
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, Task, TextColumn, TimeElapsedColumn
from rich.text import Text
from typer.core import TyperCommand, TyperGroup, TyperOption

EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

EXIT_STATUS_HELP = (
    "Exit status: 0 done; 1 the command failed while running (a file it cannot read or write, "
    "a damaged run, a creature that cannot enter); 2 usage: a bad option, argument or "
    "configuration value; 130 interrupted."
)

_UNWRAPPED = 1 << 16  # columns of a console that is not a terminal: wide enough never to wrap

# click's exception classes, from wherever this typer takes click (its own copy or the package).
_click_errors = sys.modules[typer.BadParameter.__module__]
ClickException: type[Exception] = _click_errors.ClickException
UsageError: type[Exception] = _click_errors.UsageError
Abort: type[BaseException] = getattr(_click_errors, "Abort", typer.Abort)


def console(stderr: bool = False) -> Console:
    """A console on standard output (or error) that wraps only on a terminal.

    Made when used, so that each command sees the streams (and terminal) it runs with.
    """
    on_terminal = Console(stderr=stderr, highlight=False)
    if on_terminal.is_terminal:
        return on_terminal
    return Console(stderr=stderr, highlight=False, width=_UNWRAPPED)


def one_line(text: str) -> str:
    """`text` with each line break (and the indentation after it) made one space."""
    return " ".join(line.strip() for line in str(text).splitlines() if line.strip())


def error(message: str) -> None:
    """Print `error: message` on one line to standard error (soft-wrapped, even on a terminal);
    a `bestiary ...` hint in it names the command as the user invoked it (`as_invoked`)."""
    console(stderr=True).print(Text.assemble(("error:", "red"), " ", one_line(as_invoked(message))), soft_wrap=True)


def fail(message: str, code: int = EXIT_FAILURE) -> typer.Exit:
    """Print the error and return the Exit to raise: `raise fail("...") from None`."""
    error(message)
    return typer.Exit(code)


def note(message: str) -> None:
    """A line for the person watching (a banner, "wrote ..."): standard error, not data; its
    `bestiary ...` hints as the user invoked the command (`as_invoked`)."""
    console(stderr=True).print(Text(as_invoked(message)), soft_wrap=True)


def usage(message: str) -> Exception:
    """A usage error (exit status 2) that names no single option: `raise usage("...")`."""
    return UsageError(message)


# --- help that reads well ---

# The panels a command's options are grouped in (typer's rich_help_panel), in this order.
RUN_PANEL, EVOLUTION_PANEL, CONTEST_PANEL, COMPUTE_PANEL, OUTPUT_PANEL = "Run", "Evolution", "Contest", "Compute", "Output"


def flow(text: str | None) -> str | None:
    """A docstring's paragraphs as flowing text: the line breaks inside a paragraph made spaces,
    paragraphs kept apart by a blank line (one starting with click's \\b kept as written, and
    anything after \\f too).

    typer's rich help keeps a docstring's single line breaks in the command list and in every
    paragraph after the first, so a docstring wrapped at 100 columns broke its rows mid-sentence
    wherever the terminal was wider or narrower; flowed, rich wraps them to the terminal."""
    if not text:
        return text
    head, cut, tail = text.partition("\f")
    paragraphs = [p if p.startswith("\b") else " ".join(p.split()) for p in re.split(r"\n[ \t]*\n", head.strip())]
    return "\n\n".join(p for p in paragraphs if p) + cut + tail


class _ReadableOption(TyperOption):
    """An option as its help shows it: a flag without a value type (`--videos / --no-videos`,
    not `<bool>`), and a default said in words as written (`[default: the run's]`, not
    `[default: (the run's)]`)."""

    def display_type_rich(self, ctx: Any) -> str | None:
        return None if self.is_flag else super().display_type_rich(ctx)

    def _get_default_string(self, *, ctx: Any, show_default_is_str: bool, default_value: Any) -> str:
        if show_default_is_str:
            return str(self.show_default)
        return super()._get_default_string(ctx=ctx, show_default_is_str=False, default_value=default_value)


def _readable(param: Any) -> None:
    if type(param) is TyperOption:  # the same option, shown as _ReadableOption says
        param.__class__ = _ReadableOption


class _ReadableHelp:
    """What makes a command's (or group's) help read well: its help flows (`flow`), its options
    show as `_ReadableOption` says, and --help sits in the last panel of a command whose options
    are grouped in panels (else it would be alone in a panel of its own, on top)."""

    params: list[Any]
    help: str | None

    def _tidy(self) -> None:
        self.help = flow(self.help)
        for param in self.params:
            _readable(param)

    def get_help_option(self, ctx: Any) -> Any:
        option = super().get_help_option(ctx)  # type: ignore[misc]
        if option is not None:
            _readable(option)
            panels = [p.rich_help_panel for p in self.params if getattr(p, "rich_help_panel", None)]
            if panels and isinstance(option, TyperOption):
                option.rich_help_panel = panels[-1]
        return option


class Command(_ReadableHelp, TyperCommand):
    """Every Bestiary command (cli.py gives this class to all of them): help that reads well."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._tidy()


class Group(_ReadableHelp, TyperGroup):
    """Every Bestiary command group (the root, `genome`): help that reads well."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._tidy()


# The species' names (bestiary.viz.plot.SPECIES_NAMES: not imported, it loads matplotlib)
SPECIES_NAMES = "ABCDEFGHIJKLMNOP"
SPECIES_HELP = "A, B, ... (or its 0-based index: 0 = A, 1 = B)"
SPECIES_METAVAR = "<A|B|...>"


def species_index(text: str, option: str = "--species") -> int:
    """A species as a user names it, `A`, `b` or its 0-based index `0`, as its index; a
    usage error naming `option` for anything else."""
    word = str(text).strip()
    if len(word) == 1 and word.upper() in SPECIES_NAMES:
        return SPECIES_NAMES.index(word.upper())
    if word.isdigit() and int(word) < len(SPECIES_NAMES):
        return int(word)
    raise typer.BadParameter(f"{text!r} is not a species (name it A, B, ... or by its 0-based index)",
                             param_hint=option)


def check_species(index: int, given: str, count: int, option: str = "--species") -> None:
    """A one-line usage error (exit status 2) unless species `index` (as the user `given` it)
    is one of a run's `count` species."""
    if not 0 <= index < count:
        names = ", ".join(SPECIES_NAMES[:count])
        if str(given).strip().isdigit():
            raise fail(f"{option}: {index} is outside [0, {count - 1}] (the run's species: {names})", EXIT_USAGE)
        raise fail(f"{option}: {str(given).strip().upper()} is not one of the run's species ({names})", EXIT_USAGE)


# --- progress with a count and the time left ---


class _TimeLeft(ProgressColumn):
    """The time left at the pace so far, counting down between steps: the steps still to do at the
    mean time of those done (`done_at`: the elapsed time when the last one was done), less the
    time since. Known after the first step however long the steps are (rich's own column waits
    for two within 30 s)."""

    max_refresh = 0.5

    def render(self, task: Task) -> Text:
        done_at = task.fields.get("done_at")
        if task.finished:
            return Text("0:00:00", style="progress.remaining")
        if not task.completed or not task.total or task.elapsed is None or done_at is None:
            return Text("-:--:--", style="progress.remaining")
        pace = done_at / task.completed
        left = max(0, round(pace * (task.total - task.completed) - (task.elapsed - done_at)))
        return Text(f"{left // 3600}:{left // 60 % 60:02d}:{left % 60:02d}", style="progress.remaining")


class Bar:
    """A progress bar on standard error (drawn on a terminal only, gone when done): the label,
    the bar, done/total and `unit` ("frames", "champions"), the time elapsed and the time left
    (`_TimeLeft`; `clock`, seconds, for tests).
    Fed by (done, total) calls: a new bar starts at done == 0 once the last had begun (a new
    batch); `label` renames it."""

    def __init__(self, label: str, unit: str = "", clock: Callable[[], float] | None = None) -> None:
        out = console(stderr=True)
        self.label = label
        self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn(unit),
                            TextColumn("elapsed"), TimeElapsedColumn(), TextColumn("left"), _TimeLeft(),
                            console=out, transient=True, disable=not out.is_terminal, get_time=clock)
        self.task: Any = None

    def __call__(self, done: int, total: int, label: str | None = None) -> None:
        if label is not None:
            self.label = label
        if self.task is None or (done == 0 and self.bar.tasks[-1].completed > 0):
            if self.task is not None:
                self.bar.remove_task(self.task)
            self.task = self.bar.add_task(self.label, total=total, done_at=None)
        task = self.bar.tasks[-1]
        if done != task.completed:  # a step done: the pace so far is known to this moment
            self.bar.update(self.task, done_at=task.elapsed)
        self.bar.update(self.task, completed=done, total=total, description=self.label)

    def __enter__(self) -> Bar:
        self.bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.stop()


# --- hints: the command as the user invoked it ---

_PACKAGE = Path(__file__).resolve().parents[1]  # src/bestiary, or site-packages/bestiary


def program(argv0: str | None = None) -> str:
    """How the user ran Bestiary (`argv0`, default sys.argv[0]), as a hint should say it.

    `bestiary` when that is what PATH finds (an activated venv, a pipx or user install); the
    script as typed otherwise (`.venv/bin/bestiary`, `/opt/x/bin/bestiary`); `python -m
    bestiary.cli` (or `python -m bestiary`) with the interpreter as PATH finds it or as its path
    (`.venv/bin/python -m bestiary.cli`); and plain `bestiary` when argv[0] is not Bestiary's
    (a test runner, a notebook, a program that embeds the app).
    """
    argv0 = sys.argv[0] if argv0 is None else argv0
    if not argv0:
        return "bestiary"
    here = Path(os.path.abspath(argv0))
    if here.parent == _PACKAGE and here.name in ("cli.py", "__main__.py"):  # python -m ...
        module = "bestiary.cli" if here.name == "cli.py" else "bestiary"
        return f"{_typed(sys.executable, ('python', 'python3'))} -m {module}"
    name = here.name.removesuffix(".exe").removesuffix("-script.py")
    if name != "bestiary" or not here.exists():
        return "bestiary"
    return _typed(argv0, ("bestiary",))


def _typed(path: str, names: tuple[str, ...]) -> str:
    """`path` as a person types it: the first of `names` that PATH resolves to this very file
    (compared unresolved: a venv's python is a link to the system's, and differs from it), else
    the path itself, relative to the working directory when under it."""
    absolute = os.path.abspath(path)
    for name in names:
        found = shutil.which(name)
        if found is not None and os.path.abspath(found) == absolute:
            return name
    if os.path.isabs(path):
        relative = os.path.relpath(absolute)
        path = absolute if relative.startswith("..") else relative
    if os.sep not in path:  # a bare name would be looked up on PATH, which finds another one
        path = os.path.join(".", path)
    return shlex.quote(path)


def command(*args: object) -> str:
    """A command line to suggest, in backticks, named as the user invoked Bestiary (`program`):
    command("status", "runs/x") is "`.venv/bin/bestiary status runs/x`" when the user typed
    `.venv/bin/bestiary evolve`. Arguments are shell-quoted."""
    return "`" + " ".join([program(), *(shlex.quote(str(a)) for a in args)]) + "`"


def as_invoked(text: str) -> str:
    """`text` with each hint "`bestiary ...`" (as the library's messages say it, e.g. a
    StoreError's "use `bestiary resume runs/x`") naming the command as the user invoked it."""
    name = program()
    return text if name == "bestiary" else text.replace("`bestiary ", f"`{name} ")


# --- the compiled physics: numba's cache ---

COMPILING = "Compiling the physics loop, once: about a minute (numba caches it; later runs start at once)."


def say_if_compiling() -> None:
    """Say COMPILING once, before a command's first contest, when the physics loop is not in
    numba's cache yet (a first run: `physics_compiled() is False`)."""
    if physics_compiled() is False:
        note(COMPILING)


def physics_compiled() -> bool | None:
    """Whether numba's on-disk cache already holds the compiled physics loop (world.loop's entry
    and the brains' kernel, bestiary.brain.step_kernel) for this installation, Python, CPU and
    source; False when the first contest will compile it (a minute or so). None when it cannot
    tell: no cache (NUMBA_DISABLE_JIT), or a numba whose cache is laid out otherwise.

    numba keys a cache entry on (signature, CPU, hashes of the function's bytecode and closure)
    and drops the whole index when the source file's time stamp or size changed; an entry
    for this CPU, bytecode and closure is the compiled loop (the loop has one signature). Reading
    the index files compiles nothing and takes milliseconds. It looks at this machine's cache:
    Ray workers on other nodes keep their own.
    """
    try:
        from bestiary import brain
        from bestiary.world import loop

        dispatchers: tuple[Any, ...] = (loop._advance, brain.step_kernel)
        for dispatcher in dispatchers:
            cache = dispatcher._cache
            wanted = cache._index_key(None, dispatcher.targetctx.codegen())[1:]
            if not any(tuple(key[1:]) == wanted for key in cache._cache_file._load_index()):
                return False
        return True
    except Exception:  # numba's cache is not public API: not knowing is not an error
        return None


# --- click's errors as one line ---

_PYDANTIC_PHRASES = {  # typer checks values with pydantic; its messages, said the way click said them
    "int_parsing": "is not a valid integer",
    "int_from_float": "is not a valid integer",
    "float_parsing": "is not a valid number",
    "bool_parsing": "is not a valid boolean",
}


def click_error_line(e: Exception) -> str:
    """One line for a click error: `--population: 'abc' is not a valid integer (see bestiary evolve
    --help)`; the option or argument first, then the value and what is wrong with it."""
    bad_value = isinstance(e, typer.BadParameter) and bool(e.message)  # not a missing one
    text = e.message if bad_value else e.format_message()  # type: ignore[attr-defined]
    message = str(text).removeprefix("Value error, ").rstrip(".")
    hint = _param_hint(e) if bad_value else None
    value, kind = _pydantic_input(e)
    if kind in _PYDANTIC_PHRASES:
        message = f"{value!r} {_PYDANTIC_PHRASES[kind]}"
    elif message[:1].isupper() and message[1:2].islower():
        message = message[0].lower() + message[1:]
    line = f"{hint}: {message}" if hint else message
    ctx = getattr(e, "ctx", None)
    if isinstance(e, UsageError) and ctx is not None:
        subcommands = ctx.command_path[len(ctx.find_root().command_path):]  # " evolve", or ""
        line += f" (see {program()}{subcommands} --help)"
    return one_line(line)


def _param_hint(e: Any) -> str | None:
    hint = e.param_hint
    if isinstance(hint, (list, tuple)):
        hint = " / ".join(hint)
    if hint:
        return str(hint)
    param = e.param
    if param is None:
        return None
    options = [o for o in param.opts if o.startswith("-")]
    return max(options, key=len) if options else str(param.name).upper()


def _pydantic_input(e: Exception) -> tuple[Any, str | None]:
    """The value typer refused and pydantic's error type, when pydantic said why."""
    errors = getattr(e.__cause__, "errors", None)
    try:
        first = errors()[0] if callable(errors) else None
    except Exception:
        first = None
    return (first.get("input"), first.get("type")) if isinstance(first, dict) else (None, None)


# --- watching a run while it goes on: --follow, --interval ---

INTERVAL = (0.1, 3600.0)  # s: the range of --interval
DEFAULT_INTERVAL = 2.0  # s


def check_interval(value: float) -> float:
    """--interval as given, or a usage error naming it, the value and the range."""
    low, high = INTERVAL
    if not low <= value <= high:
        raise typer.BadParameter(f"{value:g} is outside [{low:g}, {high:g}] seconds", param_hint="--interval")
    return value


def follow_option(meanwhile: str, panel: str | None = None) -> Any:
    """The --follow/-f flag of a command that keeps watching a run while `evolve` or `resume`
    writes it: `meanwhile` says what the command does meanwhile (for its help)."""
    return typer.Option("--follow", "-f", help=f"{meanwhile}; stop when the run is complete, or on Ctrl-C.",
                        rich_help_panel=panel)


def interval_option(panel: str | None = None) -> Any:
    """The --interval of a command with --follow."""
    return typer.Option(help="With --follow: seconds between looks at run.db.", callback=check_interval,
                        rich_help_panel=panel)


Interval = Annotated[float, interval_option()]  # = DEFAULT_INTERVAL


def leave_on_interrupt() -> None:
    """Make Ctrl-C end a read-only watcher at once: print the error and exit with 130 from the
    signal handler itself, so no KeyboardInterrupt can be swallowed on its way out (one raised
    inside a finalizer is only reported, and the watcher would go on looking for ever)."""

    def leave(signum: int, frame: Any) -> None:
        try:
            sys.stdout.flush()
            error("interrupted")
            sys.stderr.flush()
        finally:
            os._exit(EXIT_INTERRUPTED)

    signal.signal(signal.SIGINT, leave)


# --- files a command writes ---


class OutputFile:
    """A file a command will write, reserved before the work starts and put in place at the end.

    Creating it checks the path at once: no such directory, a file where a directory should be,
    a directory where the file should be, or no permission is a one-line error naming `option`
    (exit status 1) before any work is done (a probe file is made and removed). `write(writer)`
    has `writer` fill a hidden file beside `path` (same suffix, for formats that follow it) and
    then moves it onto `path`; leaving the `with` block any other way removes that file, so
    nothing half-written is ever left under the name. The hidden file's name is fixed, so the
    one a killed command leaves behind is taken over by the next write of the same file.
    """

    def __init__(self, path: Path, option: str) -> None:
        self.path, self.option = Path(path), option
        self.partial = _reserve(self.path, option)

    def write(self, writer: Callable[[Path], object]) -> Path:
        """Write the file with `writer(partial_path)`; an OSError is a one-line error."""
        try:
            writer(self.partial)
            os.replace(self.partial, self.path)
        except OSError as e:
            raise fail(f"{self.option}: cannot write {self.path}: {_reason(e)}") from None
        return self.path

    def __enter__(self) -> OutputFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.partial.unlink(missing_ok=True)


def _reserve(path: Path, option: str) -> Path:
    if path.is_dir():
        raise fail(f"{option}: {path} is a directory, not a file")
    partial = path.parent / f".{path.stem}-partial{path.suffix}"
    try:
        os.close(os.open(partial, os.O_WRONLY | os.O_CREAT, 0o666))
        os.unlink(partial)  # made again only when written: a kill before then leaves nothing
    except FileNotFoundError:
        raise fail(f"{option}: cannot write {path}: no such directory {path.parent}") from None
    except NotADirectoryError:
        blocker = next((p for p in reversed(path.parents) if p.exists() and not p.is_dir()), path.parent)
        raise fail(f"{option}: cannot write {path}: {blocker} is a file, not a directory") from None
    except OSError as e:
        raise fail(f"{option}: cannot write {path}: {_reason(e)}") from None
    return partial


def _reason(e: OSError) -> str:
    return e.strerror.lower() if e.strerror else str(e)


def io_error_line(e: OSError | sqlite3.Error) -> str:
    """One line for a file or database error: "cannot write runs/x/run.db: no space left on device"."""
    if isinstance(e, sqlite3.Error):
        from bestiary.store import write_reason

        return f"a database could not be read or written: {write_reason(e)}"
    name = e.filename if e.filename is not None else None
    return f"{name}: {_reason(e)}" if name else f"a file could not be read or written: {_reason(e)}"


# --- contest results in words ---

_ENDS = {  # ContestResult.ended -> what a person reads
    "still": "both creatures came to rest",
    "time": "time up",
    "disqualified": "a creature was disqualified",
    "not-viable": "a creature is not viable",
    "cut": "cut (over the cost budget)",
}
_SOLO_ENDS = {
    "still": "the creature came to rest",
    "disqualified": "the creature was disqualified",
    "not-viable": "the creature is not viable",
}


def describe_end(ended: Any, solo: bool = False) -> str:
    """How a contest ended, in words: "time up", "both creatures came to rest", ...

    `ended` is ContestResult.ended (a string, or an enum whose value is one of those strings);
    an unknown value is shown as it is.
    """
    key = str(getattr(ended, "value", ended))
    return (_SOLO_ENDS.get(key) if solo else None) or _ENDS.get(key, key)
