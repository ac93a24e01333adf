"""The shipped systemd unit (deploy/clutchd.service) and configuration (deploy/clutch.toml):
the hardening directives, systemd's own exposure rating, every system call clutchd makes
against the unit's SystemCallFilter=, and SecOC starting as the unit's user with the key the
unit's LoadCredential= hands over (docs/DEPLOY.md, "The service", "The SecOC key")."""
import json
import os
import pathlib
import pwd
import re
import shutil
import subprocess
import tempfile

import pytest

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = pytest.importorskip("tomli")

ROOT = pathlib.Path(__file__).resolve().parents[2]
UNIT = ROOT / "deploy" / "clutchd.service"
BIN = pathlib.Path(os.environ.get("CLUTCHCTL_BIN_DIR", ROOT / "build" / "cpp" / "cpp" / "runtime"))
KEY = "2b7e151628aed2a6abf7158809cf4f3c\n"
CRED = "/run/credentials/clutchd.service/secoc.key"  # systemd's $CREDENTIALS_DIRECTORY/<id>


def directives():
    """{key: [values]} of the unit's [Service] section, comments dropped."""
    out, section = {}, None
    for line in UNIT.read_text(encoding="utf-8").splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("["):
            section = line
            continue
        if section == "[Service]":
            k, v = line.split("=", 1)
            out.setdefault(k, []).append(v)
    return out


def clutchd_exe():
    exe = BIN / "clutchd"
    if not exe.is_file():
        pytest.fail(f"{exe} not found: build the C++ tree first (make cpp) or set CLUTCHCTL_BIN_DIR", pytrace=False)
    return exe


def test_the_unit_has_every_hardening_directive_and_keeps_rt_and_can():
    d = directives()
    want = {"ProtectClock": "yes", "ProtectKernelLogs": "yes", "RestrictSUIDSGID": "yes",
            "ProtectProc": "invisible", "ProcSubset": "pid", "UMask": "0077", "RemoveIPC": "yes",
            "PrivateMounts": "yes", "LimitCORE": "0", "NoNewPrivileges": "yes", "ProtectSystem": "strict",
            "User": "clutchd", "RestartPreventExitStatus": "2", "IPAddressDeny": "any"}
    for k, v in want.items():
        assert d.get(k) == [v], (k, d.get(k))
    assert d["SystemCallFilter"][0] == "@system-service"
    assert "sched_setscheduler" in d["SystemCallFilter"][-1].split()
    # Still what the daemon needs: SCHED_FIFO, mlockall, the raw CAN socket.
    assert set(d["AmbientCapabilities"][0].split()) == {"CAP_NET_RAW", "CAP_SYS_NICE", "CAP_IPC_LOCK"}
    assert d["CapabilityBoundingSet"] == d["AmbientCapabilities"]
    assert "AF_CAN" in d["RestrictAddressFamilies"][0].split()
    assert d["LimitRTPRIO"] == ["90"] and d["LimitMEMLOCK"] == ["infinity"]
    assert "RestrictRealtime" not in d and "PrivateNetwork" not in d
    # SecOC: the key is the unit's credential, and the shipped configuration reads it there.
    assert d["LoadCredential"] == ["secoc.key:/etc/clutchctl/secoc.key"]
    with open(ROOT / "deploy" / "clutch.toml", "rb") as f:
        assert tomllib.load(f)["secoc"]["key_file"] == CRED


def test_systemd_rates_the_unit_at_most_2():
    if shutil.which("systemd-analyze") is None:
        pytest.skip("systemd-analyze not installed (Debian: apt-get install systemd)")
    r = subprocess.run(["systemd-analyze", "security", "--offline=true", str(UNIT)], capture_output=True,
                       text=True, timeout=60)
    m = re.search(r"Overall exposure level for clutchd\.service: ([0-9.]+)", r.stdout)
    assert m, r.stdout + r.stderr
    assert float(m.group(1)) <= 2.0, r.stdout  # 4.3 before issue 22


def _allowed_syscalls():
    """The system calls the unit's SystemCallFilter= lines allow, in order (the first an allow
    list, then ~ removes and plain adds), expanded by systemd-analyze syscall-filter."""
    def expand(names):
        out = set()
        for n in names:
            if n.startswith("@"):
                r = subprocess.run(["systemd-analyze", "syscall-filter", n], capture_output=True, text=True,
                                   check=True)
                for line in r.stdout.splitlines()[1:]:
                    s = line.strip()
                    if s and not s.startswith("#"):
                        out |= expand([s])
            else:
                out.add(n)
        return out
    allowed = set()
    for v in directives()["SystemCallFilter"]:
        names = v.split()
        if names[0].startswith("~"):
            allowed -= expand([names[0][1:]] + names[1:])
        else:
            allowed |= expand(names)
    return allowed


