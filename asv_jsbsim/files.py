"""Result files: atomic writes, JSON without NaN, and output folders that are locked while a
command writes them and never silently overwritten.

* :func:`atomic_path` / :func:`write_text` / :func:`write_json`: a file appears under its final
  name only when complete (temporary name in the same folder, renamed on success, removed on
  every failure, including Ctrl-C).
* :func:`jsonable`: the one non-finite policy — NaN/inf become ``null`` (the result says why,
  e.g. ``converged: false``); :func:`write_json` refuses anything not JSON-safe.
* :func:`output_folder`: create ``--out``, take an exclusive lock on it for the life of the
  command (a second command on the same folder fails at once, naming the holder; a lock left
  by a dead process is free again), remove the temporary files a killed command left there
  (those it journaled in ``.asv-jsbsim-partials``: nothing of another command or of a user),
  refuse earlier results unless asked, and remove a folder that the failed command created
  and left empty. Each command lists the files it wrote there in ``.asv-jsbsim-files``;
  ``--overwrite`` first removes the files of that list (and nothing else of the folder), so no
  result of an earlier run stays beside the new ones.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .errors import OutputExistsError, OutputLockedError, UsageError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_FILE", "MANIFEST_FILE", "PARTIALS_FILE", "PARTIAL_SUFFIX", "RESULT_MARKERS",
           "OutputLock", "atomic_path", "check_folder_path", "check_no_link", "jsonable",
           "note_partial", "note_written", "output_folder", "remove_partials", "replace_folder",
           "write_json", "write_text"]

#: Files whose presence marks a folder as holding earlier results.
RESULT_MARKERS = ("metrics.json", "reproduction.json", "summary.json", "validation.json",
                  "results.jsonl", "bench.json", "tuning.json", "export.json")
#: The lock file inside a locked output folder (holds the holder's pid, host and command).
LOCK_FILE = ".asv-jsbsim.lock"
#: The list of the files the last command wrote in an output folder (relative paths).
MANIFEST_FILE = ".asv-jsbsim-files"
#: The journal of the temporary files the running command creates in its output folder.
PARTIALS_FILE = ".asv-jsbsim-partials"
#: The output folders open in this process (innermost last): (resolved folder, what was
#: written in it, the folder as given, made absolute).
_ACTIVE: list[tuple[Path, set[str], Path]] = []


def link_on_the_way(path: str | Path) -> Path | None:
    """The first symbolic link between the running command's output folder and ``path``
    (a folder inside it that is a link, possibly out of it), or None."""
    a = Path(os.path.abspath(path))
    for folder, _, given in reversed(_ACTIVE):
        for base in (given, folder):
            try:
                rel = a.relative_to(base)
            except ValueError:
                continue
            d = base
            for part in rel.parts[:-1]:
                d = d / part
                if d.is_symlink():
                    return d
            return None
    return None


def check_no_link(path: str | Path) -> None:
    """Refuse to write ``path`` through a symbolic link inside the output folder (it would land
    outside it, or replace what the link points to)."""
    link = link_on_the_way(path)
    if link is not None:
        raise UsageError(f"{link} is a symbolic link inside the output folder; asv-jsbsim "
                         "writes only inside the folder, not through links (remove the link "
                         "or choose another --out)")


def note_written(path: str | Path) -> None:
    """Record ``path`` as written by the running command, if inside its output folder."""
    if not _ACTIVE:
        return
    folder, names, _ = _ACTIVE[-1]
    try:
        rel = Path(path).resolve().relative_to(folder)
    except ValueError:
        return
    if rel.as_posix() not in names:
        names.add(rel.as_posix())
        # listed at once (rewritten whole at the end): a killed command's files are in the
        # list too, so that --overwrite removes them
        with open(folder / MANIFEST_FILE, "a", encoding="utf-8") as fh:
            fh.write(f"{rel.as_posix()}\n")


def _manifest(folder: Path) -> list[str]:
    try:
        lines = (folder / MANIFEST_FILE).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return []
    return [ln for ln in lines if ln and not ln.startswith("/") and ".." not in ln.split("/")]


def _remove_previous(folder: Path) -> None:
    """``--overwrite``: delete the files the previous command listed (then empty subfolders)."""
    for rel in _manifest(folder):
        f = folder / rel
        if f.is_symlink() or f.resolve().parent != (folder.resolve() / rel).parent:
            continue  # not through a link to another folder
        if not f.is_file():
            continue
        f.unlink(missing_ok=True)
        for d in f.parents:
            if d == folder or not d.is_relative_to(folder):
                break
            try:
                d.rmdir()  # only when empty
            except OSError:
                break
    (folder / MANIFEST_FILE).unlink(missing_ok=True)


def _write_manifest(folder: Path, names: set[str]) -> None:
    keep = {n for n in _manifest(folder) if (folder / n).is_file()}  # a resumed study's files
    names = {n for n in names | keep if (folder / n).is_file()}
    if names:
        with atomic_path(folder / MANIFEST_FILE) as tmp:
            tmp.write_text("".join(f"{n}\n" for n in sorted(names)), encoding="utf-8")
    else:  # (the lines added while the command ran name files that are gone)
        (folder / MANIFEST_FILE).unlink(missing_ok=True)


def check_folder_path(p: Path) -> None:
    """Refuse an empty folder name, a path through a file, or /proc, /sys, /dev."""
    if str(p).strip() == "":
        raise UsageError("the output folder must not be empty (give --out DIR)")
    for parent in (p, *p.parents):
        if parent.exists() and not parent.is_dir():
            raise UsageError(f"output folder {p}: {parent} exists and is not a folder")
    real = p.resolve()
    if real.parts[:2] in (("/", "proc"), ("/", "sys"), ("/", "dev")):
        raise UsageError(f"output folder {p}: refusing to write under /{real.parts[1]}")


def _mkdir(p: Path) -> Path | None:
    """Create ``p`` (and parents); the outermost folder this call created, or None."""
    check_folder_path(p)
    top = next((d for d in reversed((p, *p.parents)) if not d.exists()), None)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UsageError(f"cannot create the output folder {p}: {err.strerror or err}") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise UsageError(f"the output folder {p} is not writable")
    return top


def _refuse_results(p: Path, *, overwrite: bool, resume: bool) -> None:
    found = [m for m in RESULT_MARKERS if (p / m).exists()]
    if found and not (overwrite or resume):
        raise OutputExistsError(
            f"output folder {p} already holds results ({', '.join(found)}); "
            "pass --overwrite to replace them or choose another --out")


class OutputLock:
    """An exclusive, advisory lock on a folder for the life of this object's ``with`` block.

    POSIX ``flock`` on ``<folder>/.asv-jsbsim.lock``: the kernel releases it when the holder
    dies, so a lock of a dead process never blocks (its file stays, but is free). The file
    holds the holder's pid, host, start time and command, quoted in the error of a second
    writer.
    """

    def __init__(self, folder: Path, command: str = "") -> None:
        self.folder, self.command = Path(folder), command
        self.path = self.folder / LOCK_FILE
        self._fh = None

    def acquire(self) -> None:
        for _ in range(100):  # a holder that just finished unlinks the file: lock the new one
            fh = open(self.path, "a+")  # noqa: SIM115 - kept open while locked
            if fcntl is not None:
                try:
                    fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    fh.seek(0)
                    holder = fh.read().strip() or "another process"
                    fh.close()
                    raise OutputLockedError(
                        f"output folder {self.folder} is in use by {holder}; wait for it to "
                        "finish or choose another --out") from None
            try:
                if os.stat(self.path).st_ino == os.fstat(fh.fileno()).st_ino:
                    break
            except FileNotFoundError:
                pass
            fh.close()
        else:  # pragma: no cover - a pathological race
            raise OutputLockedError(f"output folder {self.folder}: could not lock {self.path}")
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()} since "
                 f"{time.strftime('%Y-%m-%dT%H:%M:%S%z')} ({self.command or 'asv-jsbsim'})\n")
        fh.flush()
        self._fh = fh

    def release(self) -> None:
        if self._fh is None:
            return
        try:
            self._fh.seek(0)
            self._fh.truncate()
            if fcntl is not None:
                fcntl.flock(self._fh.fileno(), fcntl.LOCK_UN)
        finally:
            self._fh.close()
            self._fh = None
        self.path.unlink(missing_ok=True)

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


@contextmanager
def output_folder(path: str | Path, *, overwrite: bool = False, resume: bool = False,
                  command: str = "") -> Iterator[Path]:
    """Create and lock the output folder ``path`` for the block; see the module doc.

    Earlier results are refused unless ``overwrite`` or ``resume``; a folder this call created
    is removed again if the block fails before anything was written into it.
    """
    p = Path(path)
    created = _mkdir(p)
    lock = OutputLock(p, command)
    try:
        lock.acquire()
    except BaseException:
        if created is not None:
            shutil.rmtree(created, ignore_errors=True)
        raise
    ok = False
    names: set[str] = set()
    try:
        remove_partials(p)
        _refuse_results(p, overwrite=overwrite, resume=resume)
        if overwrite:
            _remove_previous(p)
        _ACTIVE.append((p.resolve(), names, Path(os.path.abspath(p))))
        yield p
        ok = True
    finally:
        if _ACTIVE and _ACTIVE[-1][1] is names:
            _ACTIVE.pop()
            _write_manifest(p, names)
        if not _journaled(p):  # (one left would be removed by the next command here)
            (p / PARTIALS_FILE).unlink(missing_ok=True)
        lock.release()
        if not ok and created is not None:
            _remove_empty(p, created)


def _remove_empty(p: Path, top: Path) -> None:
    """Remove ``p`` and its parents up to ``top`` while they are empty (a failed start)."""
    for d in (p, *p.parents):
        try:
            d.rmdir()
        except OSError:
            return
        if d == top:
            return


PARTIAL_SUFFIX = ".partial"


def note_partial(path: str | Path) -> None:
    """Journal a temporary file (or folder) ``path`` of the running command, if it is inside
    the command's output folder, in that folder's ``.asv-jsbsim-partials``: if the command is
    killed, the next command there removes exactly these (:func:`remove_partials`)."""
    for folder, _, _ in reversed(_ACTIVE):
        try:
            rel = Path(path).resolve().relative_to(folder)
        except ValueError:
            continue
        with open(folder / PARTIALS_FILE, "a", encoding="utf-8") as fh:
            fh.write(f"{rel.as_posix()}\n")
        return


def _journaled(folder: Path) -> list[Path]:
    """The journaled temporary files of ``folder`` that still exist there (not through links)."""
    try:
        lines = (folder / PARTIALS_FILE).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return []
    real, found = folder.resolve(), []
    for rel in dict.fromkeys(lines):
        if not rel.endswith(PARTIAL_SUFFIX) or rel.startswith("/") or ".." in rel.split("/"):
            continue
        f = folder / rel
        if (f.exists() and not f.is_symlink() and f.parent.resolve() == (real / rel).parent
                and f.name.startswith(".")):
            found.append(f)
    return found


def replace_folder(src: Path, dest: Path, edit: Callable[[Path], None]) -> None:
    """Copy the folder ``src`` beside ``dest``, ``edit(copy)``, then put the copy in place of
    ``dest`` (an earlier folder or file there is replaced only now, whole: the command that
    makes a copy owns it): ``dest`` appears only complete, a killed command leaves a journaled
    ``.partial`` folder, never through a link. The copy's files are listed as written, so
    another command's ``--overwrite`` removes them and keeps a file a user added there."""
    check_no_link(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", suffix=PARTIAL_SUFFIX, dir=dest.parent))
    try:
        note_partial(tmp)
        shutil.copytree(src, tmp, dirs_exist_ok=True)
        edit(tmp)
        if dest.is_dir() and not dest.is_symlink():
            shutil.rmtree(dest)
        elif dest.exists() or dest.is_symlink():
            dest.unlink()
        os.replace(tmp, dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    for f in dest.rglob("*"):
        if f.is_file() and not f.is_symlink():
            note_written(f)


def remove_partials(folder: Path) -> list[Path]:
    """Delete the temporary files a killed command left in ``folder``: those it journaled
    (:func:`note_partial`), nothing else — not another command's, not a user's. Call it only
    while holding the folder's lock (no live writer owns them then)."""
    gone = []
    for f in _journaled(folder):
        if f.is_dir():
            shutil.rmtree(f, ignore_errors=True)
        else:
            f.unlink(missing_ok=True)
        gone.append(f)
    (folder / PARTIALS_FILE).unlink(missing_ok=True)
    return gone


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success."""
    target = Path(path)
    check_no_link(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=PARTIAL_SUFFIX,
                                   dir=target.parent)
    except OSError as err:  # an unwritable folder: name the file asked for, not the temporary
        raise OSError(err.errno, err.strerror, str(target)) from None
    os.close(fd)
    try:
        note_partial(tmp)
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are meant to be shared
        os.replace(tmp, target)
        note_written(target)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        if err.filename is None or str(err.filename) == tmp:  # a failed write (a full disk),
            raise OSError(err.errno, err.strerror, str(target)) from err  # say which file
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def jsonable(obj: Any) -> Any:
    """A JSON-safe copy: NumPy scalars/arrays to Python, tuples to lists, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, str | bytes):  # NumPy scalar or array
        return jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _check_finite(obj: Any, where: str = "$") -> None:
    if isinstance(obj, float) and not math.isfinite(obj):
        raise ValueError(f"refusing to write a non-finite number at {where}")
    if isinstance(obj, dict):
        for k, v in obj.items():
            _check_finite(v, f"{where}.{k}")
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            _check_finite(v, f"{where}[{i}]")


def write_json(path: str | Path, data: Any) -> None:
    """Write JSON atomically; NaN/inf are refused (pass the data through :func:`jsonable`
    where null with an explicit status is the right answer)."""
    _check_finite(data)
    write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")

