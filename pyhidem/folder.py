"""A run folder: its file names, the scene it holds, its results and its lock.

A folder written by :func:`pyhidem.deck.write_scene` holds the inputs
(``in.lammps``, ``in.resume.lammps``, the probe decks, ``ice.data``,
``run.json``, ``scene.json``) and, once run and probed, the results (restart
and checkpoint files, probe logs, the break log, LAMMPS logs, dumps, the
energy tally, ``rheology.*`` and the figures). :class:`RunFolder` owns those
names, so that the deck writer, ``pyhidem run``, ``pyhidem probe`` and
``pyhidem analyze`` agree on them.

The scene a folder holds is named by its *scene hash*: the SHA-256 of
``scene.json`` (first 16 hex digits), written into ``run.json``
(``scene_hash``) and, as a one-line file ``SCENE``, into ``restart/``,
``checkpoints/`` and ``probes/`` when the deck is written. The restart and
checkpoint files LAMMPS writes there, and the probe logs, belong to that scene;
``pyhidem run`` resumes a restart only when ``restart/SCENE`` names the scene of
``run.json`` and ``scene.json``.

:meth:`RunFolder.prepare` (called first by the deck writer) refuses a folder
holding another run's results unless told to replace them, and never
overwrites files that pyhidem did not write. :meth:`RunFolder.lock` marks a
folder in use while a run or probe works in it: the lock file names the
pyhidem process and the process groups it launched (``mpiexec`` and the
``lmp`` ranks), so that a second run refuses, naming what is alive, and a lock
left by a dead run is recognised as stale and taken over.

:func:`cut_back` trims the outputs of an interrupted run to the step of the
restart file it resumes from; :func:`restart_step` reads that step from a
LAMMPS binary restart file; :func:`atomic_file` writes a file under a
temporary name and moves it into place only when it is complete.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import re
import shutil
import signal
import struct
import sys
import threading
from pathlib import Path
from typing import Iterator

__all__ = [
    "RunFolder",
    "FolderError",
    "FolderBusy",
    "scene_json",
    "scene_hash",
    "text_hash",
    "restart_step",
    "cut_back",
    "merge_energy",
    "summarize",
    "atomic_file",
    "register_child",
    "unregister_child",
    "held_lock",
]


def _json_object(path: Path) -> dict | None:
    """The JSON object in ``path``, or None when it is missing, unreadable or
    not an object."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


class FolderError(ValueError):
    """A run folder cannot be used as asked; the message says why, on one line."""


class FolderBusy(FolderError):
    """A live run or probe holds the folder's lock."""


# --------------------------------------------------------------------------
# the scene hash


def scene_json(scene) -> str:
    """The text of ``scene.json`` for a :class:`~pyhidem.scene.Scene`: every
    parameter but those added after run folders existed
    (:data:`pyhidem.scene.ADDED_LATER`) while they keep their default, so that
    an earlier folder keeps its scene hash (and resumes) and reads back the same."""
    from .scene import ADDED_LATER

    d = {k: v for k, v in scene.to_dict().items() if not (k in ADDED_LATER and v == ADDED_LATER[k])}
    return json.dumps(d, indent=1) + "\n"


def read_scene_json(path):
    """The :class:`~pyhidem.scene.Scene` a ``scene.json`` holds, its warnings
    silenced (they were given when the scene was written)."""
    import warnings

    from .scene import Scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Scene(**json.loads(Path(path).read_text()))


def text_hash(text: str | bytes) -> str:
    """First 16 hex digits of the SHA-256 of ``text``."""
    if isinstance(text, str):
        text = text.encode()
    return hashlib.sha256(text).hexdigest()[:16]


def scene_hash(scene) -> str:
    """The scene hash of a :class:`~pyhidem.scene.Scene`: :func:`text_hash` of
    its ``scene.json``."""
    return text_hash(scene_json(scene))


# --------------------------------------------------------------------------
# restart files


_MAGIC = b"LammpS RestartT"


