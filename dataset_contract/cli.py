"""What every command line shares: a bad input is one line naming the key or the path,
exit status 2, and nothing started or written.

Each Hydra app (``python -m simgen``, ``python -m training``, ``python -m evaluation``, ...)
uses two pieces:

* :func:`reports` wraps the task function: the errors it lists (:class:`InputError` always;
  ``DatasetError``, ``CheckpointError``, simgen's ``ConfigError`` where the app raises
  them) become ``<prog>: error: <message>`` on stderr and exit status 2. Its checks run
  before any work, and the app's config sets ``hydra.run.dir: .``, ``output_subdir: null``
  and ``hydra/job_logging: stdout``, so Hydra itself writes nothing either.
* :func:`run_app` runs the ``@hydra.main`` function: a command line Hydra cannot compose
  (a misspelt key, an unknown group option, an unparsable override) becomes one line
  and exit status 2 as well, instead of Hydra's several lines. ``HYDRA_FULL_ERROR=1``
  still shows the full stack trace.

The ``check_*`` helpers raise :class:`InputError` with the ``key=value`` in the message.
"""

from __future__ import annotations

import functools
import os
import re
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NoReturn

#: Exit status of a command line that cannot run (the usual "usage error" status).
EXIT_USAGE = 2
_FULL_ERROR = "HYDRA_FULL_ERROR"
#: The user's own HYDRA_FULL_ERROR, kept across processes a launcher starts from inside run_app.
_SAVED = "TOWELGRASP_USER_HYDRA_FULL_ERROR"
_USER_FULL_ERROR = os.environ[_SAVED] or None if _SAVED in os.environ else os.environ.get(_FULL_ERROR)


class InputError(ValueError):
    """A command-line input is missing, out of range or points nowhere; the message names it."""


def one_line(error: BaseException | str) -> str:
    """An error message on one line: its lines joined, whitespace runs collapsed."""
    text = str(error).split("\nConfig search path:")[0]  # Hydra's list of config folders: noise here
    if isinstance(error, BaseException) and error.__cause__ is not None and str(error.__cause__) not in text:
        cause = str(error.__cause__).strip().splitlines()
        if cause:
            text = f"{text} ({cause[0].strip()})"
    text = re.sub(r"\n\t", ", ", text).replace(":, ", ": ")  # Hydra's tab-indented option lists
    return re.sub(r"\s+", " ", text).strip()


def fail(prog: str, error: BaseException | str) -> NoReturn:
    """Print ``<prog>: error: <message>`` (one line) on stderr and exit with status 2."""
    print(f"{prog}: error: {one_line(error)}", file=sys.stderr, flush=True)
    sys.exit(EXIT_USAGE)


def reports(prog: str, *errors: type[BaseException]) -> Callable[[Callable[[Any], Any]], Callable[[Any], Any]]:
    """Decorate a Hydra task function: :class:`InputError` and ``errors`` raised by it are
    reported by :func:`fail`. Hydra sees through the wrapper (``__wrapped__``), so the
    config path stays relative to the task function's own file."""
    caught = (InputError, *errors)

    def decorate(task: Callable[[Any], Any]) -> Callable[[Any], Any]:
        @functools.wraps(task)
        def wrapper(cfg: Any) -> Any:
            _restore_full_error()  # the task's own errors: Hydra's usual report
            try:
                return task(cfg)
            except caught as err:
                fail(prog, err)

        return wrapper

    return decorate


def run_app(prog: str, main: Callable[[], Any], help_config: str | None = None) -> None:
    """Call a ``@hydra.main`` function; a command line that does not compose is one line.

    ``help_config``: the ``conf/hydra/help/<name>.yaml`` page ``--help`` shows, for an app
    that shares its config file with another (pipeline.shift_suite uses conf/demo.yaml)."""
    if help_config is not None and any(arg in ("--help", "-h") for arg in sys.argv[1:]):
        sys.argv.append(f"hydra/help={help_config}")
    if _USER_FULL_ERROR == "1":
        main()
        return
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    # Hydra re-raises composition errors under HYDRA_FULL_ERROR instead of printing them over
    # several lines; the task function (reports) restores the user's setting before it runs.
    os.environ[_SAVED] = _USER_FULL_ERROR or ""
    os.environ[_FULL_ERROR] = "1"
    try:
        main()
    except (HydraException, OmegaConfBaseException) as err:
        override = getattr(err, "override", None)  # OverrideParseException: name the override
        fail(prog, f"cannot parse the override '{override}': {one_line(err)}" if override else err)
    finally:
        _restore_full_error()


def _restore_full_error() -> None:
    os.environ.pop(_SAVED, None)
    if _USER_FULL_ERROR is None:
        os.environ.pop(_FULL_ERROR, None)
    else:
        os.environ[_FULL_ERROR] = _USER_FULL_ERROR


# -- checks ----------------------------------------------------------------------------------

def check_given(cfg: Any, keys: Iterable[str], usage: str) -> None:
    """Every key must have a value (not Hydra's ``???``)."""
    from omegaconf import OmegaConf

    missing = [key for key in keys if OmegaConf.is_missing(cfg, key)]
    if missing:
        raise InputError(f"missing {', '.join(repr(k) for k in missing)}; usage: {usage}")


def check_integer(key: str, value: Any, minimum: int) -> int:
    """``value`` must be an integer (not a bool, not a float) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InputError(f"{key} must be an integer >= {minimum}, got {value!r}")
    return value


def check_choice(key: str, value: Any, choices: Iterable[Any]) -> Any:
    """``value`` must be one of ``choices``."""
    allowed = sorted(choices)
    if isinstance(value, bool) or value not in allowed:
        raise InputError(f"{key} must be one of {allowed}, got {value!r}")
    return value


def check_positive_number(key: str, value: Any, allow_none: bool = True) -> None:
    """``value`` must be a number > 0 (or None when ``allow_none``)."""
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise InputError(f"{key} must be a number > 0{' or null' if allow_none else ''}, got {value!r}")


def check_file(key: str, value: Any, what: str = "file") -> Path:
    """``value`` must name an existing file."""
    path = Path(str(value)).expanduser()
    if not path.is_file():
        problem = "is a folder, not a file" if path.is_dir() else "not found"
        raise InputError(f"{key}={value}: {what} {problem}")
    return path


def check_folder(key: str, value: Any, what: str = "folder") -> Path:
    """``value`` must name an existing folder."""
    path = Path(str(value)).expanduser()
    if not path.is_dir():
        problem = "is a file, not a folder" if path.is_file() else "not found"
        raise InputError(f"{key}={value}: {what} {problem}")
    return path


def check_output_folder(key: str, value: Any) -> Path:
    """``value`` may not exist yet, but must not be a file."""
    path = Path(str(value)).expanduser()
    if path.exists() and not path.is_dir():
        raise InputError(f"{key}={value} is a file, not a folder")
    return path
