"""A throw-away PostgreSQL server on loopback for the tests, as `.ci/run` starts one.

``.ci/run`` starts a server itself and exports ``GEYER_TEST_POSTGRES_URL``; when that variable is
unset, :func:`server` starts its own from locally installed binaries (Debian: ``apt-get install
postgresql``) if there are any: ``initdb`` into a temporary folder with trust authentication,
``postgres`` on a free loopback port with its socket in that folder, a database ``geyer_test``,
and ``kill -INT`` (fast shutdown) at the end. As root the server runs as user ``postgres`` (it
refuses root). :func:`unavailable` says why no server can be had (then the tests skip).
"""

from __future__ import annotations

import contextlib
import glob
import os
import pwd
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

ENV = "GEYER_TEST_POSTGRES_URL"
DB = "geyer_test"


def bin_dir() -> Path | None:
    """The folder of ``initdb``/``postgres``: Debian's newest version, else one on PATH."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"),
                   key=lambda p: [int(x) if x.isdigit() else 0
                                  for x in Path(p).parent.parent.name.split(".")])
    if found:
        return Path(found[-1]).parent
    initdb = shutil.which("initdb")
    if initdb and (Path(initdb).parent / "postgres").exists():
        return Path(initdb).parent
    return None


def _run_as() -> pwd.struct_passwd | None:
    """The user the server runs as: ``postgres`` when we are root, else ourselves."""
    if os.geteuid() != 0:
        return None
    return pwd.getpwnam("postgres")


def unavailable() -> str | None:
    """Why :func:`server` cannot start one here, or None if it can."""
    if bin_dir() is None:
        return (f"{ENV} is unset and no PostgreSQL server binaries are installed "
                "(Debian: apt-get install postgresql)")
    if os.geteuid() == 0:
        try:
            pwd.getpwnam("postgres")
        except KeyError:
            return (f"{ENV} is unset and, running as root, there is no user 'postgres' to run "
                    "a server as")
    return None


def free_port(first: int = 55432, count: int = 200) -> int:
    for port in range(first, first + count):
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError(f"no free loopback port in {first}..{first + count - 1}")


@contextlib.contextmanager
def server(timeout: float = 60.0) -> Iterator[str]:
    """Start a throw-away server; yields its SQLAlchemy URL (database ``geyer_test``)."""
    bindir = bin_dir()
    if bindir is None:
        raise RuntimeError(unavailable())
    user = _run_as()
    tmp = Path(tempfile.mkdtemp(prefix="geyer-pg-"))
    data, log = tmp / "data", tmp / "server.log"
    drop: dict = {}  # run initdb and postgres as that user
    if user is not None:
        os.chown(tmp, user.pw_uid, user.pw_gid)
        drop = {"user": user.pw_uid, "group": user.pw_gid, "extra_groups": []}
    proc = None
    try:
        try:
            with open(log, "ab") as out:
                subprocess.run([str(bindir / "initdb"), "-D", str(data), "-U", "postgres",
                                "--auth=trust", "-E", "UTF8", "--locale=C", "--no-sync"],
                               stdout=out, stderr=subprocess.STDOUT, check=True, cwd=tmp, **drop)
                port = free_port()
                proc = subprocess.Popen([str(bindir / "postgres"), "-D", str(data), "-h",
                                         "127.0.0.1", "-p", str(port), "-k", str(tmp),
                                         "-c", "fsync=off"],
                                        stdout=out, stderr=subprocess.STDOUT, cwd=tmp, **drop)
            deadline = time.monotonic() + timeout
            while subprocess.run([str(bindir / "pg_isready"), "-q", "-h", "127.0.0.1", "-p",
                                  str(port)], check=False).returncode != 0:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("PostgreSQL did not start: " + log.read_text()[-2000:])
                time.sleep(0.2)
            subprocess.run([str(bindir / "psql"), "-q", "-h", "127.0.0.1", "-p", str(port),
                            "-U", "postgres", "-d", "postgres", "-c", f"CREATE DATABASE {DB}"],
                           check=True, capture_output=True)
        except subprocess.CalledProcessError as e:
            raise RuntimeError(f"{Path(e.cmd[0]).name} failed: " + log.read_text()[-2000:]
                               + (e.stderr or b"").decode(errors="replace")) from None
        yield f"postgresql+psycopg2://postgres@127.0.0.1:{port}/{DB}"
    finally:
        if proc is not None and proc.poll() is None:
            proc.send_signal(signal.SIGINT)  # fast shutdown
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":  # start one by hand: prints its URL; Ctrl-C or SIGTERM stops it
    import sys

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    with server() as url:
        print(url, flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            signal.pause()