def restart_step(path) -> int | None:
    """The time step stored in a LAMMPS binary restart file, or None when the
    file is not one (or is cut short before the step).

    Reads the file's header (magic string, endianness, format revision, then
    the flagged header fields up to ``NTIMESTEP``)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return None
    if not head.startswith(_MAGIC):
        return None
    pos = len(_MAGIC) + 1
    for order in ("<", ">"):
        if len(head) >= pos + 8 and struct.unpack_from(order + "i", head, pos)[0] == 1:
            break
    else:
        return None
    p = pos + 8  # endian flag, format revision
    # header fields before NTIMESTEP: VERSION (string), SMALLINT, IMAGEINT,
    # TAGINT, BIGINT (ints), UNITS (string); NTIMESTEP is a bigint
    strings, ints, ntimestep = {0, 4}, {1, 2, 3, 48}, 5
    try:
        for _ in range(32):
            flag = struct.unpack_from(order + "i", head, p)[0]
            p += 4
            if flag == ntimestep:
                return int(struct.unpack_from(order + "q", head, p)[0])
            if flag in strings:
                n = struct.unpack_from(order + "i", head, p)[0]
                p += 4 + n
            elif flag in ints:
                p += 4
            else:
                return None
    except struct.error:
        return None
    return None


def _last_int(name: str) -> int | None:
    nums = re.findall(r"\d+", name)
    return int(nums[-1]) if nums else None


# --------------------------------------------------------------------------
# processes (for the lock)


def _proc_stat_full(pid: int) -> tuple[str, int, int, int] | None:
    """(comm, ppid, pgrp, starttime) of a live process from /proc, or None."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    i, j = text.find("("), text.rfind(")")
    fields = text[j + 2 :].split()
    # fields[0] is the state (field 3); ppid field 4, pgrp field 5, starttime field 22
    if len(fields) < 20 or fields[0] in ("Z", "X"):
        return None
    return text[i + 1 : j], int(fields[1]), int(fields[2]), int(fields[19])


def _proc_stat(pid: int) -> tuple[str, int, int] | None:
    """(comm, pgrp, starttime) of a live process from /proc, or None."""
    st = _proc_stat_full(pid)
    return None if st is None else (st[0], st[2], st[3])


def _descendants(root: int) -> list[tuple[int, str, int]]:
    """Live descendants of ``root`` as (pid, name, starttime); [] without /proc.
    (Under ``mpiexec`` the ranks run in sessions of their own, outside the
    launcher's process group: they are found through their parents.)"""
    if not _have_proc():
        return []
    children: dict[int, list[int]] = {}
    info = {}
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            st = _proc_stat_full(int(p.name))
            if st is not None:
                children.setdefault(st[1], []).append(int(p.name))
                info[int(p.name)] = st
    out, todo = [], list(children.get(root, []))
    while todo:
        pid = todo.pop()
        out.append((pid, info[pid][0], info[pid][3]))
        todo += children.get(pid, [])
    return sorted(out)


def _have_proc() -> bool:
    return Path("/proc/self/stat").exists()


def _alive(pid: int, start: int | None) -> bool:
    if _have_proc():
        st = _proc_stat(pid)
        return st is not None and (start is None or st[2] == start)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _group_members(pgid: int, since: int | None) -> list[tuple[int, str]]:
    """Live processes of process group ``pgid`` started at or after ``since``
    (clock ticks since boot), as (pid, name)."""
    if not _have_proc():
        try:
            os.killpg(pgid, 0)
        except (ProcessLookupError, PermissionError):
            return []
        return [(pgid, "process group")]
    out = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        st = _proc_stat(int(p.name))
        if st is not None and st[1] == pgid and (since is None or st[2] >= since):
            out.append((int(p.name), st[0]))
    return sorted(out)


def _self_start() -> int | None:
    st = _proc_stat(os.getpid())
    return st[2] if st else None


def _describe(procs: list[tuple[int, str]]) -> str:
    by_name: dict[str, list[int]] = {}
    for pid, name in procs:
        by_name.setdefault(name, []).append(pid)
    parts = []
    for name, pids in by_name.items():
        label = "pid" if len(pids) == 1 else "pids"
        parts.append(f"{name} ({label} {', '.join(map(str, pids))})")
    return ", ".join(parts)


# --------------------------------------------------------------------------
# the lock


_held: dict[str, "Lock"] = {}
_held_guard = threading.Lock()


