"""The Table 2 sweep's aggregation worker: tables and figures prepared while the jobs run.

A basic sweep runs its jobs one after the other in one process, on one core; at its end
:func:`benchmarks.sweep.aggregate.aggregate` imported pandas and matplotlib, read every job's files
and drew the figures: ~3.5 s after the last job (issue 17). :class:`AggregationWorker` forks a
process at the sweep's start (:meth:`AggregateCallback.on_multirun_start
<benchmarks.sweep.aggregate.AggregateCallback>`) which

1. imports pandas, tabulate and matplotlib (Agg, and its PDF backend) and makes the empty
   figures of Figs. 1-2 with their tick objects (:func:`benchmarks.sweep.figures.prepare_figures`)
   while the first job runs;
2. reads each job's files (metrics.json, .hydra/*.yaml, timeseries.csv.gz) as the job ends
   (:meth:`job_done`, from the callback's ``on_job_end``: in this process with the basic
   launcher; a launcher that runs its jobs elsewhere sends nothing and all is read at the end)
   into a :class:`benchmarks.sweep.aggregate.FileCache`, which parses a file again if it changed;
3. at the start of the sweep's last job (:meth:`draw_ahead`, from the callback's
   ``on_job_start`` where the sweeper says how many jobs it launches) forks a child (its
   niceness +:data:`PLAN_NICE`) which plans the figures' layouts with that job's lines still
   empty (:func:`benchmarks.sweep.figures.draw_ahead`,
   :mod:`benchmarks.sweep.figure_layout`: the ~400 tick labels' extents of Fig. 1 measured three
   times over, ~1.2-1.7 s CPU) and sends each back as it is done, Fig. 1 first; at the end
   the child is stopped and what it had not planned is laid out as without a plan, so a
   short last job waits for nothing;
4. at the sweep's end (:meth:`aggregate`) runs :func:`benchmarks.sweep.aggregate.write_aggregate`
   on the sweep dir, every job dir found again as the serial path finds them, the figures in
   three processes (``parallel=True``), each figure laid out by its plan where the finished
   figure's layout key is the planned one (the last job's lines inside the others' limits),
   else as the serial path does, and sends back the text to print.

Only files go from the jobs to the worker, no state: the files it writes are the ones
:func:`~benchmarks.sweep.aggregate.aggregate` writes in this process (tested). If the worker cannot
start (no ``os.fork``, macOS, other threads running, ``VMSCTL_AGGREGATE_WORKER=0``), dies,
reports an error or takes longer than :data:`TIMEOUT_S`, the caller aggregates in its own
process as before, so no table or figure is lost; a failure of the worker is reported as one
line on stderr.
"""

from __future__ import annotations

import json
import os
import pickle
import select
import signal
import sys
import time
from pathlib import Path

from benchmarks.sweep import figures as figs
from benchmarks.sweep.jobs import FileCache, load_job

__all__ = ["AggregationWorker", "ENV", "TIMEOUT_S", "TRACE_ENV", "PLAN_NICE", "PLAN_NICE_ENV",
           "PLAN_WAIT_ENV"]

#: ``VMSCTL_AGGREGATE_WORKER=0`` (or false/no/off): aggregate at the sweep's end in the sweep's
#: own process, as without the worker
ENV = "VMSCTL_AGGREGATE_WORKER"
#: seconds the sweep waits for the worker's files before it stops the worker and writes them
TIMEOUT_S = 300.0
#: ``VMSCTL_AGGREGATE_TRACE=1``: the worker prints its warm-up's CPU time, the layouts planned
#: ahead and the end's wall and CPU time (one line on stderr)
TRACE_ENV = "VMSCTL_AGGREGATE_TRACE"
#: the niceness added to the child that plans the figures' layouts while the last job runs
#: (``VMSCTL_AGGREGATE_PLAN_NICE=N`` sets another). 0: with a free core (the sweep's jobs use
#: one) it costs the job nothing; on a busy shared machine +10 starved it (no plan in 4 of 6
#: sweeps at load ~2, 2026-12-16), while 0 planned in time in 3 of 3
PLAN_NICE = 0
PLAN_NICE_ENV = "VMSCTL_AGGREGATE_PLAN_NICE"
#: ``VMSCTL_AGGREGATE_PLAN_WAIT=S``: at the end, wait up to S seconds for a plan not finished
#: yet (default 0: drop it; the tests wait)
PLAN_WAIT_ENV = "VMSCTL_AGGREGATE_PLAN_WAIT"