def test_every_system_call_clutchd_makes_passes_the_units_filter(tmp_path):
    if shutil.which("systemd-analyze") is None or shutil.which("strace") is None:
        pytest.skip("needs systemd-analyze and strace (Debian: apt-get install systemd strace)")
    allowed = _allowed_syscalls()
    assert "sched_setscheduler" in allowed and "mlockall" in allowed and "setuid" not in allowed
    # The real-time set-up runs (rt.priority 80, mlockall: the defaults), the loop ticks, the
    # state file is written at shutdown, the summary too; with SecOC keyed.
    key = tmp_path / "k"
    key.write_text(KEY, encoding="utf-8")
    key.chmod(0o600)
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[controller]\ntype = "IV"\n[robust]\nstate_file = "{tmp_path / "s.toml"}"\n', encoding="utf-8")
    used = set()
    # The SocketCAN port up to the interface (no vcan here: it fails to open, exit 1, after its
    # socket and interface look-up calls; the VM tests run it on vcan).
    for args, rc in ((["--can", "sim", "--config", cfg], 0), (["--can", "null", "--secoc-key", key], 0),
                     (["--can", "vcan-none"], 1)):
        log = tmp_path / "strace.log"
        r = subprocess.run(["strace", "-f", "-qq", "-o", str(log), str(clutchd_exe()), *map(str, args),
                            "--duration", "0.3", "--quiet", "--stats-json", str(tmp_path / "s.json")],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == rc, r.stderr
        for line in log.read_text().splitlines():
            m = re.match(r"^\d+\s+([a-z_0-9]+)\(", line)
            if m:
                used.add(m.group(1))
    used.discard("execve")  # strace's own exec of the program
    assert {"sched_setscheduler", "mlockall", "clock_nanosleep"} <= used, sorted(used)
    assert sorted(used - allowed) == []
    # What the port does once the interface is there (cpp/can/socketcan.cpp).
    assert {"socket", "bind", "setsockopt", "ioctl", "recvmmsg", "sendto", "read", "write", "close"} <= allowed


def _unit_user():
    """The unit's user where it exists on this machine, else nobody (CI)."""
    for name in ("clutchd", "nobody"):
        try:
            return pwd.getpwnam(name)
        except KeyError:
            pass
    pytest.skip("no clutchd or nobody user")


def test_secoc_starts_as_the_units_user_with_its_credential_and_not_with_roots_key():
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to run as the unit's user")
    user = _unit_user()
    as_user = ["setpriv", f"--reuid={user.pw_uid}", f"--regid={user.pw_gid}", "--clear-groups",
               "--inh-caps=-all"]
    top = pathlib.Path(tempfile.mkdtemp(prefix="clutchctl-cred-"))
    try:
        top.chmod(0o755)
        # What LoadCredential= leaves on a file system without ACLs: a directory of the unit's
        # alone, the key owned by the unit's user, 0400.
        cred = top / "credentials" / "clutchd.service"
        cred.mkdir(parents=True)
        (top / "credentials").chmod(0o755)
        key = cred / "secoc.key"
        key.write_text(KEY, encoding="utf-8")
        os.chown(key, user.pw_uid, user.pw_gid)
        key.chmod(0o400)
        os.chown(cred, user.pw_uid, user.pw_gid)
        cred.chmod(0o500)
        out = top / "out"
        out.mkdir()
        os.chown(out, user.pw_uid, user.pw_gid)
        cfg = top / "clutch.toml"
        cfg.write_text(f'[secoc]\nkey_file = "{key}"\n', encoding="utf-8")
        cfg.chmod(0o644)
        env = {**os.environ, "CREDENTIALS_DIRECTORY": str(cred)}
        run = lambda *a: subprocess.run([*as_user, str(clutchd_exe()), "--can", "null", "--duration", "0.2",
                                         "--quiet", *map(str, a)], capture_output=True, text=True, timeout=60,
                                        env=env)
        r = run("--config", cfg, "--stats-json", out / "s.json")
        assert r.returncode == 0, r.stderr
        assert json.loads((out / "s.json").read_text())["secoc"] is True
        # systemd's ACL variant: root's file, read access for the user; the mask shows as group r.
        os.chown(key, 0, user.pw_gid)
        key.chmod(0o440)
        r = run("--config", cfg)
        assert r.returncode == 0, r.stderr
        key.chmod(0o460)  # writable by the group: refused even there
        r = run("--config", cfg)
        assert r.returncode == 2 and "or be a systemd credential" in r.stderr, r.stderr
        # The shipped unit before issue 22: root's 0600 key read by User=clutchd directly.
        root_key = top / "root.key"
        root_key.write_text(KEY, encoding="utf-8")
        root_key.chmod(0o600)
        r = run("--secoc-key", root_key)
        assert r.returncode == 2 and r.stderr.strip() == \
            f"clutchd: error: SecOC key file {root_key}: Permission denied", r.stderr
        # The user's own 0600 file outside systemd (a bench): accepted; 0640: refused.
        own = out / "own.key"
        own.write_text(KEY, encoding="utf-8")
        os.chown(own, user.pw_uid, user.pw_gid)
        own.chmod(0o600)
        assert run("--secoc-key", own).returncode == 0
        own.chmod(0o640)
        r = run("--secoc-key", own)
        assert r.returncode == 2 and "mode 0600 or 0400" in r.stderr, r.stderr
    finally:
        shutil.rmtree(top)