class Lock:
    """The lock of a run folder, held by this process (see :meth:`RunFolder.lock`).

    The lock file is JSON: ``pid`` and ``start`` (the /proc start time, to tell
    a reused pid) of this process, ``what`` (``run``, ``probe``), ``command``,
    ``since`` (ISO time) and ``groups``: the process groups launched from it
    (``pgid``, ``start``, ``what``), one per ``mpiexec``/``lmp`` command."""

    def __init__(self, path: Path, what: str):
        self.path = path
        self.what = what
        self.info = {
            "pid": os.getpid(),
            "start": _self_start(),
            "what": what,
            "command": " ".join([Path(sys.argv[0]).name] + sys.argv[1:]) if sys.argv else "",
            "since": _dt.datetime.now().isoformat(timespec="seconds"),
            "groups": [],
        }
        self.guard = threading.Lock()
        #: set by :meth:`stop`: no new LAMMPS may start under this lock
        self.stopped = False

    def stop(self, sig=signal.SIGTERM) -> None:
        """Stop the work under this lock (Ctrl-C of a probe run in threads):
        no new process group may start (:func:`register_child` raises
        KeyboardInterrupt), the recorded ones get ``sig``."""
        self.stopped = True
        self.kill_groups(sig)

    def _write(self) -> None:
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(self.info) + "\n")
        os.replace(tmp, self.path)

    def add_group(self, pgid: int, what: str = "lmp") -> None:
        """Record a launched process group (``start_new_session=True``: its id is
        the leader's pid) and, while its leader lives, the leader's descendants
        (``mpiexec`` starts its ranks in sessions of their own): a watcher
        thread adds each new one to the lock file."""
        st = _proc_stat(pgid)
        entry = {"pgid": int(pgid), "start": st[2] if st else None, "what": what, "pids": []}
        with self.guard:
            self.info["groups"].append(entry)
            self._write()
        if _have_proc():
            threading.Thread(target=self._watch, args=(entry,), daemon=True).start()

    def _watch(self, entry: dict) -> None:
        import time

        t0 = time.monotonic()
        known = set()
        while _alive(entry["pgid"], entry["start"]):
            with self.guard:
                if entry not in self.info["groups"]:
                    return
            new = [(p, n, s) for p, n, s in _descendants(entry["pgid"]) if (p, s) not in known]
            if new:
                with self.guard:
                    if entry not in self.info["groups"]:
                        return
                    entry["pids"] += [[p, s, n] for p, n, s in new]
                    known.update((p, s) for p, _, s in new)
                    self._write()
            # the ranks start within the first seconds; later look less often
            time.sleep(0.1 if time.monotonic() - t0 < 5 else 2.0)

    def remove_group(self, pgid: int) -> None:
        with self.guard:
            self.info["groups"] = [g for g in self.info["groups"] if g["pgid"] != pgid]
            self._write()

    def kill_groups(self, sig=signal.SIGTERM) -> None:
        """Send ``sig`` to every recorded process group and process."""
        with self.guard:
            groups = [dict(g, pids=list(g.get("pids", []))) for g in self.info["groups"]]
        for g in groups:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(g["pgid"], sig)
            for pid, start, _ in g["pids"]:
                if _alive(pid, start):
                    with contextlib.suppress(ProcessLookupError, PermissionError):
                        os.kill(pid, sig)

    def release(self) -> None:
        with _held_guard:
            for k, v in list(_held.items()):
                if v is self:
                    del _held[k]
        info = _json_object(self.path)
        if info is not None and info.get("pid") == os.getpid():
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()


def _lock_live(info: dict) -> list[tuple[int, str]]:
    """The live processes a lock file names."""
    live = []
    pid = info.get("pid")
    if isinstance(pid, int) and pid != os.getpid() and _alive(pid, info.get("start")):
        st = _proc_stat(pid)
        live.append((pid, "pyhidem" if st is None or st[0].startswith("python") else st[0]))
    for g in info.get("groups") or []:
        try:
            found = _group_members(int(g["pgid"]), g.get("start"))
            for pid, start, name in g.get("pids") or []:
                if _alive(int(pid), start):
                    st = _proc_stat(int(pid))
                    found.append((int(pid), st[0] if st else name))
        except (KeyError, TypeError, ValueError):
            continue
        seen = {p for p, _ in live}
        for m in found:
            if m[0] not in seen:
                live.append(m)
                seen.add(m[0])
    return live


def held_lock(dir) -> Lock | None:
    """The lock this process holds on ``dir`` (or on a folder above it), if any."""
    p = Path(dir).resolve()
    with _held_guard:
        for q in (p, *p.parents):
            if str(q) in _held:
                return _held[str(q)]
    return None


def register_child(dir, pgid: int, what: str = "lmp") -> None:
    """Record a process group launched in ``dir`` in the lock this process
    holds there (nothing when it holds none). When that lock was stopped
    (:meth:`Lock.stop`) the group is terminated at once and KeyboardInterrupt
    raised."""
    lock = held_lock(dir)
    if lock is not None:
        lock.add_group(pgid, what)
        if lock.stopped:
            lock.kill_groups()
            raise KeyboardInterrupt


def unregister_child(dir, pgid: int) -> None:
    lock = held_lock(dir)
    if lock is not None:
        lock.remove_group(pgid)


