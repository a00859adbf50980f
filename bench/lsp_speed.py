"""``btc lsp``: diagnostics latency after an edit (issue 26).

A ``btc lsp --stdio`` server is started as an editor starts it, a generated ``.bt`` file of
1,000 and of 10,000 lines is opened, and then edited as a user types: each edit (an incremental
``didChange`` of one character inside a tree in the middle of the file, alternately making and
fixing a typo, so that every other check finds an error) is timed from the moment it is sent to
the moment the server publishes the diagnostics of that version.  Also timed: an edit that adds
a line (every later line moves), and a change of an imported file, which the open file is
checked against again.  The targets are 50 ms (1,000 lines) and 300 ms (10,000 lines).

    python bench/lsp_speed.py [--quick] [--edits N] [--hostile]

Prints the median and the slowest of the edits per size, and the same work done in-process
with a full parse and check (``btc check``'s cost), for comparison.  ``--hostile`` instead
opens each hostile file of tests/test_lsp.py (deep, wide, exponential, malformed) in a fresh
server and prints the seconds to its diagnostics and the server's peak memory.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from lspclient import Client  # noqa: E402

TARGETS = {1_000: 0.050, 10_000: 0.300}


def generate(lines: int) -> str:
    """A file of about ``lines`` lines: a main fallback over many rule trees of 10 lines."""
    body: list[str] = []
    names: list[str] = []
    i = 0
    while len(body) + len(names) + 4 < lines:
        name = f"rule{i}"
        names.append(name)
        body += [
            f"# rule {i}: jump when something is ahead",
            f"tree {name}:",
            "    sequence:",
            "        can_jump",
            "        fallback:",
            f"            obstacle(1, {i % 3})",
            "            enemy(2, 0)",
            "            not obstacle(1, -1)",
            "        jump",
            "",
        ]
        i += 1
    head = ["import platformer", "", "tree main:", "    fallback:"]
    head += [f"        {n}" for n in names] + ["        right", ""]
    return "\n".join(head + body) + "\n"


def at(line: int, column: int, end: int | None = None) -> dict:
    return {
        "start": {"line": line, "character": column},
        "end": {"line": line, "character": column if end is None else end},
    }


def timed_edit(client: Client, u: str, version: int, text: str, range: dict) -> float:
    start = time.perf_counter()
    client.change(u, version, text, range)
    client.diagnostics(u, version)
    return time.perf_counter() - start


def in_process(text: str, repeat: int) -> float:
    """The median seconds of a full parse and check of ``text`` (what btc check does)."""
    from btc.checker import check
    from btc.parser import parse

    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        check(parse(text, "bench.bt"))
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def bench(lines: int, edits: int, folder: Path) -> None:
    text = generate(lines)
    count = text.count("\n")
    path = folder / f"lines{lines}.bt"
    path.write_text(text)
    source = text.split("\n")
    # the `jump` of a rule tree in the middle of the file
    target = next(i for i in range(len(source) // 2, len(source)) if source[i] == "        jump")
    client = Client()
    try:
        client.initialize(folder)
        u = client.open(path, text)
        start = time.perf_counter()
        client.diagnostics(u, 1)
        opened = time.perf_counter() - start
        times = []
        for k in range(edits):
            # "jump" -> "jupm" -> "jump": every other check finds the unknown leaf
            new = "pm" if k % 2 == 0 else "mp"
            times.append(timed_edit(client, u, k + 2, new, at(target, 10, 12)))
        version = edits + 2
        newline = timed_edit(client, u, version, "        right\n", at(target, 0))
        client.close()
    finally:
        client.kill()
    full = in_process(text, 3)
    target_s = TARGETS[lines]
    print(
        f"{count:>6,} lines: edit -> diagnostics median {statistics.median(times) * 1000:6.1f} ms,"
        f" slowest {max(times) * 1000:6.1f} ms over {edits} edits (target {target_s * 1000:.0f}"
        f" ms); a new line {newline * 1000:6.1f} ms; open {opened * 1000:6.1f} ms;"
        f" a full parse + check in-process {full * 1000:6.1f} ms"
    )


def bench_import(edits: int, folder: Path) -> None:
    """An open 1,000-line file importing an open library: edits of the library."""
    lib = "import platformer\n" + "".join(
        f"tree lib{i}: sequence(jump, right)\n" for i in range(50)
    )
    (folder / "lib.bt").write_text(lib)
    text = generate(1_000).replace("import platformer", 'import platformer\nimport "lib.bt"', 1)
    path = folder / "user.bt"
    path.write_text(text)
    client = Client()
    try:
        client.initialize(folder)
        u = client.open(path, text)
        client.diagnostics(u, 1)
        lib_u = client.open(folder / "lib.bt", lib)
        client.diagnostics(lib_u, 1)
        times = []
        for k in range(edits):
            new = "pm" if k % 2 == 0 else "mp"
            start = time.perf_counter()
            client.change(lib_u, k + 2, new, at(1, 23, 25))
            client.diagnostics(lib_u, k + 2)
            client.wait("textDocument/publishDiagnostics", lambda p: p["uri"] == u)
            times.append(time.perf_counter() - start)
        client.close()
    finally:
        client.kill()
    print(
        f"an edit of an imported file -> the importer's diagnostics (1,000 lines): median"
        f" {statistics.median(times) * 1000:6.1f} ms, slowest {max(times) * 1000:6.1f} ms"
    )


def bench_hostile() -> None:
    from test_lsp import HOSTILE

    with tempfile.TemporaryDirectory() as folder:
        for name, text in HOSTILE.items():
            client = Client()
            try:
                client.initialize(folder)
                start = time.perf_counter()
                u = client.open(Path(folder) / "hostile.bt", text)
                found = client.diagnostics(u)
                seconds = time.perf_counter() - start
                memory = client.peak_memory()
                client.close()
            finally:
                client.kill()
            shown = f"{memory / 2**20:5.0f} MB" if memory else "    ? MB"
            path = Path(folder) / "hostile.bt"
            path.write_text(text, encoding="utf-8", errors="surrogatepass")
            start = time.perf_counter()
            check = subprocess.Popen(
                [sys.executable, "-m", "btc", "check", str(path)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            _, _, usage = os.wait4(check.pid, 0)
            check_seconds = time.perf_counter() - start
            print(
                f"{name:<36} lsp: {seconds:5.2f} s to {len(found)} diagnostics, peak {shown};"
                f" btc check: {check_seconds:5.2f} s, peak {usage.ru_maxrss / 1024:5.0f} MB"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="5 edits per size")
    parser.add_argument("--edits", type=int, default=20, help="edits per size (default 20)")
    parser.add_argument("--hostile", action="store_true", help="the hostile files instead")
    args = parser.parse_args()
    if args.hostile:
        bench_hostile()
        return
    edits = 5 if args.quick else args.edits
    with tempfile.TemporaryDirectory() as folder:
        for lines in TARGETS:
            bench(lines, edits, Path(folder))
        bench_import(edits, Path(folder))


if __name__ == "__main__":
    main()
