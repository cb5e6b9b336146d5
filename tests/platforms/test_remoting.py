"""fmpy drives the win64 binary from Linux through its remoting (fmpy.util.add_remoting): a copy
of BicycleLPV.fmu with only binaries/win64 gets fmpy's linux64 client, which starts fmpy's
win64 server under Wine; the server loads BicycleLPV.dll and answers over TCP.

Three pitfalls, each worked around here, in the test only:
- the client starts the server as `wine64 server_tcp.exe MODEL.dll LOCKFILE` through /bin/sh,
  and Debian installs wine64 outside PATH: a `wine64` script in a temporary folder put first
  on PATH runs /usr/lib/wine/wine64;
- the server polls the lock file (a Linux path, which it opens as a Windows one under Wine) to
  notice that its client died, fails to lock it and exits at once: the script drops that
  argument (the server then runs until the client kills it, which fmi2FreeInstance does);
- the port is fixed (8080, fmpy's rpc default) and the client connects to whatever listens
  there: the test takes a machine-wide lock file so two suites on this machine never share it,
  and fails, naming the port, if something else is listening there.
"""

from __future__ import annotations

import fcntl
import json
import socket
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu, supported_platforms
from fmpy.util import add_remoting

from support.platforms import WINE64

PORT = 8080
MACHINE_LOCK = Path("/tmp/riderless-fmpy-remoting.lock")
# fmpy's remoting client waits for the server's answer without a timeout: in one CI rehearsal
# on a fresh clone (2026-12-20) the Wine server closed the connection and the client waited
# forever. The remoted run therefore goes in a child process given this long (a passing run
# takes about 10 s, most of it Wine starting).
REMOTE_TIMEOUT = 120  # s

# The child: simulate_fmu on the remoted copy, the outputs as JSON lists of floats (repr
# round-trips doubles, so the comparison stays bit for bit).
_REMOTE_RUN = """
import json, sys
from fmpy import simulate_fmu
settings = json.loads(sys.argv[2])
result = simulate_fmu(sys.argv[1], **settings)
print(json.dumps({name: [float(x) for x in result[name]] for name in settings["output"]}))
"""


def win64_only_copy(source: Path, target: Path) -> Path:
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if not info.filename.startswith("binaries/") or info.filename.startswith("binaries/win64/"):
                dst.writestr(info, src.read(info))
    return target


@pytest.fixture
def remoting_environment(wine, tmp_path, monkeypatch):
    launcher = tmp_path / "bin" / "wine64"
    launcher.parent.mkdir()
    # "$1" server_tcp.exe, "$2" the model's DLL; the lock file ("$3") is dropped (see above).
    launcher.write_text(f'#!/bin/sh\nexec "{WINE64}" "$1" "$2"\n')
    launcher.chmod(0o755)
    for key, value in wine.env.items():
        if key.startswith("WINE") or key == "DISPLAY":
            monkeypatch.setenv(key, value)
    monkeypatch.setenv("PATH", f"{launcher.parent}:{wine.env['PATH']}")
    with MACHINE_LOCK.open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        with socket.socket() as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind(("127.0.0.1", PORT))
            except OSError as e:
                pytest.fail(f"port {PORT}, which fmpy's remoting always uses, is taken ({e}): stop what listens there")
        yield
        fcntl.flock(lock, fcntl.LOCK_UN)


def test_fmpy_runs_the_win64_binary_through_remoting_like_linux64(bicycle_fmu, tmp_path, remoting_environment):
    remote = win64_only_copy(bicycle_fmu.path, tmp_path / "BicycleLPV.fmu")
    assert supported_platforms(str(remote)) == ["win64"]
    add_remoting(str(remote), "linux64", "win64")
    assert "linux64" in supported_platforms(str(remote))
    # Open loop at 2 m/s from 1 deg of roll with a steer torque: the bicycle moves, and every
    # value crosses the process boundary as a double (msgpack), so the run must equal the
    # native linux64 one bit for bit (test_platforms.py shows win64 computes linux64's bits).
    settings = dict(start_values={"phi_0": np.radians(1.0), "v": 2.0, "T_delta": 0.05}, stop_time=2.0,
                    step_size=0.01, output_interval=0.01, output=["phi", "delta", "phi_dot", "delta_dot"])
    native = simulate_fmu(str(bicycle_fmu.path), **settings)
    try:
        child = subprocess.run([sys.executable, "-c", _REMOTE_RUN, str(remote), json.dumps(settings)],
                               capture_output=True, text=True, timeout=REMOTE_TIMEOUT)
    except subprocess.TimeoutExpired:
        # Not a wrong answer but no answer: fmpy's client has no timeout (see REMOTE_TIMEOUT).
        pytest.xfail(f"fmpy's remoting under Wine gave no answer within {REMOTE_TIMEOUT} s (its client waits forever)")
    assert child.returncode == 0, child.stdout[-2000:] + child.stderr[-2000:]
    remoted = json.loads(child.stdout.strip().splitlines()[-1])
    assert len(native) == 201
    for name in settings["output"]:
        assert len(remoted[name]) == 201
        assert np.array_equal(np.array(remoted[name]), native[name]), f"{name}: remoted win64 differs from linux64"
    assert np.ptp(native["phi"]) > np.radians(0.5), "the run does not move: the comparison would prove nothing"