# --------------------------------------------------------------------------
# writing files


@contextlib.contextmanager
def atomic_file(path, keep_failed: bool = True) -> Iterator[Path]:
    """Write ``path`` under a temporary name; move it into place on success.

    Yields the temporary path (``.NAME.part`` next to ``path``): give it to
    the writer (e.g. as the LAMMPS ``-log``). When the block ends normally the
    file replaces ``path`` in one step (a reader never sees a partial file,
    and an earlier complete file survives a failure); when it raises, the
    partial file is kept as ``NAME.failed`` (``keep_failed``) or removed, and
    the exception goes on."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.part")
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()
    try:
        yield tmp
    except BaseException:
        if tmp.exists():
            if keep_failed:
                os.replace(tmp, path.with_name(path.name + ".failed"))
            else:
                tmp.unlink()
        raise
    if not tmp.exists():
        raise FileNotFoundError(f"{tmp}: the writer left no file")
    os.replace(tmp, path)
    with contextlib.suppress(FileNotFoundError):
        path.with_name(path.name + ".failed").unlink()


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


# --------------------------------------------------------------------------
# the folder


class RunFolder:
    """The files of one run folder (see the module's description).

    Parameters
    ----------
    path : str or os.PathLike
        The folder (it need not exist yet).
    """

    RUN_JSON = "run.json"
    SCENE_JSON = "scene.json"
    DATA = "ice.data"
    DECK = "in.lammps"
    RESUME_DECK = "in.resume.lammps"
    PROBE_DECKS = ("probe_G.lammps", "probe_eta.lammps", "probe_eta2.lammps", "probe_creep.lammps")
    LOG = "log.lammps"
    BREAKS = "breaks.txt"
    ENERGY = "energy.txt"
    RESTART = "restart"
    CHECKPOINTS = "checkpoints"
    #: the checkpoints the probes continue, when run.json names none
    CHECKPOINT_GLOB = "checkpoints/ckpt.*.restart"
    PROBES = "probes"
    DUMPS = "dumps"
    LOCK = "pyhidem.lock"
    #: the scene-hash file written into RESTART, CHECKPOINTS and PROBES
    SCENE_TAG = "SCENE"
    SLURM = "job.slurm"
    #: analysis outputs of ``pyhidem analyze``
    ANALYSIS = ("rheology.csv", "rheology.json", "figure3.png", "figure4.png", "damage_map.png", "strain_map.png")
    #: files of the rubble scene (``pyhidem deck rubble``)
    RUBBLE = (
        "rubble.json",
        "rubble.data",
        "in.liggghts",
        "in.slow.lammps",
        "in.slow.liggghts",
        "wall_top.stl",
        "wall_bottom.stl",
    )
    #: folders whose whole contents are results
    RESULT_DIRS = (RESTART, CHECKPOINTS, PROBES, DUMPS)
    #: the part of the energy tally written before a resume (see cut_back)
    ENERGY_BEFORE = ".energy.txt.before"

    def __init__(self, path):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    def __truediv__(self, name) -> Path:
        return self.path / name

    # -- names -----------------------------------------------------------
    @property
    def run_json(self) -> Path:
        return self.path / self.RUN_JSON

    @property
    def scene_json(self) -> Path:
        return self.path / self.SCENE_JSON

    @property
    def data_file(self) -> Path:
        return self.path / self.DATA

    @property
    def deck(self) -> Path:
        return self.path / self.DECK

    @property
    def resume_deck(self) -> Path:
        return self.path / self.RESUME_DECK

    @property
    def log(self) -> Path:
        return self.path / self.LOG

    def run_logs(self) -> list[Path]:
        """The run's LAMMPS logs in the order they were written: those of
        earlier starts that a resume kept (``log.lammps.K``, K ascending),
        then ``log.lammps``."""
        kept = [q for q in self.path.glob(self.LOG + ".*") if q.suffix[1:].isdigit()]
        kept.sort(key=lambda q: int(q.suffix[1:]))
        return kept + ([self.log] if self.log.is_file() else [])

    @property
    def breaks(self) -> Path:
        return self.path / self.BREAKS

    @property
    def energy(self) -> Path:
        return self.path / self.ENERGY

    @property
    def restart_dir(self) -> Path:
        return self.path / self.RESTART

    @property
    def checkpoint_dir(self) -> Path:
        return self.path / self.CHECKPOINTS

    @property
    def probe_dir(self) -> Path:
        return self.path / self.PROBES

    @property
    def dump_dir(self) -> Path:
        return self.path / self.DUMPS

    @property
    def lock_path(self) -> Path:
        return self.path / self.LOCK

    def inputs(self) -> tuple[str, ...]:
        """Names of the files the deck writer writes."""
        return (self.DECK, self.RESUME_DECK, *self.PROBE_DECKS, self.DATA, self.RUN_JSON, self.SCENE_JSON)

    # -- what the folder holds --------------------------------------------
    def read_run(self) -> dict | None:
        """``run.json`` as a dict, or None when it is missing or not a JSON object."""
        return _json_object(self.run_json)

    def require_run(self) -> dict:
        """``run.json`` as a dict; a missing or broken one is a
        :class:`FolderError` that says what to do."""
        if not self.run_json.is_file():
            raise FolderError(
                f"{self.path}: no {self.RUN_JSON} (not a pyhidem run folder? write one with `pyhidem deck`)"
            )
        run = self.read_run()
        if run is None:
            raise FolderError(
                f"{self.run_json}: not a JSON object (write the folder again with `pyhidem deck --replace`)"
            )
        return run

    def checkpoint_glob(self, run: dict | None = None) -> str:
        """run.json's ``checkpoint_glob``, or :data:`CHECKPOINT_GLOB`."""
        run = self.read_run() if run is None else run
        return (run or {}).get("checkpoint_glob") or self.CHECKPOINT_GLOB

    def stored_hash(self) -> str | None:
        """The scene hash ``run.json`` records (None for a folder without one)."""
        run = self.read_run() or {}
        h = run.get("scene_hash")
        return h if isinstance(h, str) else None

    def scene_hash(self) -> str | None:
        """The hash of ``scene.json`` as it is now (None without the file)."""
        try:
            return text_hash(self.scene_json.read_bytes())
        except OSError:
            return None

    def tag(self, sub: str) -> str | None:
        """The scene hash in ``sub/SCENE`` (None without the file)."""
        try:
            return (self.path / sub / self.SCENE_TAG).read_text().strip() or None
        except OSError:
            return None

    def write_tags(self, h: str) -> None:
        """Write the scene hash ``h`` into ``restart/``, ``checkpoints/`` and
        ``probes/`` (made when missing)."""
        for sub in (self.RESTART, self.CHECKPOINTS, self.PROBES):
            (self.path / sub).mkdir(parents=True, exist_ok=True)
            (self.path / sub / self.SCENE_TAG).write_text(h + "\n")

    def is_pyhidem(self) -> bool:
        """Whether the folder was written by pyhidem: a ``run.json`` of the deck
        writer (a scene hash, or the keys an older pyhidem wrote) or a
        ``rubble.json``."""
        run = self.read_run()
        if run is not None and ("scene_hash" in run or {"deck", "thermo_columns"} <= set(run)):
            return True
        return (self.path / "rubble.json").is_file()

    def results(self) -> list[Path]:
        """Everything the folder holds that a run, a probe or ``analyze`` wrote:
        the contents of ``restart/``, ``checkpoints/``, ``probes/``, ``dumps/``
        (less the ``SCENE`` tags), the break log, energy tally, LAMMPS logs
        (``log.*``), ``slurm-*.out``, ``rheology.*`` and the figures."""
        out: list[Path] = []
        if not self.path.is_dir():
            return out
        for sub in self.RESULT_DIRS:
            d = self.path / sub
            if d.is_dir():
                out += sorted(p for p in d.iterdir() if p.name != self.SCENE_TAG)
        if (self.path / "-p").is_dir():
            out.append(self.path / "-p")  # an older deck's `shell mkdir -p` made it
        for p in sorted(self.path.iterdir()):
            n = p.name
            if (
                n in (self.BREAKS, self.ENERGY, self.ENERGY_BEFORE)
                or n in self.ANALYSIS
                or n.startswith("log.")
                or re.fullmatch(r"slurm-\d+\.out", n)
            ):
                out.append(p)
        return out

    def known(self) -> set[str]:
        """Names in the folder's top level that pyhidem writes."""
        return {
            *self.inputs(),
            *self.RESULT_DIRS,
            "-p",
            self.BREAKS,
            self.ENERGY,
            self.ENERGY_BEFORE,
            *self.ANALYSIS,
            *self.RUBBLE,
            self.SLURM,
            self.LOCK,
        }

    def _pyhidem_names_present(self) -> list[str]:
        names = []
        for p in sorted(self.path.iterdir()):
            n = p.name
            if (
                n in self.known()
                or n.startswith("log.")
                or re.fullmatch(r"slurm-\d+\.out", n)
                or re.fullmatch(r"(probe_\w+|in\.[\w.]+)\.lammps", n)
            ):
                if p.is_dir() and n in self.RESULT_DIRS and not any(q.name != self.SCENE_TAG for q in p.iterdir()):
                    continue  # an empty restart/ etc. overwrites nothing
                names.append(n + ("/" if p.is_dir() else ""))
        return names

    def lock_info(self) -> dict | None:
        return _json_object(self.lock_path)

    def live_lock(self) -> list[tuple[int, str]]:
        """The live processes named by the folder's lock file ([] when there is
        none, or when it is stale)."""
        info = self.lock_info()
        return _lock_live(info) if info else []

    def _busy_message(self, live, info) -> str:
        pids = " ".join(str(p) for p, _ in live)
        what = info.get("what", "run") if info else "run"
        since = f" since {info['since']}" if info and info.get("since") else ""
        return (
            f"{self.path} is in use by a live {what} ({_describe(live)}{since}); "
            f"wait for it to end or stop it (kill {pids})"
        )

    # -- the deck writer's check -----------------------------------------
    def prepare(self, scene=None, replace: bool = False, log=None) -> None:
        """Make the folder ready for a new deck (called first by
        :func:`pyhidem.deck.write_scene`).

        Creates the folder; refuses (:class:`FolderError`, one line) a path that
        is a file or cannot be written, a folder in use by a live run, a folder
        holding files of pyhidem's names that pyhidem did not write (a user's
        own ``in.lammps``, ``log.lammps``...), and a pyhidem folder holding
        results unless ``replace``, which deletes them all first. Then writes the
        scene hash of ``scene`` into ``restart/SCENE``, ``checkpoints/SCENE``
        and ``probes/SCENE``.

        Parameters
        ----------
        scene : Scene or None
            The scene about to be written (None: no tags).
        replace : bool
            Delete the results of an earlier run instead of refusing.
        log : callable or None
            Called with a one-line note for what was deleted.
        """
        p = self.path
        if p.exists() and not p.is_dir():
            raise FolderError(f"--out {p}: is a file, not a folder")
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FolderError(f"--out {p}: cannot create the folder ({exc.strerror or exc})") from None
        if not os.access(p, os.W_OK | os.X_OK):
            raise FolderError(f"--out {p}: the folder is not writable")
        info = self.lock_info()
        if info:
            live = _lock_live(info)
            if live:
                raise FolderBusy(self._busy_message(live, info))
        present = self._pyhidem_names_present()
        present = [n for n in present if n != self.LOCK]
        if present and not self.is_pyhidem():
            shown = ", ".join(present[:6]) + (", ..." if len(present) > 6 else "")
            raise FolderError(
                f"--out {p}: holds files that pyhidem did not write ({shown}); "
                "not overwriting them: choose a new or empty folder"
            )
        results = self.results()
        if results:
            if not replace:
                raise FolderError(
                    f"--out {p}: holds the results of an earlier run "
                    f"({summarize(p, results)}); add --replace to delete them, "
                    "or choose another folder"
                )
            for r in results:
                if r.is_dir() and not r.is_symlink():
                    shutil.rmtree(r)
                else:
                    r.unlink()
            if log is not None:
                log(f"{p}: deleted the earlier run's results ({summarize(p, results)})")
        if replace and scene is not None:
            # the other scene kind's inputs (a rubble folder decked as sea ice)
            for n in self.RUBBLE:
                with contextlib.suppress(FileNotFoundError):
                    (p / n).unlink()
        with contextlib.suppress(FileNotFoundError):
            self.lock_path.unlink()  # a stale lock (checked above)
        if scene is not None:
            self.write_tags(scene_hash(scene))

    # -- clearing ----------------------------------------------------------
    def clear_results(self) -> str:
        """Delete every result (:meth:`results`; the ``SCENE`` tags stay);
        returns a summary of what went ('' for nothing)."""
        results = self.results()
        for r in results:
            if r.is_dir() and not r.is_symlink():
                shutil.rmtree(r)
            else:
                r.unlink()
        return summarize(self.path, results) if results else ""

    def clear_run_outputs(self, restart_glob: str = "restart/*.restart", break_log: str | None = BREAKS) -> str:
        """Delete what a compression run writes (restart files, checkpoints,
        dumps, the break log, the energy tally): a fresh start's first step.
        Probes, logs and ``rheology.*`` stay. Returns a summary ('' for nothing)."""
        gone = [p for p in self.path.glob(restart_glob) if p.is_file()]
        gone += [p for p in self.checkpoint_dir.glob("*.restart") if p.is_file()]
        if self.dump_dir.is_dir():
            gone += [p for p in self.dump_dir.iterdir() if p.is_file()]
        for name in (break_log, self.ENERGY, self.ENERGY_BEFORE):
            if name and (self.path / name).is_file():
                gone.append(self.path / name)
        for p in gone:
            p.unlink()
        return summarize(self.path, gone) if gone else ""

    def check_scene(self, sub: str = PROBES) -> None:
        """Refuse (:class:`FolderError`) when ``sub/SCENE`` (default
        ``probes/``) names another scene than run.json (for ``analyze``: only
        this scene's probe logs). A folder without a scene hash in run.json
        is not checked; a missing tag is an error."""
        stored = self.stored_hash()
        if stored is None:
            return
        tag = self.tag(sub)
        if tag != stored:
            raise FolderError(
                f"{self.path / sub}: "
                + (
                    f"holds files of another scene ({tag}; run.json: {stored})"
                    if tag
                    else f"cannot tell which scene wrote it (no {self.SCENE_TAG})"
                )
                + "; write the deck again with pyhidem deck ... --replace"
            )

    # -- pyhidem run's check --------------------------------------------
    def check_resume(self, restart: Path) -> None:
        """Refuse (:class:`FolderError`) to resume ``restart`` unless it belongs
        to the folder's scene: ``restart/SCENE``, ``run.json``'s scene hash
        and the hash of ``scene.json`` must agree. A folder whose run.json has
        no scene hash (an older pyhidem, a hand-made folder) is not checked."""
        stored = self.stored_hash()
        if stored is None:
            return
        now = self.scene_hash()
        if now is not None and now != stored:
            raise FolderError(
                f"{self.scene_json} (scene {now}) is not the scene the decks were "
                f"written for (run.json: {stored}); write the deck again "
                "(pyhidem deck ... --replace)"
            )
        tag = self.tag(self.RESTART)
        rel = restart.relative_to(self.path) if restart.is_relative_to(self.path) else restart
        if tag is None:
            raise FolderError(
                f"{rel}: cannot tell which scene wrote it (no {self.RESTART}/"
                f"{self.SCENE_TAG}); start over with pyhidem run --fresh"
            )
        if tag != stored:
            raise FolderError(
                f"{rel} was written by another scene ({tag}, this folder's is "
                f"{stored}); start over with pyhidem run --fresh"
            )

    # -- the lock ----------------------------------------------------------
    @contextlib.contextmanager
    def lock(self, what: str = "run", log=None) -> Iterator[Lock]:
        """Hold the folder's lock while the block runs.

        Raises :class:`FolderBusy` (naming the live processes) when a live run
        or probe holds it; a lock left by processes that are all gone is taken
        over, with a note to ``log`` (default: stderr). Nested use in one
        process (a run inside a held lock) shares the outer lock."""
        outer = held_lock(self.path)
        if outer is not None:
            yield outer
            return
        lk = self._acquire(what, log)
        with _held_guard:
            _held[str(self.path.resolve())] = lk
        try:
            yield lk
        finally:
            lk.release()

    def _acquire(self, what: str, log) -> Lock:
        lk = Lock(self.lock_path, what)
        for _ in range(5):
            try:
                fd = os.open(self.lock_path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                info = self.lock_info()
                if info is None:
                    # being written this instant, or garbage: look again, then take it
                    import time

                    time.sleep(0.2)
                    info = self.lock_info() or {}
                live = _lock_live(info)
                if live:
                    raise FolderBusy(self._busy_message(live, info)) from None
                note = (
                    f"{self.path}: taking over the lock of a {info.get('what', 'run')} "
                    f"that is no longer running (pid {info.get('pid', '?')}"
                    f"{', started ' + info['since'] if info.get('since') else ''})"
                )
                (log or (lambda m: print(f"pyhidem: {m}", file=sys.stderr)))(note)
                stale = self.lock_path.with_name(f".{self.LOCK}.stale.{os.getpid()}")
                with contextlib.suppress(FileNotFoundError):
                    os.replace(self.lock_path, stale)
                    stale.unlink()
                continue
            except OSError as exc:
                raise FolderError(
                    f"{self.path}: cannot create the lock file {self.LOCK} ({exc.strerror or exc})"
                ) from None
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(lk.info) + "\n")
            return lk
        raise FolderBusy(f"{self.path}: could not take the lock {self.LOCK} (other processes keep taking it)")


def summarize(root: Path, paths: list[Path]) -> str:
    groups: dict[str, int] = {}
    for p in paths:
        rel = p.relative_to(root)
        key = rel.parts[0] + "/" if len(rel.parts) > 1 else re.sub(r"\.\d+$", ".*", rel.name)
        groups[key] = groups.get(key, 0) + 1
    parts = [f"{k} ({n} files)" if k.endswith("/") or n > 1 else k for k, n in groups.items()]
    return ", ".join(parts[:12]) + (", ..." if len(parts) > 12 else "")


# --------------------------------------------------------------------------
# cutting an interrupted run's outputs back to its restart


def _cut_rows(path: Path, step: int, step_of) -> int:
    """Drop the data rows of ``path`` whose step (``step_of(fields)``) exceeds
    ``step``; comment lines stay. Returns the number dropped."""
    if not path.is_file():
        return 0
    kept, dropped = [], 0
    with open(path, errors="replace") as fh:
        for line in fh:
            s = line.split()
            if s and not s[0].startswith("#"):
                try:
                    st = step_of(s)
                except (ValueError, IndexError):
                    st = None
                if st is None:
                    # a torn last line (the run was killed while writing it)
                    dropped += 1
                    continue
                if st > step:
                    dropped += 1
                    continue
            if not line.endswith("\n"):
                dropped += 1  # torn, unterminated
                continue
            kept.append(line)
    if dropped:
        _write_atomic(path, "".join(kept))
    return dropped


def _int_field(s: list[str]) -> int:
    v = float(s[0])
    if v != int(v):
        raise ValueError(s[0])
    return int(v)


def cut_back(
    folder, step: int, restart_glob: str = "restart/*.restart", break_log: str | None = "breaks.txt"
) -> list[str]:
    """Trim what an interrupted run wrote after step ``step`` (the step of the
    restart file it resumes from), so that the resumed run continues the
    outputs instead of duplicating them.

    - the break log: rows with a step above ``step`` are dropped;
    - the energy tally (``energy.txt``): rows above ``step`` are dropped, and
      what remains is set aside as ``.energy.txt.before`` for
      :func:`merge_energy` (the resumed deck writes the file anew);
    - dumps (``dumps/*``) and checkpoints (``checkpoints/*.restart``) of later
      steps, restart files of later steps (matching ``restart_glob``) are
      deleted.

    Returns one note per output changed."""
    d = Path(folder)
    rf = RunFolder(d)
    notes = []
    merge_energy(d)  # a journal left by a resumed run that was killed
    if break_log:
        n = _cut_rows(d / break_log, step, _int_field)
        if n:
            notes.append(f"{break_log}: {n} rows after step {step} dropped")
    if rf.energy.is_file():
        n = _cut_rows(rf.energy, step, _int_field)
        if n:
            notes.append(f"{rf.ENERGY}: {n} rows after step {step} dropped")
        os.replace(rf.energy, d / rf.ENERGY_BEFORE)
    gone = 0
    if rf.dump_dir.is_dir():
        for p in rf.dump_dir.iterdir():
            s = _last_int(p.name)
            if p.is_file() and s is not None and s > step:
                p.unlink()
                gone += 1
        if gone:
            notes.append(f"{rf.DUMPS}/: {gone} dumps after step {step} deleted")
    later = []
    for p in list(rf.checkpoint_dir.glob("*.restart")) + list(d.glob(restart_glob)):
        s = restart_step(p)
        if s is not None and s > step:
            p.unlink()
            later.append(p.relative_to(d).as_posix())
    if later:
        notes.append(f"restart files after step {step} deleted: {', '.join(sorted(later))}")
    return notes


def merge_energy(folder) -> bool:
    """Join the energy tally set aside by :func:`cut_back` with what the
    resumed run wrote since (its rows after the last step kept); True if there
    was one to join."""
    d = Path(folder)
    rf = RunFolder(d)
    before = d / rf.ENERGY_BEFORE
    if not before.is_file():
        return False
    head = before.read_text(errors="replace")
    last = None
    for line in head.splitlines():
        s = line.split()
        if s and not s[0].startswith("#"):
            with contextlib.suppress(ValueError, IndexError):
                last = _int_field(s)
    new_rows = []
    if rf.energy.is_file():
        for line in rf.energy.read_text(errors="replace").splitlines(keepends=True):
            s = line.split()
            if not s or s[0].startswith("#") or not line.endswith("\n"):
                continue
            try:
                st = _int_field(s)
            except (ValueError, IndexError):
                continue
            if last is None or st > last:
                new_rows.append(line)
    _write_atomic(rf.energy, head + "".join(new_rows))
    before.unlink()
    return True