class AggregationWorker:
    """The parent's handle on a worker process (see the module docstring)."""

    def __init__(self, pid: int, commands: int, results: int) -> None:
        self.pid = pid
        self._commands = commands  # write end of the command pipe
        self._results = results  # read end of the result pipe
        self._owner = os.getpid()

    # ------------------------------------------------------------------ parent side
    @classmethod
    def start(cls, figures: bool = True, write=None) -> AggregationWorker | None:
        """Fork the worker (``figures``: it imports matplotlib too) that aggregates with
        ``write`` (the caller's :func:`benchmarks.sweep.aggregate.write_aggregate`, passed in so
        that this module imports no module above it); None where it cannot start (the caller
        aggregates itself)."""
        if write is None:
            return None
        if os.environ.get(ENV, "1").strip().lower() in ("0", "false", "no", "off"):
            return None
        if not figs._can_fork():
            return None
        cmd_r, cmd_w = os.pipe()
        res_r, res_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        parent = os.getpid()
        try:
            pid = os.fork()
        except OSError:
            for fd in (cmd_r, cmd_w, res_r, res_w):
                os.close(fd)
            return None
        if pid == 0:  # pragma: no cover - the worker (coverage does not follow it)
            os.close(cmd_w)
            os.close(res_r)
            code = 1
            try:
                code = _serve(cmd_r, res_w, parent, figures, write)
            finally:
                os._exit(code)
        os.close(cmd_r)
        os.close(res_w)
        return cls(pid, cmd_w, res_r)

    def job_done(self, job_dir: str | Path | None) -> None:
        """Tell the worker that the job of ``job_dir`` ended (its files are written)."""
        if job_dir is None or os.getpid() != self._owner or self._commands < 0:
            return
        if not self._send({"op": "job", "dir": str(job_dir)}):
            self._commands = -1  # the worker is gone; aggregate() says so

    def draw_ahead(self, root: str | Path, job_dir: str | Path | None) -> None:
        """Tell the worker that the job of ``job_dir`` (under the sweep dir ``root``), just
        started, is the sweep's last: it plans the figures' layouts while the job runs."""
        if job_dir is None or os.getpid() != self._owner or self._commands < 0:
            return
        if not self._send({"op": "ahead", "root": str(root), "dir": str(job_dir)}):
            self._commands = -1

    def aggregate(self, root: str | Path, figures: bool = True,
                  timeout: float = TIMEOUT_S) -> str | None:
        """Have the worker write the tables (and figures) of ``root``; returns the text to
        print, or None if it failed (one line on stderr says why; the worker is gone, and the
        caller writes the files itself)."""
        if os.getpid() != self._owner:
            return None
        why = None
        try:
            if self._commands < 0 or not self._send(
                    {"op": "aggregate", "dir": str(root), "figures": bool(figures)}):
                why = "it ended early"
            else:
                reply, why = self._reply(timeout)
            if why is None:
                why = self._check(reply, Path(root), figures)
        finally:
            status = self._close()
        if why is None and status not in (0, None):
            why = f"exit status {status}"
        if why is not None:
            print(f"vmsctl: the aggregation worker failed ({why}); aggregating in this process",
                  file=sys.stderr, flush=True)
            return None
        return reply[len(b"ok\n"):].decode("utf-8")

    def _send(self, msg: dict) -> bool:
        data = (json.dumps(msg) + "\n").encode("utf-8")
        try:
            while data:
                data = data[os.write(self._commands, data):]
        except OSError:  # EPIPE: the worker ended
            return False
        return True

    def _reply(self, timeout: float) -> tuple[bytes, str | None]:
        """Everything the worker writes until it closes the pipe; (data, why it failed)."""
        chunks = []
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return b"", f"no answer within {timeout:g} s"
            ready, _, _ = select.select([self._results], [], [], left)
            if ready:
                chunk = os.read(self._results, 1 << 16)
                if not chunk:
                    return b"".join(chunks), None
                chunks.append(chunk)

    @staticmethod
    def _check(reply: bytes, root: Path, figures: bool) -> str | None:
        if not reply.startswith(b"ok\n"):
            return reply.decode("utf-8", "replace").strip() or "no answer"
        names = ["table2.csv", "table2.md", "table2.tex"]
        names += list(figs.FIGURE_FILES) if figures else []
        missing = [n for n in names if not (root / n).is_file()]
        return f"missing {', '.join(missing)}" if missing else None

    def _close(self) -> int | None:
        """Close the pipes and reap the worker (killed if it still runs); its exit status
        (None if someone else reaped it)."""
        for fd in (self._commands, self._results):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._commands = self._results = -1
        try:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid == 0:  # still running: a timeout or an interrupt
                os.kill(self.pid, signal.SIGKILL)
                _, status = os.waitpid(self.pid, 0)
        except ChildProcessError:
            return None
        return os.waitstatus_to_exitcode(status)


