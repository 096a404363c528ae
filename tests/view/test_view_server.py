# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The viewer's server without a browser: refusals (4xx, and the server lives on), the start-up
errors of the command line, `idmatte view` from the C++ command, Ctrl-C, and the names panel's
endpoints on a 250,000-name manifest."""

import http.client
import json
import os
import signal
import stat
import subprocess
import sys

import pytest
from conftest import BUILD, CITY_NAMES, PYTHONPATH, Server, Truth, to_8bit

import idmatte
import idmatte_reference as ref


@pytest.fixture
def server(start_server, demo_exr):
    return start_server(demo_exr)


def raw_request(server, method, path, host=None, body=None, headers=None):
    """A request with a Host header of our choosing (urllib always sends the real one)."""
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    conn.putrequest(method, path, skip_host=True)
    conn.putheader("Host", host if host is not None else f"127.0.0.1:{server.port}")
    for k, v in (headers or {}).items():
        conn.putheader(k, v)
    if body is not None:
        conn.putheader("Content-Length", str(len(body)))
    conn.endheaders(body)
    r = conn.getresponse()
    data = r.read()
    conn.close()
    return r.status, data


def assert_alive(server):
    status, _, data = server.request("/api/state")
    assert status == 200, data
    assert server.proc.poll() is None


def test_token_is_required_everywhere(server):
    for path in ("/", "/static/view.js", "/api/state", "/api/image?view=matte",
                 "/api/hover?x=1&y=1"):
        status, _, data = server.request(path, token=False)
        assert status == 403, (path, status)
        assert b"token" in data
    status, _, _ = server.request("/api/state?token=wrong" + "x" * 20, token=False)
    assert status == 403
    status, _, _ = server.request("/api/pick", body={"x": 10, "y": 10}, token=False)
    assert status == 403
    assert server.json("/api/state")["list"] == ""      # the refused pick did nothing
    status, _, _ = server.request("/api/state", token=False,
                                  headers={"X-Idmatte-Token": server.token})
    assert status == 200
    assert_alive(server)


def test_host_header_must_be_loopback(server):
    path = f"/api/state?token={server.token}"
    for host in (f"127.0.0.1:{server.port}", f"localhost:{server.port}",
                 f"[::1]:{server.port}", f"LOCALHOST:{server.port}"):
        assert raw_request(server, "GET", path, host)[0] == 200, host
    for host in ("evil.example:%d" % server.port, f"127.0.0.1:{server.port + 1}", "127.0.0.1",
                 "", f"127.0.0.1.evil.example:{server.port}", f"localhost:{server.port}@x"):
        status, data = raw_request(server, "GET", path, host)
        assert status == 403, (host, status)
        assert b"Host" in data
    assert_alive(server)


def test_nothing_outside_the_given_files(server, demo_exr):
    for path in ("/etc/passwd", "/static/../server.py", "/static/server.py",
                 "/static/%2e%2e/session.py", "/static/", "/api/file?path=/etc/passwd",
                 "/" + str(demo_exr), "/api/image/../../etc/passwd"):
        status, _, data = server.request(path)
        assert status == 404, (path, status, data[:100])
    # Frames and layers are chosen among those given, never by path.
    for body in ({"frame": 1}, {"frame": "/etc/passwd"}):
        assert server.request("/api/frame", body)[0] == 400
    assert server.request("/api/layer", {"layer": "/etc/passwd"})[0] == 400
    assert_alive(server)


@pytest.mark.parametrize("path", [
    "/api/hover?x=abc&y=1", "/api/hover?x=1", "/api/hover?x=1e3&y=2", "/api/hover?x=1&y=" + "9" * 40,
    "/api/image?view=bogus", "/api/image?view=matte&w=-1", "/api/image?view=matte&w=99999",
    "/api/image?view=matte&format=exr", "/api/image",
    "/api/tree?offset=-1", "/api/tree?offset=x", "/api/tree?path=no/such/group",
    "/api/tree?path=" + "a" * 2000, "/api/names?q=" + "a" * 2000,
])
def test_malformed_queries(server, path):
    status, _, data = server.request(path)
    assert 400 <= status < 500, (path, status)
    assert json.loads(data)["error"]
    assert_alive(server)


@pytest.mark.parametrize("path,body", [
    ("/api/pick", b"not json"),
    ("/api/pick", b"[1, 2]"),
    ("/api/pick", b'{"x": 1.5, "y": 2}'),
    ("/api/pick", b'{"x": "1", "y": 2}'),
    ("/api/pick", b'{"x": 1, "y": 2, "mode": "smash"}'),
    ("/api/pick", b'{"x": 1, "y": 2, "extra": 1}'),
    ("/api/pick", b'{"x": true, "y": 2}'),
    ("/api/list", b'{"list": 5}'),
    ("/api/list", b'{"list": "\\"unclosed"}'),
    ("/api/grade", b'{"grade": {"exposure": 1e9}}'),
    ("/api/grade", b'{"grade": {"exposure": NaN}}'),
    ("/api/grade", b'{"grade": {"slope": [1, 1]}}'),
    ("/api/grade", b'{"grade": {"gamma": 2}}'),
    ("/api/grade", b'{"before": "yes"}'),
    ("/api/layer", b'{"layer": ["CryptoObject"]}'),
    ("/api/entries", b'{"entries": "bunny1:*"}'),
    ("/api/entries", b'{"entries": []}'),
    ("/api/entries", b'{"entries": [""]}'),
    ("/api/entries", b'{"entries": [1]}'),
    ("/api/entries", b'{"entries": ["a"], "mode": "toggle"}'),
    ("/api/entries", b'{"entries": ["<zzz>"]}'),
    ("/api/save", b'{"kind": "matte", "name": "../x.exr"}'),
    ("/api/save", b'{"kind": "matte", "name": "/tmp/x.exr"}'),
    ("/api/save", b'{"kind": "matte", "name": ".hidden.exr"}'),
    ("/api/save", b'{"kind": "matte", "name": "a/b.exr"}'),
    ("/api/save", b'{"kind": "script", "name": "x.sh"}'),
    ("/api/save", b'{"kind": "matte", "name": "' + b"x" * 300 + b'"}'),
])
def test_malformed_bodies(server, path, body):
    status, _, data = server.request(path, raw=body)
    assert 400 <= status < 500, (path, body, status, data)
    assert json.loads(data)["error"]
    assert sorted(server.save_dir.iterdir()) == []
    assert_alive(server)


def test_bodies_are_bounded(server):
    status, _, _ = server.request("/api/list", raw=json.dumps({"list": "a" * 400_000}).encode())
    assert status == 413
    status, _, _ = server.request("/api/list", raw=json.dumps({"list": "a," * 70_000}).encode())
    assert status == 400
    assert_alive(server)


def test_wrong_methods_and_content_type(server):
    assert server.request("/api/pick")[0] == 405
    status, _, _ = server.request("/api/pick", raw=b'{"x": 1, "y": 1}',
                                  headers={"Content-Type": "text/plain"})
    assert status == 400
    assert_alive(server)


def test_api_pick_and_matte_follow_the_truth(server, demo_exr):
    """The endpoints the page uses, without the page: pick, remove, matte pixels."""
    truth = Truth(demo_exr)
    assert server.json("/api/pick", {"x": 110, "y": 195})["list"] == "bunny1:body"
    assert server.json("/api/pick", {"x": 110, "y": 195})["list"] == "bunny1:body"  # no repeat
    m = server.matte()
    assert (abs(m.astype(int) - to_8bit(truth.matte(["bunny1:body"]))) <= 1).all()
    # At screen resolution: a smaller image of the same matte.
    assert server.matte(width=240).shape == (135, 240)
    assert server.json("/api/pick", {"x": 110, "y": 195, "mode": "remove"})["list"] == ""
    assert server.matte().max() == 0
    # Outside the image: refused with the image's size, the list unchanged.
    server.json("/api/pick", {"x": 110, "y": 195})
    status, _, data = server.request("/api/pick", {"x": -5, "y": 10_000})
    assert status == 400 and "outside the image" in json.loads(data)["error"]
    assert server.json("/api/state")["list"] == "bunny1:body"
    assert server.json("/api/hover?x=-5&y=3")["ids"] == []


def test_responses_forbid_external_loads(server):
    status, headers, page = server.request("/")
    assert status == 200
    csp = headers["Content-Security-Policy"]
    assert "default-src 'none'" in csp and "script-src 'self'" in csp
    assert headers["Referrer-Policy"] == "no-referrer"
    # The page and its assets name no other origin.
    for path in ("/", "/static/view.js", "/static/view.css"):
        text = server.request(path)[2].decode()
        assert "http://" not in text and "https://" not in text and "//cdn" not in text, path


def run_view(*args):
    env = {"PYTHONPATH": PYTHONPATH, "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "idmatte.view", *args], capture_output=True,
                          text=True, timeout=60, env=env)


def test_start_up_errors_are_one_line(tmp_path, demo_exr):
    cases = [
        ([str(tmp_path / "missing.exr")], "missing.exr: no such file"),
        ([str(demo_exr), "--frames", "1-3"], "has no frame token"),
        ([str(demo_exr), "--layer", "Nope"], "Nope"),
        ([str(demo_exr), "--save-dir", str(tmp_path / "nowhere")], "not a folder"),
        ([str(tmp_path / "shot.####.exr"), "--frames", "1-2"], "missing frames 1-2 (2 frames)"),
        # The CLI's resolution and words (idmatte.sequence_frames), with its hint for #.
        ([str(tmp_path / "shot.#.exr")],
         "no files match this sequence (# is one digit here: #### is four)"),
        ([str(demo_exr), "--port", "70000"], "--port"),
    ]
    for args, text in cases:
        r = run_view(*args)
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("idmatte view: error:"), (args, r.stderr)
        assert text in lines[0], (args, lines)
    (tmp_path / "bad.exr").write_bytes(b"not an exr at all")
    r = run_view(str(tmp_path / "bad.exr"))
    assert r.returncode == 2 and "bad.exr" in r.stderr and "Traceback" not in r.stderr


def test_idmatte_view_from_the_command_and_ctrl_c(start_server, demo_exr):
    """`idmatte view FILE`: the C++ command hands over to the same server; Ctrl-C stops it."""
    exe = BUILD / "bin" / "idmatte"
    assert exe.is_file(), f"{exe} not built"
    server = start_server(demo_exr, command=[str(exe), "view"])
    assert server.json("/api/state")["layer"] == "CryptoObject"
    assert server.json("/api/pick", {"x": 160, "y": 140})["list"] == "bunny1:head"
    code, out = server.stop()
    assert code == 0 and "stopped" in out
    help_text = subprocess.run([str(exe), "--help"], capture_output=True, text=True).stdout
    assert "idmatte view INPUT" in help_text
    r = subprocess.run([str(exe), "view", "--help"], capture_output=True, text=True, timeout=60,
                       env={"PATH": "/usr/bin:/bin"})
    assert r.returncode == 0 and "--save-dir" in r.stdout and "--frames" in r.stdout


def test_ctrl_c_stops_even_when_sigint_was_ignored_and_sigterm_stops(start_server, demo_exr,
                                                                    tmp_path):
    """A background job of a non-interactive shell starts with SIGINT ignored (and Python then
    raises no KeyboardInterrupt): the server still stops on Ctrl-C, and on SIGTERM."""
    ignoring = ["/bin/sh", "-c", 'trap "" INT; exec "$0" "$@"', sys.executable, "-m",
                "idmatte.view"]
    server = start_server(demo_exr, command=ignoring)
    assert server.json("/api/state")["layer"] == "CryptoObject"
    code, out = server.stop()  # SIGINT
    assert code == 0 and "stopped" in out, (code, out)
    server = start_server(demo_exr)
    server.proc.send_signal(signal.SIGTERM)
    code, out = server.stop()
    assert code == 0 and "stopped" in out, (code, out)
    # A second signal while it stops (a `kill`, then a Ctrl-C) is still a clean stop: sent
    # right after "stopped" is printed, it killed the shutting-down interpreter (exit -2).
    server = Server([demo_exr], tmp_path)  # not start_server's: this test reads its output
    server.proc.send_signal(signal.SIGTERM)
    lines = [server.proc.stdout.readline()]
    while lines[-1] and "stopped" not in lines[-1]:
        lines.append(server.proc.stdout.readline())
    assert "stopped" in lines[-1], lines
    server.proc.send_signal(signal.SIGINT)
    assert server.proc.wait(timeout=20) == 0


def test_save_writes_only_into_save_dir(server, demo_exr):
    server.json("/api/pick", {"x": 110, "y": 195})
    r = server.json("/api/save", {"kind": "matte", "name": "m"})
    assert r["name"] == "m.exr"
    pixels, _ = ref.read_image(server.save_dir / "m.exr")
    assert (pixels[..., 0] == Truth(demo_exr).matte(["bunny1:body"])).all()
    r = server.json("/api/save", {"kind": "graded", "name": "g.png"})
    assert (server.save_dir / "g.png").stat().st_size > 0
    # A symlink planted in the save folder is not followed.
    (server.save_dir / "link.exr").symlink_to(server.save_dir.parent / "target.exr")
    status, _, _ = server.request("/api/save", {"kind": "matte", "name": "link.exr"})
    assert status == 400
    assert not (server.save_dir.parent / "target.exr").exists()
    assert sorted(p.name for p in server.save_dir.iterdir()) == ["g.png", "link.exr", "m.exr"]


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_saves_honour_the_umask(start_server, demo_exr, umask):
    """The viewer's saves go through the core's writer, as the CLI's outputs do: atomic (no
    temporary left behind) and with the mode any new file gets, 0666 less the umask."""
    old = os.umask(umask)
    try:
        server = start_server(demo_exr)  # the server inherits this umask
    finally:
        os.umask(old)
    server.json("/api/pick", {"x": 110, "y": 195})
    server.json("/api/save", {"kind": "matte", "name": "m"})
    server.json("/api/save", {"kind": "graded", "name": "g.png"})
    assert sorted(p.name for p in server.save_dir.iterdir()) == ["g.png", "m.exr"]
    for name in ("m.exr", "g.png"):
        mode = stat.S_IMODE((server.save_dir / name).stat().st_mode)
        assert mode == 0o666 & ~umask, (name, oct(mode))
    # The graded picture: display-referred RGB, 8 bits, as write_png always wrote it.
    import OpenImageIO as oiio
    png = oiio.ImageBuf(str(server.save_dir / "g.png"))
    assert png.spec().format == oiio.UINT8 and png.spec().nchannels == 3


def test_help_says_which_layer_opens_first(tmp_path, demo_exr):
    """The demo has CryptoAsset, CryptoMaterial and CryptoObject: the help says the viewer opens
    the one ending in Object, and it does."""
    r = run_view("--help")
    text = " ".join(r.stdout.split())
    assert r.returncode == 0 and "ends in 'Object', such as CryptoObject" in text, r.stdout
    assert "(default: the first)" not in text
    layers = idmatte.open(str(demo_exr)).layers
    assert layers.index("CryptoObject") > 0  # not simply the first


def test_tree_levels_and_pages_follow_the_reference(start_server, city_exr):
    """/api/tree on 250,000 names: one level per request, in pages, each node as the
    reference's names_tree has it (counts, paths, entries)."""
    from urllib.parse import quote
    names = list(Truth(city_exr).manifest)
    server = start_server(city_exr)

    def level(path, offset=0):
        return server.json(f"/api/tree?path={quote(path)}&offset={offset}")

    def want_children(tree):
        return [{"name": k, **{f: v for f, v in n.items() if f != "children"}}
                for k, n in sorted(tree["children"].items())]

    top = level("")
    want = ref.names_tree(names, 1)
    assert top["count"] == CITY_NAMES and top["total"] == 1
    assert top["children"] == want_children(want)
    assert top["children"][0]["entries"] == ["/city/*"]

    want = ref.names_tree(names, 1, under="/city/block_0003")
    pages = [level("/city/block_0003", offset) for offset in (0, 500, 1000)]
    assert [len(p["children"]) for p in pages] == [500, 500, 0]
    assert all(p["total"] == 1000 and p["count"] == 1000 for p in pages)
    assert pages[0]["entries"] == ["/city/block_0003/*"]
    assert pages[0]["children"] + pages[1]["children"] == want_children(want)
    # The same node spelled with the other separators.
    assert level("city:block_0003")["children"] == pages[0]["children"]


def test_names_search_and_list_edits(start_server, city_exr):
    import fnmatch
    from urllib.parse import quote
    names = sorted(Truth(city_exr).manifest)
    server = start_server(city_exr)

    r = server.json("/api/names?q=PROP_017")
    want = [n for n in names if "prop_017" in n]
    assert r["total"] == len(want) == 250 and r["limit"] == 200
    assert [e["name"] for e in r["names"]] == want[:200]
    pattern = "/city/block_000[12]/prop_00?/geo"
    r = server.json(f"/api/names?q={quote(pattern)}")
    want = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
    assert r["total"] == 20 and [e["name"] for e in r["names"]] == want
    assert all(e["entry"] == ref.escape_name(e["name"]) for e in r["names"])

    s = server.json("/api/entries", {"entries": ["/city/block_0003/*"]})
    assert s["list"] == "/city/block_0003/*" and s["entries"] == ["/city/block_0003/*"]
    s = server.json("/api/entries", {"entries": [want[0], "/city/block_0003/*"]})
    assert s["entries"] == ["/city/block_0003/*", want[0]]
    s = server.json("/api/entries", {"entries": ["/city/block_0003/*"], "mode": "remove"})
    assert s["entries"] == [want[0]]
