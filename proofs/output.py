"""Safe output directories: every file symfactor writes goes through :class:`OutputDir`.

The contract (issue 8, item 4):

* **A user's files are never overwritten.**  A command writes into ``--out`` only when the
  directory is missing, empty, or holds nothing but files an earlier symfactor run wrote there,
  unchanged since (each listed, with its SHA-256, in the manifest ``.symfactor-manifest.json``).
  Anything else is refused with :class:`~symfactor.symbolic.errors.InvalidParameter` naming
  ``--out`` (exit 2) unless ``force=True`` (``--force``).
* **Outputs are atomic, together.**  Files are written into a hidden staging directory inside
  ``--out``; only when the ``with`` block ends without an exception are they moved into place
  (``os.replace``, same file system), the previous manifest having been removed first and the new
  manifest written last.  A run that fails or is interrupted (Ctrl-C) commits nothing: the
  previous report stays as it was.  Readers that must know a report is whole check it with
  :func:`verify` (manifest present, every listed file with its recorded hash).  Commits of two
  concurrent runs into one directory are serialised by a lock, SIGINT is held back during the
  few renames of a commit, and files a previous run of the same command wrote but this run did
  not (e.g. ``report.tex`` of an earlier ``--latex`` run) are removed, so no mixed report is left
  (``prune=False`` keeps them: figures, whose files per figure stand alone).

Usage::

    with OutputDir(args.out, force=args.force, command="check") as out:
        out.write_text("report.json", text)
        fig.savefig(out.path_for("plot.png"))      # a staging path; committed at exit
    out.final("report.json")                         # where it now is

Call :meth:`OutputDir.check` early (right after validating the other options, before a long
computation) to refuse a bad ``--out`` at once; ``__enter__`` checks again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import secrets
import shutil
import signal
import threading
import time
from pathlib import Path

from symfactor.symbolic.errors import InvalidParameter

__all__ = ["OutputDir", "MANIFEST", "verify", "atomic_write_text"]

#: Name of the manifest listing the files symfactor wrote into a directory.
MANIFEST = ".symfactor-manifest.json"
_PREFIX = ".symfactor-"  # manifest, lock and staging directories: symfactor's own bookkeeping
_LOCK = ".symfactor-lock"
_FORMAT = 1


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _read_manifest(root: Path) -> dict:
    try:
        data = json.loads((root / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    files = data.get("files") if isinstance(data, dict) else None
    return files if isinstance(files, dict) else {}


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_text(path, text: str) -> Path:
    """Write one file atomically (temp file in the same directory, then ``os.replace``)."""
    path = Path(path)
    tmp = path.with_name(f"{_PREFIX}tmp-{os.getpid()}-{secrets.token_hex(4)}-{path.name}")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return path


def verify(path) -> bool:
    """True when ``path`` holds a complete symfactor output: a manifest, and every file it lists
    present with the recorded SHA-256."""
    root = Path(path)
    if not (root / MANIFEST).is_file():
        return False
    files = _read_manifest(root)
    for name, entry in files.items():
        p = root / name
        if not p.is_file() or not isinstance(entry, dict) or _sha256(p) != entry.get("sha256"):
            return False
    return bool(files)


@contextlib.contextmanager
def _sigint_held():
    """Hold SIGINT back (delivered on exit) while a commit renames files; main thread only."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def _locked(root: Path, shared: bool = False):
    """The directory's commit lock: exclusive for a commit; shared for a check, taken only when
    the lock file exists already (a check never creates files in a directory it may refuse)."""
    import fcntl

    try:
        fd = os.open(root / _LOCK, os.O_RDWR | (0 if shared else os.O_CREAT), 0o644)
    except FileNotFoundError:
        yield
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_SH if shared else fcntl.LOCK_EX)
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