# ---------------------------------------------------------------------------- worker side
def _serve(commands: int, results: int, parent: int,
           figures: bool = True, write=None) -> int:  # pragma: no cover - a child
    """The worker's loop: warm up, prefetch each finished job, aggregate on request. Ends when
    it has answered, or when the parent is gone (end of the pipe, or a new parent)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the sweep's; it stops us
    cache = FileCache()
    planner = None
    try:
        c0 = _cpu()
        _warm_up(figures)
        warm = _cpu() - c0
        buf = b""
        while True:
            ready, _, _ = select.select([commands], [], [], 1.0)
            if not ready:
                if os.getppid() != parent:
                    return 0
                continue
            chunk = os.read(commands, 1 << 16)
            if not chunk:
                return 0
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                msg = json.loads(line)
                if msg["op"] == "job":
                    _prefetch(cache, Path(msg["dir"]))
                elif msg["op"] == "ahead" and figures and planner is None:
                    _prefetch(cache, Path(msg["dir"]))  # its .hydra files, for the end too
                    planner = _Planner.start(cache, Path(msg["root"]), Path(msg["dir"]))
                elif msg["op"] == "aggregate":
                    ahead, planned = planner.result(_env_number(PLAN_WAIT_ENV, 0.0)) if planner \
                        else ({}, "none asked")
                    t0, c0 = time.perf_counter(), _cpu()
                    _, text = write(msg["dir"], msg["figures"], cache,
                                                  parallel=True, ahead=ahead)
                    _write_all(results, b"ok\n" + text.encode("utf-8"))
                    if os.environ.get(TRACE_ENV):
                        print(f"vmsctl: aggregation worker: warm-up {warm:.2f} s CPU; "
                              f"layouts ahead: {planned}; at the end "
                              f"{time.perf_counter() - t0:.2f} s wall, {_cpu() - c0:.2f} s "
                              "CPU (with its children)", file=sys.stderr, flush=True)
                    return 0
    except BaseException as exc:
        _write_all(results, f"{type(exc).__name__}: {exc}".encode("utf-8", "replace"))
        return 1
    finally:
        if planner is not None:
            planner.stop()


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _warm_up(figures: bool = True) -> None:  # pragma: no cover - a child
    """What the end would do first: the imports (~0.7 s on this machine) and, for the
    figures, their empty figures and tick objects (:func:`benchmarks.sweep.figures.prepare_figures`,
    ~0.3 s)."""
    import pandas  # noqa: F401
    import tabulate  # noqa: F401

    if figures:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.backends.backend_pdf  # noqa: F401
        import matplotlib.pyplot  # noqa: F401

        figs.prepare_figures()


def _prefetch(cache: FileCache, job_dir: Path) -> None:  # pragma: no cover - a child
    """Read one finished job's files into ``cache`` (a failure here is only a lost head
    start: the end reads again, and reports what the serial path would)."""
    try:
        job = load_job(job_dir, 0, cache)
        figs._timeseries([job], cache)
    except (OSError, ValueError, KeyError, TypeError):  # unreadable now: read (and reported)
        return  # again at the end


class _Planner:  # pragma: no cover - in the worker
    """The child that plans the figures' layouts while the last job runs (module docstring,
    step 3): :func:`benchmarks.sweep.figures.plan_ahead` at niceness +:data:`PLAN_NICE`, each
    figure's layout pickled back through a pipe as it is done. It inherits the worker's file
    cache and empty figures (its own copies: the worker's stay for the end)."""

    def __init__(self, pid: int, fd: int) -> None:
        self.pid, self._fd, self._t0 = pid, fd, time.perf_counter()

    @classmethod
    def start(cls, cache: FileCache, root: Path, job_dir: Path) -> _Planner | None:
        if not figs._can_fork():
            return None
        r, w = os.pipe()
        try:
            pid = os.fork()
        except OSError:
            os.close(r)
            os.close(w)
            return None
        if pid == 0:
            os.close(r)
            code = 1
            try:
                os.nice(int(_env_number(PLAN_NICE_ENV, PLAN_NICE)))
                c0 = _cpu()
                for name, layout in figs.plan_ahead(root, job_dir, cache):  # Fig. 1 first
                    data = pickle.dumps((name, layout, _cpu() - c0))
                    _write_all(w, len(data).to_bytes(8, "little") + data)
                code = 0
            finally:
                os._exit(code)
        os.close(w)
        return cls(pid, r)

    def result(self, wait: float = 0.0) -> tuple[dict, str]:
        """The figures' layouts the child has planned, waiting up to ``wait`` seconds for it
        to finish (then it is stopped: the figures it had not planned yet are laid out at the
        end as without a plan), and a line saying which."""
        deadline = time.monotonic() + wait
        while not (done := os.waitpid(self.pid, os.WNOHANG)[0] != 0) \
                and time.monotonic() < deadline:
            time.sleep(0.02)
        if done:
            self.pid = -1
        else:
            os.kill(self.pid, signal.SIGKILL)  # what it wrote stays in the pipe
        plan, cpu = {}, 0.0
        try:
            data = _read_all(self._fd)
            while len(data) >= 8 and len(data) >= 8 + (n := int.from_bytes(data[:8], "little")):
                name, layout, cpu = pickle.loads(data[8:8 + n])
                plan[name] = layout
                data = data[8 + n:]
        except Exception:
            plan = {}
        finally:
            self.stop()
        line = f"{', '.join(plan) or 'none'} ({cpu:.2f} s CPU)"
        if not done:
            line += f", stopped after {time.perf_counter() - self._t0:.2f} s"
        return plan, line

    def stop(self) -> None:
        if self.pid > 0:
            try:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
            except (OSError, ChildProcessError):
                pass
            self.pid = -1
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


def _env_number(name: str, default: float) -> float:  # pragma: no cover - in the worker
    """``float($name)`` if it is a number >= 0, else ``default``."""
    try:
        value = float(os.environ.get(name, default))
    except ValueError:
        return default
    return value if value >= 0 else default


def _read_all(fd: int) -> bytes:  # pragma: no cover - in the worker
    chunks = []
    while chunk := os.read(fd, 1 << 16):
        chunks.append(chunk)
    return b"".join(chunks)


def _write_all(fd: int, data: bytes) -> None:  # pragma: no cover - a child
    try:
        while data:
            data = data[os.write(fd, data):]
    except OSError:
        pass
