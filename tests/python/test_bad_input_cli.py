"""Bad input through the real command line (``python -m flexarm`` in a subprocess, under a
memory limit and a timeout): one line on stderr, exit status 2, no traceback, nothing changed.

Add a case as one row of :data:`CASES`. Every case runs in a fresh folder (``{tmp}`` in its
arguments) that its ``setup`` fills; the folder, byte for byte and mode for mode, and the
paths in ``watch`` must be the same afterwards. The cases run in parallel, once per module.
Interrupted, killed and concurrent runs are the tests at the end.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import stat
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

MEMORY_LIMIT = 1 << 30  # bytes of address space per run: a run that needs more fails here
TIMEOUT_S = 120.0  # per run, on a loaded 2-core machine; a case takes about a second
DEEP = 3000  # nesting of the deep scenario files (Python's recursion limit is 1000)
SIM = ("simulate", "--controller", "pd", "--duration", "0.1")


@dataclass(frozen=True)
class Case:
    """One bad input: ``flexarm ARGS`` must fail with one line containing ``message``."""

    name: str
    args: tuple[str, ...]  # "{tmp}" is the case's folder
    message: str  # a part of the one-line error
    setup: Callable[[Path], None] = lambda tmp: None
    watch: tuple[str, ...] = ()  # paths outside {tmp} that must not change
    file_size_limit: int | None = None  # RLIMIT_FSIZE, bytes: a disk that fills up


def _write(files: dict[str, str | bytes], mode: int | None = None) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        for name, content in files.items():
            path = tmp / name
            path.parent.mkdir(parents=True, exist_ok=True)
            if isinstance(content, bytes):
                path.write_bytes(content)
            else:
                path.write_text(content)
            if mode is not None:
                path.chmod(mode)

    return setup


def _mkdir(*names: str) -> Callable[[Path], None]:
    return lambda tmp: [(tmp / n).mkdir(parents=True) for n in names] and None


OLD_CSV = {"out.csv": "precious\n"}
UNKNOWN_KEY = {"s.toml": "[controllers.pd]\nki = 1.0\n"}
OLD_REPORT = {
    "rep/index.html": "old report",
    "rep/metrics.json": '{"flexarm_version": "old"}',
    "rep/figures/fig5_open.png": b"\x89PNG old",
    "rep/data/trajectory_open.csv": "t\n0\n",
}

CASES: list[Case] = [
    # -- output files ---------------------------------------------------------------------
    Case("csv to /dev/full", (*SIM, "--csv", "/dev/full"), "No space left on device",
         watch=("/dev/full",)),
    Case("csv to a folder", (*SIM, "--csv", "{tmp}/d"), "it is a folder", _mkdir("d")),
    Case("csv in a missing folder", (*SIM, "--csv", "{tmp}/no/x.csv"), "does not exist"),
    Case("csv under a file", (*SIM, "--csv", "{tmp}/out.csv/x.csv"), "Not a directory",
         _write(OLD_CSV)),
    Case("csv empty", (*SIM, "--csv", ""), "argument --csv: must name a file or folder"),
    Case("csv on a full disk", (*SIM, "--csv", "{tmp}/out.csv"), "File too large",
         _write(OLD_CSV, 0o600), file_size_limit=4096),
    Case("csv kept after a bad scenario",
         (*SIM, "--scenario", "{tmp}/s.toml", "--csv", "{tmp}/out.csv"),
         "unknown key 'controllers.pd.ki'", _write({**UNKNOWN_KEY, **OLD_CSV}, 0o600)),
    Case("sweep csv to a folder", ("sweep", "--scenario", "{tmp}/s.toml", "--csv", "{tmp}"),
         "it is a folder", _write({"s.toml": "[sweep]\n"})),
    # -- report folders -------------------------------------------------------------------
    Case("report out empty", ("report", "--out", ""), "argument --out: must name a file or"),
    Case("report out is a file", ("report", "--out", "{tmp}/out.csv"), "it is not a folder",
         _write(OLD_CSV)),
    Case("report out holds other files", ("report", "--out", "{tmp}/rep"),
         "it holds 'notes.txt'", _write({**OLD_REPORT, "rep/notes.txt": "mine"})),
    Case("report with an unknown section keeps the old report",
         ("report", "--out", "{tmp}/rep", "--sections", "scenario,lqg"),
         "sections must be one of scenario, paper", _write(OLD_REPORT)),
    Case("report with a bad scenario keeps the old report",
         ("report", "--out", "{tmp}/rep", "--scenario", "{tmp}/s.toml"),
         "unknown key 'controllers.pd.ki'", _write({**OLD_REPORT, **UNKNOWN_KEY})),
    # -- scenario files nested thousands deep -------------------------------------------------
    Case("nested unknown tables", ("modes", "--scenario", "{tmp}/s.toml"),
         "unknown key 'zz' (allowed here:",
         _write({"s.toml": "[" + ".".join(["zz"] * DEEP) + "]\nx = 1\n"})),
    Case("nested tables under a number", ("modes", "--scenario", "{tmp}/s.toml"),
         "controllers.pd.kp must be a number, got {'a': {'a': {...}}}",
         _write({"s.toml": "[controllers.pd.kp" + ".a" * DEEP + "]\nx = 1\n"})),
    Case("nested inline tables", ("modes", "--scenario", "{tmp}/s.toml"),
         "nests inline tables or arrays too deeply",
         _write({"s.toml": "x = " + "{a = " * DEEP + "1" + "}" * DEEP + "\n"})),
    Case("nested arrays", ("modes", "--scenario", "{tmp}/s.toml"),
         "nests inline tables or arrays too deeply",
         _write({"s.toml": "[controllers.lqr_paper]\ngain = " + "[" * DEEP + "]" * DEEP})),
    Case("nested sweep grid", ("sweep", "--scenario", "{tmp}/s.toml"),
         "sweep.grid.controllers.pd.kp must be a non-empty list",
         _write({"s.toml": '[sweep]\ncontroller = "pd"\n[sweep.grid."controllers.pd.kp"'
                 + ".a" * DEEP + "]\nx = 1\n"})),
    # -- argument errors: one line, not usage text ---------------------------------------------
    Case("verify bad controller", ("verify", "--controller", "bogus"),
         "argument --controller: invalid choice: 'bogus'"),
    Case("verify bad number", ("verify", "--duration", "x"), "invalid float value: 'x'"),
    Case("verify bad rate", ("verify", "--rate", "-1"), "simulation.rate_hz must be finite"),
    Case("missing command", (), "the following arguments are required: COMMAND"),
    Case("unknown command", ("bogus",), "invalid choice: 'bogus'"),
    Case("missing option", ("simulate",), "required: --controller"),
    Case("unknown option", ("modes", "--bogus"), "unrecognized arguments: --bogus"),
    Case("scenario empty", ("modes", "--scenario", ""), "argument --scenario: must name"),
    # -- sizes past their limits (docs/limits.md): refused before any allocation -----------------
    Case("duration 1e5", ("simulate", "--controller", "pd", "--duration", "1e5"),
         "duration_s * rate_hz = 100000000 samples would need 8.94 GiB for the trajectory; "
         "the limit is 20000000 samples"),
    Case("duration 1e6", ("simulate", "--controller", "pd", "--duration", "1e6"),
         "1000000000 samples would need 89.4 GiB"),
    Case("verify duration 1e6", ("verify", "--controller", "pd", "--duration", "1e6"),
         "1000000000 samples would need 89.4 GiB"),
    Case("verify rate 1e12", ("verify", "--rate", "1e12"),
         "2000000000000 samples would need 175 TiB"),
    Case("substeps 2**31", ("simulate", "--controller", "pd", "--substeps", "2147483648"),
         "substeps = 2147483648 RK4 steps per period would need 2147483648 matrix products"),
    Case("substeps 2**31 in a file", ("simulate", "--controller", "pd", "--scenario",
                                      "{tmp}/s.toml"),
         "the limit is 100000", _write({"s.toml": "[simulation]\nsubsteps = 2147483648\n"})),
    Case("substeps 1e9", ("simulate", "--controller", "pd", "--substeps", "1000000000"),
         "substeps = 1000000000 RK4 steps"),
    Case("sweep axis of 1e8 points", ("sweep", "--scenario", "{tmp}/s.toml"),
         "num = 100000000 points would need 140 GiB for the results; the limit is 1e+06",
         _write({"s.toml": '[sweep]\ncontroller = "dfs"\n[sweep.grid]\n"controllers.dfs.k" = '
                           "{ start = 1.0, stop = 100.0, num = 100000000 }\n"})),
    Case("sweep product of large axes", ("sweep", "--scenario", "{tmp}/s.toml"),
         "the sweep grid has 10000 x 10000 = 1e+08 points",
         _write({"s.toml": '[sweep]\ncontroller = "dfs"\n[sweep.grid]\n"controllers.dfs.k" = '
                           "{ start = 1.0, stop = 100.0, num = 10000 }\n"
                           '"controllers.dfs.tau_s" = '
                           "{ start = 0.001, stop = 0.01, num = 10000 }\n"})),
    Case("stability tau 100", ("stability", "--tau", "100"),
         "100000 samples would need an eigenproblem of 100006 unknowns (74.5 GiB"),
    Case("stability tau 3", ("stability", "--tau", "3"), "3000 samples would need"),
    Case("thickness 1e-300", ("modes", "--scenario", "{tmp}/s.toml"),
         "the area b h (m^2) = 1.9008e-302 is outside [1e-100, 1e100]",
         _write({"s.toml": "[beam]\nthickness = 1e-300\n"})),
]  # fmt: skip


def _limits(file_size: int | None) -> Callable[[], None]:
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        if file_size is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_size, file_size))

    return apply


ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONWARNINGS": ""}


def flexarm(
    *args: str, cwd: Path, file_size_limit: int | None = None, **popen: object
) -> subprocess.Popen[str]:
    """``python -m flexarm ARGS`` started in ``cwd`` under the memory limit."""
    return subprocess.Popen(
        [sys.executable, "-m", "flexarm", *args],
        cwd=cwd,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_limits(file_size_limit),
        **popen,  # type: ignore[arg-type]
    )


def snapshot(*roots: Path) -> dict[str, tuple[object, ...]]:
    """Every path under ``roots`` (hidden ones too) with its kind, mode and content."""
    out: dict[str, tuple[object, ...]] = {}

    def visit(path: Path) -> None:
        st = path.lstat()
        kind = stat.S_IFMT(st.st_mode)
        if stat.S_ISLNK(st.st_mode):
            out[str(path)] = (kind, os.readlink(path))
        elif stat.S_ISREG(st.st_mode):
            out[str(path)] = (kind, stat.S_IMODE(st.st_mode), path.read_bytes())
        elif stat.S_ISDIR(st.st_mode):
            out[str(path)] = (kind, stat.S_IMODE(st.st_mode))
            for child in sorted(path.iterdir()):
                visit(child)
        else:  # devices and FIFOs: what they are, never their content
            out[str(path)] = (kind, stat.S_IMODE(st.st_mode), st.st_rdev)

    for root in roots:
        visit(root)
    return out


@dataclass
class Outcome:
    status: int
    stdout: str
    stderr: str
    changed: list[str] = field(default_factory=list)


def _run_case(case: Case, tmp: Path) -> Outcome:
    tmp.mkdir()
    case.setup(tmp)
    roots = (tmp, *map(Path, case.watch))
    before = snapshot(*roots)
    args = [a.replace("{tmp}", str(tmp)) for a in case.args]
    proc = flexarm(*args, cwd=tmp, file_size_limit=case.file_size_limit)
    try:
        out, err = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        err += f"\n(timed out after {TIMEOUT_S:g} s)"
    after = snapshot(*roots)
    changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
    return Outcome(proc.returncode, out, err, changed)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Outcome]]:
    base = tmp_path_factory.mktemp("bad-input")
    full = os.stat("/dev/full")
    try:
        with ThreadPoolExecutor(max_workers=4) as pool:
            runs = [pool.submit(_run_case, c, base / f"case{i}") for i, c in enumerate(CASES)]
        yield {c.name: run.result() for c, run in zip(CASES, runs, strict=True)}
    finally:  # a regression must not leave this machine without /dev/full (the case fails)
        if not stat.S_ISCHR(os.lstat("/dev/full").st_mode) and os.geteuid() == 0:
            os.unlink("/dev/full")
            os.mknod("/dev/full", full.st_mode, full.st_rdev)
            os.chmod("/dev/full", stat.S_IMODE(full.st_mode))  # mknod applies the umask


def assert_one_line_error(status: int, err: str, message: str = "", expected: int = 2) -> None:
    assert status == expected, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert message in err, err


def test_case_names_are_unique():
    assert len({c.name for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_bad_input_is_one_line_status_2_and_changes_nothing(case, outcomes):
    result = outcomes[case.name]
    assert_one_line_error(result.status, result.stderr, case.message)
    assert result.stdout == ""
    assert result.changed == []


# -- outputs that are written: what they are stays what it is -------------------------------


def _read_fifo(path: Path) -> str:
    received: list[str] = []
    reader = threading.Thread(target=lambda: received.append(path.read_text()))
    reader.start()
    reader.join(TIMEOUT_S)
    if reader.is_alive():  # no writer came: open one so that the thread ends
        os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
        reader.join()
        pytest.fail(f"nothing was written to the FIFO {path}")
    return received[0]


def test_outputs_keep_their_kind_and_mode(tmp_path):
    """A 0600 file keeps its mode, a symlink stays a link to its written target, a FIFO is
    written in place, /dev/null stays a device."""
    (tmp_path / "private.csv").write_text("old")
    (tmp_path / "private.csv").chmod(0o600)
    (tmp_path / "target.csv").write_text("old")
    (tmp_path / "link.csv").symlink_to("target.csv")
    os.mkfifo(tmp_path / "pipe.csv")
    null = os.stat("/dev/null")
    runs = {
        name: flexarm(*SIM, "--csv", name, cwd=tmp_path)
        for name in ("private.csv", "link.csv", "pipe.csv", "/dev/null")
    }
    piped = _read_fifo(tmp_path / "pipe.csv")  # the reader the FIFO waits for
    for name, proc in runs.items():
        out, err = proc.communicate(timeout=TIMEOUT_S)
        assert proc.returncode == 0 and err == "", (name, err)
        assert f"trajectory written to {name}" in out
    header = "t,theta,q1,q2,theta_dot,q1_dot,q2_dot,u,tip_deflection"
    assert piped.splitlines()[0] == header and len(piped.splitlines()) == 102
    for name in ("private.csv", "target.csv"):
        assert (tmp_path / name).read_text() == piped, name
    assert stat.S_IMODE((tmp_path / "private.csv").stat().st_mode) == 0o600
    assert os.readlink(tmp_path / "link.csv") == "target.csv"
    assert stat.S_ISFIFO((tmp_path / "pipe.csv").lstat().st_mode)
    assert os.stat("/dev/null").st_mode == null.st_mode
    assert sorted(os.listdir(tmp_path)) == ["link.csv", "pipe.csv", "private.csv", "target.csv"]


def test_a_reader_that_leaves_is_not_an_error(tmp_path):
    """``flexarm modes --json | head -c 0``: the write fails with EPIPE; no message."""
    proc = flexarm("modes", "--modes", "10", "--json", cwd=tmp_path)
    assert proc.stdout is not None
    proc.stdout.close()  # before the process has written anything: it takes >0.1 s to start
    _, err = proc.communicate(timeout=TIMEOUT_S)
    assert proc.returncode == 141 and err == ""


# -- interrupted and killed runs -----------------------------------------------------------


def wait_for(condition: Callable[[], object], proc: subprocess.Popen[str]) -> bool:
    """Poll until ``condition()`` holds (True) or the process has ended (False)."""
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        if condition():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.002)
    raise AssertionError("timed out")


def temporaries(folder: Path) -> list[str]:
    return sorted(n for n in os.listdir(folder) if ".flexarm-tmp." in n)


def test_sigkill_during_csv_leaves_a_temporary_that_the_next_run_removes(tmp_path):
    (tmp_path / "out.csv").write_text("precious\n")
    for duration in ("30", "120", "600"):  # until the kill lands while the CSV is written
        proc = flexarm(*SIM[:-1], duration, "--csv", "out.csv", cwd=tmp_path)
        caught = wait_for(lambda: temporaries(tmp_path), proc)
        proc.kill()
        proc.communicate()
        if caught:
            break
    else:
        pytest.fail("every run ended before it wrote its CSV")
    assert temporaries(tmp_path) == [f".out.csv.flexarm-tmp.{proc.pid}"]
    assert (tmp_path / "out.csv").read_text() == "precious\n"
    later = flexarm(*SIM, "--csv", "out.csv", cwd=tmp_path)
    later.communicate(timeout=TIMEOUT_S)
    assert later.returncode == 0
    assert sorted(os.listdir(tmp_path)) == ["out.csv"]


def _maps(proc: subprocess.Popen[str]) -> str:
    try:
        return Path(f"/proc/{proc.pid}/maps").read_text()
    except OSError:
        return ""


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc/PID/maps")
@pytest.mark.parametrize("loaded", ["_multiarray_umath", "_core.cpython"])
def test_ctrl_c_while_the_package_imports_exits_130_quietly(tmp_path, loaded):
    """SIGINT once the process maps numpy (flexarm/__init__ imports it) or flexarm's own
    extension: the package is importing, or the command has just started."""
    proc = flexarm(*SIM[:-1], "30", cwd=tmp_path)
    assert wait_for(lambda: loaded in _maps(proc), proc), proc.communicate()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=TIMEOUT_S)
    assert_one_line_error(proc.returncode, err, "interrupted", expected=130)
    assert err.startswith("flexarm") and out == ""


def _report_args(tmp: Path) -> tuple[str, ...]:
    (tmp / "short.toml").write_text("[simulation]\nduration_s = 0.5\n")
    return ("report", "--out", "rep", "--scenario", "short.toml", "--quiet", *_FEW_SECTIONS)


# the folder handling is the same for any set of sections; two keep these runs short
_FEW_SECTIONS = ("--sections", "scenario,responses")


def test_killed_and_interrupted_reports_keep_the_old_report(tmp_path):
    _write(OLD_REPORT)(tmp_path)
    old = snapshot(tmp_path / "rep")
    # SIGKILL once the new report's folder is being filled: a leftover, the old report intact
    killed = flexarm(*_report_args(tmp_path), cwd=tmp_path)
    leftover = f".rep.flexarm-tmp.{killed.pid}"
    assert wait_for(lambda: (tmp_path / leftover / "figures").exists(), killed)
    killed.kill()
    killed.communicate()
    assert snapshot(tmp_path / "rep") == old and temporaries(tmp_path) == [leftover]
    # SIGINT: status 130, one line, the old report intact and no temporary (not even the
    # leftover of the killed run, which the new run removes)
    proc = flexarm(*_report_args(tmp_path), cwd=tmp_path)
    mine = f".rep.flexarm-tmp.{proc.pid}"
    assert wait_for(lambda: (tmp_path / mine / "figures").exists(), proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=TIMEOUT_S)
    assert_one_line_error(proc.returncode, err, "flexarm report: interrupted", expected=130)
    assert snapshot(tmp_path / "rep") == old and temporaries(tmp_path) == []


def test_concurrent_reports_leave_one_whole_report(tmp_path):
    """Two reports of different scenarios into one folder at once: the folder ends up as one
    of them, every file from the same run."""
    _write(OLD_REPORT)(tmp_path)
    (tmp_path / "a.toml").write_text("[simulation]\nduration_s = 0.5\n")
    (tmp_path / "b.toml").write_text("[simulation]\nduration_s = 0.7\n")
    runs = [
        flexarm("report", "--out", "rep", "--scenario", s, "--quiet", *_FEW_SECTIONS, cwd=tmp_path)
        for s in ("a.toml", "b.toml")
    ]
    for proc in runs:
        _, err = proc.communicate(timeout=2 * TIMEOUT_S)
        assert proc.returncode == 0 and err == "", err
    rep = tmp_path / "rep"
    source = json.loads((rep / "metrics.json").read_text())["scenario"]["source"]
    rows = {"a.toml": 501, "b.toml": 701}[source]
    assert f"from {source}." in (rep / "index.html").read_text()
    assert f"from {source}." in (rep / "report.md").read_text()
    for csv in (rep / "data").glob("trajectory_*.csv"):
        assert len(csv.read_text().splitlines()) == rows + 1, csv
    assert sorted(os.listdir(tmp_path)) == ["a.toml", "b.toml", "rep"]
    assert not (rep / "figures" / "fig5_open.png").read_bytes().endswith(b"old")