class OutputDir:
    """An output directory written atomically and only where symfactor owns the files.

    Parameters
    ----------
    path : str or Path
        The directory (``--out``); created (with parents) when missing.
    force : bool
        Write even into a directory holding files symfactor did not write (``--force``); such
        files are left alone unless this run writes a file of the same name.
    command : str
        The writer's name recorded in the manifest (``"check"``, ``"figures"``...); files an
        earlier run of the same command wrote and this one does not are removed at commit.
    name : str
        The option named in error messages (default ``"--out"``).
    prune : bool
        Remove, at commit, files an earlier run of the same ``command`` wrote and this run did not
        (default; a report is one set of files).  ``figures`` passes ``False``: each figure's files
        are a set of their own, and ``--only fig4`` keeps the other figures.
    """

    def __init__(self, path, *, force: bool = False, command: str = "symfactor", name: str = "--out",
                 prune: bool = True):
        if path is None or str(path).strip() == "":
            raise InvalidParameter(name, path, "a directory path")
        self.root = Path(path)
        self.force = bool(force)
        self.command = str(command)
        self.name = name
        self.prune = bool(prune)
        self._staging: Path | None = None
        self._written: list[str] = []
        self._created_root = False
        self.committed = False

    # -------------------------------------------------------------- checks
    def _refuse(self, expected: str):
        raise InvalidParameter(self.name, str(self.root), expected)

    def foreign_files(self) -> list[str]:
        """Entries of the directory that symfactor did not write (or that changed since)."""
        if not self.root.is_dir():
            return []
        listed = _read_manifest(self.root)
        foreign = []
        for entry in sorted(os.listdir(self.root)):
            if entry.startswith(_PREFIX):
                continue
            p = self.root / entry
            rec = listed.get(entry)
            if not isinstance(rec, dict) or not p.is_file() or p.is_symlink() or _sha256(p) != rec.get("sha256"):
                foreign.append(entry)
        return foreign

    def check(self) -> "OutputDir":
        """Refuse now (exit 2) if the directory cannot be written or holds files not ours."""
        if self.root.is_dir():
            with _locked(self.root, shared=True):  # not while another run commits
                return self._check()
        return self._check()

    def _check(self) -> "OutputDir":
        root = self.root
        if root.exists() and not root.is_dir():
            self._refuse("a directory (this path is a file)")
        if root.is_dir():
            if not os.access(root, os.W_OK | os.X_OK):
                self._refuse("a writable directory")
            if not self.force:
                foreign = self.foreign_files()
                if foreign:
                    shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
                    self._refuse(f"an empty directory or one holding only files symfactor wrote (found {len(foreign)} "
                                 f"other: {shown}); choose another --out or pass --force")
        else:
            parent = next((p for p in root.absolute().parents if p.exists()), None)
            if parent is None or not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
                self._refuse("a directory that can be created (its parent is not writable)")
        return self

    # -------------------------------------------------------------- writing
    def __enter__(self) -> "OutputDir":
        self.check()
        if not self.root.exists():
            try:
                self.root.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                self._refuse(f"a directory that can be created ({exc.strerror or exc})")
            self._created_root = True
        self._staging = self.root / f"{_PREFIX}staging-{os.getpid()}-{secrets.token_hex(4)}"
        try:
            self._staging.mkdir()
        except OSError as exc:
            self._refuse(f"a writable directory ({exc.strerror or exc})")
        self._written = []
        self.committed = False
        return self

    def _stage(self, name: str) -> Path:
        if self._staging is None:
            raise RuntimeError("OutputDir: write inside the 'with' block")
        if not name or "/" in name or "\\" in name or name.startswith(".") or name in (".", ".."):
            raise ValueError(f"OutputDir: file name {name!r}, expected a plain name without '/' or a leading dot")
        if name not in self._written:
            self._written.append(name)
        return self._staging / name

    def path_for(self, name: str) -> Path:
        """A staging path for ``name`` to be written by someone else (``savefig``, ``pdflatex``);
        moved to ``final(name)`` at commit.  The file must exist by then."""
        return self._stage(name)

    def write_text(self, name: str, text: str) -> Path:
        """Stage a text file (UTF-8); returns its final path."""
        self._stage(name).write_text(text, encoding="utf-8")
        return self.final(name)

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Stage a binary file; returns its final path."""
        self._stage(name).write_bytes(data)
        return self.final(name)

    def final(self, name: str) -> Path:
        """Where ``name`` lives once committed."""
        return self.root / name

    @property
    def files(self) -> list[Path]:
        """Final paths of the files staged so far, in the order written."""
        return [self.final(n) for n in self._written]

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                self._commit()
        finally:
            if self._staging is not None:
                shutil.rmtree(self._staging, ignore_errors=True)
                self._staging = None
            if not self.committed and self._created_root:
                with contextlib.suppress(OSError):
                    (self.root / _LOCK).unlink(missing_ok=True)
                    self.root.rmdir()  # only if empty: a directory this run created and left unused
        return False

    def _commit(self) -> None:
        staged = self._staging
        missing = [n for n in self._written if not (staged / n).is_file()]
        if missing:
            raise RuntimeError(f"OutputDir: staged files never written: {missing}")
        hashes = {n: _sha256(staged / n) for n in self._written}
        for n in self._written:
            with open(staged / n, "rb") as f:
                os.fsync(f.fileno())
        with _locked(self.root), _sigint_held():
            if not self.force:
                self._check()  # another run may have put foreign files here meanwhile
            old = _read_manifest(self.root)
            now = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
            def intact(n, e):
                p = self.root / n
                return isinstance(e, dict) and p.is_file() and _sha256(p) == e.get("sha256")

            stale = [n for n, e in old.items()
                     if self.prune and isinstance(e, dict) and e.get("command") == self.command and n not in hashes]
            # kept: other commands' files, and (prune=False) this command's files not rewritten, while unchanged
            files = {n: e for n, e in old.items() if n not in hashes and n not in stale and intact(n, e)}
            with contextlib.suppress(FileNotFoundError):
                os.remove(self.root / MANIFEST)  # from here until the new manifest: visibly incomplete
            _fsync_dir(self.root)
            for n in stale:
                if intact(n, old[n]):  # never a file someone changed since
                    (self.root / n).unlink()
            for n in self._written:
                os.replace(staged / n, self.root / n)
                files[n] = {"sha256": hashes[n], "bytes": (self.root / n).stat().st_size, "command": self.command,
                            "written": now}
            _fsync_dir(self.root)
            atomic_write_text(self.root / MANIFEST,
                              json.dumps({"format": _FORMAT, "files": files}, indent=1, sort_keys=True) + "\n")
            _fsync_dir(self.root)
        self.committed = True
